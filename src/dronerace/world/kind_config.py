"""Configs of the structured segment kinds (not in the paper), held by ``WaypointGenCfg.kinds``: the
gate sequences of the hard tracks, named and parameterized, drawn on purpose beside the paper's
segments (:mod:`dronerace.world.kinds`). Like every world config, each class validates itself when built.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from dronerace.cfg import Validated, bounded, check_ordered
from dronerace.errors import ConfigError

PI = math.pi


class SegmentKind(enum.IntEnum):
    """Kind of an env's segment chain (:class:`SegmentKindsCfg`); ``PAPER`` draws the paper's segments."""

    PAPER = 0
    ZIGZAG = 1
    WIDE_ENTRY = 2
    SMALL_GATES = 3
    VERTICAL = 4
    LOW = 5
    LINE_POLES = 6
    FRAMES = 7
    CAGES = 8
    WALLS = 9


@dataclass
class KindShareCfg(Validated):
    """A kind's share (every kind has one). Alone, a kind whose obstacles are sized elsewhere: ``cages``
    by ``obstacles.dressing``'s cage ranges, ``walls`` by the blockers' ``obstacles.sizes.wall_lo/hi``,
    ``blocker_offset`` and ``blocker_margin``."""

    share: float = bounded(0.0, 0.0, 1.0)
    """probability per env and draw (0 = never, and no extra random draws)."""


@dataclass
class ZigzagCfg(KindShareCfg):
    """Short legs whose heading turns alternately left and right; every gate faces the bisector of its
    incoming and outgoing legs (the first and the last face their one leg)."""

    r_range: tuple[float, float] = bounded((3.0, 6.0), 0.0, 100.0)
    """m: leg length, raised to ρ_i + ρ_j + ``approach`` where shorter (the paper's bound on r plus the
    approach: the gates and their approaches never overlap)."""
    turn_range: tuple[float, float] = bounded((0.5, 1.6), 0.0, 3.0)
    """rad: |heading change| at each gate, its sign alternating along the chain."""
    climb_range: tuple[float, float] = bounded((-0.2, 0.2), -PI / 2, PI / 2)
    """rad: climb of each leg above the horizontal."""

    def check(self, source: str, prefix: str) -> None:
        for name in ("r_range", "turn_range", "climb_range"):
            check_ordered(f"{prefix}{name}", getattr(self, name), source)


@dataclass
class WideEntryCfg(KindShareCfg):
    """Gates entered at a large angle: each gate's normal is the incoming leg turned by U(``angle_range``)
    about the leg's up axis, to alternate sides (the first a fair coin, so the chain does not curl up),
    so beyond 90° the drone arrives from the gate's exit side and must turn round it (``multistory``:
    a 110° entry); each leg leaves along its gate's normal, turned by U(``exit_range``)."""

    angle_range: tuple[float, float] = bounded((0.8, 2.1), 0.0, PI)
    """rad: angle between the incoming leg and the gate's normal (2.1 rad = 120°)."""
    exit_range: tuple[float, float] = bounded((-0.3, 0.3), -PI, PI)
    """rad: heading of the outgoing leg from its gate's normal."""
    r_range: tuple[float, float] = bounded((4.0, 10.0), 0.0, 100.0)
    """m: leg length (raised as ``zigzag.r_range``)."""
    climb_range: tuple[float, float] = bounded((-0.2, 0.2), -1.4, 1.4)
    """rad: climb of each leg above the horizontal (below vertical: the leg's up axis turns it)."""

    def check(self, source: str, prefix: str) -> None:
        for name in ("angle_range", "exit_range", "r_range", "climb_range"):
            check_ordered(f"{prefix}{name}", getattr(self, name), source)


@dataclass
class SmallGatesCfg(KindShareCfg):
    """Every waypoint of the chain small (the paper's are 1.4-2.0 m): the paper's segments otherwise."""

    size_range: tuple[float, float] = bounded((1.0, 1.0), 0.1, 10.0)
    """m: width and height, each drawn independently."""

    def check(self, source: str, prefix: str) -> None:
        check_ordered(f"{prefix}size_range", self.size_range, source)


@dataclass
class VerticalCfg(KindShareCfg):
    """One gate whose normal points straight up or down (a fair coin): waypoint v ~ U{2..G-2} (U{1} for
    G = 3, so the spawn leg 0 -> 1 stays near level when it can); the legs into and out of it climb or
    dive steeply the same way, the other legs are near level, and every other gate faces the bisector of
    its legs. With ``floor_share`` the vertical gate is a hole through a floor (a ``frames`` wall)."""

    steep_range: tuple[float, float] = bounded((0.6, 1.1), 0.0, 1.5)
    """rad: |climb| of the two legs at the vertical gate (its entry angle is pi/2 minus this)."""
    climb_range: tuple[float, float] = bounded((-0.2, 0.2), -PI / 2, PI / 2)
    """rad: climb of the other legs."""
    turn_range: tuple[float, float] = bounded((-1.0, 1.0), -3.0, 3.0)
    """rad: heading change at each gate."""
    r_range: tuple[float, float] = bounded((4.0, 8.0), 0.0, 100.0)
    """m: leg length (raised as ``zigzag.r_range``)."""
    floor_share: float = bounded(0.5, 0.0, 1.0)
    """probability (times the density scale) that the vertical gate sits in a floor: a frame of
    ``frames.border`` and ``frames.depth`` in its plane (0 = never)."""

    def check(self, source: str, prefix: str) -> None:
        for name in ("steep_range", "climb_range", "turn_range", "r_range"):
            check_ordered(f"{prefix}{name}", getattr(self, name), source)


