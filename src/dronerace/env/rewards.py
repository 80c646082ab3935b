"""The eight reward terms of paper §III-B (reference §7), each a pure function returning (N,) unweighted.

One name in three places: the function, the weight field of :class:`RewardWeights` and the log key
``Episode_Reward/<name>``. Terms are functions of a :class:`RewardInputs` and a :class:`RewardCfg`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass

import torch
from torch import Tensor

from dronerace.env.config import RewardCfg


@dataclass
class RewardInputs:
    """Everything the reward terms read, for one policy step (after the waypoint update)."""

    target_dist: Tensor
    """(N,) m: drone centre to the (new) target waypoint centre."""
    prev_target_dist: Tensor
    """(N,) m: the same distance at the previous step, to the same target unless one was passed."""
    passed: Tensor
    """(N,) long: waypoints passed this step."""
    cam_pos_w: Tensor
    """(N, 3) m, world frame: camera position."""
    cam_axis_w: Tensor
    """(N, 3) world frame, unit: camera optical axis."""
    target_pos_w: Tensor
    """(N, 3) m, world frame: target waypoint centre."""
    target_pos_g: Tensor
    """(N, 3) m, target waypoint frame: drone position (x along the pass-through normal)."""
    target_width: Tensor
    """(N,) m: target opening along its y-axis."""
    target_height: Tensor
    """(N,) m: target opening along its z-axis."""
    action: Tensor
    """(N, 4) AETR in [-1, 1]: action applied this step."""
    prev_action: Tensor
    """(N, 4) AETR: previous action (the random initial command after a reset)."""
    vel_b: Tensor
    """(N, 3) m/s, body frame (FLU): velocity after the last substep."""
    crashed: Tensor
    """(N,) bool: collision or out of bounds this step."""
    timed_out: Tensor
    """(N,) bool: the time limit was reached this step (and no crash or finish)."""


def progress(s: RewardInputs, cfg: RewardCfg) -> Tensor:
    """Distance gained toward the target waypoint; 0 on a step that passes one. Returns (N,) m."""
    return torch.where(s.passed > 0, torch.zeros_like(s.target_dist), s.prev_target_dist - s.target_dist)


def perception(s: RewardInputs, cfg: RewardCfg) -> Tensor:
    """exp(k_cam * delta^4), delta = angle between optical axis and camera -> target. Returns (N,) in [0, 1]."""
    to_target = s.target_pos_w - s.cam_pos_w
    cos = (s.cam_axis_w * to_target).sum(-1) / to_target.norm(dim=-1)
    delta = torch.arccos(cos.clamp(-1.0, 1.0)).nan_to_num(0.0)
    return torch.exp(cfg.k_cam * delta.pow(4))


def command(s: RewardInputs, cfg: RewardCfg) -> Tensor:
    """k_cmd_rate * ||a_AER|| + k_cmd_diff * ||a_t - a_t-1|| (L2 norms, not squared). Returns (N,) <= 0."""
    aer = s.action[:, [0, 1, 3]]
    return cfg.k_cmd_rate * aer.norm(dim=-1) + cfg.k_cmd_diff * (s.action - s.prev_action).norm(dim=-1)


def collision(s: RewardInputs, cfg: RewardCfg) -> Tensor:
    """1 on a crash step (contact or out of bounds). Returns (N,) in {0, 1}."""
    return s.crashed.float()


def guidance(s: RewardInputs, cfg: RewardCfg) -> Tensor:
    """-f^2 g: pulls toward the opening near the gate plane, rejects the exit side. Returns (N,) in [-k1, 0].

    f = max(1 - |x| / k0, 0); v = k2 (1 + f^2) sqrt((y^2 + z^2) / ((z/h)^2 + (y/w)^2)), the root
    replaced by 1 at y = z = 0; g = k1 exp(-(y^2+z^2) / 2v) for x > 0, 1 - exp(-(y^2+z^2) / 2v) else.
    """
    x, y, z = s.target_pos_g.unbind(-1)
    exit_side = x > 0
    f = (1.0 - x.abs() / cfg.guidance_x_thresh).clamp_min(0.0)
    r2 = y.square() + z.square()
    ellipse = torch.sqrt(r2 / ((z / s.target_height).square() + (y / s.target_width).square())).nan_to_num(1.0)
    k2 = torch.where(exit_side, cfg.guidance_width_front, cfg.guidance_width_back)
    v = k2 * (1.0 + f.square()) * ellipse
    bump = torch.exp(-r2 / (2.0 * v))
    g = torch.where(exit_side, cfg.guidance_rejection * bump, 1.0 - bump)
    return -f.square() * g


def waypoint(s: RewardInputs, cfg: RewardCfg) -> Tensor:
    """Number of waypoints passed this step. Returns (N,) float."""
    return s.passed.float()


def timeout(s: RewardInputs, cfg: RewardCfg) -> Tensor:
    """1 on the step the time limit ends the episode. Returns (N,) in {0, 1}."""
    return s.timed_out.float()


def lin_vel(s: RewardInputs, cfg: RewardCfg) -> Tensor:
    """k3 v_y^2 + k4 min(v_x, 0)^2 with the body velocity (FLU; squares equal FRD). Returns (N,) (m/s)^2-weighted."""
    return cfg.k_vel_lateral * s.vel_b[:, 1].square() + cfg.k_vel_backward * s.vel_b[:, 0].clamp(max=0.0).square()


TERMS: dict[str, Callable[[RewardInputs, RewardCfg], Tensor]] = {
    "progress": progress, "perception": perception, "command": command, "collision": collision,
    "guidance": guidance, "waypoint": waypoint, "timeout": timeout, "lin_vel": lin_vel,
}
"""The one list of reward terms (no registry)."""


def weighted_terms(s: RewardInputs, cfg: RewardCfg) -> dict[str, Tensor]:
    """Each term times its weight, each (N,). The env sums them and logs Episode_Reward/<name>."""
    w = asdict(cfg.weights)
    return {name: w[name] * fn(s, cfg) for name, fn in TERMS.items()}
