"""Checkpoint selection by validation: success on held-out random segments, never the evaluation
suites' tracks or seeds.

Each checkpoint's deterministic policy flies one episode on each of ``--episodes`` fresh random
segments (seed 987654321, which no evaluation suite and no training run uses) of six sets:

* ``L1``: evaluation level 1's worlds and stress spawns, 4 waypoints, 150 steps;
* ``L4``: the same on level 4;
* ``L1long``: level-1 worlds with 8 waypoints (6 gates), walls at +-120 m, 350 steps: whether the
  policy keeps racing after the two gates of a training segment (the named tracks have 8-12);
* ``L4close``: level-4 worlds whose obstacles may stand right beside and behind the gates (no
  extra clearance), legs of 3-18 m, gates of 1.0-2.0 m, 6 waypoints, walls at +-120 m, 200 steps:
  the situation of the hard tracks, on random worlds (added with the ``depth_close`` stage);
* ``L4block``: ``L4close`` with a blocker on every flown segment (a wall across the straight line
  between two gates; added with the ``depth_block`` stage);
* ``L4slalom``: ``L4block`` with legs of 3-6 m, gates up to 0.6 rad (34 deg) oblique to the path,
  8 waypoints (6 gates) in 250 steps, and no obstacle but the gates' bars and the blockers: a
  random slalom of the hard ``walls`` track's kind (short legs, level-4 turns, a wall on every
  straight line, nothing else; added with the ``depth_slalom`` stage).
* ``K4``: ``L4`` with every track one of the generator's structured segment kinds (zigzags, wide
  entries, small gates, vertical gates, low gates, poles and walls across the line, frames, cages;
  in ``depth_structured``'s proportions, scaled to sum to 1): held-out random worlds of the kinds
  that the structured training draws, for selecting among its checkpoints without touching the
  ``structured`` or hard suites (added with issue 34's soups).

The selection score (``score``) is the mean of the sets a checkpoint was measured on, and ``sets``
says how many: rows measured before ``L4close`` (3), ``L4block`` (4), ``L4slalom`` (5) or ``K4`` (6)
existed keep their score; compare scores of rows with the same ``sets``. Writes
results/validation.json (merged with the checkpoints measured before) and the ``validation`` section of BENCHMARKS.md.

    .venv/bin/python benchmarks/validate.py RUN_DIR ITERATION [ITERATION ...] [--episodes 128]

A row is one (run, iteration, episodes, cpu): re-measuring with more episodes or on another CPU
adds a row (the same policy on another CPU model differs by float rounding, which a closed-loop
flight can amplify into a different outcome); rows from before the CPU was recorded have none.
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
from dronerace.learn.config import load_train_cfg, train_cfg_from_dict
from dronerace.world.config import OrbitPoolCfg

SEED = 987_654_321
WALLS = ((-120.0, -120.0, -60.0), (120.0, 120.0, 100.0))
SETS = ("L1", "L4", "L1long", "L4close", "L4block", "L4slalom", "K4")
KINDS_PRESET = "depth_structured"
"""The train preset whose structured kinds' proportions ``K4`` draws."""
WORLDS = 2
"""Version of the random world draws a row was measured on: 1 until 2026-12-23, when float rounding
still decided whether an orbit obstacle on an obstacle-free sphere stayed (the level-4 sets' worlds
changed with ``world.obstacles.ON_SPHERE_TOL``); 2 since. Rows without the field are version 1."""


def validation_cfgs(env_cfg) -> dict:
    """The validation env configs built from a run's env (its camera and observations)."""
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
    block = replace(close, world=replace(close.world, obstacles=replace(close.world.obstacles, blocker_share=1.0)))
    slalom = replace(block, episode=replace(block.episode, max_steps=250), world=replace(
        block.world, generator=replace(block.world.generator, num_waypoints=8, r_range=(3.0, 6.0),
                                       gamma_range=(0.0, 0.6)),
        obstacles=replace(block.world.obstacles, num_trees=0, num_walls=0, num_orbit=OrbitPoolCfg())))
    kinds = load_train_cfg(KINDS_PRESET).env.world.generator.kinds
    kinds = replace(kinds, share_scale=1.0 / sum(kinds.shares()))  # every track one of the kinds
    k4 = replace(l4, world=replace(l4.world, generator=replace(l4.world.generator, kinds=kinds)))
    return {"L1": l1, "L4": l4, "L1long": long, "L4close": close, "L4block": block, "L4slalom": slalom, "K4": k4}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="training run directory")
    parser.add_argument("iterations", type=int, nargs="+", help="checkpoint iterations to validate")
    parser.add_argument("--episodes", type=int, default=128)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = train_cfg_from_dict(load_yaml(args.run / "config.yaml"), str(args.run / "config.yaml"))
    cfgs = validation_cfgs(cfg.env)
    cpu = machine_info("cpu")["cpu"]
    rows = []
    for it in args.iterations:
        ckpt = checkpoint_path(args.run, it)
        row = {"run": args.run.name, "iteration": it, "episodes": args.episodes, "cpu": cpu, "worlds": WORLDS,
               **{k: success_rate(ckpt, c, args.episodes, SEED)["success"] for k, c in cfgs.items()}}
        row["score"], row["sets"] = sum(row[k] for k in SETS) / len(SETS), len(SETS)
        print(row, flush=True)
        rows.append(row)
    # read the file only now, so that runs validated side by side do not drop each other's rows
    path = RESULTS / "validation.json"
    old = json.loads(path.read_text())["points"] if path.exists() else []
    new = {_key(r) for r in rows}
    write([p for p in old if _key(p) not in new] + rows)


