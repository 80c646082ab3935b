"""Observation groups of the racing POMDP (paper §III-B, reference §6), as pure functions.

Frames and quaternion order: see :mod:`dronerace.sim.frames`. Each function returns one group;
:class:`dronerace.env.racing_env.RacingEnv` puts them into a TensorDict.
"""

from __future__ import annotations

import torch
from torch import Tensor

from dronerace.env.config import ObsCfg
from dronerace.sim.frames import quat_rotate, quat_rotate_inv, quat_to_rotmat

STATE_DIM = 18
WAYPOINT_DIM = 17
NUM_OBS_WAYPOINTS = 2
ACTION_DIM = 4
POLICY_DIM = STATE_DIM + NUM_OBS_WAYPOINTS * WAYPOINT_DIM + ACTION_DIM  # 56


def drone_state(pos_w: Tensor, spawn_pos_w: Tensor, quat_w: Tensor, vel_w: Tensor,
                ang_vel_b: Tensor, cfg: ObsCfg) -> Tensor:
    """The 18-d drone state, every entry clamped to [-1, 1].

    Args:
        pos_w: (N, 3) m, world frame.
        spawn_pos_w: (N, 3) m, world frame: position at the episode start.
        quat_w: (N, 4) (w, x, y, z), body -> world.
        vel_w: (N, 3) m/s, world frame.
        ang_vel_b: (N, 3) rad/s, body frame (FLU).

    Returns:
        (N, 18): [rel. position / pos_max (3), body axes x_B, y_B, z_B in world (9),
        velocity / vel_max (3), body rates / ang_vel_max (3)].
    """
    axes = quat_to_rotmat(quat_w).transpose(-1, -2).reshape(-1, 9)  # rows of R^T = columns of R
    return torch.cat((
        (pos_w - spawn_pos_w) / cfg.pos_max,  # 3
        axes,  # 9
        vel_w / cfg.vel_max,  # 3
        ang_vel_b / cfg.ang_vel_max,  # 3
    ), dim=-1).clamp(-1.0, 1.0)


def waypoint_info(pos_w: Tensor, quat_w: Tensor, wp_pos_w: Tensor, wp_quat_w: Tensor,
                  corners_w: Tensor, cfg: ObsCfg) -> Tensor:
    """The 17 values describing one waypoint as seen from the drone.

    Args:
        pos_w: (N, 3) m, world frame: drone position.
        quat_w: (N, 4) (w, x, y, z), body -> world.
        wp_pos_w: (N, 3) m, world frame: waypoint centre.
        wp_quat_w: (N, 4) (w, x, y, z), waypoint -> world (x = pass-through normal).
        corners_w: (N, 4, 3) m, world frame: corners in the order (+y,+z), (-y,+z), (-y,-z), (+y,-z).

    Returns:
        (N, 17): [cosine(waypoint x-axis, centre - drone) (1), corner distances / corner_dist_max
        clamped to [0, 1] (4), unit vectors drone -> corner in the body frame (12)]; NaN -> 0.
    """
    to_centre = wp_pos_w - pos_w
    cos_sim = (x_axis_w(wp_quat_w) * to_centre).sum(-1) / to_centre.norm(dim=-1)
    to_corner_w = corners_w - pos_w.unsqueeze(1)  # (N, 4, 3)
    dist = to_corner_w.norm(dim=-1)  # (N, 4)
    unit_b = quat_rotate_inv(quat_w.unsqueeze(1).expand(-1, 4, -1), to_corner_w / dist.unsqueeze(-1))
    return torch.cat((
        cos_sim.unsqueeze(-1),  # 1
        (dist / cfg.corner_dist_max).clamp(0.0, 1.0),  # 4
        unit_b.reshape(-1, 12),  # 12
    ), dim=-1).nan_to_num(0.0)


def observed_waypoints(pos_w: Tensor, quat_w: Tensor, wp_pos_w: Tensor, wp_quat_w: Tensor,
                       corners_w: Tensor, target: Tensor, cfg: ObsCfg) -> Tensor:
    """Info of the target waypoint and the one after it (index clamped to the last waypoint).

    Args:
        pos_w: (N, 3) m, world frame.
        quat_w: (N, 4) (w, x, y, z), body -> world.
        wp_pos_w: (N, G, 3) m, world frame.
        wp_quat_w: (N, G, 4) (w, x, y, z), waypoint -> world.
        corners_w: (N, G, 4, 3) m, world frame.
        target: (N,) long, index of the next waypoint to pass.

    Returns:
        (N, 34): two :func:`waypoint_info` blocks.
    """
    last = wp_pos_w.shape[1] - 1
    blocks = []
    for offset in range(NUM_OBS_WAYPOINTS):
        idx = (target + offset).clamp(max=last)
        blocks.append(waypoint_info(pos_w, quat_w, gather_waypoint(wp_pos_w, idx),
                                    gather_waypoint(wp_quat_w, idx), gather_waypoint(corners_w, idx), cfg))
    return torch.cat(blocks, dim=-1)


def gather_waypoint(values: Tensor, idx: Tensor) -> Tensor:
    """Pick one waypoint per env. values: (N, G, ...); idx: (N,) long. Returns (N, ...)."""
    index = idx.view(-1, *([1] * (values.dim() - 1))).expand(-1, 1, *values.shape[2:])
    return values.gather(1, index).squeeze(1)


def x_axis_w(quat_w: Tensor) -> Tensor:
    """The rotated x-axis (a waypoint's normal, a camera's optical axis). quat_w: (..., 4). Returns (..., 3)."""
    return quat_rotate(quat_w, quat_w.new_tensor((1.0, 0.0, 0.0)).expand(*quat_w.shape[:-1], 3))
