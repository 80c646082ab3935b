"""Exact closed-form distances between points, segments and an axis-aligned box.

Building blocks of the pair tests in :mod:`dronerace.world._geom_pairs`. Every function is batched
over any leading dimensions, works in the dtype it is given (the pair tests pass float64) and has
no data-dependent Python control flow.
"""

from __future__ import annotations

import torch
from torch import Tensor

# Corner signs of the 12 box edges: edge e starts at EDGE_START[e] * h and runs along axis
# EDGE_AXIS[e] for the full length 2 * h[axis]. Four edges per axis.
_EDGE_START = (
    (-1, -1, -1), (-1, 1, -1), (-1, -1, 1), (-1, 1, 1),
    (-1, -1, -1), (1, -1, -1), (-1, -1, 1), (1, -1, 1),
    (-1, -1, -1), (1, -1, -1), (-1, 1, -1), (1, 1, -1),
)
_EDGE_AXIS = (0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2)


def norm3(v: Tensor) -> Tensor:
    """Euclidean norm over the last dim of size 3 (..., 3) -> (...); on CPU a reduction over a dim of
    3 costs 2-3x the three multiplies."""
    x, y, z = v.unbind(-1)
    return (x * x + y * y + z * z).sqrt()


def point_box_sd(p: Tensor, h: Tensor) -> Tensor:
    """Exact signed distance from points to a centred axis-aligned box (negative inside).

    Args:
        p: (..., 3) m, box frame.
        h: (..., 3) m, half-extents (broadcast against p).

    Returns:
        (...) m.
    """
    q = p.abs() - h
    return q.clamp_min(0).norm(dim=-1) + q.amax(-1).clamp_max(0)


def segment_box_distance(p0: Tensor, d: Tensor, h: Tensor) -> Tensor:
    """Exact distance from the segments ``p0 + t d, t in [0, 1]`` to a centred axis-aligned box.

    ``f(t)^2 = |x(t) - clamp(x(t), -h, h)|^2`` is piecewise quadratic in t, with pieces separated
    by the (at most 6) times where one coordinate crosses a face plane ``+-h_i``. On each piece
    the set of clamped coordinates is fixed, so the piece's minimiser is a closed-form quadratic
    vertex clamped to the piece. f is convex, so the minimum over the 7 pieces is the global one.
    The returned value is f evaluated at the best candidate time (always a real distance).

    Args:
        p0: (..., 3) m, box frame: segment start.
        d: (..., 3) m, box frame: segment vector (end - start); zero for a point.
        h: (..., 3) m, half-extents (broadcast).

    Returns:
        (...) m, >= 0 (0 where the segment touches or crosses the box).
    """
    h = h.expand_as(p0)
    moving = d != 0
    d_safe = torch.where(moving, d, torch.ones_like(d))
    cross = torch.cat(((h - p0) / d_safe, (-h - p0) / d_safe), -1)
    cross = torch.where(torch.cat((moving, moving), -1), cross, torch.zeros_like(cross)).clamp(0, 1)
    ends = torch.cat((torch.zeros_like(cross[..., :1]), torch.ones_like(cross[..., :1])), -1)
    ts = torch.cat((ends, cross), -1).sort(-1).values  # (..., 8) piece boundaries
    lo, hi = ts[..., :-1], ts[..., 1:]
    p0_, d_, h_ = p0.unsqueeze(-2), d.unsqueeze(-2), h.unsqueeze(-2)
    x_mid = p0_ + (0.5 * (lo + hi)).unsqueeze(-1) * d_  # (..., 7, 3)
    clamped = x_mid.abs() > h_
    face = torch.where(x_mid > 0, h_, -h_)
    d_act = torch.where(clamped, d_, torch.zeros_like(d_))
    # vertex of sum over clamped axes of (p0_i + d_i t - face_i)^2
    num = -(d_act * (p0_ - face)).sum(-1)
    den = (d_act * d_act).sum(-1)
    t_star = torch.where(den > 0, num / torch.where(den > 0, den, torch.ones_like(den)), lo)
    t_star = torch.minimum(torch.maximum(t_star, lo), hi)
    x = p0_ + t_star.unsqueeze(-1) * d_
    return (x.abs() - h_).clamp_min(0).norm(dim=-1).amin(-1)


def segment_origin_distance_2d(a: Tensor, b: Tensor) -> Tensor:
    """Distance from the origin to 2-D segments [a, b].

    Args:
        a, b: (..., 2) m, segment end points.

    Returns:
        (...) m.
    """
    d = b - a
    dd = (d * d).sum(-1)
    t = torch.where(dd > 0, -(a * d).sum(-1) / torch.where(dd > 0, dd, torch.ones_like(dd)),
                    torch.zeros_like(dd)).clamp(0, 1)
    return (a + t.unsqueeze(-1) * d).norm(dim=-1)


def box_edges(h: Tensor) -> tuple[Tensor, Tensor]:
    """The 12 edges of centred axis-aligned boxes.

    Args:
        h: (..., 3) m, half-extents.

    Returns:
        start (..., 12, 3) m and vector (..., 12, 3) m (end - start), box frame.
    """
    signs = torch.tensor(_EDGE_START, dtype=h.dtype, device=h.device)
    axis = torch.nn.functional.one_hot(torch.tensor(_EDGE_AXIS, device=h.device), 3).to(h.dtype)
    h_ = h.unsqueeze(-2)
    return signs * h_, 2.0 * axis * h_
