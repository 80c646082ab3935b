"""Pure-PyTorch depth renderer: every ray against every primitive, exact analytic hits.

The reference oracle for the Warp renderer (same packed inputs, same interval math) and a
fallback that needs no Warp. Work is chunked over rays so memory stays at about
``chunk`` (env, primitive, ray) triples.

Each primitive's hit is the interval ``[t_in, t_out]`` of ray parameters inside the solid
(empty: ``t_in > t_out``); the depth is the smallest ``t >= 0`` inside any solid, so a camera
inside a solid sees depth 0 (there is no near plane).
"""

from __future__ import annotations

import torch
from torch import Tensor

from dronerace.sensors.prims import PackedPrims
from dronerace.world.scene import Kind

INF = float("inf")
_PARALLEL_EPS = 1e-12
"""Below this squared radial ray speed a ray counts as parallel to a cylinder axis."""


def render_torch(prims: PackedPrims, num_prims: int, ground_z: Tensor, cam_pos_w: Tensor,
                 cam_rot_w: Tensor, dirs_c: Tensor, max_depth: float, chunk: int) -> Tensor:
    """Planar depth of every pixel, clipped at ``max_depth``.

    Args:
        prims: packed primitives of all N envs (M = N * P rows).
        num_prims: P.
        ground_z: (N,) m, world frame.
        cam_pos_w: (N, 3) m, world frame.
        cam_rot_w: (N, 3, 3) camera -> world rotation.
        dirs_c: (H, W, 3) camera frame, x component 1 (see :func:`pinhole.ray_dirs_c`).
        max_depth: m.
        chunk: (env, primitive, ray) triples per chunk.

    Returns:
        (N, H, W) m, planar depth in [0, max_depth].
    """
    n, (h, w) = cam_pos_w.shape[0], dirs_c.shape[:2]
    dirs_w = torch.einsum("nij,rj->nri", cam_rot_w, dirs_c.reshape(-1, 3))  # (N, R, 3)
    p = max(num_prims, 1)
    pos = prims.pos_w.reshape(n, num_prims, 1, 3)
    rot = prims.rot_lw.reshape(n, num_prims, 1, 3, 3)
    size = prims.size.reshape(n, num_prims, 1, 3)
    kind = prims.kind.reshape(n, num_prims, 1)
    orig_l = (rot @ (cam_pos_w.reshape(n, 1, 1, 3) - pos).unsqueeze(-1)).squeeze(-1)  # (N, P, 1, 3)
    rays = max(1, chunk // (n * p))
    depth = []
    for r0 in range(0, h * w, rays):
        d_w = dirs_w[:, r0:r0 + rays]
        t = _ground(ground_z, cam_pos_w, d_w)
        if num_prims:
            d_l = torch.einsum("npij,nrj->npri", rot.squeeze(2), d_w)
            t_prim = _first_hit(kind, orig_l, d_l, size).amin(dim=1)
            t = torch.minimum(t, t_prim)
        depth.append(t)
    return torch.cat(depth, dim=1).clamp_max(max_depth).reshape(n, h, w)


def _ground(ground_z: Tensor, o: Tensor, d: Tensor) -> Tensor:
    """Entry parameter into the half-space z <= ground_z. o: (N, 3); d: (N, R, 3). Returns (N, R)."""
    gz, oz = ground_z.unsqueeze(1), o[:, 2:3]
    dz = d[..., 2]
    t = torch.where(dz < 0, (gz - oz) / dz, INF)
    return torch.where(oz <= gz, 0.0, t)


def _first_hit(kind: Tensor, o: Tensor, d: Tensor, size: Tensor) -> Tensor:
    """Smallest t >= 0 inside each primitive, inf for none. Shapes (N, P, R[, 3]). Returns (N, P, R)."""
    r, hz = size[..., 0], size[..., 1]
    box = _slab(o, d, ((0, size[..., 0]), (1, size[..., 1]), (2, size[..., 2])))
    zslab = _slab(o, d, ((2, hz),))
    cyl = _intersect(_infinite_cylinder(o, d, r), zslab)
    cap_o = o.clone()
    cap_o[..., 2] = o[..., 2] - hz
    top = _sphere(cap_o, d, r)
    cap_o[..., 2] = o[..., 2] + hz
    bottom = _sphere(cap_o, d, r)
    capsule = _union(_union(cyl, top), bottom)
    sphere = _sphere(o, d, r)
    t_in = torch.full_like(box[0], INF)
    t_out = torch.full_like(box[0], -INF)
    for k, (a, b) in ((Kind.BOX, box), (Kind.CYLINDER, cyl), (Kind.CAPSULE, capsule),
                      (Kind.SPHERE, sphere)):
        sel = kind == k
        t_in = torch.where(sel, a, t_in)
        t_out = torch.where(sel, b, t_out)
    hit = (t_in <= t_out) & (t_out >= 0)
    return torch.where(hit, t_in.clamp_min(0), INF)


def _slab(o: Tensor, d: Tensor, slabs: tuple[tuple[int, Tensor], ...]) -> tuple[Tensor, Tensor]:
    """Interval inside |x_a| <= h for each (local axis a, half-width h) (oriented box slab test)."""
    t_in, t_out = None, None
    for a, ha in slabs:
        oa, da = o[..., a], d[..., a]
        inside = oa.abs() <= ha
        t1 = (-ha - oa) / da
        t2 = (ha - oa) / da
        lo = torch.where(da == 0, torch.where(inside, -INF, INF), torch.minimum(t1, t2))
        hi = torch.where(da == 0, torch.where(inside, INF, -INF), torch.maximum(t1, t2))
        t_in = lo if t_in is None else torch.maximum(t_in, lo)
        t_out = hi if t_out is None else torch.minimum(t_out, hi)
    return t_in, t_out


def _quadratic(a: Tensor, b: Tensor, c: Tensor) -> tuple[Tensor, Tensor]:
    """Interval where a t^2 + 2 b t + c <= 0, for a > 0."""
    disc = b * b - a * c
    s = disc.clamp_min(0).sqrt()
    miss = disc < 0
    return torch.where(miss, INF, (-b - s) / a), torch.where(miss, -INF, (-b + s) / a)


def _sphere(o: Tensor, d: Tensor, r: Tensor) -> tuple[Tensor, Tensor]:
    """Interval inside the sphere |x| <= r."""
    a = (d * d).sum(-1)
    b = (o * d).sum(-1)
    c = (o * o).sum(-1) - r * r
    return _quadratic(a, b, c)


def _infinite_cylinder(o: Tensor, d: Tensor, r: Tensor) -> tuple[Tensor, Tensor]:
    """Interval inside x^2 + y^2 <= r^2 (axis = local z)."""
    a = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
    b = o[..., 0] * d[..., 0] + o[..., 1] * d[..., 1]
    c = o[..., 0] * o[..., 0] + o[..., 1] * o[..., 1] - r * r
    parallel = a <= _PARALLEL_EPS
    t_in, t_out = _quadratic(torch.where(parallel, 1.0, a), b, c)
    inside = c <= 0
    t_in = torch.where(parallel, torch.where(inside, -INF, INF), t_in)
    t_out = torch.where(parallel, torch.where(inside, INF, -INF), t_out)
    return t_in, t_out


def _intersect(u: tuple[Tensor, Tensor], v: tuple[Tensor, Tensor]) -> tuple[Tensor, Tensor]:
    """Intersection of two intervals, an empty one normalised to (inf, -inf) for :func:`_union`."""
    t_in, t_out = torch.maximum(u[0], v[0]), torch.minimum(u[1], v[1])
    empty = t_in > t_out
    return torch.where(empty, INF, t_in), torch.where(empty, -INF, t_out)


def _union(u: tuple[Tensor, Tensor], v: tuple[Tensor, Tensor]) -> tuple[Tensor, Tensor]:
    """Hull of two intervals; exact when their union is convex (the parts of a capsule)."""
    return torch.minimum(u[0], v[0]), torch.maximum(u[1], v[1])
