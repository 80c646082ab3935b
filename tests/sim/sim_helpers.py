"""Helpers for the simulator tests: drones reset level at rest, constant AETR actions."""

from __future__ import annotations

import torch

from dronerace.sim import Quadrotor, SimCfg


def make_quad(device: torch.device, cfg: SimCfg | None = None, n: int = 1, rpm: float | None = None,
              seed: int = 0) -> Quadrotor:
    """A Quadrotor on ``device`` with every env reset level at rest at the origin."""
    quad = Quadrotor(cfg or SimCfg(), n, device, torch.Generator(device=device).manual_seed(seed))
    reset_level(quad, rpm)
    return quad


def reset_level(quad: Quadrotor, rpm: float | None = None,
                ang_vel_b: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
    """Reset every env level at the origin at rest, rotors at ``rpm`` (None: cfg.rotor_init)."""
    n, dev = quad.num_envs, quad.device
    quat = torch.zeros(n, 4, device=dev)
    quat[:, 0] = 1.0
    zeros = torch.zeros(n, 3, device=dev)
    rotor = None if rpm is None else torch.full((n, 4), rpm, device=dev)
    quad.reset(torch.arange(n, device=dev), zeros, quat, zeros,
               torch.tensor(ang_vel_b, device=dev).repeat(n, 1), rotor)


def aetr(n: int, device: torch.device, a: float = 0.0, e: float = 0.0, t: float = -1.0,
         r: float = 0.0) -> torch.Tensor:
    """(n, 4) AETR actions, the same for every env."""
    return torch.tensor([[a, e, t, r]], device=device).repeat(n, 1)
