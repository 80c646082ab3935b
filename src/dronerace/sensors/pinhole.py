"""Pinhole camera model and the camera mount: intrinsics, pixel rays, camera pose, mount sampling.

Camera frame ``_c`` is FLU like the body (x = optical axis, y left, z up), as in the original
code. Pixel (row j, column i) has its centre at ``(i + 0.5, j + 0.5)`` px from the top-left
image corner; row 0 is the top of the image. Frames and quaternion order: :mod:`dronerace.sim.frames`.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from dronerace.sensors.config import CameraCfg
from dronerace.sim.frames import quat_mul, quat_normalize, quat_rotate, rot_y


def focal_px(width: int, hfov_deg: float) -> float:
    """Focal length [px] of a pinhole with square pixels: f = (W / 2) / tan(hfov / 2)."""
    return 0.5 * width / math.tan(math.radians(hfov_deg) / 2)


def ray_dirs_c(width: int, height: int, focal: float, device: torch.device | str = "cpu") -> Tensor:
    """Direction through every pixel centre, scaled so that its x (optical-axis) component is 1.

    A point ``cam_pos + t * dir`` therefore has planar depth ``t``.

    Returns:
        (H, W, 3) camera frame (FLU), unitless.
    """
    cols = torch.arange(width, device=device, dtype=torch.float32) + 0.5
    rows = torch.arange(height, device=device, dtype=torch.float32) + 0.5
    y = (0.5 * width - cols) / focal  # columns to the right are -y (left is +y)
    z = (0.5 * height - rows) / focal  # rows further down are -z
    yy, zz = torch.meshgrid(y, z, indexing="xy")
    return torch.stack((torch.ones_like(yy), yy, zz), dim=-1)


def mount_quat_b(tilt: Tensor) -> Tensor:
    """Camera -> body rotation of an up-tilted mount: a rotation about body y by ``-tilt``.

    Args:
        tilt: (N,) rad, positive = optical axis above the body x axis.

    Returns:
        (N, 4) (w, x, y, z), camera -> body.
    """
    return rot_y(-tilt)


def camera_pose_w(drone_pos_w: Tensor, drone_quat_w: Tensor, mount_pos_b: Tensor,
                  mount_tilt: Tensor) -> tuple[Tensor, Tensor]:
    """World pose of each env's camera.

    Args:
        drone_pos_w: (N, 3) m, world frame.
        drone_quat_w: (N, 4) (w, x, y, z), body -> world.
        mount_pos_b: (N, 3) m, body frame (FLU).
        mount_tilt: (N,) rad, up-tilt of the optical axis.

    Returns:
        cam_pos_w: (N, 3) m, world frame; cam_quat_w: (N, 4) (w, x, y, z), camera -> world.
    """
    q_wb = quat_normalize(drone_quat_w)
    cam_pos_w = drone_pos_w + quat_rotate(q_wb, mount_pos_b)
    cam_quat_w = quat_mul(q_wb, mount_quat_b(mount_tilt))
    return cam_pos_w, cam_quat_w


def sample_mounts(cfg: CameraCfg, num_envs: int, generator: torch.Generator,
                  device: torch.device | str = "cpu") -> tuple[Tensor, Tensor]:
    """Per-env randomised mounts (the original re-samples them once per rollout).

    Returns:
        mount_pos_b: (N, 3) m, body frame, ``mount_pos_b + U(-range, range)`` per axis;
        mount_tilt: (N,) rad, ``tilt + U(-tilt_range, tilt_range)``.
    """
    gen_device = generator.device
    u = torch.rand(num_envs, 4, generator=generator, device=gen_device).to(device) * 2 - 1
    nominal = torch.tensor(cfg.mount_pos_b, device=device)
    half = torch.tensor(cfg.mount_pos_range, device=device)
    mount_pos_b = nominal + u[:, :3] * half
    mount_tilt = torch.deg2rad(cfg.tilt_deg + u[:, 3] * cfg.tilt_range_deg)
    return mount_pos_b, mount_tilt
