"""Configuration tree of the world: ``WorldCfg`` (waypoint generator, obstacle manager, trees,
virtual walls) and the drone's collision box; the generator's structured segment kinds are in
:mod:`dronerace.world.kind_config`.

Defaults are the paper's training run (original §2.4), which is also level 1. Field docstrings
give unit and meaning; each range is in its ``bounded(...)`` call (see :mod:`dronerace.cfg`).
Every class validates itself when built, in code or by :func:`dronerace.cfg.update`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

from dronerace.cfg import Validated, bounded, check_ordered
from dronerace.errors import ConfigError
from dronerace.world.kind_config import SegmentKindsCfg

PI = math.pi


@dataclass
class SegmentMixCfg(Validated):
    """Tight segments mixed into the generator's (not in the paper; off by default). The hard tracks
    turn sharply between close gates (``walls``: 4 m legs turning 60° at gates 30° oblique to both;
    ``multistory``: a 110° entry), which the paper's ranges never draw; a fine-tuning on such
    ranges alone forgets the long segments (docs/recipes.md). Each env draws its segment's ψ, θ, γ
    and r from these ranges with probability ``share``, else from the generator's own."""

    share: float = bounded(0.0, 0.0, 1.0)
    """probability per env and track (0 = never, and no extra random draws)."""
    psi_range: tuple[float, float] = bounded((-1.57, 1.57), -PI, PI)
    """rad: ψ, heading change of the flight direction."""
    theta_range: tuple[float, float] = bounded((-0.8, 0.8), -PI / 2, PI / 2)
    """rad: θ, climb of the flight direction."""
    gamma_range: tuple[float, float] = bounded((0.0, 0.8), 0.0, PI / 2)
    """rad: γ, tilt of the next normal away from the flight direction."""
    r_range: tuple[float, float] = bounded((3.0, 8.0), 0.0, 100.0)
    """m: distance between consecutive waypoint centres (raised where the gates would overlap)."""

    def check(self, source: str, prefix: str) -> None:
        for name in ("psi_range", "theta_range", "gamma_range", "r_range"):
            check_ordered(f"{prefix}{name}", getattr(self, name), source)


@dataclass
class WaypointGenCfg(Validated):
    """Ranges of the random track segments (paper §III-C, original §8.2)."""

    num_waypoints: int = bounded(4, 2, 64)
    """Waypoints per env (the paper trains on 4: fly 0 -> 1 -> 2, waypoint 3 only observed)."""
    size_range: tuple[float, float] = bounded((1.4, 2.0), 0.1, 10.0)
    """m: width and height, each drawn independently and uniformly."""
    init_roll_range: tuple[float, float] = bounded((-0.2, 0.2), -PI, PI)
    """rad: roll of waypoint 0."""
    init_pitch_range: tuple[float, float] = bounded((-0.2, 0.2), -PI / 2, PI / 2)
    """rad: pitch of waypoint 0."""
    init_yaw_range: tuple[float, float] = bounded((-3.14, 3.14), -PI, PI)
    """rad: yaw of waypoint 0."""
    psi_range: tuple[float, float] = bounded((-0.3, 0.3), -PI, PI)
    """rad: ψ, heading change of the flight direction (about the waypoint z-axis)."""
    theta_range: tuple[float, float] = bounded((-0.3, 0.3), -PI / 2, PI / 2)
    """rad: θ, climb of the flight direction (positive = up)."""
    alpha_range: tuple[float, float] = bounded((-3.14, 3.14), -PI, PI)
    """rad: α, azimuth of the next normal's tilt (code: symmetric; paper: [0, 3.14])."""
    gamma_range: tuple[float, float] = bounded((0.0, 0.2), 0.0, PI / 2)
    """rad: γ, tilt of the next normal away from the flight direction."""
    r_range: tuple[float, float] = bounded((6.0, 18.0), 0.0, 100.0)
    """m: r_min, r_max of the distance between consecutive waypoint centres (the bars' reach,
    from ``ObstacleCfg.gate_bar_width``, can raise r_min)."""
    gate_flag: int = bounded(-1, choices=(-1, 0, 1))
    """-1: each waypoint has bars with probability 1/2; 0: none; 1: all (bars exist only on 1..G-2)."""
    anchor_id: int = bounded(1, 0, 63)
    """Index of the waypoint pinned to ``anchor_pos`` (below num_waypoints)."""
    anchor_pos: tuple[float, float, float] = bounded((0.0, 0.0, 20.0), -1000.0, 1000.0)
    """m, world frame: where waypoint ``anchor_id`` is placed (the centre of the 40 m env cube)."""
    mix: SegmentMixCfg = field(default_factory=SegmentMixCfg)
    """tight segments drawn instead for a share of the envs."""
    kinds: SegmentKindsCfg = field(default_factory=SegmentKindsCfg)
    """structured segment kinds drawn instead of the paper's for a share of the envs."""

    def check(self, source: str, prefix: str) -> None:
        for name in ("size_range", "init_roll_range", "init_pitch_range", "init_yaw_range", "psi_range",
                     "theta_range", "alpha_range", "gamma_range", "r_range"):
            check_ordered(f"{prefix}{name}", getattr(self, name), source)
        if self.anchor_id >= self.num_waypoints:
            raise ConfigError(f"{source}: {prefix}anchor_id: {self.anchor_id} must be below num_waypoints "
                              f"({self.num_waypoints})")
        if any(self.kinds.shares()) and self.num_waypoints < 3:
            raise ConfigError(f"{source}: {prefix}kinds: the structured kinds need at least 3 waypoints, "
                              f"num_waypoints is {self.num_waypoints}")


