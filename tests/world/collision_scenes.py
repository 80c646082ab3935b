"""Small scenes and poses shared by the collision and distance tests."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from dronerace.sim.frames import quat_from_euler, quat_normalize
from dronerace.world.scene import Kind, Scene

IDENTITY = (1.0, 0.0, 0.0, 0.0)


def euler_quat(roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> tuple[float, ...]:
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll), as a tuple."""
    q = quat_from_euler(torch.tensor(roll, dtype=torch.float64), torch.tensor(pitch, dtype=torch.float64),
                        torch.tensor(yaw, dtype=torch.float64))
    return tuple(q.tolist())


def prim_scene(prims: list[tuple[Kind, tuple, tuple, tuple]], n: int = 1,
               ground_z: float = -math.inf) -> Scene:
    """A scene whose n envs all hold the same primitives (kind, pos, quat, size), all active."""
    s = Scene.empty(n, len(prims))
    for i, (kind, pos, quat, size) in enumerate(prims):
        s.kind[:, i] = int(kind)
        s.pos_w[:, i] = torch.tensor(pos, dtype=torch.float32)
        s.quat_w[:, i] = torch.tensor(quat, dtype=torch.float32)
        s.size[:, i] = torch.tensor(size, dtype=torch.float32)
    s.active[:] = True
    s.ground_z[:] = ground_z
    return s


def poses(*items: tuple[tuple, tuple]) -> tuple[Tensor, Tensor]:
    """Stack (pos, quat) pairs into (N, 3) and (N, 4) float32 tensors."""
    pos = torch.tensor([p for p, _ in items], dtype=torch.float32)
    quat = torch.tensor([q for _, q in items], dtype=torch.float32)
    return pos, quat


def random_quat(n: int, gen: torch.Generator) -> Tensor:
    """(n, 4) uniformly random unit quaternions (normalised Gaussians)."""
    return quat_normalize(torch.randn(n, 4, generator=gen))


def random_one_prim_scene(n: int, gen: torch.Generator, spread: float = 0.45,
                          size_lo: float = 0.02, size_hi: float = 0.4) -> Scene:
    """n envs, each with one random primitive (kinds cycle) centred within ``spread`` m of the origin."""
    s = Scene.empty(n, 1)
    s.kind[:, 0] = torch.arange(n) % 4
    s.pos_w[:, 0] = (torch.rand(n, 3, generator=gen) * 2 - 1) * spread
    s.quat_w[:, 0] = random_quat(n, gen)
    s.size[:, 0] = size_lo + (size_hi - size_lo) * torch.rand(n, 3, generator=gen)
    s.active[:] = True
    return s
