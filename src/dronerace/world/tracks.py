"""Hand-made tracks: YAML files of waypoints and obstacles (schema: docs/tracks.md), and the
shipped tracks of the paper's experiments in ``dronerace/data/tracks``.

Hand-made gates are hollow-cuboid frames (original §9): 0.15 m deep, a 0.15 m border around
the opening.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import torch

from dronerace.cfg import clip, data_path, load_yaml, show
from dronerace.errors import ConfigError, DroneraceError
from dronerace.sim.frames import quat_from_euler
from dronerace.world import shapes
from dronerace.world.collision import collision_info
from dronerace.world.config import ObstacleCfg, TreeCfg
from dronerace.world.kind_config import SegmentKind
from dronerace.world.obstacles import free_radius
from dronerace.world.scene import Scene, Tag
from dronerace.world.shapes import Prims
from dronerace.world.trackfile import DEFAULT_BOUNDS, ObstacleSpec, StartSpec, WaypointSpec, parse_track
from dronerace.world.waypoints import Waypoints
from dronerace.world.world import World

GATE_FRAME_DEPTH = 0.15
"""m: thickness of a hand-made gate frame along the waypoint normal."""
GATE_FRAME_BORDER = 0.15
"""m: frame border on each side of the opening (outer = inner + 2 · border)."""
GATE_FRAME_PRIMS = 4
"""Boxes per gate frame (:func:`dronerace.world.shapes.hollow_cuboid`: top, bottom, left, right)."""


def _tracks_dir() -> Path:
    return data_path("tracks")


def list_tracks() -> list[str]:
    """Names of the shipped tracks, sorted."""
    return sorted(p.stem for p in _tracks_dir().glob("*.yaml"))


@dataclass(frozen=True)
class TrackSpec:
    """A validated track file."""

    name: str
    description: str
    suite: tuple[str, ...]
    """collections the track belongs to (no_obstacles, obstacles, hard, structured)."""
    path: Path
    waypoints: list[WaypointSpec]
    obstacles: list[ObstacleSpec]
    ground: float | None
    """m, world frame: ground top height, None for no ground."""
    bounds: tuple[tuple[float, ...], tuple[float, ...]] | None
    """(lo, hi) m, world frame, or None for :data:`DEFAULT_BOUNDS`."""
    start: StartSpec
    obstacle_ids: tuple[int, ...] | None = None
    """each obstacle's index in the file (from 0) once :meth:`only_obstacles` kept some; None: all, in file order."""

    def only_obstacles(self, ids: Sequence[int]) -> TrackSpec:
        """The same track with only its obstacles ``ids`` (file order, from 0), in that order."""
        n = len(self.obstacles)
        for i in ids:
            if not 0 <= i < n:
                raise DroneraceError(f"{self.path}: no obstacle {i}: the file has {n} obstacles"
                                     + (f" (indices 0-{n - 1})" if n else ""))
        file_ids = self.obstacle_ids if self.obstacle_ids is not None else range(n)
        return replace(self, obstacles=[self.obstacles[i] for i in ids], obstacle_ids=tuple(file_ids[i] for i in ids))

    def part_labels(self) -> list[str]:
        """What each primitive slot of :meth:`to_world`'s scene belongs to, for crash reports:
        ``gate K`` (the frame of waypoint K) or ``obstacle I (SHAPE)`` (I its index in the file, from 0,
        also when :meth:`only_obstacles` kept only some)."""
        file_ids = self.obstacle_ids if self.obstacle_ids is not None else range(len(self.obstacles))
        labels = [f"gate {k}" for k, w in enumerate(self.waypoints) if w.gate for _ in range(GATE_FRAME_PRIMS)]
        for i, o in zip(file_ids, self.obstacles, strict=True):
            labels += [f"obstacle {i} ({o.shape})"] * _obstacle_prims(o, "cpu").kind.shape[1]
        return labels

    def to_world(self, num_envs: int, device: torch.device | str = "cpu") -> World:
        """The same track in every env. Gate frames first (Tag.GATE), then obstacles (Tag.TRACK); every
        env's segment kind ``PAPER`` (a track file draws no kind)."""
        n = num_envs
        f32 = dict(dtype=torch.float32, device=device)
        pos = torch.tensor([w.pos for w in self.waypoints], **f32)
        rpy = torch.tensor([w.rpy_deg for w in self.waypoints], **f32) * (math.pi / 180.0)
        quat = quat_from_euler(rpy[:, 0], rpy[:, 1], rpy[:, 2])
        width = torch.tensor([w.width for w in self.waypoints], **f32)
        height = torch.tensor([w.height for w in self.waypoints], **f32)
        gate = torch.tensor([w.gate for w in self.waypoints], dtype=torch.bool, device=device)
        per_env = dict(pos_w=pos, quat_w=quat, width=width, height=height, gate=gate)
        waypoints = Waypoints(**{k: v.unsqueeze(0).repeat((n,) + (1,) * v.dim()) for k, v in per_env.items()})

        parts = []
        if gate.any():
            inner = torch.stack((width[gate], height[gate]), -1)
            frames = shapes.hollow_cuboid(torch.full_like(width[gate], GATE_FRAME_DEPTH), inner,
                                          inner + 2 * GATE_FRAME_BORDER).transform(pos[gate], quat[gate])
            parts.append((_flat(frames), Tag.GATE))
        if self.obstacles:
            parts.append((Prims.cat([_obstacle_prims(o, device) for o in self.obstacles]), Tag.TRACK))
        scene = Scene.empty(n, 0, device)
        if parts:
            scene = Scene.cat([_scene(p, tag, n) for p, tag in parts])
        scene.ground_z = torch.full((n,), float("-inf") if self.ground is None else self.ground, **f32)

        lo, hi = self.bounds or DEFAULT_BOUNDS
        return World(
            waypoints=waypoints, scene=scene,
            bounds_lo_w=torch.tensor(lo, **f32).expand(n, 3).clone(),
            bounds_hi_w=torch.tensor(hi, **f32).expand(n, 3).clone(),
            obstacle_free_radius=free_radius(waypoints, ObstacleCfg().extra_clearance),
            kind=torch.full((n,), int(SegmentKind.PAPER), dtype=torch.long, device=device),
        )


