"""Configuration of the depth camera."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import ClassVar

from dronerace.cfg import Validated, bounded


class Backend(enum.Enum):
    """Which renderer computes the depth image."""

    WARP = "warp"
    """Warp kernels: per-env frustum culling into image tiles, exact hits (fast; CPU or CUDA)."""
    TORCH = "torch"
    """Pure-PyTorch brute force over all primitives (the test oracle; needs no Warp)."""


@dataclass
class CameraCfg(Validated):
    """Pinhole depth camera fixed to the drone body (defaults: the paper's 480x270 camera)."""

    REMOVED_FIELDS: ClassVar[dict[str, str]] = {
        "bvh_update": "the Warp renderer culls per image tile and keeps no BVH since 2026-12; it never changed the image"}
    """Fields of older configs (saved runs, checkpoints) that are accepted and ignored, with why."""

    width: int = bounded(480, 1, 4096)
    """Image width [px]. Paper 480; the cpu preset uses 64 (see docs/camera.md)."""
    height: int = bounded(270, 1, 4096)
    """Image height [px]. Paper 270; the cpu preset uses 36."""
    hfov_deg: float = bounded(90.0, 1.0, 179.0)
    """Horizontal field of view [deg]; pixels are square, so VFOV follows from the aspect."""
    max_depth: float = bounded(20.0, 0.1, 1000.0)
    """Depth normalisation and far clip [m]: pixel = min(depth / max_depth, 1)."""
    mount_pos_b: tuple[float, float, float] = bounded((0.08, 0.0, 0.015), -1.0, 1.0)
    """Nominal camera position [m], body frame (FLU)."""
    tilt_deg: float = bounded(30.0, -90.0, 90.0)
    """Nominal up-tilt of the optical axis [deg] (positive = nose up)."""
    mount_pos_range: tuple[float, float, float] = bounded((0.01, 0.0, 0.01), 0.0, 0.5)
    """Half-width of the uniform per-env mount offset [m], body x, y, z."""
    tilt_range_deg: float = bounded(5.0, 0.0, 45.0)
    """Half-width of the uniform per-env tilt offset [deg]."""
    backend: Backend = Backend.WARP
    """Renderer: "warp" (default) or "torch" (oracle)."""
    supersample: int = bounded(1, 1, 8)
    """Render at k x the resolution and min-pool k x k blocks (1 = off): a pixel reads the nearest
    surface any of its k^2 sub-rays saw, at k^2 times the rays. The policy's 16x9 input needs k >= 4 for a
    0.1 m pole at 4 m (docs/camera.md, *Thin poles in the policy's input*)."""
    cpu_threads: int = bounded(2, 1, 64)
    """Python threads that split the env range of a Warp CPU launch (ignored on CUDA)."""
    torch_chunk: int = bounded(1 << 18, 1 << 10, 1 << 26)
    """Torch oracle: (env, primitive, ray) triples per chunk (bounds its memory)."""
