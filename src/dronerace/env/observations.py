"""Observation groups of the racing POMDP (paper §III-B, reference §6), as pure functions.

Frames and quaternion order: see :mod:`dronerace.sim.frames`. Each function returns one group;
:class:`dronerace.env.racing_env.RacingEnv` puts them into a TensorDict.
"""

from __future__ import annotations

import torch
from torch import Tensor

from dronerace.env.config import ObsCfg
from dronerace.sim.frames import quat_normalize, quat_rotate, quat_rotate_inv, quat_to_rotmat
from dronerace.world.distance import nearest_primitives
from dronerace.world.scene import Kind, Scene, Tag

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


def clearance(distance: Tensor, cfg: ObsCfg) -> Tensor:
    """Privileged clearance for the critic. distance: (N,) m, signed. Returns (N, 1) in [-1, 1]."""
    return (distance / cfg.clearance_max).clamp(-1.0, 1.0).unsqueeze(-1)


GEOMETRY = "geometry"
"""Name of the privileged group :func:`nearest_geometry` fills (``obs.geometry`` > 0)."""

PRIMITIVE_DIM = 17
"""Features of one primitive in the privileged ``geometry`` group (see :func:`nearest_geometry`)."""


def nearest_geometry(scene: Scene, pos_w: Tensor, quat_w: Tensor, vel_w: Tensor, cfg: ObsCfg) -> Tensor:
    """Privileged (training-only) view of the obstacles: the ``cfg.geometry`` nearest primitives.

    What a teacher may see and a deployed policy may not: the exact obstacles nearest to the drone
    by signed distance, in the body frame, and the height above the ground. "Nearest" counts from
    the point the drone reaches in ``cfg.geometry_lookahead`` s at its current velocity (0: from the
    drone itself), so that the slots can hold what lies ahead. Gate bars are left out: the waypoint
    group's corners already place them, and near a gate they would fill every slot. Every feature
    of a primitive is scaled by its nearness ``w = clamp(1 - sd / geometry_range, 0, 1)`` (sd from
    that point): a primitive fades in as it comes within range, a slot changing hands far away
    changes nothing, and an empty slot is all zero (no input is constant, which would act as a bias
    with a many-fold learning rate).

    Args:
        scene: N envs.
        pos_w: (N, 3) m, world frame: body origin.
        quat_w: (N, 4) (w, x, y, z), body -> world.
        vel_w: (N, 3) m/s, world frame.

    Returns:
        (N, K * PRIMITIVE_DIM + 1): per primitive, nearest first, each times w: [w (1), kind one-hot
        box, capsule, cylinder, sphere (4), centre in the body frame / geometry_range (3), the
        primitive's local x and z axes in the body frame (6), size / geometry_range (3, the scene's
        per-kind sizes)], clamped to [-1, 1]; then the height above the ground / clearance_max
        clamped to [-1, 1] (1 without ground).
    """
    k = cfg.geometry
    sd, idx = nearest_primitives(scene, pos_w + cfg.geometry_lookahead * vel_w, k, skip_tag=Tag.GATE)
    near = scene.gather(idx) if scene.num_prims else Scene.empty(scene.num_envs, k, scene.device)
    body = quat_w.unsqueeze(1).expand(-1, k, -1)
    axes_w = quat_to_rotmat(quat_normalize(near.quat_w))  # (N, K, 3, 3), columns = local axes in world
    axes_b = torch.cat((quat_rotate_inv(body, axes_w[..., 0]), quat_rotate_inv(body, axes_w[..., 2])), -1)
    nearness = (1.0 - sd / cfg.geometry_range).clamp(0.0, 1.0).nan_to_num(0.0).unsqueeze(-1)  # +inf sd -> 0
    feats = torch.cat((
        torch.ones_like(nearness),  # 1
        torch.nn.functional.one_hot(near.kind, len(Kind)).to(pos_w.dtype),  # 4
        quat_rotate_inv(body, near.pos_w - pos_w.unsqueeze(1)) / cfg.geometry_range,  # 3
        axes_b,  # 6
        near.size / cfg.geometry_range,  # 3
    ), -1).clamp(-1.0, 1.0) * nearness
    height = ((pos_w[:, 2] - scene.ground_z) / cfg.clearance_max).clamp(-1.0, 1.0)
    return torch.cat((feats.reshape(feats.shape[0], -1), height.unsqueeze(-1)), -1)


def gather_waypoint(values: Tensor, idx: Tensor) -> Tensor:
    """Pick one waypoint per env. values: (N, G, ...); idx: (N,) long. Returns (N, ...)."""
    index = idx.view(-1, *([1] * (values.dim() - 1))).expand(-1, 1, *values.shape[2:])
    return values.gather(1, index).squeeze(1)


def x_axis_w(quat_w: Tensor) -> Tensor:
    """The rotated x-axis (a waypoint's normal, a camera's optical axis). quat_w: (..., 4). Returns (..., 3)."""
    return quat_rotate(quat_w, quat_w.new_tensor((1.0, 0.0, 0.0)).expand(*quat_w.shape[:-1], 3))
