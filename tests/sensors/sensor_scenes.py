"""Tiny scenes and cameras shared by the sensor tests."""

from __future__ import annotations

import torch

from dronerace.sim.frames import quat_normalize
from dronerace.world.scene import Kind, Scene

MAX_DEPTH = 20.0


def identity_quat(n: int) -> torch.Tensor:
    """(n, 4) identity quaternions."""
    q = torch.zeros(n, 4)
    q[:, 0] = 1.0
    return q


def one_prim_scene(kind: Kind, pos: tuple, size: tuple, quat: tuple = (1.0, 0.0, 0.0, 0.0),
                   num_envs: int = 1, ground_z: float = float("-inf")) -> Scene:
    """Every env holds the same single primitive."""
    s = Scene.empty(num_envs, 1)
    s.kind[:] = int(kind)
    s.pos_w[:] = torch.tensor(pos)
    s.size[:] = torch.tensor(size)
    s.quat_w[:] = torch.tensor(quat)
    s.active[:] = True
    s.ground_z[:] = ground_z
    return s


def random_scene(num_envs: int, num_prims: int, seed: int) -> Scene:
    """Random rotated primitives of all kinds 1-15 m in front of the origin, some inactive, ground below."""
    g = torch.Generator().manual_seed(seed)
    n, p = num_envs, num_prims
    s = Scene.empty(n, p)
    s.kind[:] = torch.arange(n * p).reshape(n, p) % len(Kind)
    s.pos_w[:] = torch.rand(n, p, 3, generator=g) * torch.tensor([14.0, 12.0, 5.0]) + torch.tensor([1.0, -6.0, -2.0])
    s.quat_w[:] = quat_normalize(torch.randn(n, p, 4, generator=g))
    s.size[:] = torch.rand(n, p, 3, generator=g) * 0.9 + 0.05
    s.active[:] = torch.rand(n, p, generator=g) > 0.15
    s.ground_z[:] = -2.0 - torch.rand(n, generator=g)
    return s


def random_poses(num_envs: int, seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Cameras near the origin looking roughly along +x (yaw +-40 deg, pitch +-25 deg, any roll)."""
    from dronerace.sim.frames import quat_from_euler

    g = torch.Generator().manual_seed(seed)
    pos = (torch.rand(num_envs, 3, generator=g) - 0.5) * 2.0
    ang = (torch.rand(num_envs, 3, generator=g) * 2 - 1) * torch.tensor([3.14, 0.44, 0.7])
    return pos, quat_from_euler(ang[:, 0], ang[:, 1], ang[:, 2])
