"""Exact contact tests between the drone's collision box and a :class:`Scene`, at one pose or
swept through the physics substeps of an env step, plus the out-of-bounds test.

The drone collides as one box (original §3.2), oriented with the body. Each query runs a cheap
float32 broad phase (the env's whole path against bounding spheres and the ground, then each
sampled pose against each surviving primitive's exact distance bound), then exact float64 pair
tests (:mod:`dronerace.world._geom_pairs`) on the surviving candidates only; envs whose path
comes near nothing are never interpolated. Selecting the candidates, the envs and the triples
(``nonzero``, three times) and splitting them by kind synchronise with the device four times
per call; there is no other host round trip. Frames and quaternion order: :mod:`dronerace.sim.frames`.

A pose that is not finite (or a quaternion of norm below 1e-6) counts as a contact with no
primitive (``prim = NO_HIT``), so a diverged env terminates instead of silently flying through
everything; other envs are unaffected.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import torch
from torch import Tensor

from dronerace.sim.frames import (
    quat_conj,
    quat_from_axis_angle,
    quat_mul,
    quat_normalize,
    quat_to_rotmat,
)
from dronerace.world import _geom_pairs as pairs
from dronerace.world._geom import norm3
from dronerace.world.config import DroneBox
from dronerace.world.scene import Kind, Scene

NO_HIT = -1
"""``prim`` value: no primitive touched."""
GROUND = -2
"""``SweptHit.prim`` value: the first contact is with the ground."""

BROAD_EPS = 1e-3
"""m: slack added to the bounding-sphere test so float32 round-off never drops a candidate."""

_OVERLAPS = (pairs.box_overlaps, pairs.capsule_overlaps, pairs.cylinder_overlaps,
             pairs.sphere_overlaps)  # indexed by Kind
_MIN_QUAT_NORM = 1e-6
_NONE = torch.iinfo(torch.int64).max  # "no contact" key, larger than any t * P + p


DEFAULT_BOX = DroneBox()
"""The original's box, the default of every query."""


class Contact(NamedTuple):
    """Result of :func:`collision_info`."""

    hit: Tensor
    """(N,) bool: the box touches an active primitive or the ground (or the pose is invalid)."""
    prim: Tensor
    """(N,) long: lowest index of a touched primitive, ``NO_HIT`` if none."""
    ground: Tensor
    """(N,) bool: the box touches the ground."""


class SweptHit(NamedTuple):
    """Result of :func:`collides_along`."""

    hit: Tensor
    """(N,) bool: some sampled pose of the step touches a primitive or the ground."""
    first_substep: Tensor
    """(N,) long: substep s (0..S-1) whose interval (s-1, s] holds the first contact, -1 if none."""
    prim: Tensor
    """(N,) long: primitive of the first contact (lowest index on ties), ``GROUND``, or ``NO_HIT``
    (no contact, or an invalid pose)."""


def drone_box_collides(scene: Scene, pos_w: Tensor, quat_w: Tensor,
                       box: DroneBox = DEFAULT_BOX) -> Tensor:
    """Whether the drone box touches any active primitive or the ground.

    Args:
        scene: N envs.
        pos_w: (N, 3) m, world frame: body origin.
        quat_w: (N, 4) (w, x, y, z), body -> world.
        box: the collision box.

    Returns:
        (N,) bool.
    """
    return collision_info(scene, pos_w, quat_w, box).hit


def collision_info(scene: Scene, pos_w: Tensor, quat_w: Tensor,
                   box: DroneBox = DEFAULT_BOX) -> Contact:
    """Exact contact of the drone box at one pose, and with what.

    Args: as :func:`drone_box_collides`.

    Returns:
        :class:`Contact` of (N,) tensors.
    """
    n = scene.num_envs
    check_tensor(pos_w, "pos_w", (n, 3), scene)
    check_tensor(quat_w, "quat_w", (n, 4), scene)
    pos, quat = pos_w.unsqueeze(1), quat_w.unsqueeze(1)
    first = _first_contacts(scene, pos, quat, 1, lambda rows: (pos[rows], quat[rows]), box)
    prim = torch.where(first.key < _NONE, first.key, NO_HIT)  # one pose: key = prim index
    ground = first.ground[:, 0]
    return Contact(hit=(prim >= 0) | ground | first.invalid[:, 0], prim=prim, ground=ground)


