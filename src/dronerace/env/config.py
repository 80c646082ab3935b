"""Configuration tree of the racing environment: ``EnvCfg`` and its env-owned parts.

Every field has a default (the paper training run, reference §2.4) and a docstring with unit and
meaning; the range is in its ``bounded(...)`` call (see :mod:`dronerace.cfg`). Presets in
``dronerace/data/configs/env/*.yaml`` list only what differs; :func:`load_env_cfg` merges defaults,
preset and ``key.sub=value`` overrides.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

from dronerace.cfg import (
    Retired,
    Validated,
    bounded,
    find_preset,
    load_yaml,
    parse_overrides,
    shipped_presets,
    update_layers,
)
from dronerace.errors import ConfigError
from dronerace.sensors.config import CameraCfg
from dronerace.sim.config import SimCfg
from dronerace.world.config import DroneBox, WorldCfg


class Mode(enum.Enum):
    """What an episode flies."""

    SEGMENT = "segment"
    """Training: random 4-waypoint segments; spawn near waypoint 0, finish after waypoint 2."""
    TRACK = "track"
    """Evaluation: a full track file (``EnvCfg.track``) plus a dummy waypoint after the last one."""


@dataclass
class EpisodeCfg(Validated):
    """Episode length and task mode."""

    mode: Mode = Mode.SEGMENT
    """segment (training) or track (evaluation on ``track``)."""
    track: str = "kebab"
    """Track name or YAML file, used when mode = track."""
    max_steps: int = bounded(150, 1, 10_000_000)
    """Policy steps until timeout (150 = 6 s at 25 Hz)."""
    append_dummy_dist: float = bounded(10.0, 0.0, 100.0)
    """m: distance of the gate-less dummy waypoint after a track's last waypoint."""
    obstacles: bool = True
    """Keep a track file's obstacles (False: only its gates); mode = track only."""
    only_obstacles: tuple[int, ...] | None = bounded(None, 0, 9999)
    """With ``obstacles``: indices (file order, from 0) of the track file's obstacles to keep, the
    others left out (None: all); mode = track only."""
    mirror: bool = False
    """Fly the track's mirror image in the world xz-plane (y -> -y; ``World.mirrored``): a left
    turn becomes a right one. A diagnosis of a policy's left-right asymmetry; mode = track only."""

    def check(self, source: str, prefix: str) -> None:
        if self.mirror and self.mode is not Mode.TRACK:
            raise ConfigError(f"{source}: {prefix}mirror: applies to mode track only (random segments are "
                              "left-right symmetric in distribution already)")
    collision_samples: int = bounded(4, 1, 16)
    """drone-box poses tested per physics substep by the swept collision check (4: no miss of any
    obstacle up to ~48 m/s, see docs/collision.md; fewer is faster and coarser)."""


_PRIVILEGED_GROUPS = "experiments/README.md, rows teacher → student and `depth_union_wide_pcritic`"
"""Where the experiments that read the retired privileged ``geometry`` group are recorded."""


@dataclass
class ObsCfg(Validated):
    """Observation normalization and optional groups (reference §6)."""

    pos_max: float = bounded(40.0, 1e-3, 1e4)
    """m: position relative to the spawn point is divided by this, then clamped to [-1, 1]."""
    vel_max: float = bounded(20.0, 1e-3, 1e4)
    """m/s: world linear velocity scale."""
    ang_vel_max: float = bounded(12.0, 1e-3, 1e4)
    """rad/s: body-rate scale (the controller's max rate is 11.7 rad/s)."""
    corner_dist_max: float = bounded(20.0, 1e-3, 1e4)
    """m: gate-corner distances are divided by this, then clamped to [0, 1]."""
    camera: bool = True
    """Render the depth group (False: state-only, 56-d policy input)."""

    RETIRED_FIELDS: ClassVar[dict[str, Retired]] = {
        "critic": Retired(False, "experiments/README.md, row `depth_union_wide_pcritic`: the asymmetric critic "
                                 "measured there replaced this unmeasured one"),
        "clearance_max": Retired(5.0, _PRIVILEGED_GROUPS),
        "geometry": Retired(0, _PRIVILEGED_GROUPS),
        "geometry_range": Retired(10.0, _PRIVILEGED_GROUPS),
        "geometry_lookahead": Retired(0.0, _PRIVILEGED_GROUPS),
    }


@dataclass
class RewardWeights(Validated):
    """Weight of each reward term, per policy step; 0 switches a term off. Names equal the term names."""

    progress: float = bounded(1.0, -1e3, 1e3)
    """per m of distance gained toward the target waypoint."""
    perception: float = bounded(0.02, -1e3, 1e3)
    """per step with the target centre on the optical axis (term in [0, 1])."""
    command: float = bounded(1.0, -1e3, 1e3)
    """scales the command term (its own coefficients are in RewardCfg)."""
    collision: float = bounded(-10.0, -1e3, 1e3)
    """per crash (contact or leaving the bounds)."""
    guidance: float = bounded(1.0, -1e3, 1e3)
    """scales the guidance field (term in [-2, 0])."""
    waypoint: float = bounded(5.0, -1e3, 1e3)
    """per waypoint passed."""
    timeout: float = bounded(-10.0, -1e3, 1e3)
    """per episode that hits the time limit."""
    lin_vel: float = bounded(1.0, -1e3, 1e3)
    """scales the linear-velocity term (its own coefficients are in RewardCfg)."""

    RETIRED_FIELDS: ClassVar[dict[str, Retired]] = {
        "proximity": Retired(0.0, "experiments/narratives.md, *Every recipe we ran*, run 2"),
    }