@dataclass
class OrbitPoolCfg(Validated):
    """Orbit obstacles per env, per shape (pool sizes)."""

    box: int = bounded(0, 0, 1000)
    capsule: int = bounded(0, 0, 1000)
    wireframe: int = bounded(0, 0, 1000)
    cylinder: int = bounded(0, 0, 1000)
    hollow_cuboid: int = bounded(0, 0, 1000)
    sphere: int = bounded(0, 0, 1000)


@dataclass
class ShapeSizeCfg(Validated):
    """Size ranges (lo, hi) of the random obstacles (original §2.2), full sizes, each drawn uniformly."""

    box: tuple[float, float] = bounded((0.3, 2.0), 0.01, 50.0)
    """m: edge length, per axis."""
    capsule_radius: tuple[float, float] = bounded((0.3, 1.0), 0.01, 50.0)
    """m."""
    capsule_length: tuple[float, float] = bounded((0.3, 1.0), 0.0, 50.0)
    """m: distance between the two cap centres."""
    wireframe: tuple[float, float] = bounded((0.3, 2.0), 0.01, 50.0)
    """m: outer edge length, per axis."""
    wireframe_bar: tuple[float, float] = bounded((0.2, 0.4), 0.01, 5.0)
    """m: bar cross-section edge."""
    cylinder_radius: tuple[float, float] = bounded((0.1, 1.0), 0.01, 50.0)
    """m."""
    cylinder_length: tuple[float, float] = bounded((0.2, 2.0), 0.01, 50.0)
    """m."""
    hollow_depth: tuple[float, float] = bounded((0.1, 0.25), 0.01, 5.0)
    """m: hollow cuboid thickness along its x-axis."""
    hollow_inner: tuple[float, float] = bounded((0.5, 1.4), 0.01, 50.0)
    """m: opening, per axis (y, z)."""
    hollow_extra: tuple[float, float] = bounded((0.2, 0.6), 0.0, 50.0)
    """m: outer minus inner size, per axis (border = extra / 2 per side)."""
    sphere_radius: tuple[float, float] = bounded((0.3, 1.0), 0.01, 50.0)
    """m."""
    wall_lo: tuple[float, float, float] = bounded((0.2, 1.5, 1.5), 0.01, 50.0)
    """m: smallest wall (thickness along the path, width, height)."""
    wall_hi: tuple[float, float, float] = bounded((0.2, 2.5, 2.5), 0.01, 50.0)
    """m: largest wall."""

    def check(self, source: str, prefix: str) -> None:
        for name in self.__dataclass_fields__:
            if name not in ("wall_lo", "wall_hi"):
                check_ordered(f"{prefix}{name}", getattr(self, name), source)
        for axis, lo_hi in enumerate(zip(self.wall_lo, self.wall_hi)):
            check_ordered(f"{prefix}wall_lo[{axis}] / wall_hi[{axis}]", lo_hi, source)


