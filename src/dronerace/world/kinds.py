"""Structured segment kinds (not in the paper), the generator's side: which kind each env's chain is,
and the waypoints of the kinds that change them (configs: :mod:`dronerace.world.kind_config`).

:func:`draw_kinds` gives each env one :class:`SegmentKind` for its whole chain. The geometry kinds
(zigzag, wide entry, vertical) build their chains in world terms, from the heading h_k, climb c_k and
length r_k of each leg k (waypoint k -> k+1) and a normal n_k per waypoint::

    d_k = (cos c_k cos h_k, cos c_k sin h_k, sin c_k),   p_{k+1} = p_k + r_k d_k

each waypoint upright (width axis horizontal) facing n_k; heading h_0 is the paper's waypoint-0 yaw.
Small gates change the sizes only; the other kinds keep the paper's waypoints and act in the obstacle
manager (:mod:`dronerace.world.kind_obstacles`). :func:`relative_params` measures ψ, θ, r, α, γ of any
chain, so the obstacle manager reads the structured chains as it reads the paper's.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import torch
from torch import Tensor

from dronerace.sim.frames import quat_from_euler, quat_mul, quat_rotate, quat_rotate_inv
from dronerace.world.kind_config import SegmentKind, SegmentKindsCfg, VerticalCfg, WideEntryCfg, ZigzagCfg
from dronerace.world.sampling import uniform, uniform_raised

GEOMETRY_KINDS = (SegmentKind.ZIGZAG, SegmentKind.WIDE_ENTRY, SegmentKind.VERTICAL)
"""The kinds that replace the paper's waypoint poses."""


@dataclass
class Chain:
    """One chain of waypoints per env, before anchoring."""

    pos_w: Tensor
    """(N, G, 3) m, world frame (waypoint 0 at the origin)."""
    quat_w: Tensor
    """(N, G, 4) (w, x, y, z), waypoint -> world."""
    width: Tensor
    """(N, G) m."""
    height: Tensor
    """(N, G) m."""
    vertical: Tensor
    """(N, G) bool: the vertical kind's gate (normal straight up or down)."""


def draw_kinds(cfg: SegmentKindsCfg, num_envs: int, generator: torch.Generator,
               device: torch.device | str) -> Tensor:
    """Kind of each env's chain: kind k with probability its share, ``PAPER`` with the rest. Returns (N,) long."""
    edges = torch.tensor(cfg.shares(), dtype=torch.float64).cumsum(0).to(device)  # upper edge of kinds 1..K
    u = uniform(generator, (num_envs,), 0.0, 1.0, device).double()
    below = (u.unsqueeze(-1) >= edges).sum(-1)  # kinds 1..K occupy [0, e_1), [e_1, e_2), ...
    return torch.where(below == edges.numel(), int(SegmentKind.PAPER), below + 1)


def structure(cfg: SegmentKindsCfg, kind: Tensor, paper: Chain, rho: Tensor, yaw0: Tensor,
              generator: torch.Generator) -> tuple[Chain, Tensor]:
    """The chains of every env of a structured kind, the paper's elsewhere.

    A geometry kind's legs are at least ρ_i + ρ_j + ``approach`` long; where two waypoints further
    apart along the chain come closer than that (a chain folding back on itself, about 1 in 500 of the
    wide-entry chains of 6 waypoints), the env keeps the paper's chain and kind.

    Args:
        kind: (N,) long, from :func:`draw_kinds`.
        paper: the paper's chains (waypoint 0 at the origin).
        rho: (N, G) m, each waypoint's clearance radius ρ (the generator's, from its sizes and flags).
        yaw0: (N,) rad, waypoint 0's yaw: the heading of the geometry kinds' first waypoint.
        generator: the draws of every kind whose share is above 0 (for all envs, so the draws do not
            depend on which envs drew which kind).

    Returns:
        The chains and the kind of each env's chain (N,) long.
    """
    out, dev = paper, paper.pos_w.device
    apart = rho.unsqueeze(1) + rho.unsqueeze(2) + cfg.approach  # (N, G, G) m
    idx = torch.arange(rho.shape[1], device=dev)
    far = (idx.unsqueeze(0) - idx.unsqueeze(1)).abs() >= 2
    for k, sub, build in ((SegmentKind.ZIGZAG, cfg.zigzag, _zigzag), (SegmentKind.WIDE_ENTRY, cfg.wide_entry,
                                                                    _wide_entry),
                          (SegmentKind.VERTICAL, cfg.vertical, _vertical)):
        if sub.share > 0:
            pos, normal, heading, vertical = build(sub, apart.diagonal(1, 1, 2), yaw0, generator)
            folded = (((pos.unsqueeze(1) - pos.unsqueeze(2)).norm(dim=-1) < apart) & far).flatten(1).any(-1)
            kind = torch.where((kind == k) & folded, int(SegmentKind.PAPER), kind)
            on = kind == k
            out = replace(out, pos_w=torch.where(on[:, None, None], pos, out.pos_w),
                          quat_w=torch.where(on[:, None, None], _facing(normal, heading), out.quat_w),
                          vertical=out.vertical | (on[:, None] & vertical))
    if cfg.small_gates.share > 0:
        on = (kind == SegmentKind.SMALL_GATES)[:, None]
        size = tuple(uniform(generator, tuple(paper.width.shape), *cfg.small_gates.size_range, dev) for _ in range(2))
        out = replace(out, width=torch.where(on, size[0], out.width), height=torch.where(on, size[1], out.height))
    return out, kind