@dataclass
class RewardCfg(Validated):
    """Reward weights and the constants inside the terms (reference §2.1, §7)."""

    weights: RewardWeights = field(default_factory=RewardWeights)
    """One weight per term."""
    k_cam: float = bounded(-10.0, -1e3, 0.0)
    """1/rad^4: perception = exp(k_cam * angle^4)."""
    k_cmd_rate: float = bounded(-4e-4, -1.0, 0.0)
    """per unit: coefficient of ||a_AER||."""
    k_cmd_diff: float = bounded(-2e-4, -1.0, 0.0)
    """per unit: coefficient of ||a_t - a_t-1||."""
    guidance_x_thresh: float = bounded(3.0, 1e-3, 100.0)
    """m, k0: guidance acts within this distance of the gate plane."""
    guidance_rejection: float = bounded(2.0, 0.0, 100.0)
    """k1: peak penalty on the exit (wrong) side of the target gate."""
    guidance_width_front: float = bounded(0.5, 1e-3, 100.0)
    """m: k2 on the exit side (x > 0)."""
    guidance_width_back: float = bounded(0.2, 1e-3, 100.0)
    """m: k2 on the approach side (x <= 0)."""
    k_vel_lateral: float = bounded(-1e-3, -1.0, 0.0)
    """s^2/m^2, k3: coefficient of the body lateral velocity squared."""
    k_vel_backward: float = bounded(-5e-3, -1.0, 0.0)
    """s^2/m^2, k4: coefficient of the body backward velocity squared."""

    RETIRED_FIELDS: ClassVar[dict[str, Retired]] = {
        "proximity_dist": Retired(1.0, "experiments/narratives.md, *Every recipe we ran*, run 2"),
    }


@dataclass
class InitCfg(Validated):
    """Random agent initialization at every episode reset (reference §11)."""

    along_line: tuple[float, float] = bounded((0.0, 0.25), 0.0, 1.0)
    """fraction of the segment waypoint 0 -> 1 where the spawn sits, [lo, hi]."""
    lateral_max: float = bounded(2.0, 0.0, 20.0)
    """m: spawn offset from the segment line, uniform in radius and direction."""
    roll_max: float = bounded(1.0, 0.0, 3.1416)
    """rad: roll about the segment line in the line-aligned attitude mode."""
    line_attitude_prob: float = bounded(0.5, 0.0, 1.0)
    """chance of the line-aligned attitude (else waypoint 0's attitude)."""
    lin_vel_max: float = bounded(1.0, 0.0, 50.0)
    """m/s: body linear velocity uniform in +-this per axis."""
    ang_vel_max: float = bounded(1.0, 0.0, 20.0)
    """rad/s: body rates uniform in +-this per axis (body frame, fixing quirk 13)."""
    aer_max: float = bounded(0.2, 0.0, 1.0)
    """initial A, E, R command uniform in +-this (seeds last_action only)."""
    throttle: tuple[float, float] = bounded((-1.0, -0.5), -1.0, 1.0)
    """initial T command range [lo, hi]."""
    spawn_tries: int = bounded(4, 1, 64)
    """draws per env before falling back to waypoint 0's centre when a spawn collides."""


STRESS_INIT = InitCfg(along_line=(0.0, 0.1), lateral_max=0.0, roll_max=1.57, lin_vel_max=2.0,
                      ang_vel_max=2.0, aer_max=0.5, throttle=(-1.0, 0.0))
"""The wider ranges of every original test script (reference §11), for evaluation and tests."""


@dataclass
class EnvCfg(Validated):
    """The whole racing environment."""

    episode: EpisodeCfg = field(default_factory=EpisodeCfg)
    """Episode length, mode and track."""
    obs: ObsCfg = field(default_factory=ObsCfg)
    """Observation options."""
    rewards: RewardCfg = field(default_factory=RewardCfg)
    """Reward weights and constants."""
    init: InitCfg = field(default_factory=InitCfg)
    """Random agent initialization."""
    sim: SimCfg = field(default_factory=SimCfg)
    """Quadrotor simulator (substeps, dt, dynamics randomization)."""
    world: WorldCfg = field(default_factory=WorldCfg)
    """Random waypoints and obstacles (mode = segment)."""
    camera: CameraCfg = field(default_factory=CameraCfg)
    """Depth camera (used when obs.camera)."""
    drone_box: DroneBox = field(default_factory=DroneBox)
    """The drone's collision box: the env step's contact, spawn-safety and clearance queries, the
    evaluator's safety margins, and the encoder pretraining (which inflates scenes by its
    bounding-sphere radius) all read it here."""
    randomize_dynamics: bool = False
    """Re-draw the simulator's dynamics parameters in ``randomize()``."""


def load_env_cfg(preset: str = "default", overrides: list[str] | None = None) -> EnvCfg:
    """Defaults, then a preset (a shipped name like ``cpu`` or a YAML path), then dotted overrides.

    Raises:
        ConfigError: unknown preset, unknown field or out-of-range value (names file and field).
    """
    layers = [(parse_overrides(list(overrides or [])), "command line")]
    path = env_preset_path(preset)
    if path is not None:
        layers.insert(0, (load_yaml(path), str(path)))
    return update_layers(EnvCfg(), layers)


def preset_names() -> list[str]:
    """Names of the shipped env presets."""
    return shipped_presets("env")


def env_preset_path(preset: str) -> Path | None:
    """The YAML file of an env preset (a shipped name or a YAML path); None for ``default``.

    Raises:
        ConfigError: an unknown preset name (lists the shipped ones).
    """
    return None if preset == "default" else find_preset("env", preset, "env preset", also=("default",))
