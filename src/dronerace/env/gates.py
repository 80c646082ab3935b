"""Waypoint passing: a segment-plane test on every physics substep, and the in-order tracker.

A waypoint is passed when a straight piece of the drone's path (one physics substep) crosses its
plane in the direction of its x-axis, inside its w x h rectangle (reference §7.3). The tracker
walks the substeps in order, so a fast crossing between two policy steps is never missed and two
waypoints passed in one policy step both count, in order.
"""

from __future__ import annotations

import torch
from torch import Tensor

from dronerace.sim.frames import quat_to_rotmat


def segment_crossings(start_w: Tensor, end_w: Tensor, wp_pos_w: Tensor, wp_quat_w: Tensor,
                      width: Tensor, height: Tensor) -> Tensor:
    """Which path segments pass which waypoints.

    Args:
        start_w: (N, S, 3) m, world frame: segment starts.
        end_w: (N, S, 3) m, world frame: segment ends.
        wp_pos_w: (N, G, 3) m, world frame: waypoint centres.
        wp_quat_w: (N, G, 4) (w, x, y, z), waypoint -> world (x = pass-through normal).
        width: (N, G) m, opening along the waypoint y-axis.
        height: (N, G) m, opening along the waypoint z-axis.

    Returns:
        (N, S, G) bool: crossed in the +x direction at a parameter t in [0, 1), inside the rectangle.
    """
    rot = quat_to_rotmat(wp_quat_w)  # (N, G, 3, 3), columns = waypoint axes in world
    # segment start and direction in each waypoint frame: R^T (a - c), R^T (b - a)
    a_g = torch.einsum("nsgi,ngij->nsgj", start_w.unsqueeze(2) - wp_pos_w.unsqueeze(1), rot)  # (N, S, G, 3)
    d_g = torch.einsum("nsi,ngij->nsgj", end_w - start_w, rot)
    t = -a_g[..., 0] / d_g[..., 0]  # NaN or inf for a segment parallel to the plane: rejected below
    hit_y = a_g[..., 1] + t * d_g[..., 1]
    hit_z = a_g[..., 2] + t * d_g[..., 2]
    return ((d_g[..., 0] > 0) & (t >= 0) & (t < 1)
            & (hit_y.abs() < 0.5 * width.unsqueeze(1)) & (hit_z.abs() < 0.5 * height.unsqueeze(1)))


def advance_targets(crossed: Tensor, target: Tensor, valid: Tensor, num_tracked: int) -> tuple[Tensor, Tensor]:
    """Walk the substeps in order and advance each env's target waypoint on every pass.

    Args:
        crossed: (N, S, G) bool, from :func:`segment_crossings`.
        target: (N,) long, index of the next waypoint to pass before this step.
        valid: (N, S) bool: the segment happened (False from the first crash substep on).
        num_tracked: waypoints 0 .. num_tracked - 1 can be passed; target == num_tracked = finished.

    Returns:
        new target (N,) long and the number of waypoints passed this step (N,) long.
        Only the target waypoint can be passed (in order), at most one per substep segment.
    """
    new_target = target.clone()
    for s in range(crossed.shape[1]):
        idx = new_target.clamp(max=crossed.shape[2] - 1).unsqueeze(-1)
        hit = crossed[:, s].gather(1, idx).squeeze(-1) & valid[:, s] & (new_target < num_tracked)
        new_target += hit.long()
    return new_target, new_target - target


def path_segments(prev_pos_w: Tensor, pos_w: Tensor) -> tuple[Tensor, Tensor]:
    """Substep segments prev -> substep 1 -> ... -> substep S.

    Args:
        prev_pos_w: (N, 3) m, world frame: position before the first substep.
        pos_w: (N, S, 3) m, world frame: position after each substep.

    Returns:
        starts (N, S, 3) and ends (N, S, 3), m, world frame.
    """
    return torch.cat((prev_pos_w.unsqueeze(1), pos_w[:, :-1]), dim=1), pos_w
