"""Strict reading of track YAML files: every field is checked, nothing is fixed silently.

Each error is a :class:`~dronerace.errors.ConfigError` that names the file, the field (as
``waypoints[3].size``) and what is allowed. The schema is documented in docs/tracks.md.
"""

from __future__ import annotations

import math
import unicodedata
from dataclasses import dataclass
from typing import Any

from dronerace.cfg import MAX_SEED, clip, show
from dronerace.errors import ConfigError
from dronerace.world.shapes import PRIMS_PER_GATE, PRIMS_PER_HOLLOW_CUBOID, PRIMS_PER_TREE, PRIMS_PER_WIREFRAME

POS_LIMIT = 1000.0
"""m: largest |coordinate| accepted in a track file."""
ANGLE_LIMIT_DEG = 360.0
"""deg: largest |roll|, |pitch|, |yaw| accepted."""
WAYPOINT_SIZE = (0.1, 20.0)
"""m: allowed waypoint width and height."""
OBSTACLE_SIZE = (0.001, 200.0)
"""m: allowed obstacle dimensions."""
SUITES = ("no_obstacles", "obstacles", "hard", "structured")
"""Track collections a file may declare it belongs to."""

SHAPE_FIELDS: dict[str, dict[str, int]] = {
    "box": {"size": 3},
    "capsule": {"radius": 0, "length": 0},
    "cylinder": {"radius": 0, "length": 0},
    "sphere": {"radius": 0},
    "wireframe": {"size": 3, "bar": 0},
    "hollow_cuboid": {"depth": 0, "inner": 2, "outer": 2},
    "tree": {"seed": -1},
}
"""Size fields per obstacle shape: 0 = a number, n = a list of n numbers, -1 = an integer seed."""
DEFAULT_BOUNDS = ((-20.0, -20.0, -40.0), (20.0, 20.0, 40.0))
"""m, world frame: virtual walls of a track file without ``bounds`` (the random worlds' box)."""
MIN_WAYPOINT_GAP = 0.1
"""m: consecutive waypoints closer than this are refused (a drone cannot pass both gates)."""
MAX_WAYPOINTS = 1000
"""Most waypoints in a track file (the shipped tracks have up to 12)."""
MAX_OBSTACLES = 1000
"""Most obstacles in a track file (the shipped tracks have up to 43)."""
MAX_PRIMS = 4000
"""Most collision primitives of a track file's scene: 4 per gate frame plus each obstacle's
(:data:`PRIMS_PER_SHAPE`; the shipped tracks have up to 121). Every env holds them all and every
substep queries them: a 1 MiB file of trees took 7 GB and 1 m 45 s to draw."""
PRIMS_PER_SHAPE = {"box": 1, "capsule": 1, "cylinder": 1, "sphere": 1, "wireframe": PRIMS_PER_WIREFRAME,
                   "hollow_cuboid": PRIMS_PER_HOLLOW_CUBOID, "tree": PRIMS_PER_TREE}
"""Collision primitives of one obstacle of each shape (see :mod:`dronerace.world.shapes`)."""
MAX_NAME = 100
"""Most characters of a track's ``name`` (it titles plots; where it names a file,
:func:`dronerace.evaluate.replays.slug` makes it safe)."""


@dataclass(frozen=True)
class WaypointSpec:
    """One waypoint of a track file."""

    pos: tuple[float, float, float]
    """m, world frame."""
    rpy_deg: tuple[float, float, float]
    """deg, R = Rz(yaw) Ry(pitch) Rx(roll)."""
    width: float
    """m."""
    height: float
    """m."""
    gate: bool
    """a physical gate frame surrounds it."""


@dataclass(frozen=True)
class ObstacleSpec:
    """One obstacle of a track file."""

    shape: str
    """a key of :data:`SHAPE_FIELDS`."""
    pos: tuple[float, float, float]
    """m, world frame: the shape's origin (centre; tree: trunk base)."""
    rpy_deg: tuple[float, float, float]
    """deg."""
    params: dict[str, Any]
    """its size fields (m) or tree seed."""


