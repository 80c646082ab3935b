"""Gymnasium adapter overhead: ``RacingVectorEnv.step`` next to ``RacingEnv.step`` (and SyncVectorEnv).

Run:  python benchmarks/gym.py [--quick] [--threads K]

Per N: env-steps/s of the bare batched ``RacingEnv.step`` (torch actions, same-track re-spawns:
the rsl_rl path), of ``RacingVectorEnv.step`` (numpy in and out, a new world per episode, final
observations for the ended envs, the SAME_STEP info dicts), and, for small N, of Gymnasium's
``SyncVectorEnv`` over N one-env ``RacingGymEnv`` (the only vector env before). Medians over
repeated blocks of steps; actions random around hover (``benchmarks/env.py``), so envs crash and
reset as in early training.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import torch
from gymnasium.vector import AutoresetMode, SyncVectorEnv

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine_info, write_results  # noqa: E402
from env import random_actions  # noqa: E402

from dronerace.env.config import load_env_cfg  # noqa: E402
from dronerace.env.gym_adapter import RacingGymEnv  # noqa: E402
from dronerace.env.gym_vector import RacingVectorEnv  # noqa: E402
from dronerace.env.racing_env import RacingEnv  # noqa: E402

CASES = (("state", 1), ("state", 64), ("state", 1024), ("cpu", 1), ("cpu", 64))
QUICK_CASES = (("state", 1), ("state", 4), ("cpu", 2))
SYNC_MAX_N = 64
"""Largest N measured with SyncVectorEnv (it steps its envs one by one)."""
BLOCK_S = 0.5
"""s of stepping per timed block (0.05 with --quick)."""
REPEATS = 5
"""Timed blocks per measurement (the median is reported)."""


def steps_per_s(step: Callable[[], object], n: int, quick: bool) -> float:
    """Median env-steps/s of ``step()`` (one step of n envs) over REPEATS blocks after two warm-up steps."""
    step()
    t0 = time.perf_counter()
    step()
    per_block = max(2, int((0.05 if quick else BLOCK_S) / max(time.perf_counter() - t0, 1e-6)))
    rates = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for _ in range(per_block):
            step()
        rates.append(n * per_block / (time.perf_counter() - t0))
    return statistics.median(rates)


def bench(preset: str, n: int, quick: bool) -> dict:
    """env-steps/s of the three ways to step ``n`` envs of ``preset``."""
    cfg = load_env_cfg(preset)
    gen = torch.Generator().manual_seed(0)
    row = {"preset": preset, "n": n}
    env = RacingEnv(cfg, n, "cpu", seed=0)
    row["racing_env"] = steps_per_s(lambda: env.step(random_actions(n, gen, env.device)), n, quick)
    env.close()
    vec = RacingVectorEnv(cfg, n)
    vec.reset(seed=0)
    row["vector_env"] = steps_per_s(lambda: vec.step(random_actions(n, gen, vec.env.device).numpy()), n, quick)
    vec.close()
    if n <= SYNC_MAX_N:
        sync = SyncVectorEnv([lambda: RacingGymEnv(cfg) for _ in range(n)], autoreset_mode=AutoresetMode.SAME_STEP)
        sync.reset(seed=0)
        row["sync_vector_env"] = steps_per_s(lambda: sync.step(random_actions(n, gen, "cpu").numpy()), n, quick)
        sync.close()
    row["vector_over_racing"] = row["vector_env"] / row["racing_env"]
    return row


def markdown(results: list[dict], info: dict) -> str:
    lines = [
        "## gym: Gymnasium vector env overhead",
        "",
        f"`OMP_NUM_THREADS=1 python benchmarks/gym.py` on {info['cpu']} ({info['cores']} cores, torch "
        f"{info['torch']}, {info['torch_threads']} threads), {info['date']}, 1-min load average "
        f"{info['load_avg_1min'][0]} before / {info['load_avg_1min'][1]} after (the other core was busy with a "
        "training run). env-steps/s, medians of 5 blocks; random actions around hover (crashes and resets "
        "included). `RacingVectorEnv` draws a new world at every episode end and renders the ended envs' "
        "final observations; `RacingEnv.step` re-spawns on the same track (the rsl_rl path).",
        "",
        "| preset | N | RacingEnv.step | RacingVectorEnv.step | ratio | SyncVectorEnv of RacingGymEnv |",
        "|---|---|---|---|---|---|",
    ]
    for r in results:
        sync = f"{r['sync_vector_env']:,.0f}" if "sync_vector_env" in r else "not run (steps envs one by one)"
        lines.append(f"| {r['preset']} | {r['n']} | {r['racing_env']:,.0f} | {r['vector_env']:,.0f} | "
                     f"{r['vector_over_racing']:.2f} | {sync} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes and budgets (checks the script)")
    parser.add_argument("--threads", type=int, default=None, help="torch CPU threads (default: torch's choice)")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    load_before = os.getloadavg()[0]
    results = []
    for preset, n in QUICK_CASES if args.quick else CASES:
        r = bench(preset, n, args.quick)
        print(f"{preset:6s} N={n:5d}: RacingEnv {r['racing_env']:9,.0f}  vector {r['vector_env']:9,.0f}  "
              f"sync {r.get('sync_vector_env', float('nan')):9,.0f} env-steps/s", flush=True)
        results.append(r)
    info = machine_info("cpu")
    info["load_avg_1min"] = [round(load_before, 2), round(os.getloadavg()[0], 2)]
    if args.quick:
        print("quick run: results not written")
        return
    write_results("gym", {"machine": info, "results": results}, markdown(results, info))


if __name__ == "__main__":
    main()
