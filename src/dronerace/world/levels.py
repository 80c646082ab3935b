"""Difficulty levels 1-4 of the paper's benchmark (§IV-B) as YAML presets of a :class:`WorldCfg`,
and the random world they describe.

``WorldCfg()`` defaults are the training distribution of the paper policy (original §2.4), which is
also level 1. ``data/levels/level<N>.yaml`` spell every level out in full, so a change of defaults
cannot silently change a benchmark.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import torch

from dronerace.cfg import bounded, data_path, load_yaml, update
from dronerace.errors import ConfigError, DroneraceError
from dronerace.world.generator import WaypointGenCfg, generate_waypoints
from dronerace.world.obstacles import ObstacleCfg, place_obstacles
from dronerace.world.world import World

LEVELS = (1, 2, 3, 4)
TRAINING_LEVEL = 1
"""The level whose distribution the paper policy was trained on."""


@dataclass
class WorldCfg:
    """A random-world distribution: waypoint generator, obstacle manager and virtual walls."""

    description: str = "training distribution of the paper policy"
    """free text shown in plots."""
    generator: WaypointGenCfg = field(default_factory=WaypointGenCfg)
    """waypoint generator."""
    obstacles: ObstacleCfg = field(default_factory=ObstacleCfg)
    """obstacle manager."""
    bounds_lo: tuple[float, float, float] = bounded((-20.0, -20.0, -40.0), -1000.0, 1000.0)
    """m, world frame: lower corner of the virtual walls (original: |x|, |y| <= 20, |z| <= 40 around
    the env origin; waypoint 1 sits at (0, 0, 20))."""
    bounds_hi: tuple[float, float, float] = bounded((20.0, 20.0, 40.0), -1000.0, 1000.0)
    """m, world frame: upper corner of the virtual walls."""


def level_path(level: int) -> Path:
    """The shipped preset of a level (1-4)."""
    if level not in LEVELS:
        raise DroneraceError(f"unknown difficulty level {level!r}; choose one of {', '.join(map(str, LEVELS))}")
    return data_path("levels", f"level{level}.yaml")


def load_level(level: int) -> WorldCfg:
    """The WorldCfg of a difficulty level (1 = training distribution, 4 = hardest)."""
    path = level_path(level)
    return update(WorldCfg(), load_yaml(path), str(path))


def random_world(cfg: WorldCfg, num_envs: int, generator: torch.Generator,
                 device: torch.device | str) -> World:
    """One random track segment with obstacles per env.

    ``waypoints.gate`` is True exactly where bars were placed (waypoints 1..G-2 whose flag was drawn).
    """
    if cfg.generator.num_waypoints < 3:
        raise ConfigError(f"WorldCfg: generator.num_waypoints: {cfg.generator.num_waypoints} is too few for "
                          "obstacles; at least 3 (the paper uses 4)")
    for axis in range(3):
        if cfg.bounds_lo[axis] >= cfg.bounds_hi[axis]:
            raise ConfigError(f"WorldCfg: bounds_lo[{axis}]: {cfg.bounds_lo[axis]:g} must be below "
                              f"bounds_hi[{axis}] ({cfg.bounds_hi[axis]:g})")
    waypoints, params = generate_waypoints(cfg.generator, num_envs, generator, device)
    scene, rho = place_obstacles(cfg.obstacles, waypoints, params, generator)
    has_bars = torch.zeros_like(waypoints.gate)
    has_bars[:, 1:-1] = True
    waypoints.gate = waypoints.gate & has_bars
    lo = torch.tensor(cfg.bounds_lo, device=device).expand(num_envs, 3).clone()
    hi = torch.tensor(cfg.bounds_hi, device=device).expand(num_envs, 3).clone()
    return World(waypoints=waypoints, scene=scene, bounds_lo_w=lo, bounds_hi_w=hi, obstacle_free_radius=rho)
