"""Composite obstacles built from Scene primitives, batched over any leading dims (envs, slots).

A builder returns :class:`Prims`: K primitives per obstacle in the obstacle's local frame. The
obstacle manager and the track loader move them into the world with :meth:`Prims.transform` and
write them into a :class:`~dronerace.world.scene.Scene` with :func:`scene_from_prims`.
Primitive size conventions are those of :mod:`dronerace.world.scene`; the builders here take
full sizes (edge lengths, lengths) as the config tables do.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor

from dronerace.sim.frames import quat_from_axis_angle, quat_mul, quat_normalize, quat_rotate, rot_x
from dronerace.world.config import TreeCfg
from dronerace.world.sampling import uniform
from dronerace.world.scene import Kind, Scene

PRIMS_PER_WIREFRAME = 12
PRIMS_PER_HOLLOW_CUBOID = 4
PRIMS_PER_GATE = 4
PRIMS_PER_TREE = 13


@dataclass
class Prims:
    """K primitives per obstacle for leading dims (...), in a parent frame."""

    kind: Tensor
    """(..., K) int64, a :class:`Kind`."""
    pos: Tensor
    """(..., K, 3) m, parent frame: primitive centre."""
    quat: Tensor
    """(..., K, 4) (w, x, y, z), primitive -> parent."""
    size: Tensor
    """(..., K, 3) m, Scene convention (half-extents, radius + half-length, ...)."""

    @property
    def prims_per_obstacle(self) -> int:
        return self.kind.shape[-1]

    def transform(self, pos: Tensor, quat: Tensor) -> Prims:
        """The same primitives seen from the frame in which the obstacle frame is at (pos, quat).

        pos: (..., 3) m; quat: (..., 4) obstacle -> new parent. Leading dims broadcast.
        """
        q = quat.unsqueeze(-2)
        q_k = q.expand(torch.broadcast_shapes(q.shape, self.quat.shape))
        return Prims(
            kind=self.kind.expand(q_k.shape[:-1]),
            pos=pos.unsqueeze(-2) + quat_rotate(q_k, self.pos.expand(q_k.shape[:-1] + (3,))),
            quat=quat_mul(q_k, self.quat.expand_as(q_k)),
            size=self.size.expand(q_k.shape[:-1] + (3,)),
        )

    @staticmethod
    def cat(parts: list[Prims]) -> Prims:
        """Stack primitive lists of one obstacle side by side (along K); leading dims must match."""
        return Prims(*(torch.cat([getattr(p, f) for p in parts], -2 if f != "kind" else -1)
                       for f in ("kind", "pos", "quat", "size")))


def _single(kind: Kind, size: Tensor) -> Prims:
    """One primitive at the obstacle origin. size: (..., 3) Scene convention."""
    lead = size.shape[:-1]
    quat = torch.zeros(lead + (1, 4), dtype=size.dtype, device=size.device)
    quat[..., 0] = 1.0
    return Prims(kind=torch.full(lead + (1,), int(kind), dtype=torch.long, device=size.device),
                 pos=torch.zeros(lead + (1, 3), dtype=size.dtype, device=size.device),
                 quat=quat, size=size.unsqueeze(-2))


def _boxes(centre: Tensor, full_size: Tensor, quat: Tensor | None = None) -> Prims:
    """K boxes. centre, full_size: (..., K, 3) m; quat: (..., K, 4) or None for aligned."""
    if quat is None:
        quat = torch.zeros(centre.shape[:-1] + (4,), dtype=centre.dtype, device=centre.device)
        quat[..., 0] = 1.0
    kind = torch.full(centre.shape[:-1], int(Kind.BOX), dtype=torch.long, device=centre.device)
    return Prims(kind=kind, pos=centre, quat=quat, size=0.5 * full_size)


def box(size: Tensor) -> Prims:
    """An axis-aligned box. size: (..., 3) m, full edge lengths."""
    return _single(Kind.BOX, 0.5 * size)


def capsule(radius: Tensor, length: Tensor) -> Prims:
    """A capsule along local z. radius: (...) m; length: (...) m, between the two cap centres."""
    return _single(Kind.CAPSULE, torch.stack((radius, 0.5 * length, torch.zeros_like(radius)), -1))


def cylinder(radius: Tensor, length: Tensor) -> Prims:
    """A flat-capped cylinder along local z. radius, length: (...) m."""
    return _single(Kind.CYLINDER, torch.stack((radius, 0.5 * length, torch.zeros_like(radius)), -1))


def sphere(radius: Tensor) -> Prims:
    """A sphere. radius: (...) m."""
    z = torch.zeros_like(radius)
    return _single(Kind.SPHERE, torch.stack((radius, z, z), -1))


def wireframe(size: Tensor, bar: Tensor) -> Prims:
    """The 12 edges of a cuboid as square bars lying inside its outer extent.

    size: (..., 3) m, outer edge lengths; bar: (...) m, bar cross-section edge.
    """
    half = 0.5 * size.unsqueeze(-2)  # (..., 1, 3)
    b = bar[..., None, None]
    off = half - 0.5 * b  # bar axis offset from the centre, per axis
    signs = size.new_tensor(((1, 1), (1, -1), (-1, 1), (-1, -1)))  # (4, 2)
    centres, sizes = [], []
    for axis in range(3):  # bars along x, then y, then z
        others = [a for a in range(3) if a != axis]
        c = torch.zeros(size.shape[:-1] + (4, 3), dtype=size.dtype, device=size.device)
        c[..., others[0]] = signs[:, 0] * off[..., others[0]]
        c[..., others[1]] = signs[:, 1] * off[..., others[1]]
        s = b.expand(size.shape[:-1] + (4, 3)).clone()
        s[..., axis] = size[..., axis, None]
        centres.append(c)
        sizes.append(s)
    return _boxes(torch.cat(centres, -2), torch.cat(sizes, -2))


def hollow_cuboid(depth: Tensor, inner: Tensor, outer: Tensor) -> Prims:
    """A rectangular frame in the local y-z plane (a gate frame): top, bottom, left, right slabs.

    depth: (...) m along x; inner, outer: (..., 2) m, opening and outer (y, z) extents (outer >= inner).
    """
    iy, iz, oy, oz = inner[..., 0], inner[..., 1], outer[..., 0], outer[..., 1]
    ty, tz = 0.5 * (oy - iy), 0.5 * (oz - iz)  # border thickness per side
    zero = torch.zeros_like(iy)
    zc = 0.5 * (iz + tz)
    yc = 0.5 * (iy + ty)
    centre = torch.stack((torch.stack((zero, zero, zc), -1), torch.stack((zero, zero, -zc), -1),
                          torch.stack((zero, yc, zero), -1), torch.stack((zero, -yc, zero), -1)), -2)
    horiz = torch.stack((depth, oy, tz), -1)
    vert = torch.stack((depth, ty, iz), -1)
    return _boxes(centre, torch.stack((horiz, horiz, vert, vert), -2))


def gate_bars(width: Tensor, height: Tensor, depth: float, bar_width: float, bar_length: float) -> Prims:
    """The 4 loose bars of a random-track gate (original §9), in the waypoint frame.

    Top/bottom bars lie along y at z = ±(h + bar_width)/2; left/right bars are the same box turned
    90° about x, at y = ±(w + bar_width)/2. The bars have a fixed length, so corners can be open.
    width, height: (...) m, the opening; depth (x), bar_width, bar_length: m.
    """
    zero = torch.zeros_like(width)
    zc, yc = 0.5 * (height + bar_width), 0.5 * (width + bar_width)
    centre = torch.stack((torch.stack((zero, zero, zc), -1), torch.stack((zero, zero, -zc), -1),
                          torch.stack((zero, yc, zero), -1), torch.stack((zero, -yc, zero), -1)), -2)
    size = width.new_tensor((depth, bar_length, bar_width)).expand(centre.shape)
    turn = torch.cat((torch.zeros(2), torch.full((2,), math.pi / 2))).to(width)
    quat = rot_x(turn).expand(centre.shape[:-1] + (4,))
    return _boxes(centre, size, quat)


def _quat_z_to(direction: Tensor) -> Tensor:
    """Shortest rotation taking local z onto unit ``direction`` (..., 3). Returns (..., 4)."""
    dx, dy, dz = direction.unbind(-1)
    q = torch.stack((1.0 + dz, -dy, dx, torch.zeros_like(dz)), -1)
    flip = direction.new_tensor((0.0, 1.0, 0.0, 0.0)).expand_as(q)  # direction = -z: half turn about x
    return quat_normalize(torch.where((1.0 + dz).unsqueeze(-1) < 1e-6, flip, q))


def _sticks(start: Tensor, direction: Tensor, length: Tensor, radius: Tensor) -> Prims:
    """Capsules from ``start`` along unit ``direction`` (..., K, 3) with length, radius (..., K)."""
    return Prims(kind=torch.full(length.shape, int(Kind.CAPSULE), dtype=torch.long, device=length.device),
                 pos=start + 0.5 * length.unsqueeze(-1) * direction, quat=_quat_z_to(direction),
                 size=torch.stack((radius, 0.5 * length, torch.zeros_like(radius)), -1))


def _dir(azimuth: Tensor, elevation: Tensor) -> Tensor:
    """Unit vectors from azimuth (about z from x) and elevation (above x-y), rad. Returns (..., 3)."""
    ce = torch.cos(elevation)
    return torch.stack((ce * torch.cos(azimuth), ce * torch.sin(azimuth), torch.sin(elevation)), -1)


def tree(cfg: TreeCfg, shape: tuple[int, ...], generator: torch.Generator,
         device: torch.device | str) -> Prims:
    """Procedural trees: a leaning trunk, 4 primary branches, 2 secondary branches on each (13 capsules).

    The trunk base is the local origin, the trunk grows along about +z. Returns Prims of (*shape, 13).
    """
    def u(rng: tuple[float, float], *extra: int) -> Tensor:
        return uniform(generator, shape + extra, rng[0], rng[1], device)

    deg = math.pi / 180.0
    origin = torch.zeros(shape + (1, 3), device=device)
    lean_az = u((0.0, 2 * math.pi), 1)
    trunk_dir = _dir(lean_az, math.pi / 2 - u(cfg.trunk_lean_deg, 1) * deg)  # (..., 1, 3)
    trunk_len = u(cfg.trunk_length, 1)
    trunk = _sticks(origin, trunk_dir, trunk_len, u(cfg.trunk_radius, 1))

    # 4 primaries around the trunk, a quarter turn apart with jitter
    quarter = torch.arange(4, device=device) * (math.pi / 2)
    p_az = u((0.0, 2 * math.pi), 1) + quarter + u((-0.4, 0.4), 4)
    p_dir = _dir(p_az, u(cfg.primary_elevation_deg, 4) * deg)  # (..., 4, 3)
    p_len = u(cfg.primary_length, 4)
    p_start = u(cfg.primary_attach, 4).unsqueeze(-1) * trunk_len.unsqueeze(-1) * trunk_dir
    primary = _sticks(p_start, p_dir, p_len, u(cfg.primary_radius, 4))

    # 2 secondaries per primary, one to each side of it (axis = up x primary, horizontal)
    up = p_dir.new_tensor((0.0, 0.0, 1.0)).expand_as(p_dir)
    side_axis = F.normalize(torch.cross(up, p_dir, dim=-1), dim=-1).repeat_interleave(2, -2)  # (..., 8, 3)
    sign = p_dir.new_tensor((1.0, -1.0)).repeat(4)
    spread = sign * u(cfg.secondary_spread_deg, 8) * deg
    parent_dir = p_dir.repeat_interleave(2, -2)
    s_dir = quat_rotate(quat_from_axis_angle(side_axis, spread), parent_dir)
    s_start = (p_start.repeat_interleave(2, -2)
               + (u(cfg.secondary_attach, 8) * p_len.repeat_interleave(2, -1)).unsqueeze(-1) * parent_dir)
    secondary = _sticks(s_start, s_dir, u(cfg.secondary_length, 8), u(cfg.secondary_radius, 8))
    return Prims.cat([trunk, primary, secondary])


def scene_from_prims(prims: Prims, active: Tensor, tag: Tensor, ground_z: Tensor) -> Scene:
    """A Scene whose P = M·K slots are M obstacles of K primitives each.

    prims: (N, M, K) in the world frame; active: (N, M) bool, per obstacle; tag: (N, M) int64;
    ground_z: (N,) m.
    """
    n, m, k = prims.kind.shape
    return Scene(
        kind=prims.kind.reshape(n, m * k), pos_w=prims.pos.reshape(n, m * k, 3),
        quat_w=prims.quat.reshape(n, m * k, 4), size=prims.size.reshape(n, m * k, 3),
        active=active.unsqueeze(-1).expand(n, m, k).reshape(n, m * k),
        tag=tag.unsqueeze(-1).expand(n, m, k).reshape(n, m * k), ground_z=ground_z,
    )
