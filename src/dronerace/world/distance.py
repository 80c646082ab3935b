"""Exact signed distances: from points to a :class:`Scene`, and from the drone box to it.

``signed_distance`` evaluates each primitive's exact SDF. ``drone_clearance`` is the safety
margin measured from the collision box's surface (not the body centre): the box-centre SDF
bounds every primitive's box distance within [sdf - radius, sdf] (radius: the box's bounding
sphere), so only primitives whose lower bound is below the best upper bound get the exact
float64 pair distance (:mod:`dronerace.world._geom_pairs`). The result is therefore exact, not
an approximation of the nearest few.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from dronerace.sim.frames import quat_normalize, quat_rotate_inv
from dronerace.world import _geom_pairs as pairs
from dronerace.world._geom import point_box_sd
from dronerace.world.collision import DEFAULT_BOX, box_pose, check_tensor
from dronerace.world.config import DroneBox
from dronerace.world.scene import Kind, Scene, Tag

_SDS = (pairs.box_sd, pairs.capsule_sd, pairs.cylinder_sd, pairs.sphere_sd)  # indexed by Kind
_PRUNE_EPS = 1e-4
"""m: slack on the pruning bound so float32 round-off never drops the nearest primitive."""


def signed_distance(scene: Scene, points_w: Tensor, ground: bool = False) -> Tensor:
    """Exact signed distance from points to the nearest active primitive (negative inside).

    Args:
        scene: N envs.
        points_w: (N, K, 3) m, world frame.
        ground: also count the ground half-space (distance ``z - ground_z``).

    Returns:
        (N, K) m; +inf where an env has nothing to measure to.
    """
    check_tensor(points_w, "points_w", (scene.num_envs, -1, 3), scene, free="K")
    sd = _min_last(_prim_sdf(scene, points_w))
    if ground:
        sd = torch.minimum(sd, points_w[..., 2] - scene.ground_z.unsqueeze(-1))
    return sd


NEAREST_CANDIDATES = 4
"""``nearest_primitives`` evaluates the exact SDF of this many times ``k`` candidates per env."""


def nearest_primitives(scene: Scene, points_w: Tensor, k: int, skip_tag: Tag | None = None) -> tuple[Tensor, Tensor]:
    """About the ``k`` active primitives of each env nearest to its point, by signed distance.

    The exact SDF is evaluated only for the ``NEAREST_CANDIDATES * k`` primitives whose bounding
    spheres come closest (a full SDF over a level-4 scene costs more than rendering it), so a
    primitive can be missed only when ``4k`` others have bounding spheres nearer than its own (the
    tests compare with the full SDF on random scenes).

    Args:
        scene: N envs.
        points_w: (N, 3) m, world frame: one query point per env.
        k: how many primitives per env.
        skip_tag: leave out the primitives of this tag (e.g. the gate bars).

    Returns:
        sd: (N, k) m, ascending; +inf in the slots an env has no (other) active primitive for.
        idx: (N, k) long primitive slots (arbitrary where ``sd`` is +inf).
    """
    check_tensor(points_w, "points_w", (scene.num_envs, 3), scene)
    n, p = scene.num_envs, scene.num_prims
    if p == 0:
        return points_w.new_full((n, k), math.inf), torch.zeros(n, k, dtype=torch.long, device=scene.device)
    bound = (scene.pos_w - points_w.unsqueeze(1)).norm(dim=-1) - scene.bounding_radius()
    keep = scene.active if skip_tag is None else scene.active & (scene.tag != skip_tag)
    bound = torch.where(keep, bound, math.inf)
    cand = bound.topk(min(p, NEAREST_CANDIDATES * k), dim=1, largest=False).indices  # (N, C)
    near = scene.gather(cand)
    near.active = keep.gather(1, cand)
    sdf = _prim_sdf(near, points_w.unsqueeze(1))[:, 0]  # (N, C)
    if sdf.shape[1] < k:  # fewer slots than asked: pad with empty ones
        sdf = torch.cat((sdf, sdf.new_full((n, k - sdf.shape[1]), math.inf)), 1)
        cand = torch.cat((cand, cand.new_zeros(n, k - cand.shape[1])), 1)
    sd, pick = sdf.topk(k, dim=1, largest=False, sorted=True)
    return sd, cand.gather(1, pick)


def drone_clearance(scene: Scene, pos_w: Tensor, quat_w: Tensor, box: DroneBox = DEFAULT_BOX,
                    ground: bool = False) -> Tensor:
    """Exact signed distance between the drone box and the nearest active primitive.

    Positive: the gap. Contact gives <= 0: minus the penetration depth for boxes, spheres and
    the ground; for capsules minus it while the capsule's axis stays outside the box, else
    -radius; 0 for cylinders (see docs/collision.md).

    Args:
        scene: N envs.
        pos_w: (N, 3) m, world frame: body origin.
        quat_w: (N, 4) (w, x, y, z), body -> world.
        box: the collision box.
        ground: also count the ground.

    Returns:
        (N,) m, float32; +inf where an env has nothing to measure to, NaN for an invalid pose
        (non-finite, or a quaternion of norm < 1e-6).
    """
    n = scene.num_envs
    check_tensor(pos_w, "pos_w", (n, 3), scene)
    check_tensor(quat_w, "quat_w", (n, 4), scene)
    centre32, _ = box_pose(pos_w, quat_w, box, torch.float32)
    sdf = _prim_sdf(scene, centre32.unsqueeze(1))[:, 0]  # (N, P): upper bounds
    best = _min_last(sdf).unsqueeze(-1)
    cand = scene.active & (sdf - box.radius <= best + _PRUNE_EPS)
    env, prim = cand.nonzero().unbind(-1)
    centre, rot = box_pose(pos_w, quat_w, box, torch.float64)
    half = torch.tensor(box.half_extents, dtype=torch.float64, device=pos_w.device)
    exact = pairs.per_kind(_SDS, scene, centre[env], rot[env], half, env, prim, torch.float64)
    out = torch.full((n,), math.inf, dtype=torch.float64, device=pos_w.device)
    out = out.scatter_reduce(0, env, exact, "amin")
    if ground:
        lowest = centre[:, 2] - (rot[:, 2, :].abs() * half).sum(-1)
        out = torch.minimum(out, lowest - scene.ground_z.double())
    valid = torch.isfinite(centre).all(-1) & (quat_w.norm(dim=-1) >= 1e-6)  # as collision.py
    return torch.where(valid, out, math.nan).float()


def _min_last(x: Tensor) -> Tensor:
    """Minimum over the last dim, +inf when it is empty (a scene with P = 0)."""
    pad = torch.full(x.shape[:-1] + (1,), math.inf, dtype=x.dtype, device=x.device)
    return torch.cat((x, pad), -1).amin(-1)


def _prim_sdf(scene: Scene, points_w: Tensor) -> Tensor:
    """Exact SDF of every primitive at every point; +inf for inactive ones. Returns (N, K, P) m."""
    quat = quat_normalize(scene.quat_w)
    q = quat_rotate_inv(quat.unsqueeze(1), points_w.unsqueeze(2) - scene.pos_w.unsqueeze(1))
    size = scene.size.unsqueeze(1)
    rad, half_len = size[..., 0], size[..., 1]
    box = point_box_sd(q, size)
    axis_pt = torch.zeros_like(q)
    axis_pt[..., 2] = torch.maximum(torch.minimum(q[..., 2], half_len), -half_len)
    capsule = (q - axis_pt).norm(dim=-1) - rad
    d = torch.stack((q[..., :2].norm(dim=-1) - rad, q[..., 2].abs() - half_len), -1)
    cylinder = d.clamp_min(0).norm(dim=-1) + d.amax(-1).clamp_max(0)
    sphere = q.norm(dim=-1) - rad
    kind = scene.kind.unsqueeze(1)
    sd = torch.where(kind == Kind.BOX, box, torch.where(kind == Kind.CAPSULE, capsule,
                     torch.where(kind == Kind.CYLINDER, cylinder, sphere)))
    return torch.where(scene.active.unsqueeze(1), sd, torch.full_like(sd, math.inf))