@dataclass
class TreeCfg(Validated):
    """Statistics (lo, hi) of the procedural trees, local frame z up, each drawn uniformly. Part sizes and
    the lean are those measured on the Aerial Gym trees (aerial-gym-dce §3.1); attachment and elevation
    are tuned so that the mean height (9.2 m) and footprint (6.0 m) match theirs (8.9 m, 5.8 x 5.9 m)."""

    trunk_length: tuple[float, float] = bounded((6.6, 10.0), 0.1, 50.0)
    """m: trunk length."""
    trunk_radius: tuple[float, float] = bounded((0.15, 0.225), 0.01, 2.0)
    """m: trunk radius."""
    trunk_lean_deg: tuple[float, float] = bounded((17.0, 32.0), 0.0, 90.0)
    """deg: trunk angle from local z, toward a uniform azimuth."""
    primary_length: tuple[float, float] = bounded((2.0, 5.9), 0.01, 50.0)
    """m: length of the 4 primary branches."""
    primary_radius: tuple[float, float] = bounded((0.051, 0.144), 0.01, 2.0)
    """m: radius of the primary branches."""
    primary_attach: tuple[float, float] = bounded((0.2, 0.7), 0.0, 1.0)
    """fraction of the trunk length where a primary branch starts."""
    primary_elevation_deg: tuple[float, float] = bounded((40.0, 75.0), -90.0, 90.0)
    """deg: primary branch angle above the local x-y plane."""
    secondary_length: tuple[float, float] = bounded((0.7, 3.5), 0.01, 50.0)
    """m: length of the 8 secondary branches (2 per primary)."""
    secondary_radius: tuple[float, float] = bounded((0.04, 0.084), 0.01, 2.0)
    """m: radius of the secondary branches."""
    secondary_attach: tuple[float, float] = bounded((0.3, 0.9), 0.0, 1.0)
    """fraction of the primary branch length where a secondary branch starts."""
    secondary_spread_deg: tuple[float, float] = bounded((25.0, 50.0), 0.0, 90.0)
    """deg: angle between a secondary branch and its primary, to either side."""

    def check(self, source: str, prefix: str) -> None:
        for name in self.__dataclass_fields__:
            check_ordered(f"{prefix}{name}", getattr(self, name), source)


