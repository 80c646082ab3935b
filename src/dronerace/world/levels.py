"""Difficulty levels 1-4 of the paper's benchmark (§IV-B) as YAML presets of a :class:`WorldCfg`,
and the random world they describe.

``WorldCfg()`` defaults are the training distribution of the paper policy (original §2.4), which is
also level 1. ``data/levels/level<N>.yaml`` spell every level out in full, so a change of defaults
cannot silently change a benchmark.
"""

from __future__ import annotations

from pathlib import Path

import torch

from dronerace.cfg import data_path, load_yaml, show, update
from dronerace.errors import DroneraceError
from dronerace.world.config import WorldCfg
from dronerace.world.gate_box import gate_half_extents, keep_free_boxes
from dronerace.world.generator import generate_waypoints
from dronerace.world.kind_config import SegmentKind
from dronerace.world.kind_obstacles import close_in
from dronerace.world.obstacles import place_obstacles
from dronerace.world.sampling import uniform
from dronerace.world.world import World

LEVELS = (1, 2, 3, 4)
TRAINING_LEVEL = 1
"""The level whose distribution the paper policy was trained on."""


def level_path(level: int) -> Path:
    """The shipped preset of a level (1-4)."""
    if level not in LEVELS:
        raise DroneraceError(f"unknown difficulty level {show(level, 60)}; choose one of {', '.join(map(str, LEVELS))}")
    return data_path("levels", f"level{level}.yaml")


def load_level(level: int) -> WorldCfg:
    """The WorldCfg of a difficulty level (1 = training distribution, 4 = hardest)."""
    path = level_path(level)
    return update(WorldCfg(), load_yaml(path), str(path))


def random_world(cfg: WorldCfg, num_envs: int, generator: torch.Generator,
                 device: torch.device | str) -> World:
    """One random track segment with obstacles per env.

    ``waypoints.gate`` is True exactly where bars were placed (waypoints 1..G-2 whose flag was drawn).
    The envs of the ``low`` segment kind get their ground, side walls and ceiling closed in last;
    ``kind`` is each env's drawn kind (``params["kind"]`` of the generator).
    """
    waypoints, params = generate_waypoints(cfg.generator, num_envs, generator, device,
                                           gate_bar_width=cfg.obstacles.gate_bar_width)
    kinds = cfg.generator.kinds
    scene, rho = place_obstacles(cfg.obstacles, waypoints, params, generator, kinds)
    has_bars = torch.zeros_like(waypoints.gate)
    has_bars[:, 1:-1] = True
    waypoints.gate = waypoints.gate & has_bars
    lo = torch.tensor(cfg.bounds_lo, device=device).expand(num_envs, 3).clone()
    hi = torch.tensor(cfg.bounds_hi, device=device).expand(num_envs, 3).clone()
    if cfg.bounds_margin[1] > 0:
        xy = waypoints.pos_w[..., :2]  # (N, G, 2)
        margin = uniform(generator, (num_envs, 2, 2), *cfg.bounds_margin, device)  # (N, lo/hi, x/y)
        lo[:, :2] = torch.maximum(lo[:, :2], xy.min(1).values - margin[:, 0])
        hi[:, :2] = torch.minimum(hi[:, :2], xy.max(1).values + margin[:, 1])
    if kinds.low.share > 0:
        boxes = keep_free_boxes(waypoints.pos_w, waypoints.quat_w,
                                gate_half_extents(waypoints.width, waypoints.height, cfg.obstacles), kinds.approach)
        scene.ground_z, lo, hi = close_in(kinds.low, boxes, params["kind"] == SegmentKind.LOW, scene.ground_z, lo, hi,
                                          cfg.obstacles.ground, generator)
    return World(waypoints=waypoints, scene=scene, bounds_lo_w=lo, bounds_hi_w=hi, obstacle_free_radius=rho,
                 kind=params["kind"])
