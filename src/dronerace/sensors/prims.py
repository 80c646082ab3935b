"""Scene primitives packed for ray casting: world -> local rotations, sizes, kinds.

Both renderers read the same packed form, so they apply bit-identical transforms. Inactive
slots keep their row with kind -1, so every env owns exactly P rows (row = env * P + slot).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.errors import DroneraceError
from dronerace.sim.frames import quat_normalize, quat_to_rotmat
from dronerace.world.scene import Kind, Scene

INACTIVE = -1
"""Packed kind of an inactive slot."""
@dataclass
class PackedPrims:
    """Primitives of K envs, flattened env-major to M = K * P rows."""

    pos_w: Tensor
    """(M, 3) m, world frame: primitive centre."""
    rot_lw: Tensor
    """(M, 3, 3) world -> primitive-local rotation (R^T)."""
    size: Tensor
    """(M, 3) m, see :mod:`dronerace.world.scene`."""
    kind: Tensor
    """(M,) int32, a :class:`Kind` value or ``INACTIVE``."""


def check_scene(scene: Scene) -> None:
    """Raise a :class:`DroneraceError` for a malformed scene (shapes, kinds, non-finite or negative sizes).

    Called when geometry is (re)packed, not per step, so its host syncs are off the hot path.
    """
    if not isinstance(scene, Scene):
        raise DroneraceError(f"render: scene must be a dronerace Scene, got {type(scene).__name__}")
    n, p = scene.kind.shape if scene.kind.dim() == 2 else (-1, -1)
    expected = {"kind": (n, p), "pos_w": (n, p, 3), "quat_w": (n, p, 4), "size": (n, p, 3),
                "active": (n, p), "ground_z": (n,)}
    for name, shape in expected.items():
        got = tuple(getattr(scene, name).shape)
        if n < 0 or got != shape:
            raise DroneraceError(f"render: scene.{name} has shape {got}, expected {shape} "
                                 f"(N envs, P primitives)")
    act = scene.active
    kinds_ok = (scene.kind >= min(Kind)) & (scene.kind <= max(Kind))
    if not bool((kinds_ok | ~act).all()):
        raise DroneraceError(f"render: scene.kind has values outside {[int(k) for k in Kind]}")
    geom = torch.cat((scene.pos_w, scene.quat_w, scene.size), dim=-1)
    if not bool((torch.isfinite(geom).all(-1) | ~act).all()):
        raise DroneraceError("render: an active primitive has a non-finite pos_w, quat_w or size")
    if not bool(((scene.size >= 0).all(-1) | ~act).all()):
        raise DroneraceError("render: an active primitive has a negative size")
    if bool((scene.quat_w.norm(dim=-1) < 1e-6)[act].any()):
        raise DroneraceError("render: an active primitive has a zero quaternion")


def pack_prims(scene: Scene, env_ids: Tensor | None = None) -> PackedPrims:
    """Pack the primitives of ``env_ids`` (all envs if None), env-major: row = k * P + slot."""
    sub = scene if env_ids is None else scene.select(env_ids)
    rot_wl = quat_to_rotmat(quat_normalize(sub.quat_w.float()))  # local -> world, (K, P, 3, 3)
    size = sub.size.float()
    kind = torch.where(sub.active, sub.kind, INACTIVE).to(torch.int32)
    return PackedPrims(
        pos_w=sub.pos_w.float().reshape(-1, 3),
        rot_lw=rot_wl.transpose(-1, -2).reshape(-1, 3, 3).contiguous(),
        size=size.reshape(-1, 3), kind=kind.reshape(-1),
    )