@dataclass
class GateDressingCfg(Validated):
    """Cages and poles at the gates (not in the paper; off by default). Hand-made tracks put obstacles
    right at a gate (``wavy_eight_obstacles``: a wireframe cage around it, a pole 3 m behind it), which the
    paper's obstacle-free spheres keep out of its worlds. Each gate of waypoints 1..G-2 gets a cage with
    probability ``cage_share`` and a pole with ``pole_share``, both times the density scale."""

    cage_share: float = bounded(0.0, 0.0, 1.0)
    """probability that a gate sits inside a wireframe cage centred on it, aligned with it (0 = none and
    no slots)."""
    cage_gap: tuple[float, float] = bounded((0.5, 2.0), 0.0, 20.0)
    """m: free space between the gate box (bars included) and the cage's bars, in the gate plane, on each
    side; one draw per in-plane axis."""
    cage_length: tuple[float, float] = bounded((2.0, 5.0), 0.1, 20.0)
    """m: cage edge along the gate normal."""
    cage_bar: tuple[float, float] = bounded((0.3, 1.0), 0.01, 5.0)
    """m: cage bar cross-section edge."""
    pole_share: float = bounded(0.0, 0.0, 1.0)
    """probability that a pole (a cylinder lying in a plane parallel to the gate, at a uniform angle)
    stands behind a gate (0 = none and no slots)."""
    pole_dist: tuple[float, float] = bounded((1.5, 4.0), 0.5, 20.0)
    """m: distance of the pole axis behind the gate plane, along the gate normal."""
    pole_offset: float = bounded(0.5, 0.0, 5.0)
    """m: the pole axis passes U(±this) from the gate's normal axis, per in-plane axis."""
    pole_radius: tuple[float, float] = bounded((0.1, 0.4), 0.01, 2.0)
    """m."""
    pole_length: tuple[float, float] = bounded((2.0, 4.0), 0.1, 20.0)
    """m."""

    def check(self, source: str, prefix: str) -> None:
        for name in ("cage_gap", "cage_length", "cage_bar", "pole_dist", "pole_radius", "pole_length"):
            check_ordered(f"{prefix}{name}", getattr(self, name), source)


@dataclass
class ObstacleCfg(Validated):
    """Obstacle manager settings (paper §III-C, original §10)."""

    num_trees: int = bounded(4, 0, 1000)
    """Tree slots per env."""
    num_walls: int = bounded(12, 0, 1000)
    """Wall slots per env."""
    num_orbit: OrbitPoolCfg = field(default_factory=OrbitPoolCfg)
    """Orbit slots per env and shape."""
    sizes: ShapeSizeCfg = field(default_factory=ShapeSizeCfg)
    """Size ranges of walls and orbit obstacles."""
    tree_density: float = bounded(1.0, 0.0, 1000.0)
    """trees per m of free segment length (count = ceil(Σ range_j · density))."""
    wall_density: float = bounded(1.0, 0.0, 1000.0)
    """walls per m² (count = ceil(Σ r_j² · density))."""
    orbit_density: float = bounded(0.0, 0.0, 1000.0)
    """orbit obstacles per m² (count = ceil(4π ‖mean‖² · density), the original's norm over segments)."""
    extra_clearance: float = bounded(1.4, 0.0, 20.0)
    """m: ρ_k = sqrt(w_k² + h_k²) + extra_clearance (the original's full diagonal)."""
    wall_dist_scale: float = bounded(0.67, 0.0, 10.0)
    """lateral and vertical wall offsets are U(±r_j/2) times this."""
    std_dev_scale: float = bounded(1.0, 0.0, 10.0)
    """orbit radius std = range_j / 6 times this."""
    blocker_share: float = bounded(0.0, 0.0, 1.0)
    """probability that a flown segment holds one blocker: a wall (``sizes.wall_lo/hi``) across the straight
    line between its gates, between their bars (not in the paper; 0 = none and no slots)."""
    blocker_offset: float = bounded(0.8, 0.0, 1.0)
    """blocker centre offset from the straight line, per lateral axis, U(±this) times the wall's half
    width / height (below 1: the line meets the wall)."""
    blocker_margin: float = bounded(0.5, 0.0, 20.0)
    """m: least gap along the segment between a blocker and either waypoint's gate (bars included)."""
    density_scale: tuple[float, float] = bounded((1.0, 1.0), 0.0, 10.0)
    """[lo, hi]: per env, the tree, wall and orbit counts (after the pool cap) are multiplied by one
    factor u ~ U(lo, hi) and rounded up, capped by the pools (a training-time spread of clutter;
    (1, 1) = off and draws nothing)."""
    ground: bool = True
    """place the ground below the track (False: no ground)."""
    ground_dist: tuple[float, float] = bounded((2.0, 5.0), -10.0, 100.0)
    """m: ground top = min_k(z_k - ρ_k) - U(ground_dist), never above min_k(z_k - ρ_k / 2) (negative values
    bring the ground within ρ of the lowest gate, as on hand-made tracks whose gates stand 1-2 m above it;
    not in the paper)."""
    ground_z_min: float = bounded(-20.0, -1000.0, 1000.0)
    """m, world frame: the ground top never goes below this."""
    gate_depth: float = bounded(0.15, 0.01, 2.0)
    """m: gate bar extent along the waypoint normal."""
    gate_bar_width: float = bounded(0.225, 0.01, 2.0)
    """m: gate bar width in the waypoint plane; the generator keeps consecutive waypoints' bars apart
    with it (original gate_weight_max)."""
    gate_bar_length: float = bounded(2.0, 0.1, 20.0)
    """m: gate bar length (fixed; openings near it leave the corners open)."""
    fixed_blueprints: bool = False
    """True: slot k always holds the same shape and size (original: shapes fixed per run); False: re-sampled
    at every call."""
    blueprint_seed: int = bounded(0, 0, 2**31 - 1)
    """seed of the fixed blueprints."""
    tree: TreeCfg = field(default_factory=TreeCfg)
    """procedural tree statistics."""
    dressing: GateDressingCfg = field(default_factory=GateDressingCfg)
    """cages and poles at the gates."""

    def check(self, source: str, prefix: str) -> None:
        check_ordered(f"{prefix}ground_dist", self.ground_dist, source)
        check_ordered(f"{prefix}density_scale", self.density_scale, source)