@dataclass(frozen=True)
class StartSpec:
    """Where the env spawns the drone on this track."""

    pos: tuple[float, float, float]
    """m, world frame: centre of the start region."""
    rpy_deg: tuple[float, float, float]
    """deg: nominal attitude."""
    spread: float
    """m: radius of the region around ``pos``."""


_TOP = ("name", "description", "suite", "ground", "bounds", "start", "waypoints", "obstacles")


class _Reader:
    """Typed field access with errors that name the file and the dotted field."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, msg: str) -> ConfigError:
        return ConfigError(f"{self.source}: {where}: {msg}")

    def mapping(self, value: Any, where: str, allowed: tuple[str, ...], required: tuple[str, ...]) -> dict:
        if not isinstance(value, dict):
            raise self.fail(where, f"expected a mapping, got {_show(value)}")
        for key in value:
            if key not in allowed:
                raise self.fail(f"{where}.{clip(str(key))}" if where != "file" else clip(str(key)),
                                f"unknown field; allowed: {', '.join(allowed)}")
        for key in required:
            if key not in value:
                raise self.fail(where, f"missing field '{key}'")
        return value

    def number(self, value: Any, where: str, lo: float, hi: float) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(where, f"expected a number, got {_show(value)}")
        try:
            value = float(value)
        except OverflowError:  # an integer beyond 1.8e308
            raise self.fail(where, f"{_show(value)} is out of range [{lo:g}, {hi:g}]") from None
        if not math.isfinite(value):
            raise self.fail(where, f"expected a finite number, got {value}")
        if not lo <= value <= hi:
            raise self.fail(where, f"{value:g} is out of range [{lo:g}, {hi:g}]")
        return float(value)

    def vector(self, value: Any, where: str, n: int, lo: float, hi: float) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise self.fail(where, f"expected a list of {n} numbers, got {_show(value)}")
        return tuple(self.number(v, f"{where}[{i}]", lo, hi) for i, v in enumerate(value))

    def boolean(self, value: Any, where: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(where, f"expected true or false, got {_show(value)}")
        return value

    def text(self, value: Any, where: str) -> str:
        if not isinstance(value, str):
            raise self.fail(where, f"expected a string, got {_show(value)}")
        return value


def _show(value: Any) -> str:
    return show(value, 40)


def _name(rd: _Reader, data: dict, default_name: str) -> str:
    """The track's ``name``: a string of 1 to :data:`MAX_NAME` characters without control characters
    (a NUL or a newline broke ``track show``; path characters are made safe where it names a file)."""
    if "name" not in data:
        return default_name
    name = rd.text(data["name"], "name")
    if not 1 <= len(name) <= MAX_NAME:
        raise rd.fail("name", f"a track name has 1 to {MAX_NAME} characters, got {len(name)}")
    bad = next((ch for ch in name if unicodedata.category(ch) in ("Cc", "Cs")), None)
    if bad is not None:
        raise rd.fail("name", f"{_show(name)} holds the control character {bad!r} (U+{ord(bad):04X}); "
                              "a track name is printable text")
    return name


def parse_track(data: Any, source: str, default_name: str) -> dict[str, Any]:
    """Validate a loaded track mapping. Returns the fields of a ``TrackSpec`` (see tracks.py)."""
    rd = _Reader(source)
    if not isinstance(data, dict):
        raise rd.fail("file", f"top level must be a mapping, got {type(data).__name__}")
    rd.mapping(data, "file", _TOP, ("waypoints",))
    name = _name(rd, data, default_name)
    description = rd.text(data.get("description", ""), "description")
    suite_raw = data.get("suite", [])
    suite = (suite_raw,) if isinstance(suite_raw, str) else suite_raw
    if not isinstance(suite, (list, tuple)):
        raise rd.fail("suite", f"expected a name or a list of names, got {_show(suite_raw)}")
    for i, s in enumerate(suite):
        if s not in SUITES:
            raise rd.fail(f"suite[{i}]", f"{_show(s)} is not one of {', '.join(SUITES)}")
    ground = data.get("ground")
    if ground is not None:
        ground = rd.number(ground, "ground", -POS_LIMIT, POS_LIMIT)

    bounds = None
    if "bounds" in data:
        b = rd.mapping(data["bounds"], "bounds", ("lo", "hi"), ("lo", "hi"))
        lo = rd.vector(b["lo"], "bounds.lo", 3, -POS_LIMIT, POS_LIMIT)
        hi = rd.vector(b["hi"], "bounds.hi", 3, -POS_LIMIT, POS_LIMIT)
        for axis in range(3):
            if lo[axis] >= hi[axis]:
                raise rd.fail(f"bounds.lo[{axis}]", f"{lo[axis]:g} must be below bounds.hi[{axis}] = {hi[axis]:g}")
        bounds = (lo, hi)

    raw_wps = data["waypoints"]
    if not isinstance(raw_wps, list):
        raise rd.fail("waypoints", f"expected a list of waypoints, got {_show(raw_wps)}")
    if not 2 <= len(raw_wps) <= MAX_WAYPOINTS:
        raise rd.fail("waypoints", f"a track needs 2 to {MAX_WAYPOINTS} waypoints, got {len(raw_wps)}")
    waypoints = [_waypoint(rd, w, f"waypoints[{i}]") for i, w in enumerate(raw_wps)]

    raw_obs = data.get("obstacles", [])
    if raw_obs is None:
        raw_obs = []
    if not isinstance(raw_obs, list):
        raise rd.fail("obstacles", f"expected a list of obstacles, got {_show(raw_obs)}")
    if len(raw_obs) > MAX_OBSTACLES:
        raise rd.fail("obstacles", f"a track has at most {MAX_OBSTACLES} obstacles, got {len(raw_obs)}")
    obstacles = [_obstacle(rd, o, f"obstacles[{i}]") for i, o in enumerate(raw_obs)]
    prims = PRIMS_PER_GATE * sum(w.gate for w in waypoints) + sum(PRIMS_PER_SHAPE[o.shape] for o in obstacles)
    if prims > MAX_PRIMS:
        raise rd.fail("obstacles", f"the gate frames and obstacles make {prims} collision primitives, more than "
                                   f"the limit of {MAX_PRIMS} (a tree is {PRIMS_PER_TREE}, a wireframe "
                                   f"{PRIMS_PER_WIREFRAME}, a hollow cuboid or a gate frame {PRIMS_PER_GATE})")

    first = waypoints[0]
    start = StartSpec(pos=first.pos, rpy_deg=first.rpy_deg, spread=0.0)
    if "start" in data:
        s = rd.mapping(data["start"], "start", ("position", "rpy_deg", "spread"), ())
        start = StartSpec(
            pos=rd.vector(s["position"], "start.position", 3, -POS_LIMIT, POS_LIMIT) if "position" in s else first.pos,
            rpy_deg=(rd.vector(s["rpy_deg"], "start.rpy_deg", 3, -ANGLE_LIMIT_DEG, ANGLE_LIMIT_DEG)
                     if "rpy_deg" in s else first.rpy_deg),
            spread=rd.number(s.get("spread", 0.0), "start.spread", 0.0, 50.0),
        )
    _check_flyable(rd, waypoints, start, ground, bounds or DEFAULT_BOUNDS)
    return {"name": name, "description": description, "suite": tuple(suite), "ground": ground,
            "bounds": bounds, "start": start, "waypoints": waypoints, "obstacles": obstacles}


def _check_flyable(rd: _Reader, waypoints: list[WaypointSpec], start: StartSpec, ground: float | None,
                   bounds: tuple[tuple[float, ...], tuple[float, ...]]) -> None:
    """Reject a track no drone can fly: a waypoint or the start outside the bounds or at/below the
    ground, or two consecutive waypoints closer than ``MIN_WAYPOINT_GAP`` (obstacle overlaps need
    the geometry: :func:`dronerace.world.tracks.load_track`)."""
    lo, hi = bounds
    points = [(f"waypoints[{i}].position", w.pos) for i, w in enumerate(waypoints)] + [("start.position", start.pos)]
    for where, pos in points:
        if not all(lo[k] < pos[k] < hi[k] for k in range(3)):
            raise rd.fail(where, f"{_vec(pos)} lies outside the bounds {_vec(lo)}..{_vec(hi)} (the episode would end "
                                 "out of bounds there)")
        if ground is not None and pos[2] <= ground:
            raise rd.fail(where, f"z = {pos[2]:g} m is at or below the ground (ground = {ground:g} m)")
    for i in range(1, len(waypoints)):
        gap = math.dist(waypoints[i].pos, waypoints[i - 1].pos)
        if gap < MIN_WAYPOINT_GAP:
            raise rd.fail(f"waypoints[{i}].position", f"{gap:.3g} m from waypoints[{i - 1}]; consecutive waypoints "
                                                        f"must be at least {MIN_WAYPOINT_GAP:g} m apart")


def _vec(v: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"


def _pose(rd: _Reader, d: dict, where: str) -> tuple[tuple[float, ...], tuple[float, ...]]:
    pos = rd.vector(d["position"], f"{where}.position", 3, -POS_LIMIT, POS_LIMIT)
    rpy = rd.vector(d.get("rpy_deg", [0.0, 0.0, 0.0]), f"{where}.rpy_deg", 3, -ANGLE_LIMIT_DEG, ANGLE_LIMIT_DEG)
    return pos, rpy


def _waypoint(rd: _Reader, w: Any, where: str) -> WaypointSpec:
    rd.mapping(w, where, ("position", "rpy_deg", "size", "gate"), ("position", "size"))
    pos, rpy = _pose(rd, w, where)
    lo, hi = WAYPOINT_SIZE
    size = w["size"]
    if isinstance(size, (list, tuple)):
        width, height = rd.vector(size, f"{where}.size", 2, lo, hi)
    else:
        width = height = rd.number(size, f"{where}.size", lo, hi)
    gate = rd.boolean(w.get("gate", True), f"{where}.gate")
    return WaypointSpec(pos=pos, rpy_deg=rpy, width=width, height=height, gate=gate)


def _obstacle(rd: _Reader, o: Any, where: str) -> ObstacleSpec:
    if not isinstance(o, dict):
        raise rd.fail(where, f"expected a mapping, got {_show(o)}")
    if "shape" not in o:
        raise rd.fail(where, "missing field 'shape'")
    shape = o["shape"]
    if not isinstance(shape, str) or shape not in SHAPE_FIELDS:
        raise rd.fail(f"{where}.shape", f"{_show(shape)} is not one of {', '.join(SHAPE_FIELDS)}")
    fields = SHAPE_FIELDS[shape]
    rd.mapping(o, where, ("shape", "position", "rpy_deg", *fields), ("position", *fields))
    pos, rpy = _pose(rd, o, where)
    params: dict[str, Any] = {}
    lo, hi = OBSTACLE_SIZE
    for key, n in fields.items():
        value, at = o[key], f"{where}.{key}"
        if n < 0:
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_SEED:
                raise rd.fail(at, f"expected an integer in [0, 2^62], got {_show(value)}")
            params[key] = value
        elif n == 0:
            params[key] = rd.number(value, at, lo, hi)
        else:
            params[key] = rd.vector(value, at, n, lo, hi)
    if shape == "hollow_cuboid":
        for axis in range(2):
            if params["outer"][axis] < params["inner"][axis]:
                raise rd.fail(f"{where}.outer[{axis}]", f"{params['outer'][axis]:g} is smaller than "
                              f"inner[{axis}] = {params['inner'][axis]:g}")
    return ObstacleSpec(shape=shape, pos=pos, rpy_deg=rpy, params=params)
