"""The chase view: the scene ray-cast from a camera behind and above the drone, as an RGB image.

A pure function of the scene and the drone pose (for the Gymnasium ``render_mode="rgb_array"``
and for replay videos). It reuses the depth camera's renderer (:class:`DepthCamera`) and pinhole
model; pixels are shaded by depth (near = bright, misses = sky), and world points (the drone,
the next gates) are drawn on top as small squares, without occlusion. The chase camera follows
the drone's heading only (yaw), so the picture does not roll with the drone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import torch
import torch.nn.functional as F
from torch import Tensor

from dronerace.cfg import Validated, bounded
from dronerace.errors import DroneraceError
from dronerace.sensors.camera import DepthCamera
from dronerace.sensors.config import Backend, CameraCfg
from dronerace.sensors.pinhole import focal_px
from dronerace.sim.frames import quat_from_euler, quat_rotate, quat_rotate_inv
from dronerace.world.scene import Scene

SKY_RGB = (150, 200, 235)
"""Colour of pixels that hit nothing within ``max_depth``."""
DRONE_RGB = (230, 40, 40)
"""Colour of the drone's marker."""
MARK_RGB = (40, 200, 70)
"""Colour of the extra world points' markers (e.g. the next gates' centres)."""


@dataclass
class ChaseCfg(Validated):
    """The chase camera: image size, placement behind the drone and depth shading."""

    width: int = bounded(256, 8, 4096)
    """Image width [px]."""
    height: int = bounded(144, 8, 4096)
    """Image height [px]."""
    hfov_deg: float = bounded(90.0, 10.0, 170.0)
    """Horizontal field of view [deg]."""
    back: float = bounded(3.0, 0.0, 100.0)
    """m: camera distance behind the drone along its horizontal heading."""
    up: float = bounded(1.2, 0.0, 100.0)
    """m: camera height above the drone; the camera pitches down to look at the drone."""
    max_depth: float = bounded(40.0, 1.0, 1000.0)
    """m: depth of the darkest shade; farther is sky."""
    marker_px: int = bounded(2, 0, 32)
    """px: half-size of the drone's and the points' square markers."""
    backend: Backend = Backend.WARP
    """Renderer of the depth camera (``warp`` or the ``torch`` oracle)."""


def chase_pose_w(drone_pos_w: Tensor, drone_quat_w: Tensor, cfg: ChaseCfg) -> tuple[Tensor, Tensor]:
    """The chase camera's pose: ``back`` m behind along the heading, ``up`` m above, looking at the drone.

    Args:
        drone_pos_w: (N, 3) m, world frame.
        drone_quat_w: (N, 4) (w, x, y, z), body -> world.

    Returns:
        cam_pos_w: (N, 3) m, world frame; cam_quat_w: (N, 4) (w, x, y, z), camera (FLU) -> world.
    """
    x_b = quat_rotate(drone_quat_w, torch.tensor([1.0, 0.0, 0.0], device=drone_pos_w.device).expand_as(drone_pos_w))
    yaw = torch.atan2(x_b[:, 1], x_b[:, 0])
    heading = torch.stack((yaw.cos(), yaw.sin(), torch.zeros_like(yaw)), dim=-1)
    cam_pos = drone_pos_w - cfg.back * heading
    cam_pos[:, 2] += cfg.up
    pitch = torch.full_like(yaw, math.atan2(cfg.up, cfg.back))  # positive pitch = nose down
    return cam_pos, quat_from_euler(torch.zeros_like(yaw), pitch, yaw)