@dataclass
class WorldCfg(Validated):
    """A random-world distribution: waypoint generator, obstacle manager and virtual walls."""

    MERGED_FIELDS: ClassVar[dict[str, str]] = {"generator.gate_bar_width": "obstacles.gate_bar_width"}
    """Configs saved before 2026-12-15 hold the bar width twice (same default, 0.225 m)."""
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
    bounds_margin: tuple[float, float] = bounded((0.0, 0.0), 0.0, 1000.0)
    """m: [lo, hi]; above 0, per env and horizontal axis the walls also close in to U(lo, hi) beyond the
    track's outermost waypoints (inside bounds_lo/hi), as the named tracks' ±20 m walls stand 4 m past
    their outer gates (not in the paper; (0, 0) = off and draws nothing)."""

    def check(self, source: str, prefix: str) -> None:
        check_ordered(f"{prefix}bounds_margin", self.bounds_margin, source)
        if self.generator.num_waypoints < 3:
            raise ConfigError(f"{source}: {prefix}generator.num_waypoints: {self.generator.num_waypoints} is too "
                              "few for obstacles; at least 3 (the paper uses 4)")
        for axis in range(3):
            if self.bounds_lo[axis] >= self.bounds_hi[axis]:
                raise ConfigError(f"{source}: {prefix}bounds_lo[{axis}]: {self.bounds_lo[axis]:g} must be below "
                                  f"bounds_hi[{axis}] ({self.bounds_hi[axis]:g})")


@dataclass(frozen=True)
class DroneBox(Validated):
    """The drone's collision box (original §3.2: bounding box of the visual parts)."""

    size: tuple[float, float, float] = bounded((0.2869, 0.3238, 0.05), 1e-3, 5.0)
    """m: full edge lengths along body x, y, z (FLU)."""
    center_b: tuple[float, float, float] = bounded((0.0, 0.0, 0.015), -1.0, 1.0)
    """m, body frame (FLU): box centre."""

    @property
    def half_extents(self) -> tuple[float, float, float]:
        """m: half edge lengths (x, y, z)."""
        return tuple(0.5 * s for s in self.size)

    @property
    def radius(self) -> float:
        """m: radius of the box's bounding sphere about the box centre."""
        return math.sqrt(sum(h * h for h in self.half_extents))

    @property
    def reach(self) -> float:
        """m: largest distance of a box point from the body origin (the rotation centre)."""
        return math.sqrt(sum((abs(c) + h) ** 2 for c, h in zip(self.center_b, self.half_extents)))