def collides_along(scene: Scene, pos_w: Tensor, quat_w: Tensor, prev_pos_w: Tensor,
                   prev_quat_w: Tensor, box: DroneBox = DEFAULT_BOX, segments: int = 4) -> SweptHit:
    """Tunnelling-safe contact test over the S physics substeps of one env step.

    Each interval from the previous pose to a substep pose is split into ``segments`` equal parts
    (position linear, attitude by slerp) and the box is tested exactly at every part's end, so
    ``segments * S`` poses per env. Guarantee (see docs/collision.md): with ``delta`` the value of
    :func:`sweep_resolution`, every interpolated pose whose penetration depth exceeds delta / 2 is
    detected; as the box is 0.05 m thick, any path of the box centre through a primitive, however
    thin, is detected while delta < 0.05 m, e.g. up to 48 m/s at 10 rad/s for 4 ms substeps.

    Args:
        scene: N envs.
        pos_w: (N, S, 3) m, world frame: body origin after each substep.
        quat_w: (N, S, 4) (w, x, y, z), body -> world, after each substep.
        prev_pos_w: (N, 3) m, world frame: body origin before the first substep.
        prev_quat_w: (N, 4) (w, x, y, z), before the first substep.
        box: the collision box.
        segments: sampled poses per substep interval, >= 1.

    Returns:
        :class:`SweptHit` of (N,) tensors.
    """
    n = scene.num_envs
    check_tensor(pos_w, "pos_w", (n, -1, 3), scene)
    s = pos_w.shape[1]
    check_tensor(quat_w, "quat_w", (n, s, 4), scene)
    check_tensor(prev_pos_w, "prev_pos_w", (n, 3), scene)
    check_tensor(prev_quat_w, "prev_quat_w", (n, 4), scene)
    if isinstance(segments, bool) or not isinstance(segments, int) or segments < 1:
        raise ValueError(f"collides_along: segments must be an integer >= 1, got {segments!r}")
    if s < 1:
        raise ValueError("collides_along: pos_w must hold at least one substep (N, S >= 1, 3)")
    first = _first_contacts(
        scene, torch.cat((prev_pos_w.unsqueeze(1), pos_w), 1), torch.cat((prev_quat_w.unsqueeze(1), quat_w), 1),
        s * segments, lambda rows: _interpolate(pos_w[rows], quat_w[rows], prev_pos_w[rows], prev_quat_w[rows],
                                                segments), box)
    p = max(scene.num_prims, 1)
    t = _first_true(first.ground | first.invalid)  # first pose on the ground or invalid
    t_other = torch.where(t >= 0, t, _NONE)
    t_prim = torch.where(first.key < _NONE, torch.div(first.key, p, rounding_mode="floor"), _NONE)
    hit = torch.minimum(t_prim, t_other) < _NONE
    on_ground = first.ground.gather(1, t.clamp_min(0).unsqueeze(1)).squeeze(1)
    prim = torch.where(t_prim <= t_other, first.key % p,  # a primitive wins a tie with the ground
                       torch.where(on_ground, GROUND, NO_HIT))
    substep = torch.div(torch.minimum(t_prim, t_other), segments, rounding_mode="floor")
    return SweptHit(hit=hit, first_substep=torch.where(hit, substep, -1),
                    prim=torch.where(hit, prim, NO_HIT))


def sweep_resolution(pos_w: Tensor, quat_w: Tensor, prev_pos_w: Tensor, prev_quat_w: Tensor,
                     box: DroneBox = DEFAULT_BOX, segments: int = 4) -> Tensor:
    """Largest displacement of any box point between consecutive poses sampled by
    :func:`collides_along` (its guarantee's delta).

    A point b of the box moves by at most ``|dp| + |b| * angle`` over an interval, where
    |b| <= ``box.reach`` and ``angle`` is the attitude change; each of the ``segments`` parts
    covers an equal share of both.

    Args: as :func:`collides_along`.

    Returns:
        (N,) m.
    """
    n = pos_w.shape[0] if isinstance(pos_w, Tensor) and pos_w.ndim else -1
    check_tensor(pos_w, "pos_w", (n, -1, 3), None)
    check_tensor(quat_w, "quat_w", (n, pos_w.shape[1], 4), None)
    check_tensor(prev_pos_w, "prev_pos_w", (n, 3), None)
    check_tensor(prev_quat_w, "prev_quat_w", (n, 4), None)
    path_pos = torch.cat((prev_pos_w.unsqueeze(1), pos_w), 1)
    path_quat = torch.cat((prev_quat_w.unsqueeze(1), quat_w), 1)
    step = (path_pos[:, 1:] - path_pos[:, :-1]).norm(dim=-1) + box.reach * _interval_angle(path_quat)
    return step.amax(-1) / segments


