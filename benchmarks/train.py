"""End-to-end PPO throughput of the training presets: samples/s, collection vs update time.

Runs ``dronerace.learn.train.train`` for a few iterations per preset and thread count (the first
is warm-up and not counted) on the real racing env and reads the per-iteration times from
progress.jsonl. The ``cpu`` preset uses its shipped DCE (``--encoder`` picks other weights of its
resolution); ``depth`` is the shipped policy's stage 2 at full obstacle density (its curriculum
off: level-4 worlds, where most of that stage's iterations run).

    .venv/bin/python benchmarks/train.py [--quick] [--device cpu] [--presets state cpu depth] [--threads 1 2]
                                         [--ranks 1 2]

``--ranks R`` runs the preset on R torchrun processes (CPU: gloo), each with 1/R of its envs and
minibatch, so that an iteration collects and learns from the same samples as one process; the
times are rank 0's, the samples all ranks'. On the CPU a thread count times process count above the
machine's cores is skipped.

``--curve RUN_DIR`` instead evaluates every checkpoint of a training run: the deterministic policy
(``load_policy``) flies one episode on each of ``--episodes`` fresh random segments of the run's
env config, or with ``--level L`` of evaluation level L (its worlds and stress spawns, the run's
episode length), a seed the run never used; success = the episode finished (passed waypoint 2).
``--own-tracks`` (naive runs) flies the run's own fixed training tracks instead, one per env.
It writes results/NAME.json, results/NAME.png and the NAME section (``--name``, default train_curve).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from itertools import product
from pathlib import Path

import torch
from _common import RESULTS, machine_info, write_results

from dronerace.errors import ConfigError
from dronerace.learn.config import load_train_cfg, per_rank_overrides
from dronerace.learn.train import train

PRESETS = ("state", "cpu", "depth")
PRESET_OVERRIDES = {"depth": ["curriculum.enabled=false"]}
"""per preset: what makes its measured iterations representative (depth: full density from the start)."""


def measure(preset: str, iterations: int, device: str, quick: bool, encoder: str | None, threads: int,
            ranks: int = 1) -> dict:
    cfg = load_train_cfg(preset)
    overrides = [f"run.iterations={iterations + 1}", "run.progress_bar=false", f"run.save_interval={10**6}",
                 f"run.torch_threads={threads}", *PRESET_OVERRIDES.get(preset, [])]
    if quick:
        overrides += ["num_envs=8", "ppo.num_steps_per_env=16", "ppo.minibatch_size=32", "ppo.num_learning_epochs=1"]
    if encoder:
        overrides.append(f"encoder.weights={encoder}")
    total = load_train_cfg(preset, overrides)
    try:
        per_rank = per_rank_overrides(total, preset, ranks)
    except ConfigError as e:
        raise SystemExit(f"--ranks {ranks}: {e}") from None
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / preset
        if ranks == 1:
            # a fresh compile per run: graphs cached by an earlier run (another thread count) count
            # towards dynamo's recompile limit, past which the simulator would silently run eager
            torch._dynamo.reset()
            train(preset, overrides, run_dir=run, device=device, seed=0)
        else:
            cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={ranks}",
                   "-m", "dronerace.cli", "train", "--config", preset, "--run-dir", str(run), "--seed", "0",
                   "--device", device, *overrides, *per_rank]
            subprocess.run(cmd, check=True, env=os.environ | {"OMP_NUM_THREADS": str(threads)})
        lines = [json.loads(ln) for ln in (run / "progress.jsonl").read_text().splitlines()][1:]
    collect = statistics.median(ln["Perf/collection_time"] for ln in lines)
    learn = statistics.median(ln["Perf/learning_time"] for ln in lines)
    samples = total.num_envs * total.ppo.num_steps_per_env
    return {"preset": preset, "threads": threads, "ranks": ranks, "num_envs": total.num_envs,
            "horizon": total.ppo.num_steps_per_env,
            "epochs": total.ppo.num_learning_epochs, "minibatch": total.ppo.minibatch_size,
            "camera": f"{cfg.env.camera.height}x{cfg.env.camera.width}" if cfg.env.obs.camera else "none",
            "iterations_measured": len(lines), "samples_per_iteration": samples,
            "collection_s": collect, "update_s": learn, "samples_per_s": samples / (collect + learn),
            "collection_samples_per_s": samples / collect}


def success_rate(checkpoint: Path, env_cfg, episodes: int, seed: int, track_state: torch.Tensor | None = None) -> dict:
    """First-episode outcome of each of ``episodes`` envs under the deterministic policy.

    ``track_state``: the env generator state a naive run drew its fixed tracks from (its checkpoints'
    ``track_generator_state``): fly those training tracks instead of fresh ones (``episodes`` must
    be the run's ``num_envs``)."""
    from dronerace.env.racing_env import RacingEnv
    from dronerace.env.terminations import Termination
    from dronerace.learn.policy import load_policy

    policy = load_policy(checkpoint)
    env = RacingEnv(env_cfg, episodes, "cpu", seed)
    if track_state is not None:
        env.generator.set_state(track_state)
    obs = env.randomize()
    outcome = torch.full((episodes,), -1)  # -1 running, 0 finish, 1 crash, 2 timeout
    with torch.inference_mode():
        for _ in range(env.max_episode_length):
            obs, _, done, extras = env.step(policy(obs))
            t = extras["step"]
            code = torch.where(t.termination == Termination.FINISH, 0, torch.where(t.timed_out, 2, 1))
            outcome = torch.where((outcome < 0) & done, code, outcome)
            if bool((outcome >= 0).all()):
                break
    return {"success": float((outcome == 0).float().mean()), "crash": float((outcome == 1).float().mean()),
            "timeout": float((outcome == 2).float().mean())}


def curve_env_cfg(env_cfg, level: int | None):
    """The run's own env, or random tracks of an evaluation level (its worlds and stress spawns),
    with the run's episode length."""
    if level is None:
        return env_cfg
    from dataclasses import replace

    from dronerace.evaluate.rollout import case_env_cfg
    from dronerace.evaluate.suites import FULL, build_cases

    case = build_cases("levels", FULL, seed=0, level=level)[0]
    cfg = case_env_cfg(env_cfg, case)
    return replace(cfg, episode=replace(cfg.episode, max_steps=env_cfg.episode.max_steps))


def curve(run_dir: Path, episodes: int, name: str, every: int, level: int | None = None,
          own_tracks: bool = False) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import yaml

    from dronerace.learn.checkpoint import list_checkpoints
    from dronerace.learn.config import train_cfg_from_dict

    cfg = train_cfg_from_dict(yaml.safe_load((run_dir / "config.yaml").read_text()), str(run_dir))
    compiled = cfg.env.sim.compile
    cfg.env.sim.compile = False  # bit-identical physics; avoids a recompile per checkpoint
    env_cfg = curve_env_cfg(cfg.env, level)
    where = f"level-{level} random tracks (stress spawns)" if level else f"{cfg.env_preset} env"
    if own_tracks:
        if not cfg.run.naive or level:
            raise SystemExit("--own-tracks: only for a naive run (its fixed training tracks), without --level")
        episodes, where = cfg.num_envs, f"{cfg.env_preset} env: the run's own fixed training tracks"
    wall = {json.loads(ln)["iteration"]: json.loads(ln)["wall_s"]
            for ln in (run_dir / "progress.jsonl").read_text().splitlines()}
    points = []
    checkpoints = list_checkpoints(run_dir)
    for path in checkpoints[every - 1::every] + ([] if len(checkpoints) % every == 0 else checkpoints[-1:]):
        state = torch.load(path, map_location="cpu", weights_only=True)
        it = int(state["iter"])
        points.append({"iteration": it, "wall_s": wall.get(it), "samples": it * cfg.num_envs * cfg.ppo.num_steps_per_env,
                       **success_rate(path, env_cfg, episodes, seed=987_654_321,
                                      track_state=state["track_generator_state"] if own_tracks else None)})
        print(points[-1])
    fig, ax = plt.subplots(figsize=(6, 3.5))
    minutes = [p["wall_s"] / 60 for p in points]
    for key in ("success", "crash", "timeout"):
        ax.plot(minutes, [100 * p[key] for p in points], marker="o", ms=3, label=key)
    ax.axhline(90, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("training wall time [min]")
    ax.set_ylabel(f"% of {episodes} random segments")
    ax.set_title(f"{run_dir.name}: deterministic policy, {where}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    RESULTS.mkdir(parents=True, exist_ok=True)
    fig.savefig(RESULTS / f"{name}.png", dpi=110)
    payload = {"machine": machine_info("cpu"), "run": str(run_dir), "episodes": episodes, "level": level, "max_steps": env_cfg.episode.max_steps, "points": points}
    best = max(points, key=lambda p: p["success"])
    md = (f"## {name}\n\nSuccess of the deterministic policy of each checkpoint of `{run_dir.name}` "
          f"({cfg.env_preset} env, {cfg.num_envs} envs x {cfg.ppo.num_steps_per_env} steps per iteration, "
          f"initial log-std {cfg.policy.init_log_std:g}, simulator {'compiled' if compiled else 'eager'} in training, "
          f"{cfg.run.torch_threads or 'default'} torch thread(s)) on "
          f"{episodes} {'' if own_tracks else 'fresh random '}segments of the {where}, "
          f"{env_cfg.episode.max_steps}-step episodes; wall time = the run's own training time. Best: "
          f"{100 * best['success']:.0f} % at iteration {best['iteration']} ({best['wall_s'] / 60:.1f} min). "
          f"Plot: results/{name}.png.\n\n| iteration | wall min | success % | crash % | timeout % |\n"
          f"|---|---|---|---|---|\n" + "\n".join(
              f"| {p['iteration']} | {p['wall_s'] / 60:.1f} | {100 * p['success']:.0f} | {100 * p['crash']:.0f} | "
              f"{100 * p['timeout']:.0f} |" for p in points) + "\n")
    print(write_results(name, payload, md))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes, to validate the script")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, nargs="+", default=[1],
                        help="torch CPU threads, one measurement per count (default 1)")
    parser.add_argument("--ranks", type=int, nargs="+", default=[1],
                        help="torchrun processes, one measurement per count (default 1; envs and minibatch split)")
    parser.add_argument("--presets", nargs="+", choices=PRESETS, default=["state", "cpu"],
                        help="presets to measure (default state cpu)")
    parser.add_argument("--iterations", type=int, default=3, help="measured iterations per preset")
    parser.add_argument("--encoder", default=None, help="DCE weights for the cpu preset (36x64)")
    parser.add_argument("--curve", type=Path, default=None, metavar="RUN_DIR",
                        help="evaluate the checkpoints of a run instead (success vs wall time)")
    parser.add_argument("--episodes", type=int, default=256, help="segments per checkpoint for --curve")
    parser.add_argument("--every", type=int, default=1, help="--curve: every K-th checkpoint (and the last)")
    parser.add_argument("--name", default="train_curve", help="result name for --curve (json, png, section)")
    parser.add_argument("--level", type=int, default=None, choices=(1, 2, 3, 4),
                        help="--curve on random tracks of this evaluation level (default: the run's env)")
    parser.add_argument("--own-tracks", action="store_true",
                        help="--curve of a naive run on its own fixed training tracks instead of fresh ones")
    args = parser.parse_args()
    torch.set_num_threads(args.threads[0])
    if args.curve is not None:
        curve(args.curve, args.episodes, args.name, max(1, args.every), args.level, args.own_tracks)
        return
    load = os.getloadavg()[0]
    cores = os.cpu_count() or 1
    combos = [(t, r) for t in args.threads for r in args.ranks if args.device != "cpu" or t * r <= cores]
    for t, r in sorted(set(product(args.threads, args.ranks)) - set(combos)):
        print(f"skipped: {t} thread(s) x {r} process(es) need more than the {cores} cores (it would time oversubscription)")
    rows = [measure(p, 1 if args.quick else args.iterations, args.device, args.quick, args.encoder, t, r)
            for p in args.presets for t, r in combos]
    # each row ran with its own thread count (train() sets it per run): record the counts, not the last one
    payload = {"machine": machine_info(args.device) | {"torch_threads": args.threads}, "load_avg_1min_at_start": load,
               "quick": args.quick, "results": rows}
    table = ["| preset | torch threads | processes | envs x horizon (all processes) | camera | samples/s | "
             "collection s/it | update s/it |", "|---|---|---|---|---|---|---|---|"]
    table += [f"| {r['preset']} | {r['threads']} | {r['ranks']} | {r['num_envs']} x {r['horizon']} | {r['camera']} | "
              f"{r['samples_per_s']:.0f} | {r['collection_s']:.2f} | {r['update_s']:.2f} |" for r in rows]
    info = payload["machine"]
    md = (f"## train\n\nEnd-to-end PPO (rollout incl. randomize + GAE + update), median of "
          f"{rows[0]['iterations_measured']} iterations after one warm-up; {info['cpu']}, "
          f"device {args.device}, 1-min load average {load:.1f} at start"
          f"{' (QUICK sizes, not representative)' if args.quick else ''}.\n\n" + "\n".join(table) + "\n")
    if args.quick:
        print(md)
        print(json.dumps(payload, indent=2))
        return
    print(write_results("train", payload, md))
    print(md)


if __name__ == "__main__":
    main()