def relative_params(pos_w: Tensor, quat_w: Tensor) -> dict[str, Tensor]:
    """ψ, θ, r of every leg, measured, and the tilt (α, γ) of the next normal from it (generator docstring).

    For a chain of the paper's generator these are its parameters; for another chain ψ, θ and r are
    exact (the obstacle manager's segment frames), γ is the angle between the leg and the next normal
    (up to π) and α its azimuth, but the pose chain on them would not reproduce the next waypoint's roll.

    Args:
        pos_w: (N, G, 3) m, world frame.
        quat_w: (N, G, 4) (w, x, y, z), waypoint -> world.

    Returns:
        ``psi``, ``theta``, ``alpha``, ``gamma`` (rad) and ``r`` (m), each (N, G-1).
    """
    delta = pos_w[:, 1:] - pos_w[:, :-1]
    r = delta.norm(dim=-1)
    d_g = quat_rotate_inv(quat_w[:, :-1], delta / r.unsqueeze(-1).clamp_min(1e-9))
    psi = torch.atan2(d_g[..., 1], d_g[..., 0])
    theta = torch.asin(d_g[..., 2].clamp(-1.0, 1.0))
    q_dir = quat_mul(quat_w[:, :-1], quat_from_euler(torch.zeros_like(psi), -theta, psi))
    x_axis = pos_w.new_tensor((1.0, 0.0, 0.0)).expand(quat_w.shape[0], quat_w.shape[1] - 1, 3)
    v = quat_rotate_inv(q_dir, quat_rotate(quat_w[:, 1:], x_axis))  # next normal in the leg frame: Rx(α) Ry(γ) x̂
    gamma = torch.atan2(torch.hypot(v[..., 1], v[..., 2]), v[..., 0])
    return {"psi": psi, "theta": theta, "alpha": torch.atan2(v[..., 1], -v[..., 2]), "gamma": gamma, "r": r}


def _zigzag(cfg: ZigzagCfg, least: Tensor, yaw0: Tensor,
            gen: torch.Generator) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """Legs turning alternately left and right (the first turn's side a fair coin), gates on the bisectors."""
    n, legs = least.shape
    dev = least.device
    side = torch.where(uniform(gen, (n, 1), 0.0, 1.0, dev) < 0.5, 1.0, -1.0)
    alternate = 1.0 - 2.0 * (torch.arange(legs - 1, device=dev) % 2)  # +1, -1, +1, ...
    turn = side * alternate * uniform(gen, (n, legs - 1), *cfg.turn_range, dev)
    heading = yaw0.unsqueeze(-1) + torch.cat((torch.zeros(n, 1, device=dev), turn.cumsum(-1)), -1)
    d = _direction(heading, uniform(gen, (n, legs), *cfg.climb_range, dev))
    pos = _positions(d, uniform_raised(gen, least, *cfg.r_range, dev))
    return pos, _bisectors(d), _per_waypoint(heading), torch.zeros(n, legs + 1, dtype=torch.bool, device=dev)


def _wide_entry(cfg: WideEntryCfg, least: Tensor, yaw0: Tensor,
                gen: torch.Generator) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """Each next normal the incoming leg turned by U(angle_range) about the leg's up axis, to alternate
    sides (the first a fair coin); each leg leaves its gate at U(exit_range) in heading from the normal.
    Waypoint 0 is level, facing yaw0."""
    n, legs = least.shape
    dev = least.device
    side = torch.where(uniform(gen, (n, 1), 0.0, 1.0, dev) < 0.5, 1.0, -1.0)
    alternate = 1.0 - 2.0 * (torch.arange(legs, device=dev) % 2)
    angle = side * alternate * uniform(gen, (n, legs), *cfg.angle_range, dev)
    exit_turn = uniform(gen, (n, legs), *cfg.exit_range, dev)
    climb = uniform(gen, (n, legs), *cfg.climb_range, dev)
    r = uniform_raised(gen, least, *cfg.r_range, dev)
    normals, legs_d, headings = [_direction(yaw0, torch.zeros_like(yaw0))], [], []
    for k in range(legs):  # a chain: each leg leaves the previous leg's normal
        headings.append(torch.atan2(normals[-1][:, 1], normals[-1][:, 0]) + exit_turn[:, k])
        legs_d.append(_direction(headings[-1], climb[:, k]))
        normals.append(_turned(legs_d[-1], angle[:, k]))
    d = torch.stack(legs_d, 1)
    return (_positions(d, r), torch.stack(normals, 1), _per_waypoint(torch.stack(headings, 1)),
            torch.zeros(n, legs + 1, dtype=torch.bool, device=dev))