def out_of_bounds(pos_w: Tensor, lo: Tensor, hi: Tensor) -> Tensor:
    """Whether positions leave the axis-aligned bounds [lo, hi] (non-finite counts as out).

    Args:
        pos_w: (N, 3) m, world frame.
        lo, hi: (N, 3) m, world frame.

    Returns:
        (N,) bool.
    """
    for name, x in (("pos_w", pos_w), ("lo", lo), ("hi", hi)):
        if x.ndim != 2 or x.shape[-1] != 3 or x.shape[0] != pos_w.shape[0]:
            raise ValueError(f"out_of_bounds: {name} must have shape (N, 3) with N = {pos_w.shape[0]}, "
                             f"got {tuple(x.shape)}")
    return ~((pos_w >= lo) & (pos_w <= hi)).all(-1)


def box_pose(pos: Tensor, quat: Tensor, box: DroneBox, dtype: torch.dtype) -> tuple[Tensor, Tensor]:
    """World pose of the collision box.

    Args:
        pos: (..., 3) m, world frame: body origin.
        quat: (..., 4) (w, x, y, z), body -> world (normalised here).
        box: the collision box.
        dtype: dtype of the results.

    Returns:
        centre (..., 3) m, world frame, and rotation box -> world (..., 3, 3).
    """
    rot = quat_to_rotmat(_unit(quat.to(dtype)))
    offset = torch.tensor(box.center_b, dtype=dtype, device=pos.device)
    return pos.to(dtype) + rot @ offset, rot


def check_tensor(x: Tensor, name: str, shape: tuple[int, ...], scene: Scene | None,
                 free: str = "S") -> None:
    """Raise a ValueError naming the argument unless x is a float tensor of ``shape`` (-1: any
    size, printed as ``free``) on the scene's device (any device without a scene)."""
    want = "(" + ", ".join(free if d == -1 else str(d) for d in shape) + ")"
    if not isinstance(x, Tensor):
        raise TypeError(f"{name} must be a torch.Tensor of shape {want}, got {type(x).__name__}")
    if x.ndim != len(shape) or any(d not in (-1, g) for d, g in zip(shape, x.shape)):
        raise ValueError(f"{name} must have shape {want} (N = scene.num_envs), got {tuple(x.shape)}")
    if not x.is_floating_point():
        raise ValueError(f"{name} must be a floating-point tensor, got {x.dtype}")
    if scene is not None and x.device != scene.device:
        raise ValueError(f"{name} is on {x.device} but the scene is on {scene.device}")


PoseSampler = Callable[[Tensor], tuple[Tensor, Tensor]]
"""rows (R,) long -> the sampled poses of those envs: pos (R, T, 3) m, world frame; quat (R, T, 4)."""


class _FirstContacts(NamedTuple):
    key: Tensor
    """(N,) long: min over touched (pose t, primitive p) of t * P + p; _NONE if none."""
    ground: Tensor
    """(N, T) bool: the box is on or below the ground at pose t."""
    invalid: Tensor
    """(N, T) bool: pose t is not finite."""


