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

    .venv/bin/python benchmarks/threads.py [--quick] [--commands train eval fly gym] [--repeats 3]
        [--settings 1/1 1/2 2/2/PASSIVE] [--beside "what else ran"]

Each case is measured ``--repeats`` times, idle and beside the spinning process in turn; a row
gives the medians (ratio = median beside / median idle of the same setting) and the JSON every
measurement. Writes results/threads.json and the threads section of BENCHMARKS.md; cases not
measured in this run (other commands or settings) keep their earlier rows, with their own date,
repeats, load and what ran beside them.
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
from _common import RESULTS, machine_info, write_results  # noqa: E402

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


def parse_setting(text: str) -> tuple[int, int, str]:
    """``T/C`` or ``T/C/WAIT`` (torch threads, camera threads, OMP_WAIT_POLICY) as a setting."""
    parts = text.split("/")
    if len(parts) not in (2, 3) or not all(p.isdigit() and int(p) > 0 for p in parts[:2]):
        raise argparse.ArgumentTypeError(f"{text!r}: expected TORCH/CAMERA[/OMP_WAIT_POLICY], e.g. 1/2 or 2/2/PASSIVE")
    return int(parts[0]), int(parts[1]), parts[2] if len(parts) == 3 else ""


def measure_case(command: str, setting: tuple[int, int, str], repeats: int, quick: bool) -> dict:
    """Medians of ``repeats`` idle and busy measurements, taken in turn (so a change of the machine's
    load during the case shows in both)."""
    idle, busy, loads = [], [], []
    for _ in range(repeats):
        loads.append(os.getloadavg()[0])
        idle.append(measure(command, setting, quick))
        spin = spinner()
        try:
            time.sleep(0.5)
            busy.append(measure(command, setting, quick))
        finally:
            spin.kill()
            spin.wait()
    row = {"command": command, "torch_threads": setting[0], "camera_threads": setting[1], "wait": setting[2],
           "repeats": repeats, "idle_runs": idle, "busy_runs": busy, "load_before": loads,
           "idle": statistics.median(idle), "busy": statistics.median(busy)}
    row["ratio"] = row["busy"] / row["idle"]
    return row


def key(row: dict) -> tuple:
    """A row's case: command, setting, and the CPU's vector flags (rows of another machine are kept)."""
    return row["command"], row["torch_threads"], row["camera_threads"], row["wait"], _flags(row)


def _flags(row: dict) -> str:
    return ", ".join(row["cpu_flags"]) if "cpu_flags" in row else "not recorded"


def merged(new: list[dict], old: list[dict]) -> list[dict]:
    """This run's rows, and the earlier rows of the cases it did not measure, in command then setting order."""
    measured = {key(r) for r in new}
    rows = new + [r for r in old if key(r) not in measured]
    commands = ["train", "eval", "fly", "gym"]
    return sorted(rows, key=lambda r: (commands.index(r["command"]) if r["command"] in commands else 99,
                                       SETTINGS.index(key(r)[1:4]) if key(r)[1:4] in SETTINGS else 99, key(r)[1:]))


def markdown(rows: list[dict], info: dict) -> str:
    lines = ["## threads", "",
             "Throughput idle and beside one spinning process (a Python busy loop on one core), per torch threads x "
             f"Warp camera threads x OMP_WAIT_POLICY; each measurement in its own process, idle and beside in turn. "
             f"{info['cpu']}, {info['cores']} cores, torch {info['torch']}. Idle and beside are medians over the "
             "row's repeats (ratio = median beside / median idle); the load column is the 1-min load before each "
             "repeat, and *else* says what else ran (a row measured beside other jobs is noisy). The machines named "
             "AMD EPYC differ (the CPU flags column; rows before 2026-12-25 10:00 did not record them): compare "
             "throughput only within a flags value. Units: samples/s (train) or env-steps/s. Script: "
             "benchmarks/threads.py.", "",
             "| command | torch threads | camera threads | OMP_WAIT_POLICY | CPU flags | idle | beside a busy process "
             "| ratio | repeats | date | load | else |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        loads = r["load_before"]
        lines.append(f"| {r['command']} | {r['torch_threads']} | {r['camera_threads']} | {r['wait'] or 'default'} "
                     f"| {_flags(r)} | {r['idle']:,.0f} | {r['busy']:,.0f} | {r['ratio']:.2f} | {r['repeats']} "
                     f"| {r['date']} | {'–'.join(f'{x:.1f}' for x in (min(loads), max(loads)))} | {r['beside']} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--commands", nargs="*", default=["train", "eval", "fly", "gym"])
    parser.add_argument("--settings", nargs="*", type=parse_setting, default=SETTINGS,
                        help="TORCH/CAMERA[/OMP_WAIT_POLICY] settings (default: all five)")
    parser.add_argument("--repeats", type=int, default=3, help="measurements per case, idle and beside each")
    parser.add_argument("--beside", default="not recorded (--beside)", help="what else ran, for the record")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    info = machine_info()
    rows = []
    for command in args.commands:
        for setting in args.settings:
            row = measure_case(command, setting, args.repeats, args.quick) | {
                "date": info["date"], "beside": args.beside, "cpu_flags": info["cpu_flags"]}
            rows.append(row)
            print(row, flush=True)
    if args.quick:
        print(markdown(rows, info))
        return
    path = RESULTS / "threads.json"
    old = json.loads(path.read_text())["rows"] if path.exists() else []
    rows = merged(rows, old)
    write_results("threads", {"machine": info, "rows": rows}, markdown(rows, info))


if __name__ == "__main__":
    main()
