"""Random track segments: the waypoint generator of paper §III-C (original §8.2), batched over envs.

Each env gets G waypoints. Waypoint 0 has a random attitude; each next waypoint follows from the
previous one by five relative parameters (ψ, θ, r, α, γ) in the body-fixed form::

    Q_dir = Q_i ⊗ Rz(ψ) ⊗ Ry(-θ)          # direction of flight, +θ climbs
    p_j   = p_i + r · Q_dir x̂
    Q_j   = Q_dir ⊗ Rx(α) ⊗ Ry(γ)          # the normal tilts by γ toward azimuth α

and the whole chain is translated so that waypoint ``anchor_id`` sits at ``anchor_pos``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.cfg import bounded
from dronerace.errors import ConfigError
from dronerace.sim.frames import quat_from_euler, quat_mul, quat_rotate, rot_x, rot_y, rot_z
from dronerace.world.sampling import check_range, uniform
from dronerace.world.waypoints import Waypoints

PI = math.pi


@dataclass
class WaypointGenCfg:
    """Ranges of the random track segments; defaults = the paper's training run (original §2.4)."""

    num_waypoints: int = bounded(4, 2, 64)
    """Waypoints per env, 2..64 (the paper trains on 4: fly 0 -> 1 -> 2, waypoint 3 only observed)."""
    size_range: tuple[float, float] = bounded((1.4, 2.0), 0.1, 10.0)
    """m, 0.1..10: width and height, each drawn independently and uniformly."""
    init_roll_range: tuple[float, float] = bounded((-0.2, 0.2), -PI, PI)
    """rad, -pi..pi: roll of waypoint 0."""
    init_pitch_range: tuple[float, float] = bounded((-0.2, 0.2), -PI / 2, PI / 2)
    """rad, -pi/2..pi/2: pitch of waypoint 0."""
    init_yaw_range: tuple[float, float] = bounded((-3.14, 3.14), -PI, PI)
    """rad, -pi..pi: yaw of waypoint 0."""
    psi_range: tuple[float, float] = bounded((-0.3, 0.3), -PI, PI)
    """rad, -pi..pi: ψ, heading change of the flight direction (about the waypoint z-axis)."""
    theta_range: tuple[float, float] = bounded((-0.3, 0.3), -PI / 2, PI / 2)
    """rad, -pi/2..pi/2: θ, climb of the flight direction (positive = up)."""
    alpha_range: tuple[float, float] = bounded((-3.14, 3.14), -PI, PI)
    """rad, -pi..pi: α, azimuth of the next normal's tilt (code: symmetric; paper: [0, 3.14])."""
    gamma_range: tuple[float, float] = bounded((0.0, 0.2), 0.0, PI / 2)
    """rad, 0..pi/2: γ, tilt of the next normal away from the flight direction."""
    r_range: tuple[float, float] = bounded((6.0, 18.0), 0.0, 100.0)
    """m, 0..100: r_min, r_max of the distance between consecutive waypoint centres."""
    gate_flag: int = bounded(-1, choices=(-1, 0, 1))
    """-1: each waypoint has bars with probability 1/2; 0: none; 1: all (bars exist only on 1..G-2)."""
    gate_bar_width: float = bounded(0.225, 0.0, 1.0)
    """m, 0..1: bar width used in the clearance term of r's lower bound (original gate_weight_max)."""
    anchor_id: int = bounded(1, 0, 63)
    """Index of the waypoint pinned to ``anchor_pos`` (< num_waypoints)."""
    anchor_pos: tuple[float, float, float] = bounded((0.0, 0.0, 20.0), -1000.0, 1000.0)
    """m, world frame: where waypoint ``anchor_id`` is placed (the centre of the 40 m env cube)."""


def validate_gen_cfg(cfg: WaypointGenCfg, source: str = "WaypointGenCfg") -> None:
    """Cross-field checks that ``bounded`` cannot express (ranges ordered, anchor inside the track)."""
    for name in ("size_range", "init_roll_range", "init_pitch_range", "init_yaw_range", "psi_range",
                 "theta_range", "alpha_range", "gamma_range", "r_range"):
        check_range(name, getattr(cfg, name), source)
    if cfg.anchor_id >= cfg.num_waypoints:
        raise ConfigError(f"{source}: anchor_id: {cfg.anchor_id} must be below num_waypoints "
                          f"({cfg.num_waypoints})")


