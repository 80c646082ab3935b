"""Checkpoint selection by validation: success on held-out random segments, never the evaluation
suites' tracks or seeds.

Each checkpoint's deterministic policy flies one episode on each of ``--episodes`` fresh random
segments (seed 987654321, which no evaluation suite and no training run uses) of three sets:

* ``L1``: evaluation level 1's worlds and stress spawns, 4 waypoints, 150 steps;
* ``L4``: the same on level 4;
* ``L1long``: level-1 worlds with 8 waypoints (6 gates), walls at +-120 m, 350 steps: whether the
  policy keeps racing after the two gates of a training segment (the named tracks have 8-12).

The selection score is the mean of the three. Writes results/validation.json (merged with the
checkpoints measured before) and the ``validation`` section of BENCHMARKS.md.

    .venv/bin/python benchmarks/validate.py RUN_DIR ITERATION [ITERATION ...] [--episodes 128]
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import torch
from _common import RESULTS, machine_info, write_results
from train import curve_env_cfg, success_rate

from dronerace.cfg import load_yaml
from dronerace.learn.checkpoint import checkpoint_path
from dronerace.learn.config import train_cfg_from_dict

SEED = 987_654_321
WALLS = ((-120.0, -120.0, -60.0), (120.0, 120.0, 100.0))
SETS = ("L1", "L4", "L1long")


def validation_cfgs(env_cfg) -> dict:
    """The three validation env configs built from a run's env (its camera and observations)."""
    base = replace(env_cfg, sim=replace(env_cfg.sim, compile=False),
                   episode=replace(env_cfg.episode, max_steps=150))
    l1 = curve_env_cfg(base, 1)
    long = replace(l1, episode=replace(l1.episode, max_steps=350),
                   world=replace(l1.world, generator=replace(l1.world.generator, num_waypoints=8),
                                 bounds_lo=WALLS[0], bounds_hi=WALLS[1]))
    return {"L1": l1, "L4": curve_env_cfg(base, 4), "L1long": long}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="training run directory")
    parser.add_argument("iterations", type=int, nargs="+", help="checkpoint iterations to validate")
    parser.add_argument("--episodes", type=int, default=128)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = train_cfg_from_dict(load_yaml(args.run / "config.yaml"), str(args.run / "config.yaml"))
    cfgs = validation_cfgs(cfg.env)
    path = RESULTS / "validation.json"
    payload = json.loads(path.read_text()) if path.exists() else {"points": []}
    points = [p for p in payload["points"] if not (p["run"] == args.run.name and p["iteration"] in args.iterations)]
    for it in args.iterations:
        ckpt = checkpoint_path(args.run, it)
        row = {"run": args.run.name, "iteration": it,
               **{k: success_rate(ckpt, c, args.episodes, SEED)["success"] for k, c in cfgs.items()}}
        row["score"] = sum(row[k] for k in SETS) / len(SETS)
        print(row, flush=True)
        points.append(row)
    points.sort(key=lambda p: (p["run"], p["iteration"]))
    payload = {"machine": machine_info("cpu"), "episodes": args.episodes, "seed": SEED, "points": points}
    best = max(points, key=lambda p: p["score"])
    lines = ["## validation", "",
             f"`benchmarks/validate.py`: deterministic policy, one episode on each of {args.episodes} fresh "
             f"random segments per set (seed {SEED}, used by no evaluation suite): L1 / L4 = evaluation "
             "levels 1 / 4 (4 waypoints, 150 steps), L1long = level-1 worlds with 8 waypoints and walls at "
             "+-120 m (350 steps); score = their mean. Best: "
             f"`{best['run']}` iteration {best['iteration']} (score {best['score']:.3f}).", "",
             "| run | iteration | L1 % | L4 % | L1long % | score |", "|---|---|---|---|---|---|"]
    lines += [f"| {p['run']} | {p['iteration']} | {100 * p['L1']:.0f} | {100 * p['L4']:.0f} | "
              f"{100 * p['L1long']:.0f} | {p['score']:.3f} |" for p in points]
    print(write_results("validation", payload, "\n".join(lines)))


if __name__ == "__main__":
    main()
