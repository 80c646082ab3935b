"""Random track segments: the waypoint generator of paper §III-C (original §8.2), batched over envs.

Each env gets G waypoints. Waypoint 0 has a random attitude; each next waypoint follows from the
previous one by five relative parameters (ψ, θ, r, α, γ) in the body-fixed form::

    Q_dir = Q_i ⊗ Rz(ψ) ⊗ Ry(-θ)          # direction of flight, +θ climbs
    p_j   = p_i + r · Q_dir x̂
    Q_j   = Q_dir ⊗ Rx(α) ⊗ Ry(γ)          # the normal tilts by γ toward azimuth α

and the whole chain is translated so that waypoint ``anchor_id`` sits at ``anchor_pos``. With
``kinds`` (not in the paper) a share of the envs draws a structured chain instead
(:mod:`dronerace.world.kinds`), anchored the same way.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from dronerace.sim.frames import quat_from_euler, quat_mul, quat_rotate, rot_x, rot_y, rot_z
from dronerace.world.config import WaypointGenCfg
from dronerace.world.kind_config import SegmentKind
from dronerace.world.kinds import GEOMETRY_KINDS, Chain, draw_kinds, relative_params, structure
from dronerace.world.sampling import uniform, uniform_raised
from dronerace.world.waypoints import Waypoints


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
                       device: torch.device | str, *, gate_bar_width: float) -> tuple[Waypoints, dict[str, Tensor]]:
    """Sample one random track segment per env.

    ``gate_bar_width`` (m, ``ObstacleCfg.gate_bar_width``) sets how far bars reach, and so r's lower bound.

    Returns:
        The waypoints, and the sampled relative parameters ``psi``, ``theta``, ``alpha``, ``gamma``
        (rad) and ``r`` (m), each (N, G-1), for the obstacle manager (measured on the chains of the
        geometry kinds, :func:`~dronerace.world.kinds.relative_params`), with ``kind`` (N,) long, each
        env's :class:`SegmentKind`, and ``vertical`` (N, G) bool, the vertical kind's gates. ``gate``
        is the sampled flag of every waypoint (it sets r's lower bound); which waypoints get bars is the
        obstacle manager's call.
    """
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
    r_min, r_max = (torch.full((n, 1), bound, device=device) for bound in cfg.r_range)
    if cfg.mix.share > 0.0:  # no draws when off: the worlds of every existing config stay as they were
        tight = (torch.rand((n, 1), generator=generator, device=generator.device).to(device) < cfg.mix.share)
        for name in ("psi", "theta", "gamma"):
            params[name] = torch.where(tight, uniform(generator, seg, *getattr(cfg.mix, f"{name}_range"), device),
                                       params[name])
        r_min = torch.where(tight, cfg.mix.r_range[0], r_min)
        r_max = torch.where(tight, cfg.mix.r_range[1], r_max)
    rho = clearance_radius(width, height, gate, gate_bar_width)
    least = rho[:, :-1] + rho[:, 1:]  # consecutive gates never overlap
    params["r"] = uniform_raised(generator, least, r_min, r_max, device)

    pos, quat = chain_poses(torch.zeros(n, 3, device=device), quat_from_euler(roll, pitch, yaw),
                            params["psi"], params["theta"], params["r"], params["alpha"], params["gamma"])
    chain = Chain(pos_w=pos, quat_w=quat, width=width, height=height,
                  vertical=torch.zeros((n, g), dtype=torch.bool, device=device))
    kind = torch.full((n,), int(SegmentKind.PAPER), device=device)
    if any(cfg.kinds.shares()):  # no draws when off: the worlds of every existing config stay as they were
        kind = draw_kinds(cfg.kinds, n, generator, device)
        chain, kind = structure(cfg.kinds, kind, chain, rho, yaw, generator)
        measured = relative_params(chain.pos_w, chain.quat_w)
        geometry = torch.isin(kind, torch.tensor(GEOMETRY_KINDS, device=device)).unsqueeze(-1)
        params = {name: torch.where(geometry, measured[name], value) for name, value in params.items()}
    anchor = torch.tensor(cfg.anchor_pos, dtype=pos.dtype, device=device)
    pos = chain.pos_w - chain.pos_w[:, cfg.anchor_id : cfg.anchor_id + 1] + anchor
    params.update(kind=kind, vertical=chain.vertical)
    return Waypoints(pos_w=pos, quat_w=chain.quat_w, width=chain.width, height=chain.height, gate=gate), params
