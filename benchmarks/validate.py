"""Checkpoint selection by validation: success on held-out random segments, never the evaluation
suites' tracks or seeds.

Each checkpoint's deterministic policy flies one episode on each of ``--episodes`` fresh random
segments (seed 987654321, which no evaluation suite and no training run uses) of three sets:

* ``L1``: evaluation level 1's worlds and stress spawns, 4 waypoints, 150 steps;
* ``L4``: the same on level 4;
* ``L1long``: level-1 worlds with 8 waypoints (6 gates), walls at +-120 m, 350 steps: whether the
  policy keeps racing after the two gates of a training segment (the named tracks have 8-12);
* ``L4close``: level-4 worlds whose obstacles may stand right beside and behind the gates (no
  extra clearance), legs of 3-18 m, gates of 1.0-2.0 m, 6 waypoints, walls at +-120 m, 200 steps:
  the situation of the hard tracks, on random worlds (added with the ``depth_close`` stage).

The selection score (``score``) is the mean of all four sets; ``score3``, the mean of the first
three, is the score of the checkpoints measured before ``L4close`` existed. Writes
results/validation.json (merged with the checkpoints measured before) and the ``validation`` section of BENCHMARKS.md.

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
SETS3 = ("L1", "L4", "L1long")
SETS = SETS3 + ("L4close",)


def validation_cfgs(env_cfg) -> dict:
    """The four validation env configs built from a run's env (its camera and observations)."""
    base = replace(env_cfg, sim=replace(env_cfg.sim, compile=False),
                   episode=replace(env_cfg.episode, max_steps=150))
    l1 = curve_env_cfg(base, 1)
    long = replace(l1, episode=replace(l1.episode, max_steps=350),
                   world=replace(l1.world, generator=replace(l1.world.generator, num_waypoints=8),
                                 bounds_lo=WALLS[0], bounds_hi=WALLS[1]))
    l4 = curve_env_cfg(base, 4)
    gen, obstacles = l4.world.generator, l4.world.obstacles
    close = replace(l4, episode=replace(l4.episode, max_steps=200), world=replace(
        l4.world, generator=replace(gen, num_waypoints=6, r_range=(3.0, 18.0), size_range=(1.0, 2.0)),
        obstacles=replace(obstacles, extra_clearance=0.0), bounds_lo=WALLS[0], bounds_hi=WALLS[1]))
    return {"L1": l1, "L4": l4, "L1long": long, "L4close": close}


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
        row["score3"] = sum(row[k] for k in SETS3) / len(SETS3)
        row["score"] = sum(row[k] for k in SETS) / len(SETS)
        print(row, flush=True)
        points.append(row)
    points.sort(key=lambda p: (p["run"], p["iteration"]))
    payload = {"machine": machine_info("cpu"), "episodes": args.episodes, "seed": SEED, "points": points}
    for p in points:  # rows measured before L4close existed: their score is the three-set one
        if "L4close" not in p and "score" in p:
            p["score3"] = p.pop("score")
    best = max((p for p in points if "L4close" in p), key=lambda p: p["score"])
    lines = ["## validation", "",
             f"`benchmarks/validate.py`: deterministic policy, one episode on each of {args.episodes} fresh "
             f"random segments per set (seed {SEED}, used by no evaluation suite): L1 / L4 = evaluation "
             "levels 1 / 4 (4 waypoints, 150 steps), L1long = level-1 worlds with 8 waypoints and walls at "
             "+-120 m (350 steps), L4close = level-4 worlds with obstacles beside and behind the gates (no "
             "extra clearance, legs 3-18 m, gates 1-2 m, 6 waypoints, 200 steps); score = the mean of "
             "the four, score3 = the mean of the first three (the rows measured before L4close). Best: "
             f"`{best['run']}` iteration {best['iteration']} (score {best['score']:.3f}).", "",
             "| run | iteration | L1 % | L4 % | L1long % | L4close % | score3 | score |",
             "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {p['run']} | {p['iteration']} | {100 * p['L1']:.0f} | {100 * p['L4']:.0f} | "
              f"{100 * p['L1long']:.0f} | {_pct(p.get('L4close'))} | {p['score3']:.3f} | "
              f"{_fmt(p.get('score'))} |" for p in points]
    print(write_results("validation", payload, "\n".join(lines)))


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.0f}"


def _fmt(x: float | None) -> str:
    return "—" if x is None else f"{x:.3f}"


if __name__ == "__main__":
    main()
