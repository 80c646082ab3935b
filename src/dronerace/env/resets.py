"""Random agent initialization (paper §III-C, reference §11), without the original's spawn bug.

The spawn lies on the segment waypoint 0 -> 1, a random fraction along it, offset sideways by a
random distance in a uniformly random direction around the line. A fixed number of spawns is drawn
per env in one batch (no sync); the first that neither collides nor lies out of bounds is kept,
and an env with none falls back to waypoint 0's centre, which the obstacle manager keeps free.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.env.config import InitCfg
from dronerace.sim.frames import quat_from_euler, quat_mul, quat_rotate, quat_rotate_inv, rot_x


@dataclass
class InitState:
    """Initial drone state and command of the reset envs."""

    pos_w: Tensor
    """(K, 3) m, world frame."""
    quat_w: Tensor
    """(K, 4) (w, x, y, z), body -> world."""
    vel_w: Tensor
    """(K, 3) m/s, world frame."""
    ang_vel_b: Tensor
    """(K, 3) rad/s, body frame (FLU)."""
    action: Tensor
    """(K, 4) AETR: the initial command, seeding last_action and the command-difference reward."""


def line_frame(wp0_pos_w: Tensor, wp0_quat_w: Tensor, wp1_pos_w: Tensor) -> Tensor:
    """Waypoint 0's attitude turned so its x-axis points at waypoint 1.

    Args:
        wp0_pos_w: (K, 3) m, world frame.
        wp0_quat_w: (K, 4) (w, x, y, z), waypoint 0 -> world.
        wp1_pos_w: (K, 3) m, world frame.

    Returns:
        (K, 4) (w, x, y, z): q0 * Rz(psi) * Ry(-theta), psi/theta the direction to waypoint 1 in waypoint 0's frame.
    """
    d = quat_rotate_inv(wp0_quat_w, wp1_pos_w - wp0_pos_w)
    d = d / d.norm(dim=-1, keepdim=True).clamp_min(1e-9)
    psi = torch.atan2(d[:, 1], d[:, 0])
    theta = torch.asin(d[:, 2].clamp(-1.0, 1.0))
    return quat_mul(wp0_quat_w, quat_from_euler(torch.zeros_like(psi), -theta, psi))


def sample_init(wp0_pos_w: Tensor, wp0_quat_w: Tensor, wp1_pos_w: Tensor, cfg: InitCfg,
                generator: torch.Generator) -> InitState:
    """Draw spawn states near waypoint 0 (no collision check; see :func:`safe_init`).

    Args:
        wp0_pos_w: (K, 3) m, world frame.
        wp0_quat_w: (K, 4) (w, x, y, z), waypoint 0 -> world.
        wp1_pos_w: (K, 3) m, world frame.
    """
    k, dev = wp0_pos_w.shape[0], wp0_pos_w.device

    def uniform(lo: float, hi: float, *shape: int) -> Tensor:
        return lo + (hi - lo) * torch.rand(k, *shape, generator=generator, device=dev)

    q_line = line_frame(wp0_pos_w, wp0_quat_w, wp1_pos_w)
    # position: p0 + d (p1 - p0) + l * (y-axis of the line frame rolled by a uniform angle)
    frac = uniform(*cfg.along_line, 1)
    lateral_dir = quat_rotate(quat_mul(q_line, rot_x(uniform(-math.pi, math.pi))),
                              wp0_pos_w.new_tensor((0.0, 1.0, 0.0)).expand(k, 3))
    pos = wp0_pos_w + frac * (wp1_pos_w - wp0_pos_w) + uniform(0.0, cfg.lateral_max, 1) * lateral_dir
    # attitude: waypoint 0's, or along the line rolled by U(+-roll_max)
    rolled = quat_mul(q_line, rot_x(uniform(-cfg.roll_max, cfg.roll_max)))
    use_line = torch.rand(k, 1, generator=generator, device=dev) < cfg.line_attitude_prob
    quat = torch.where(use_line, rolled, wp0_quat_w)
    vel_b = uniform(-cfg.lin_vel_max, cfg.lin_vel_max, 3)
    action = torch.cat((uniform(-cfg.aer_max, cfg.aer_max, 2), uniform(*cfg.throttle, 1),
                        uniform(-cfg.aer_max, cfg.aer_max, 1)), dim=-1)
    return InitState(pos_w=pos, quat_w=quat, vel_w=quat_rotate(quat, vel_b),
                     ang_vel_b=uniform(-cfg.ang_vel_max, cfg.ang_vel_max, 3), action=action)


def safe_init(wp0_pos_w: Tensor, wp0_quat_w: Tensor, wp1_pos_w: Tensor, cfg: InitCfg,
              generator: torch.Generator, unsafe: Callable[[Tensor, Tensor], Tensor]) -> tuple[InitState, Tensor]:
    """:func:`sample_init` drawn ``cfg.spawn_tries`` times per env; the first try that does not collide
    is kept, and an env whose every try collides gets the fallback.

    The tries are drawn and checked in one batch (one collision query, not one per try).

    Args:
        unsafe: (pos_w (T*K, 3), quat_w (T*K, 4)) -> (T*K,) bool, True where the drone box collides or
            lies out of bounds; the rows are the K envs' tries, try-major (row t*K + i: env i's try t).

    Returns:
        the states and (K,) bool: True where the fallback (waypoint 0's centre, line attitude) was used.
    """
    tries, k = cfg.spawn_tries, wp0_pos_w.shape[0]
    cand = sample_init(wp0_pos_w.repeat(tries, 1), wp0_quat_w.repeat(tries, 1), wp1_pos_w.repeat(tries, 1), cfg,
                       generator)
    bad = unsafe(cand.pos_w, cand.quat_w).view(tries, k)
    failed = bad.all(0)
    # the first safe try, or the last one (its velocities and command go with the fallback)
    first = torch.where(failed, tries - 1, (~bad).int().argmax(0))
    rows = first * k + torch.arange(k, device=first.device)
    state = InitState(*(getattr(cand, f)[rows] for f in _FIELDS))
    fallback = InitState(pos_w=wp0_pos_w, quat_w=line_frame(wp0_pos_w, wp0_quat_w, wp1_pos_w),
                         vel_w=state.vel_w, ang_vel_b=state.ang_vel_b, action=state.action)
    return _select(failed, fallback, state), failed


_FIELDS = ("pos_w", "quat_w", "vel_w", "ang_vel_b", "action")


def _select(mask: Tensor, a: InitState, b: InitState) -> InitState:
    m = mask.unsqueeze(-1)
    return InitState(*(torch.where(m, getattr(a, f), getattr(b, f)) for f in _FIELDS))