def _first_contacts(scene: Scene, hull_pos: Tensor, hull_quat: Tensor, num_poses: int, sample: PoseSampler,
                    box: DroneBox) -> _FirstContacts:
    """Exact tests of T sampled poses per env against the scene.

    Broad phase in three stages, float32 with ``BROAD_EPS`` slack: first each env's path (the
    convex hull of ``hull_pos``, which holds every sampled body origin, inside a ball of radius
    ``spread`` about its centre) against each primitive's bounding sphere and the ground; then the
    pairs left against a lower bound on the primitive's distance from that centre
    (:class:`_GapBound`; a tree trunk's bounding sphere is metres wider than the trunk). Only the
    envs left (those with a candidate, near the ground or with an invalid pose) get their T poses
    sampled, and each candidate is tested against each pose with the same bound from the box
    centre. Only the (env, pose, primitive) triples left get the exact float64 test.

    Args:
        hull_pos: (N, K, 3) m, world frame: body origins whose convex hull holds every sampled origin.
        hull_quat: (N, K, 4) (w, x, y, z): their attitudes (only their validity is used).
        num_poses: T, the poses per env that ``sample`` returns.
        sample: the sampled poses of the selected envs.
    """
    n, p_count, device = hull_pos.shape[0], scene.num_prims, hull_pos.device
    h32 = hull_pos.float()
    bad = ~(_valid(hull_pos, hull_quat) & torch.isfinite(h32).all(-1))  # (N, K)
    h32 = torch.where(bad.unsqueeze(-1), 0.0, h32)
    lo, hi = h32.amin(1), h32.amax(1)
    mid = 0.5 * (lo + hi)
    spread = norm3(h32 - mid.unsqueeze(1)).amax(1)  # (N,)
    slack = box.reach + BROAD_EPS + spread  # (N,): every sampled box point lies this close to mid
    near = scene.active & (norm3(scene.pos_w - mid.unsqueeze(1)) <= scene.bounding_radius() + slack.unsqueeze(1))
    env, prim = near.nonzero().unbind(-1)
    bounds = _GapBound.of(scene, env, prim)
    keep = bounds.gap(mid[env].unsqueeze(1)).squeeze(1) <= slack[env]
    env, prim, bounds = env[keep], prim[keep], bounds.select(keep)
    low = lo[:, 2] - box.reach <= scene.ground_z + BROAD_EPS
    wanted = low | bad.any(1)
    wanted[env] = True
    rows = wanted.nonzero().squeeze(1)
    key = torch.full((n,), _NONE, dtype=torch.long, device=device)
    ground = torch.zeros(n, num_poses, dtype=torch.bool, device=device)
    invalid = torch.zeros_like(ground)
    if not rows.numel():
        return _FirstContacts(key=key, ground=ground, invalid=invalid)
    pos, quat = sample(rows)  # (R, T, .)
    centre, rot = box_pose(pos, quat, box, torch.float64)
    half = torch.tensor(box.half_extents, dtype=torch.float64, device=device)
    lowest = centre[..., 2] - (rot[..., 2, :].abs() * half).sum(-1)
    ground[rows] = lowest <= scene.ground_z[rows].double().unsqueeze(1)
    bad_pose = ~_valid(pos, quat)
    invalid[rows] = bad_pose
    c32 = torch.where(bad_pose.unsqueeze(-1), 0.0, centre).float()
    row_of = torch.full((n,), -1, dtype=torch.long, device=device)
    row_of[rows] = torch.arange(rows.numel(), device=device)
    local = row_of[env]  # rows ascend, so the pairs stay in (row, primitive) order
    close = bounds.gap(c32[local]) <= box.radius + BROAD_EPS  # (C, T)
    pair, pose = close.nonzero().unbind(-1)
    local, env, prim = local[pair], env[pair], prim[pair]
    touch = pairs.per_kind(_OVERLAPS, scene, centre[local, pose], rot[local, pose], half, env, prim,
                           torch.bool)
    key = key.scatter_reduce(0, env[touch], (pose * p_count + prim)[touch], "amin")
    return _FirstContacts(key=key, ground=ground, invalid=invalid)


class _GapBound(NamedTuple):
    """A lower bound on the distance from points to C (env, primitive) pairs: exact for boxes, capsules
    and spheres, a cylinder's enclosing box for cylinders; float32. Built once per query, used by two
    broad-phase stages."""

    centre: Tensor
    """(C, 3) m, world frame."""
    rot: Tensor
    """(C, 3, 3): primitive -> world."""
    core: Tensor
    """(C, 3) m: half-extents of the inner box (the primitive minus its rounding)."""
    rounding: Tensor
    """(C,) m: radius added around the core (capsules, spheres)."""

    @staticmethod
    def of(scene: Scene, env: Tensor, prim: Tensor) -> _GapBound:
        """env, prim: (C,) long."""
        kind, size = scene.kind[env, prim], scene.size[env, prim].float()
        rot = quat_to_rotmat(quat_normalize(scene.quat_w[env, prim].float()))
        zero = torch.zeros_like(size[:, 0])
        core = torch.where((kind == Kind.BOX).unsqueeze(-1), size,
                           torch.where((kind == Kind.CYLINDER).unsqueeze(-1), size[:, [0, 0, 1]],
                                       torch.stack((zero, zero, torch.where(kind == Kind.CAPSULE, size[:, 1], zero)),
                                                   -1)))
        rounding = torch.where((kind == Kind.CAPSULE) | (kind == Kind.SPHERE), size[:, 0], zero)
        return _GapBound(scene.pos_w[env, prim], rot, core, rounding)

    def select(self, keep: Tensor) -> _GapBound:
        """The pairs where ``keep`` (C,) bool is True."""
        return _GapBound(*(t[keep] for t in self))

    def gap(self, point_w: Tensor) -> Tensor:
        """point_w: (C, T, 3) m, world frame. Returns (C, T) m (negative inside)."""
        local = (point_w - self.centre.unsqueeze(1)) @ self.rot  # row vectors: R^T (p - c)
        return norm3((local.abs() - self.core.unsqueeze(1)).clamp_min(0.0)) - self.rounding.unsqueeze(1)