def _vertical(cfg: VerticalCfg, least: Tensor, yaw0: Tensor,
              gen: torch.Generator) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """Waypoint v ~ U{2..G-2} (U{1} for G = 3) faces straight up or down (a fair coin); its two legs
    climb or dive by U(steep_range) that way; every other gate on the bisector of its legs."""
    n, legs = least.shape
    g, dev = legs + 1, least.device
    first = 1 if g == 3 else 2
    v = (first + uniform(gen, (n,), 0.0, 1.0, dev) * (g - 1 - first)).long().clamp(max=g - 2)
    sign = torch.where(uniform(gen, (n, 1), 0.0, 1.0, dev) < 0.5, 1.0, -1.0)
    turn = uniform(gen, (n, legs - 1), *cfg.turn_range, dev)
    heading = yaw0.unsqueeze(-1) + torch.cat((torch.zeros(n, 1, device=dev), turn.cumsum(-1)), -1)
    leg = torch.arange(legs, device=dev)
    steep = (leg == (v - 1).unsqueeze(-1)) | (leg == v.unsqueeze(-1))
    climb = torch.where(steep, sign * uniform(gen, (n, legs), *cfg.steep_range, dev),
                        uniform(gen, (n, legs), *cfg.climb_range, dev))
    d = _direction(heading, climb)
    pos = _positions(d, uniform_raised(gen, least, *cfg.r_range, dev))
    vertical = torch.arange(g, device=dev) == v.unsqueeze(-1)  # (N, G)
    up = torch.stack((torch.zeros_like(sign), torch.zeros_like(sign), sign), -1)  # (N, 1, 3)
    return pos, torch.where(vertical.unsqueeze(-1), up, _bisectors(d)), _per_waypoint(heading), vertical


def _direction(heading: Tensor, climb: Tensor) -> Tensor:
    """Unit vectors of a heading and a climb (rad, any shape). Returns (..., 3), world frame."""
    return torch.stack((climb.cos() * heading.cos(), climb.cos() * heading.sin(), climb.sin()), -1)


def _positions(d: Tensor, r: Tensor) -> Tensor:
    """Waypoints from the origin along legs d (N, G-1, 3) of lengths r (N, G-1) m. Returns (N, G, 3) m."""
    return torch.cat((torch.zeros_like(d[:, :1]), (r.unsqueeze(-1) * d).cumsum(1)), 1)


def _bisectors(d: Tensor) -> Tensor:
    """Normals on the bisector of each waypoint's two legs (the first and the last along their one leg).

    d: (N, G-1, 3) unit leg directions. Returns (N, G, 3) unit.
    """
    inner = d[:, :-1] + d[:, 1:]
    return torch.cat((d[:, :1], inner / inner.norm(dim=-1, keepdim=True).clamp_min(1e-9), d[:, -1:]), 1)


def _turned(d: Tensor, angle: Tensor) -> Tensor:
    """d (N, 3) unit turned by ``angle`` (N,) rad about its up axis (world z made perpendicular to d).

    Returns (N, 3) unit: cos(angle) d + sin(angle) (u × d), u the up axis; the angle to d is |angle|.
    """
    z = torch.zeros_like(d)
    z[:, 2] = 1.0
    up = z - d[:, 2:3] * d
    up = up / up.norm(dim=-1, keepdim=True).clamp_min(1e-9)
    return angle.cos().unsqueeze(-1) * d + angle.sin().unsqueeze(-1) * torch.cross(up, d, dim=-1)


def _per_waypoint(leg_heading: Tensor) -> Tensor:
    """Each waypoint's heading: its incoming leg's (waypoint 0: leg 0's). (N, G-1) -> (N, G) rad."""
    return torch.cat((leg_heading[:, :1], leg_heading), 1)


def _facing(normal: Tensor, heading: Tensor) -> Tensor:
    """Upright attitudes facing ``normal``: x-axis = normal, y-axis horizontal.

    normal: (N, G, 3) unit, world frame; heading: (N, G) rad, the yaw where the normal is vertical.
    Returns (N, G, 4) (w, x, y, z), waypoint -> world.
    """
    level = normal[..., :2].norm(dim=-1)
    yaw = torch.where(level > 1e-6, torch.atan2(normal[..., 1], normal[..., 0]), heading)
    pitch = torch.atan2(normal[..., 2], level)
    return quat_from_euler(torch.zeros_like(yaw), -pitch, yaw)