def clearance_radius(width: Tensor, height: Tensor, gate: Tensor, bar_width: float) -> Tensor:
    """ρ = half diagonal + gate · √2 · bar width: how far a waypoint's bars reach. Shapes broadcast; m."""
    return 0.5 * torch.sqrt(width**2 + height**2) + gate.float() * math.sqrt(2.0) * bar_width


def chain_poses(pos0_w: Tensor, quat0_w: Tensor, psi: Tensor, theta: Tensor, r: Tensor, alpha: Tensor,
                gamma: Tensor) -> tuple[Tensor, Tensor]:
    """Waypoint poses from the first pose and the relative parameters (module docstring).

    Args:
        pos0_w: (N, 3) m, world frame.
        quat0_w: (N, 4) (w, x, y, z), waypoint 0 -> world.
        psi, theta, r, alpha, gamma: (N, G-1) rad (r in m), segment i -> i+1.

    Returns:
        pos_w (N, G, 3) m and quat_w (N, G, 4).
    """
    x_axis = pos0_w.new_tensor((1.0, 0.0, 0.0)).expand_as(pos0_w)
    pos, quat = [pos0_w], [quat0_w]
    for i in range(psi.shape[1]):  # a chain: each pose needs the previous one
        q_dir = quat_mul(quat_mul(quat[-1], rot_z(psi[:, i])), rot_y(-theta[:, i]))
        pos.append(pos[-1] + r[:, i, None] * quat_rotate(q_dir, x_axis))
        quat.append(quat_mul(quat_mul(q_dir, rot_x(alpha[:, i])), rot_y(gamma[:, i])))
    return torch.stack(pos, 1), torch.stack(quat, 1)


def generate_waypoints(cfg: WaypointGenCfg, num_envs: int, generator: torch.Generator,
                       device: torch.device | str) -> tuple[Waypoints, dict[str, Tensor]]:
    """Sample one random track segment per env.

    Returns:
        The waypoints, and the sampled relative parameters ``psi``, ``theta``, ``alpha``, ``gamma``
        (rad) and ``r`` (m), each (N, G-1), for the obstacle manager. ``gate`` is the sampled flag of
        every waypoint (it sets r's lower bound); which waypoints get bars is the obstacle manager's call.
    """
    validate_gen_cfg(cfg)
    n, g = num_envs, cfg.num_waypoints
    width = uniform(generator, (n, g), *cfg.size_range, device)
    height = uniform(generator, (n, g), *cfg.size_range, device)
    if cfg.gate_flag < 0:
        gate = torch.rand((n, g), generator=generator, device=generator.device).to(device) < 0.5
    else:
        gate = torch.full((n, g), bool(cfg.gate_flag), device=device)

    roll = uniform(generator, (n,), *cfg.init_roll_range, device)
    pitch = uniform(generator, (n,), *cfg.init_pitch_range, device)
    yaw = uniform(generator, (n,), *cfg.init_yaw_range, device)

    seg = (n, g - 1)
    params = {
        "psi": uniform(generator, seg, *cfg.psi_range, device),
        "theta": uniform(generator, seg, *cfg.theta_range, device),
        "alpha": uniform(generator, seg, *cfg.alpha_range, device),
        "gamma": uniform(generator, seg, *cfg.gamma_range, device),
    }
    rho = clearance_radius(width, height, gate, cfg.gate_bar_width)
    r_lo = torch.clamp_min(rho[:, :-1] + rho[:, 1:], cfg.r_range[0])  # consecutive gates never overlap
    r_hi = torch.maximum(r_lo, torch.full_like(r_lo, cfg.r_range[1]))
    params["r"] = uniform(generator, seg, r_lo, r_hi, device)

    pos, quat = chain_poses(torch.zeros(n, 3, device=device), quat_from_euler(roll, pitch, yaw),
                            params["psi"], params["theta"], params["r"], params["alpha"], params["gamma"])
    anchor = torch.tensor(cfg.anchor_pos, dtype=pos.dtype, device=device)
    pos = pos - pos[:, cfg.anchor_id : cfg.anchor_id + 1] + anchor
    return Waypoints(pos_w=pos, quat_w=quat, width=width, height=height, gate=gate), params