def write(points: list[dict]) -> None:
    """results/validation.json and the BENCHMARKS.md section of these rows (scores recomputed)."""
    for p in points:  # rows measured before a set existed: the mean of the sets they have
        p.setdefault("episodes", 128)  # rows measured before the count was recorded per row
        p.setdefault("worlds", 1)
        have = [k for k in SETS if k in p]
        p["score"], p["sets"] = sum(p[k] for k in have) / len(have), len(have)
        p.pop("score3", None)
    points.sort(key=lambda p: (p["run"], p["iteration"], p["episodes"], p.get("cpu") or "", p["worlds"]))
    payload = {"machine": machine_info("cpu"), "seed": SEED, "points": points}
    newest = max(p["worlds"] for p in points)
    sets = max(p["sets"] for p in points if p["worlds"] == newest)
    full = [p for p in points if p["sets"] == sets and p["worlds"] == newest]
    most = max(p["episodes"] for p in full)
    best = max((p for p in full if p["episodes"] == most), key=lambda p: p["score"])
    lines = ["## validation", "",
             "`benchmarks/validate.py`: deterministic policy, one episode on each of `episodes` fresh "
             f"random segments per set (seed {SEED}, used by no evaluation suite): L1 / L4 = evaluation "
             "levels 1 / 4 (4 waypoints, 150 steps), L1long = level-1 worlds with 8 waypoints and walls at "
             "+-120 m (350 steps), L4close = level-4 worlds with obstacles beside and behind the gates (no "
             "extra clearance, legs 3-18 m, gates 1-2 m, 6 waypoints, 200 steps), L4block = L4close with a "
             "wall across the straight line of every flown segment, L4slalom = L4block with legs of 3-6 m, "
             "gates up to 34 deg oblique, 8 waypoints (250 steps) and no other obstacles, K4 = L4 with every track "
             "one of the structured segment kinds (depth_structured's proportions); score = the mean of the sets a "
             "row was measured on (sets: 3 before L4close existed, 4 before L4block, 5 before L4slalom, 6 before "
             "K4; compare scores with the same sets); cpu = "
             "the CPU model of the row (— = before it was recorded: an Intel Xeon or an AMD EPYC; the same "
             "policy on another model can differ by a few episodes); worlds = the version of the world draws "
             "(1: until 2026-12-23, when float rounding decided whether some level-4 orbit obstacles stayed; "
             "2: since; compare scores within one version). Best of the rows with the most sets "
             f"({sets}) on worlds {newest} with the most episodes ({most}): "
             f"`{best['run']}` iteration {best['iteration']} (score {best['score']:.3f}).", "",
             "| run | iteration | episodes | cpu | worlds | " + " | ".join(f"{k} %" for k in SETS) + " | sets | score |",
             "|---|---|---|---|---|" + "---|" * (len(SETS) + 2)]
    lines += [f"| {p['run']} | {p['iteration']} | {p['episodes']} | {p.get('cpu') or '—'} | {p['worlds']} | "
              + " | ".join(_pct(p.get(k)) for k in SETS) + f" | {p['sets']} | {p['score']:.3f} |" for p in points]
    print(write_results("validation", payload, "\n".join(lines)))


def _key(p: dict) -> tuple:
    """A row's identity; rows from before ``episodes`` (128), ``cpu`` (None) or ``worlds`` (1) were recorded."""
    return p["run"], p["iteration"], p.get("episodes", 128), p.get("cpu"), p.get("worlds", 1)


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.0f}"


if __name__ == "__main__":
    main()