class ChaseCamera:
    """The chase view's renderer, kept between frames (one :class:`DepthCamera`: packed primitives,
    Warp buffers, threads); :meth:`close` releases it."""

    def __init__(self, cfg: ChaseCfg | None = None):
        self.cfg = cfg or ChaseCfg()
        c = self.cfg
        self._camera = DepthCamera(replace(CameraCfg(), width=c.width, height=c.height, hfov_deg=c.hfov_deg,
                                           max_depth=c.max_depth, backend=c.backend))

    def view(self, scene: Scene, drone_pos_w: Tensor, drone_quat_w: Tensor, marks_w: Tensor | None = None) -> Tensor:
        """Chase-view images of every env of ``scene``.

        Args:
            scene: N envs of primitives and ground.
            drone_pos_w: (N, 3) m, world frame.
            drone_quat_w: (N, 4) (w, x, y, z), body -> world.
            marks_w: (N, M, 3) m, world frame: extra points to mark (e.g. the next gates' centres), or None.

        Returns:
            (N, H, W, 3) uint8 RGB, row 0 at the top.
        """
        cfg = self.cfg
        n = scene.num_envs if isinstance(scene, Scene) else -1
        if marks_w is not None and (not isinstance(marks_w, Tensor) or marks_w.dim() != 3 or marks_w.shape[0] != n
                                    or marks_w.shape[2] != 3):
            raise DroneraceError(f"chase_view: marks_w must be a (N, M, 3) tensor for N = {n} envs")
        cam_pos, cam_quat = chase_pose_w(drone_pos_w.float(), drone_quat_w.float(), cfg)
        depth = self._camera.render(scene, cam_pos, cam_quat)[:, 0]  # (N, H, W) in [0, 1]; render checks shapes
        shade = (40 + 215 * (1 - depth) ** 2).round().to(torch.uint8)
        image = shade.unsqueeze(-1).expand(-1, -1, -1, 3).clone()
        image[depth >= 1] = torch.tensor(SKY_RGB, dtype=torch.uint8, device=image.device)
        focal = focal_px(cfg.width, cfg.hfov_deg)
        if marks_w is not None and marks_w.shape[1]:
            _draw_points(image, marks_w.float(), cam_pos, cam_quat, focal, cfg.marker_px, MARK_RGB)
        _draw_points(image, drone_pos_w.float().unsqueeze(1), cam_pos, cam_quat, focal, cfg.marker_px, DRONE_RGB)
        return image

    def close(self) -> None:
        self._camera.close()


def chase_view(scene: Scene, drone_pos_w: Tensor, drone_quat_w: Tensor, cfg: ChaseCfg | None = None,
               marks_w: Tensor | None = None) -> Tensor:
    """One chase-view frame per env (:meth:`ChaseCamera.view` of a camera built and released here)."""
    camera = ChaseCamera(cfg)
    try:
        return camera.view(scene, drone_pos_w, drone_quat_w, marks_w)
    finally:
        camera.close()


def next_gate_marks(wp_pos_w: Tensor, target: Tensor) -> Tensor:
    """The centres of each env's target waypoint and the one after it (clamped to the last waypoint).

    Args:
        wp_pos_w: (N, G, 3) m, world frame: waypoint centres.
        target: (N,) long: the target waypoint index.

    Returns:
        (N, 2, 3) m, world frame: the ``marks_w`` of :func:`chase_view`.
    """
    idx = torch.stack((target, target + 1), dim=1).clamp(max=wp_pos_w.shape[1] - 1)
    return wp_pos_w.gather(1, idx.unsqueeze(-1).expand(-1, -1, 3))


def beside_depth(image: Tensor, depth: Tensor) -> Tensor:
    """The chase view with a depth image to its right, scaled to its height by nearest neighbour.

    Args:
        image: (N, H, W, 3) uint8 RGB (:func:`chase_view`).
        depth: (N, 1, H_d, W_d) in [0, 1], min(depth / max_depth, 1) (the depth camera's output).

    Returns:
        (N, H, W + W', 3) uint8, the depth in grey (near = bright), W' = round(W_d * H / H_d).
    """
    height = image.shape[1]
    width = max(1, round(depth.shape[-1] * height / depth.shape[-2]))
    grey = F.interpolate(depth.float(), size=(height, width), mode="nearest")[:, 0]
    grey = ((1 - grey) * 255).round().to(torch.uint8).unsqueeze(-1).expand(-1, -1, -1, 3)
    return torch.cat((image, grey.to(image.device)), dim=2)


def _draw_points(image: Tensor, points_w: Tensor, cam_pos_w: Tensor, cam_quat_w: Tensor, focal: float,
                 half: int, rgb: tuple[int, int, int]) -> None:
    """Paint (N, M, 3) world points in front of the camera as (2 half + 1)-px squares into (N, H, W, 3)."""
    n, h, w, _ = image.shape
    m = points_w.shape[1]
    p_c = quat_rotate_inv(cam_quat_w.unsqueeze(1).expand(-1, m, -1).reshape(-1, 4),
                          (points_w - cam_pos_w.unsqueeze(1)).reshape(-1, 3)).view(n, m, 3)
    ahead = p_c[..., 0] > 1e-3
    x = p_c[..., 0].clamp_min(1e-3)
    col = torch.floor(0.5 * w - focal * p_c[..., 1] / x)  # pixel centres at i + 0.5 (pinhole.ray_dirs_c)
    row = torch.floor(0.5 * h - focal * p_c[..., 2] / x)
    rows = torch.arange(h, device=image.device).view(1, 1, h, 1)
    cols = torch.arange(w, device=image.device).view(1, 1, 1, w)
    inside = ((rows - row[..., None, None]).abs() <= half) & ((cols - col[..., None, None]).abs() <= half)
    mask = (inside & ahead[..., None, None]).any(dim=1)  # (N, H, W)
    image[mask] = torch.tensor(rgb, dtype=torch.uint8, device=image.device)