def load_track(name_or_path: str | Path) -> TrackSpec:
    """A shipped track by name (``"kebab"``) or a track YAML file by path."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml") and not path.exists():
        names = list_tracks()
        if str(name_or_path) not in names:
            raise DroneraceError(f"unknown track {show(str(name_or_path), 60)}; shipped tracks: {', '.join(names)} "
                                 "(or give the path of a track .yaml file)")
        path = _tracks_dir() / f"{name_or_path}.yaml"
    where = clip(str(path))  # a path on a command line can be any length
    if not path.is_file():
        raise DroneraceError(f"{where}: track file not found; shipped tracks: {', '.join(list_tracks())}")
    spec = TrackSpec(path=path, **parse_track(load_yaml(path), where, path.stem))
    _check_clear(spec)
    return spec


def _check_clear(spec: TrackSpec) -> None:
    """Refuse a track whose start or a waypoint puts the drone box inside one of its obstacles.

    Raises:
        ConfigError: naming the file and the waypoints (or ``start``) that touch an obstacle.
    """
    if not spec.obstacles:
        return
    names = [f"waypoints[{i}]" for i in range(len(spec.waypoints))] + ["start"]
    poses = [(w.pos, w.rpy_deg) for w in spec.waypoints] + [(spec.start.pos, spec.start.rpy_deg)]
    scene = spec.to_world(len(poses)).scene
    scene.active &= scene.tag == Tag.TRACK  # its own gate frame surrounds a waypoint by design
    pos = torch.tensor([p for p, _ in poses], dtype=torch.float32)
    rpy = torch.tensor([r for _, r in poses], dtype=torch.float32) * (math.pi / 180.0)
    hit = collision_info(scene, pos, quat_from_euler(rpy[:, 0], rpy[:, 1], rpy[:, 2])).prim >= 0
    inside = [name for name, h in zip(names, hit.tolist()) if h]
    if inside:
        raise ConfigError(f"{spec.path}: {', '.join(inside)}: the drone box there touches a track obstacle "
                          "(move the obstacle or the waypoint)")


def _obstacle_prims(o: ObstacleSpec, device: torch.device | str) -> Prims:
    """One obstacle's primitives in the world frame, leading dims (1,)."""
    def t(v: float | tuple[float, ...]) -> torch.Tensor:
        return torch.tensor([v], dtype=torch.float32, device=device)

    p = o.params
    match o.shape:
        case "box":
            local = shapes.box(t(p["size"]))
        case "capsule":
            local = shapes.capsule(t(p["radius"]), t(p["length"]))
        case "cylinder":
            local = shapes.cylinder(t(p["radius"]), t(p["length"]))
        case "sphere":
            local = shapes.sphere(t(p["radius"]))
        case "wireframe":
            local = shapes.wireframe(t(p["size"]), t(p["bar"]))
        case "hollow_cuboid":
            local = shapes.hollow_cuboid(t(p["depth"]), t(p["inner"]), t(p["outer"]))
        case "tree":
            gen = torch.Generator().manual_seed(p["seed"])
            local = shapes.tree(TreeCfg(), (1,), gen, device)
        case _:
            raise DroneraceError(f"unknown obstacle shape {o.shape!r}")
    rpy = t(o.rpy_deg) * (math.pi / 180.0)
    return local.transform(t(o.pos), quat_from_euler(rpy[:, 0], rpy[:, 1], rpy[:, 2]))


def _flat(prims: Prims) -> Prims:
    """(M, K) primitives of M obstacles as one obstacle of M·K primitives, leading dims (1,)."""
    m, k = prims.kind.shape
    return Prims(kind=prims.kind.reshape(1, m * k), pos=prims.pos.reshape(1, m * k, 3),
                 quat=prims.quat.reshape(1, m * k, 4), size=prims.size.reshape(1, m * k, 3))


def _scene(prims: Prims, tag: Tag, n: int) -> Scene:
    """Broadcast one env's primitives (1, P) to n envs."""
    return shapes.scene_from_prims(
        Prims(kind=prims.kind.repeat(n, 1).unsqueeze(1), pos=prims.pos.repeat(n, 1, 1).unsqueeze(1),
              quat=prims.quat.repeat(n, 1, 1).unsqueeze(1), size=prims.size.repeat(n, 1, 1).unsqueeze(1)),
        active=torch.ones(n, 1, dtype=torch.bool, device=prims.pos.device),
        tag=torch.full((n, 1), int(tag), dtype=torch.long, device=prims.pos.device),
        ground_z=torch.full((n,), float("-inf"), device=prims.pos.device),
    )
