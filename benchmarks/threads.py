"""Thread settings beside a busy process: throughput of every command that steps the env, idle and
with one spinning process beside it, per torch thread count, Warp camera thread count and
``OMP_WAIT_POLICY``.

A user's machine always runs something else. Each case runs in its own subprocess (so the thread
settings and the OpenMP environment apply from the start), first on the idle machine, then with a
pure-Python busy loop (one core at 100 %) beside it. Commands and what is timed:

* ``train``: ``dronerace train --config depth`` (the shipped chain's stage 2; 128 envs x 50 steps,
  5 epochs of 4 minibatches), samples/s of the iterations after the first;
* ``eval``: the shipped policy flying a level-1 evaluation case (100 envs), env-steps/s;
* ``fly``: the shipped policy flying one drone on a level-1 world (``dronerace fly``), env-steps/s;
* ``gym``: ``dronerace.gym.make_vector_env`` (64 envs, ``cpu`` preset, 36 x 64 depth), random
  actions, env-steps/s.

    .venv/bin/python benchmarks/threads.py [--quick] [--commands train eval fly gym]

Writes results/threads.json and the threads section of BENCHMARKS.md (ratio = beside / idle of
the same setting; the defaults the commands use are marked).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _common import machine_info, write_results  # noqa: E402

SETTINGS = [  # (torch threads, camera threads, OMP_WAIT_POLICY)
    (1, 1, ""), (2, 2, ""), (2, 2, "PASSIVE"), (1, 2, ""), (2, 1, "")]
TARGET_S = 6.0
"""s of timed stepping per env case (1.0 with --quick)."""


def worker(command: str, camera_threads: int, quick: bool) -> float:
    """Throughput of one command in this process (its thread settings already applied)."""
    import torch

    from dronerace.env.racing_env import RacingEnv
    from dronerace.evaluate.policies import resolve_policy

    target = 1.0 if quick else TARGET_S
    if command == "train":
        from dronerace.learn.train import train

        with tempfile.TemporaryDirectory() as tmp:
            overrides = ["num_envs=128", "ppo.num_steps_per_env=50", "ppo.minibatch_size=1600",
                         f"run.iterations={2 if quick else 4}", "run.progress_bar=false", "run.save_interval=1000000",
                         f"run.torch_threads={torch.get_num_threads()}", "curriculum.enabled=false",
                         f"env.camera.cpu_threads={camera_threads}"]
            train("depth", overrides, run_dir=Path(tmp) / "run", seed=0)
            lines = [json.loads(x) for x in (Path(tmp) / "run" / "progress.jsonl").read_text().splitlines()][1:]
        return statistics.median(128 * 50 / (x["Perf/collection_time"] + x["Perf/learning_time"]) for x in lines)
    if command == "gym":
        from dronerace.gym import make_vector_env

        env = make_vector_env(64, preset="cpu", seed=0, camera={"cpu_threads": camera_threads})
        env.reset(seed=0)
        step = lambda: env.step(env.action_space.sample())  # noqa: E731
        n = 64
    else:
        from dataclasses import replace

        from dronerace.evaluate.policies import checkpoint_env_cfg
        from dronerace.evaluate.rollout import case_env_cfg
        from dronerace.evaluate.suites import FULL, build_cases

        base = checkpoint_env_cfg("shipped")
        base = replace(base, camera=replace(base.camera, cpu_threads=camera_threads))
        case = build_cases("levels", FULL, seed=0, level=1)[0]
        n = 100 if command == "eval" else 1
        env = RacingEnv(case_env_cfg(base, case), n, "cpu", 0)
        policy = resolve_policy("shipped", env, "cpu")
        obs = env.get_observations()

        def step() -> None:
            nonlocal obs
            with torch.inference_mode():
                obs = env.step(policy(obs))[0]
    for _ in range(5):
        step()
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < target:
        step()
        steps += 1
    return n * steps / (time.perf_counter() - t0)


def measure(command: str, setting: tuple[int, int, str], quick: bool) -> float:
    torch_threads, camera_threads, wait = setting
    env = os.environ | {"OMP_NUM_THREADS": str(torch_threads)}
    env.pop("OMP_WAIT_POLICY", None)
    if wait:
        env["OMP_WAIT_POLICY"] = wait
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import torch; torch.set_num_threads({torch_threads}); "
            f"from threads import worker; print('RESULT', worker({command!r}, {camera_threads}, {quick}))")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    return float(next(ln for ln in out.splitlines() if ln.startswith("RESULT")).split()[1])


def spinner() -> subprocess.Popen:
    """One core busy: a pure-Python loop (no threads of its own)."""
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def markdown(rows: list[dict], info: dict, load: float) -> str:
    lines = ["## threads", "",
             f"Throughput idle and beside one spinning process (a Python busy loop on one core), per torch threads x "
             f"Warp camera threads x OMP_WAIT_POLICY; each case in its own process. {info['cpu']}, {info['cores']} "
             f"cores, torch {info['torch']}; 1-min load {load:.1f} at start (other agents' jobs may have shared the "
             "machine: see the JSON's load per case). Units: samples/s (train) or env-steps/s. Script: "
             "benchmarks/threads.py.", "",
             "| command | torch threads | camera threads | OMP_WAIT_POLICY | idle | beside a busy process | ratio |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['command']} | {r['torch_threads']} | {r['camera_threads']} | {r['wait'] or 'default'} "
                     f"| {r['idle']:,.0f} | {r['busy']:,.0f} | {r['ratio']:.2f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--commands", nargs="*", default=["train", "eval", "fly", "gym"])
    args = parser.parse_args()
    load = os.getloadavg()[0]
    rows = []
    for command in args.commands:
        for setting in SETTINGS:
            row = {"command": command, "torch_threads": setting[0], "camera_threads": setting[1], "wait": setting[2],
                   "load_before": os.getloadavg()[0]}
            row["idle"] = measure(command, setting, args.quick)
            spin = spinner()
            try:
                time.sleep(0.5)
                row["busy"] = measure(command, setting, args.quick)
            finally:
                spin.kill()
                spin.wait()
            row["ratio"] = row["busy"] / row["idle"]
            rows.append(row)
            print(row, flush=True)
    info = machine_info()
    if args.quick:
        print(markdown(rows, info, load))
        return
    write_results("threads", {"machine": info, "load_1min_at_start": load, "rows": rows}, markdown(rows, info, load))


if __name__ == "__main__":
    main()