def _valid(pos: Tensor, quat: Tensor) -> Tensor:
    """(...) bool: the pose is finite and its quaternion not degenerate."""
    return torch.isfinite(pos).all(-1) & torch.isfinite(quat).all(-1) & (quat.norm(dim=-1) >= _MIN_QUAT_NORM)


def _first_true(mask: Tensor) -> Tensor:
    """Index of the first True along the last dim, NO_HIT where none (also for size 0)."""
    padded = torch.cat((mask, mask.new_ones(mask.shape[:-1] + (1,))), -1)
    first = padded.int().argmax(-1)
    return torch.where(first < mask.shape[-1], first, NO_HIT)


def _unit(q: Tensor) -> Tensor:
    return q / q.norm(dim=-1, keepdim=True).clamp_min(_MIN_QUAT_NORM)


def _slerp_parts(q0: Tensor, q1: Tensor) -> tuple[Tensor, Tensor]:
    """Shortest rotation from q0 to q1 as (unit axis (..., 3), angle (...) rad in [0, pi]), q0 frame."""
    rel = quat_mul(quat_conj(_unit(q0)), _unit(q1))
    rel = torch.where(rel[..., :1] < 0, -rel, rel)
    vec_norm = rel[..., 1:].norm(dim=-1)
    angle = 2.0 * torch.atan2(vec_norm, rel[..., 0])
    axis = rel[..., 1:] / vec_norm.clamp_min(1e-30).unsqueeze(-1)
    return axis, angle


def _interval_angle(path_quat: Tensor) -> Tensor:
    """Attitude change over each interval of a path (N, S + 1, 4). Returns (N, S) rad."""
    return _slerp_parts(path_quat[:, :-1], path_quat[:, 1:])[1]


def _interpolate(pos_w: Tensor, quat_w: Tensor, prev_pos_w: Tensor, prev_quat_w: Tensor,
                 segments: int) -> tuple[Tensor, Tensor]:
    """Poses at fractions (m + 1) / segments of each interval. Returns (N, S*M, 3), (N, S*M, 4) float64."""
    p = torch.cat((prev_pos_w.unsqueeze(1), pos_w), 1).double()
    q = torch.cat((prev_quat_w.unsqueeze(1), quat_w), 1).double()
    frac = torch.arange(1, segments + 1, dtype=torch.float64, device=p.device) / segments
    p0, p1 = p[:, :-1].unsqueeze(2), p[:, 1:].unsqueeze(2)  # (N, S, 1, 3)
    pos = p0 + frac.view(1, 1, -1, 1) * (p1 - p0)
    axis, angle = _slerp_parts(q[:, :-1], q[:, 1:])  # (N, S, 3), (N, S)
    step = quat_from_axis_angle(axis.unsqueeze(2).expand(-1, -1, segments, -1),
                                angle.unsqueeze(2) * frac)
    quat = quat_mul(_unit(q[:, :-1]).unsqueeze(2).expand_as(step), step)
    # an invalid end attitude must stay invalid in the samples (slerp would hide a zero quaternion)
    ok = torch.isfinite(q).all(-1) & (q.norm(dim=-1) >= _MIN_QUAT_NORM)
    ok = (ok[:, :-1] & ok[:, 1:]).view(ok.shape[0], -1, 1, 1)
    quat = torch.where(ok, quat, torch.full_like(quat, math.nan))
    n, s = pos_w.shape[:2]
    return pos.reshape(n, s * segments, 3), quat.reshape(n, s * segments, 4)