@dataclass
class LowCfg(KindShareCfg):
    """The paper's segments with the ground, the side walls and the ceiling close to the gates: each a
    gap U(range) beyond the lowest / outermost / highest point of any waypoint's keep-free box (its gate
    box, bars included, plus ``approach`` in front of it), inside the config's own bounds."""

    ground_gap: tuple[float, float] = bounded((0.3, 1.0), 0.0, 100.0)
    """m: ground top below the lowest keep-free box (needs ``obstacles.ground``)."""
    bounds_gap: tuple[float, float] = bounded((1.0, 3.0), 0.0, 1000.0)
    """m: each x and y wall and the ceiling beyond the outermost keep-free box, per env and side."""

    def check(self, source: str, prefix: str) -> None:
        check_ordered(f"{prefix}ground_gap", self.ground_gap, source)
        check_ordered(f"{prefix}bounds_gap", self.bounds_gap, source)


@dataclass
class LinePolesCfg(KindShareCfg):
    """The paper's segments with a pole (a cylinder: thin poles to trunks) across the straight line of
    every flown segment, active with probability the density scale: its axis crosses the line
    perpendicularly, within U(±``offset``), tilted U(±``tilt``) from the segment frame's z-axis, at a
    uniform distance along the gap that keeps ``obstacles.blocker_margin`` to both gate boxes."""

    radius: tuple[float, float] = bounded((0.05, 0.3), 0.01, 2.0)
    """m."""
    length: tuple[float, float] = bounded((3.0, 8.0), 0.1, 50.0)
    """m: centred on the line."""
    offset: float = bounded(0.3, 0.0, 5.0)
    """m: the axis passes U(±this) from the straight line."""
    tilt: float = bounded(0.3, 0.0, PI / 2)
    """rad: the axis leans U(±this) from the segment frame's z-axis, across the segment."""

    def check(self, source: str, prefix: str) -> None:
        check_ordered(f"{prefix}radius", self.radius, source)
        check_ordered(f"{prefix}length", self.length, source)


@dataclass
class FramesCfg(KindShareCfg):
    """The paper's segments with every barred gate set in a wall (a window; active with probability the
    density scale): a frame in the gate plane whose opening is the gate box (bars included) and whose
    border is U(``border``) wide per in-plane axis. It is dropped where another waypoint's keep-free box
    reaches within ``depth`` / 2 of the gate plane."""

    border: tuple[float, float] = bounded((1.0, 3.0), 0.01, 50.0)
    """m: wall width beyond the gate box, per in-plane axis (both sides the same)."""
    depth: float = bounded(0.2, 0.01, 5.0)
    """m: wall thickness along the gate normal."""

    def check(self, source: str, prefix: str) -> None:
        check_ordered(f"{prefix}border", self.border, source)


@dataclass
class SegmentKindsCfg(Validated):
    """Structured segment kinds mixed with the paper's (not in the paper; off by default): the gate
    sequences of the hard tracks, drawn on purpose. Per env and draw, the whole chain is of one kind:
    kind k with probability ``k.share``, the paper's segments (``mix`` included) with 1 minus their sum.
    A kind states only what it changes; the rest (sizes, flags, obstacles, ground, walls) is the paper's.
    Obstacles of the kinds (poles, frames, floors, cages, walls) are each active with probability the
    env's density scale u (clamped to 1); the geometry is not thinned. docs/world.md has the table."""

    zigzag: ZigzagCfg = field(default_factory=ZigzagCfg)
    """short alternating legs, gates facing the bisector."""
    wide_entry: WideEntryCfg = field(default_factory=WideEntryCfg)
    """gates entered up to 120° off their normal."""
    small_gates: SmallGatesCfg = field(default_factory=SmallGatesCfg)
    """1.0 m gates."""
    vertical: VerticalCfg = field(default_factory=VerticalCfg)
    """a gate facing up or down, possibly a hole through a floor."""
    low: LowCfg = field(default_factory=LowCfg)
    """ground, walls and ceiling close to the gates."""
    line_poles: LinePolesCfg = field(default_factory=LinePolesCfg)
    """a pole across the straight line of every flown segment."""
    frames: FramesCfg = field(default_factory=FramesCfg)
    """every gate a window in a wall."""
    cages: KindShareCfg = field(default_factory=KindShareCfg)
    """every gate in a wireframe cage (``obstacles.dressing``'s cage ranges)."""
    walls: KindShareCfg = field(default_factory=KindShareCfg)
    """a blocker across every flown segment (the blockers' sizes and offsets)."""
    approach: float = bounded(1.0, 0.0, 20.0)
    """m: straight run in front of every gate, along its normal, that the frames, floors, ground and
    walls of the kinds keep free (the line obstacles, poles and blockers, may stand in it)."""
    share_scale: float = bounded(1.0, 1e-3, 1000.0)
    """factor on every kind's ``share`` (their sum times it must stay at most 1): a preset that shifts
    the mix between the kinds and the paper's segments states one number instead of every share."""

    def shares(self) -> tuple[float, ...]:
        """Probability of each structured kind per env and draw (its ``share`` times ``share_scale``), in
        :class:`SegmentKind` order from ``ZIGZAG``."""
        own = (self.zigzag.share, self.wide_entry.share, self.small_gates.share, self.vertical.share,
               self.low.share, self.line_poles.share, self.frames.share, self.cages.share, self.walls.share)
        return tuple(s * self.share_scale for s in own)

    def check(self, source: str, prefix: str) -> None:
        total = sum(self.shares())
        if total > 1.0 + 1e-9:
            scaled = f" times share_scale {self.share_scale:g}" if self.share_scale != 1.0 else ""
            raise ConfigError(f"{source}: {prefix.rstrip('.') or 'kinds'}: the kinds' shares{scaled} sum to {total:g}, "
                              "above 1 (the paper's segments take 1 minus the sum)")
