"""Exact pair tests between an axis-aligned box A and one primitive kind, in A's frame.

Common arguments (batched over leading dims, float64 recommended):

* ``a``: (..., 3) m, half-extents of A, which is centred at the origin and axis-aligned.
* ``t``: (..., 3) m, A frame: centre of the primitive.
* ``r``: (..., 3, 3), A frame: rotation primitive -> A (columns = primitive axes).
* ``size``: (..., 3) m, primitive size as in :mod:`dronerace.world.scene`.

``*_overlaps`` return (...) bool (touching counts as contact); ``*_sd`` return (...) m, the signed
distance between A and the primitive (exact when positive; see each function for negatives).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import torch
from torch import Tensor

from dronerace.sim.frames import quat_normalize, quat_to_rotmat
from dronerace.world._geom import (
    box_edges,
    point_box_sd,
    segment_box_distance,
    segment_origin_distance_2d,
)
from dronerace.world.scene import Kind, Scene

AXIS_EPS = 1e-9
"""Cross products of unit edge directions shorter than this (sin of the angle between the edges)
are skipped as separating axes: the edges are parallel and the 6 face axes already cover that
direction; the error this leaves is below 1e-9 times the edge length."""

GRID_POINTS, GRID_ROUNDS = 17, 8
"""Bracketed grid search of the segment-cylinder distance: 17 points per round shrink the bracket
8-fold, so 8 rounds leave 8^-8 = 6e-8 of the edge, 2e-8 m for the drone box, below float32's
resolution of the result (few rounds: few kernel launches)."""

PairFn = Callable[[Tensor, Tensor, Tensor, Tensor], Tensor]
"""(a, t, r, size) -> (...) result, as the functions of this module."""

_FACE_AXIS = (0, 0, 1, 1, 2, 2)
_FACE_SIGN = (1.0, -1.0, 1.0, -1.0, 1.0, -1.0)


def per_kind(fns: Sequence[PairFn], scene: Scene, centre: Tensor, rot: Tensor, a: Tensor,
             env: Tensor, prim: Tensor, out_dtype: torch.dtype) -> Tensor:
    """Evaluate ``fns[kind]`` on C (box, primitive) pairs, one contiguous batch per kind.

    The pairs are sorted by kind and split by the per-kind counts, which are read on the host
    (one device sync); kinds without a pair cost nothing.

    Args:
        fns: one pair function per :class:`Kind`, indexed by kind value.
        scene: the primitives.
        centre: (C, 3) m, world frame: box centres. rot: (C, 3, 3), box -> world.
        a: (3,) m, box half-extents.
        env, prim: (C,) long: which primitive of which env each pair uses.
        out_dtype: dtype of the functions' results.

    Returns:
        (C,) results, computed in the dtype of ``centre``.
    """
    kind = scene.kind[env, prim]
    order = torch.argsort(kind, stable=True)
    counts = torch.bincount(kind, minlength=len(Kind)).tolist()
    if len(counts) > len(Kind):
        raise ValueError(f"scene.kind holds {len(counts) - 1}, not a Kind (0..{len(Kind) - 1})")
    env, prim = env[order], prim[order]
    q = scene.quat_w[env, prim].to(centre.dtype)
    r_prim = quat_to_rotmat(quat_normalize(q))
    r_box_t = rot[order].transpose(-1, -2)
    t = (r_box_t @ (scene.pos_w[env, prim].to(centre.dtype) - centre[order]).unsqueeze(-1)).squeeze(-1)
    r_rel = r_box_t @ r_prim
    size = scene.size[env, prim].to(centre.dtype)
    parts, start = [], 0
    for k, count in zip(Kind, counts):
        if count:
            sl = slice(start, start + count)
            parts.append(fns[k](a, t[sl], r_rel[sl], size[sl]).to(out_dtype))
        start += count
    out = torch.empty(env.shape, dtype=out_dtype, device=env.device)
    if parts:
        out[order] = torch.cat(parts)
    return out


def box_sat_separation(a: Tensor, t: Tensor, r: Tensor, b: Tensor) -> Tensor:
    """Largest separation of two boxes over the 15 separating-axis candidates (3 + 3 + 9 edge pairs).

    Exact sign test: the boxes overlap iff the result is <= 0, and then it equals minus the
    penetration depth (the facets of the Minkowski difference of two boxes have exactly these
    normals). When positive it is a lower bound on the distance.

    Args:
        a: (..., 3) m, half-extents of A. t, r: pose of box B in A's frame. b: (..., 3) m, B's half-extents.

    Returns:
        (...) m.
    """
    eye = torch.eye(3, dtype=t.dtype, device=t.device).expand(r.shape)
    b_axes = r.transpose(-1, -2)  # rows: B's axes in A's frame
    cross = torch.cross(eye.unsqueeze(-2), b_axes.unsqueeze(-3), dim=-1).flatten(-3, -2)
    axes = torch.cat((eye, b_axes, cross), -2)  # (..., 15, 3)
    norm = axes.norm(dim=-1)
    valid = norm > AXIS_EPS
    axes = axes / torch.where(valid, norm, torch.ones_like(norm)).unsqueeze(-1)
    rad_a = (axes.abs() * a.unsqueeze(-2)).sum(-1)
    rad_b = ((axes @ r).abs() * b.unsqueeze(-2)).sum(-1)
    sep = (axes @ t.unsqueeze(-1)).squeeze(-1).abs() - rad_a - rad_b
    return torch.where(valid, sep, torch.full_like(sep, -math.inf)).amax(-1)


def box_overlaps(a: Tensor, t: Tensor, r: Tensor, size: Tensor) -> Tensor:
    """Box-box contact by the separating axis theorem (15 axes)."""
    return box_sat_separation(a, t, r, size) <= 0


def box_sd(a: Tensor, t: Tensor, r: Tensor, size: Tensor) -> Tensor:
    """Exact box-box signed distance.

    Overlapping: minus the penetration depth, from the SAT. Apart: the closest pair of features
    always includes an edge of A or an edge of B (vertex-face, edge-edge, or a parallel face pair
    whose contact region has a vertex on an edge), so the distance is the minimum of the exact
    segment-box distances of A's 12 edges to B and B's 12 edges to A.
    """
    sat = box_sat_separation(a, t, r, size)
    rt = r.transpose(-1, -2)
    start_a, vec_a = box_edges(a)
    in_b = segment_box_distance((start_a - t.unsqueeze(-2)) @ r, vec_a @ r, size.unsqueeze(-2))
    start_b, vec_b = box_edges(size)
    in_a = segment_box_distance(t.unsqueeze(-2) + start_b @ rt, vec_b @ rt, a.unsqueeze(-2))
    apart = torch.minimum(in_b.amin(-1), in_a.amin(-1))
    return torch.where(sat <= 0, sat, apart)


def sphere_sd(a: Tensor, t: Tensor, r: Tensor, size: Tensor) -> Tensor:
    """Exact box-sphere signed distance: box SDF at the centre minus the radius (both signs)."""
    return point_box_sd(t, a) - size[..., 0]


def sphere_overlaps(a: Tensor, t: Tensor, r: Tensor, size: Tensor) -> Tensor:
    """Box-sphere contact."""
    return sphere_sd(a, t, r, size) <= 0


def capsule_sd(a: Tensor, t: Tensor, r: Tensor, size: Tensor) -> Tensor:
    """Box-capsule signed distance: exact segment-box distance of the axis minus the radius.

    Exact when the axis does not touch the box; when it does, returns -radius, an upper bound
    (the true penetration depth is at least the radius).
    """
    axis = r[..., :, 2] * size[..., 1:2]
    return segment_box_distance(t - axis, 2.0 * axis, a) - size[..., 0]


def capsule_overlaps(a: Tensor, t: Tensor, r: Tensor, size: Tensor) -> Tensor:
    """Box-capsule contact."""
    return capsule_sd(a, t, r, size) <= 0


def cylinder_overlaps(a: Tensor, t: Tensor, r: Tensor, size: Tensor) -> Tensor:
    """Exact box-cylinder contact.

    In the cylinder frame (axis z, radius rad, half-height hh) let K = box ∩ {|z| <= hh}. The
    shapes touch iff the projection of K onto the xy-plane comes within rad of the origin. That
    projection contains the origin iff the cylinder's axis segment meets the box; otherwise its
    distance to the origin is attained on the projection of an edge of K. K's edges are the box
    edges clipped to the slab and the box faces cut by the planes z = +-hh, all computed here.
    """
    rad, hh = size[..., 0], size[..., 1]
    axis = r[..., :, 2] * hh.unsqueeze(-1)
    axis_hits = segment_box_distance(t - axis, 2.0 * axis, a) <= 0
    rt = r.transpose(-1, -2)
    c = -(rt @ t.unsqueeze(-1)).squeeze(-1)  # box centre, cylinder frame
    start, vec = box_edges(a)  # box frame
    start, vec = c.unsqueeze(-2) + start @ r, vec @ r  # cylinder frame (row vectors: x^T r)
    edge_d = _clipped_edge_distance(start, vec, hh.unsqueeze(-1))
    face_d = _face_cut_distance(c, r, a, hh)
    return axis_hits | (torch.minimum(edge_d, face_d) <= rad)


def cylinder_sd(a: Tensor, t: Tensor, r: Tensor, size: Tensor) -> Tensor:
    """Box-cylinder signed distance: exact when apart, 0 on contact.

    Apart, the closest point of the box lies on an edge (vertices included) or inside a face. A
    face-interior closest point faces either a rim point, which is the rim's extreme point
    against the face normal (closed form), or a cap or side parallel to the face, whose contact
    set reaches a rim or a box edge. Edges: f(s) = dist(edge(s), cylinder) is convex in s
    (distance to a convex set along a line), minimised by a bracketed grid search; f is Lipschitz
    with the edge length L, so the error is below L * 8^-GRID_ROUNDS (2e-8 m for the drone).
    """
    rad, hh = size[..., 0], size[..., 1]
    rt = r.transpose(-1, -2)
    c = -(rt @ t.unsqueeze(-1)).squeeze(-1)
    start, vec = box_edges(a)
    start, vec = c.unsqueeze(-2) + start @ r, vec @ r
    edge_d = _edge_cylinder_distance(start, vec, rad.unsqueeze(-1), hh.unsqueeze(-1)).amin(-1)
    rim_d = _face_rim_distance(c, r, a, rad, hh)
    apart = torch.minimum(edge_d, rim_d)
    return torch.where(cylinder_overlaps(a, t, r, size), torch.zeros_like(apart), apart)


def _clipped_edge_distance(start: Tensor, vec: Tensor, hh: Tensor) -> Tensor:
    """xy-distance to the origin of segments clipped to |z| <= hh; inf where nothing is left.

    start, vec: (..., E, 3) m, cylinder frame. hh: (..., 1) m. Returns (...) m, min over E.
    """
    z0, dz = start[..., 2], vec[..., 2]
    moving = dz != 0
    dz_safe = torch.where(moving, dz, torch.ones_like(dz))
    t1, t2 = (-hh - z0) / dz_safe, (hh - z0) / dz_safe
    inside = z0.abs() <= hh
    zero, one = torch.zeros_like(z0), torch.ones_like(z0)
    lo = torch.where(moving, torch.minimum(t1, t2).clamp_min(0), zero)
    hi = torch.where(moving, torch.maximum(t1, t2).clamp_max(1), one)
    valid = torch.where(moving, lo <= hi, inside)
    p_lo = start[..., :2] + lo.unsqueeze(-1) * vec[..., :2]
    p_hi = start[..., :2] + hi.unsqueeze(-1) * vec[..., :2]
    d = segment_origin_distance_2d(p_lo, p_hi)
    return torch.where(valid, d, torch.full_like(d, math.inf)).amin(-1)


def _faces(c: Tensor, r: Tensor, a: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor, Tensor]:
    """The 6 faces of box A in the cylinder frame.

    c: (..., 3) box centre; r: rotation cylinder -> A (so box axis i is row i of r in the
    cylinder frame); a: (..., 3). Returns centre (..., 6, 3), outward normal (..., 6, 3), the two
    in-plane unit axes (..., 6, 3) each and their half-lengths (..., 6) each.
    """
    axes = r  # row i: box axis i in the cylinder frame
    i = torch.tensor(_FACE_AXIS, device=c.device)
    sign = torch.tensor(_FACE_SIGN, dtype=c.dtype, device=c.device)
    n = axes[..., i, :] * sign.unsqueeze(-1)
    centre = c.unsqueeze(-2) + n * a[..., i].unsqueeze(-1)
    j, k = (i + 1) % 3, (i + 2) % 3
    return centre, n, axes[..., j, :], axes[..., k, :], a[..., j], a[..., k]


def _face_cut_distance(c: Tensor, r: Tensor, a: Tensor, hh: Tensor) -> Tensor:
    """xy-distance to the origin of the cuts of the box faces by the planes z = +-hh.

    Returns (...) m, min over the 2 planes x 6 faces; inf where no face meets either plane.
    """
    centre, _, u, v, hu, hv = _faces(c, r, a)  # (..., 6, .)
    zeta = torch.stack((hh, -hh), -1).unsqueeze(-1)  # (..., 2, 1)
    # face point centre + al*u + be*v lies on z = zeta iff al*u_z + be*v_z = zeta - centre_z
    g = torch.stack((u[..., 2], v[..., 2]), -1)  # (..., 6, 2)
    gg = (g * g).sum(-1)
    ok = gg > AXIS_EPS**2
    rhs = (zeta - centre[..., 2].unsqueeze(-2)) / torch.where(ok, gg, torch.ones_like(gg)).unsqueeze(-2)
    base = g.unsqueeze(-3) * rhs.unsqueeze(-1)  # (..., 2, 6, 2)
    direc = torch.stack((-g[..., 1], g[..., 0]), -1).unsqueeze(-3).expand_as(base)
    lo, hi = _clip_line_to_rect(base, direc, torch.stack((hu, hv), -1).unsqueeze(-3).expand_as(base))
    ok = ok.unsqueeze(-2) & (lo <= hi)
    uv = torch.stack((u[..., :2], v[..., :2]), -2).unsqueeze(-4)  # (..., 1, 6, 2 (u, v), 2 (xy))

    def xy(s: Tensor) -> Tensor:
        coef = base + s.unsqueeze(-1) * direc  # (al, be)
        return centre[..., :2].unsqueeze(-3) + (coef.unsqueeze(-1) * uv).sum(-2)

    d = segment_origin_distance_2d(xy(lo), xy(hi))
    return torch.where(ok, d, torch.full_like(d, math.inf)).flatten(-2).amin(-1)


def _clip_line_to_rect(base: Tensor, direc: Tensor, half: Tensor) -> tuple[Tensor, Tensor]:
    """Parameter range of ``base + s * direc`` inside the rectangle |x_i| <= half_i (slab clipping).

    base, direc, half: (..., 2). Returns lo, hi (...); empty where lo > hi.
    """
    moving = direc != 0
    safe = torch.where(moving, direc, torch.ones_like(direc))
    t1, t2 = (-half - base) / safe, (half - base) / safe
    big = torch.full_like(base, math.inf)
    inside = base.abs() <= half
    lo = torch.where(moving, torch.minimum(t1, t2), torch.where(inside, -big, big))
    hi = torch.where(moving, torch.maximum(t1, t2), torch.where(inside, big, -big))
    return lo.amax(-1), hi.amin(-1)


def _point_cylinder_distance(p: Tensor, rad: Tensor, hh: Tensor) -> Tensor:
    """Unsigned distance from points to a solid cylinder (0 inside). p: (..., 3); rad, hh broadcast."""
    d_rad = (p[..., :2].norm(dim=-1) - rad).clamp_min(0)
    d_z = (p[..., 2].abs() - hh).clamp_min(0)
    return torch.hypot(d_rad, d_z)


def _edge_cylinder_distance(start: Tensor, vec: Tensor, rad: Tensor, hh: Tensor) -> Tensor:
    """Distance from segments to a cylinder by bracketed grid search of a convex function of s.

    Each round evaluates GRID_POINTS equally spaced s in the bracket; for a convex f the
    minimiser lies within one grid step of the best point, so the bracket shrinks to two steps,
    a factor 2 / (GRID_POINTS - 1) per round.

    start, vec: (..., E, 3) m, cylinder frame. rad, hh: (..., 1). Returns (..., E) m.
    """
    grid = torch.linspace(0.0, 1.0, GRID_POINTS, dtype=start.dtype, device=start.device)
    lo, width = torch.zeros_like(start[..., 0]), torch.ones_like(start[..., 0])
    best = torch.full_like(lo, math.inf)
    last = GRID_POINTS - 1
    for _ in range(GRID_ROUNDS):
        s = lo.unsqueeze(-1) + width.unsqueeze(-1) * grid  # (..., E, G)
        f = _point_cylinder_distance(start.unsqueeze(-2) + s.unsqueeze(-1) * vec.unsqueeze(-2),
                                     rad.unsqueeze(-1), hh.unsqueeze(-1))
        i = f.argmin(-1)  # argmin + amin: min(dim) is slow on small multi-threaded CPU tensors
        best = torch.minimum(best, f.amin(-1))
        step = width / last
        lo, width = lo + (i - 1).clamp_min(0) * step, ((i + 1).clamp_max(last) - (i - 1).clamp_min(0)) * step
    return best


def _face_rim_distance(c: Tensor, r: Tensor, a: Tensor, rad: Tensor, hh: Tensor) -> Tensor:
    """Face-interior to rim candidates: the rim point most against each face normal, if it lies
    in front of the face and projects inside it. Returns (...) m, min over 2 rims x 6 faces."""
    centre, n, u, v, hu, hv = _faces(c, r, a)
    n_xy = n[..., :2]
    n_len = n_xy.norm(dim=-1, keepdim=True)
    # a face parallel to the caps: every rim point is extreme; any one will do (see cylinder_sd)
    fallback = torch.zeros_like(n_xy)
    fallback[..., 0] = 1.0
    dir_xy = torch.where(n_len > AXIS_EPS, n_xy / torch.where(n_len > AXIS_EPS, n_len, 1.0), fallback)
    q_xy = (-rad[..., None, None] * dir_xy).unsqueeze(-3).expand(c.shape[:-1] + (2, 6, 2))
    q_z = torch.stack((hh, -hh), -1)[..., None, None].expand(c.shape[:-1] + (2, 6, 1))
    rel = torch.cat((q_xy, q_z), -1) - centre.unsqueeze(-3)  # (..., 2, 6, 3)
    gap = (rel * n.unsqueeze(-3)).sum(-1)
    inside = ((rel * u.unsqueeze(-3)).sum(-1).abs() <= hu.unsqueeze(-2)) \
        & ((rel * v.unsqueeze(-3)).sum(-1).abs() <= hv.unsqueeze(-2)) & (gap >= 0)
    return torch.where(inside, gap, torch.full_like(gap, math.inf)).flatten(-2).amin(-1)
