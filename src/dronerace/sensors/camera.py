"""The depth camera: ``render_depth`` and the stateful :class:`DepthCamera` an env keeps.

Output: (N, 1, H, W) float32, ``min(planar_depth / max_depth, 1)``; misses are 1. Planar
depth is measured along the optical axis (camera x), not along the ray. There is no near
plane: a surface at any ``t >= 0`` is seen, and a camera inside a solid (or below the ground)
reads 0. Camera model and frames: :mod:`dronerace.sensors.pinhole`.

Scene changes reach a :class:`DepthCamera` through the scene itself: :meth:`Scene.assign` records
the envs it overwrote in ``scene.edits`` (:mod:`dronerace.world.edits`), and the camera re-packs
exactly those envs before its next frame. A different :class:`Scene` object, or one with another
N, P or device, triggers a full rebuild. Edits of the scene's tensors that bypass ``assign`` are
not seen by the Warp backend (the ground height is read every frame and needs no record).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import torch
import torch.nn.functional as F
from torch import Tensor

from dronerace.errors import DroneraceError
from dronerace.sensors.config import Backend, CameraCfg
from dronerace.sensors.depth_torch import render_torch
from dronerace.sensors.pinhole import focal_px, ray_dirs_c
from dronerace.sensors.prims import check_scene, pack_prims
from dronerace.sim.frames import quat_normalize, quat_to_rotmat
from dronerace.world.scene import Scene

if TYPE_CHECKING:
    from dronerace.sensors.depth_warp import WarpDepth


def check_cfg(cfg: CameraCfg) -> CameraCfg:
    """Validate a config again (it may have been edited after it was built; raises ConfigError)."""
    if not isinstance(cfg, CameraCfg):
        raise DroneraceError(f"camera: cfg must be a CameraCfg, got {type(cfg).__name__}")
    return dataclasses.replace(cfg)  # a copy, checked by its __post_init__


def render_depth(scene: Scene, cam_pos_w: Tensor, cam_quat_w: Tensor, cfg: CameraCfg) -> Tensor:
    """Normalised depth images of every env (builds and drops the renderer state each call).

    Args:
        scene: N envs of primitives and ground.
        cam_pos_w: (N, 3) m, world frame.
        cam_quat_w: (N, 4) (w, x, y, z), camera -> world (camera frame FLU, x = optical axis).
        cfg: camera config; ``cfg.backend`` picks the renderer.

    Returns:
        (N, 1, H, W) float32 in [0, 1], min(planar depth / max_depth, 1), misses 1.
    """
    camera = DepthCamera(cfg)
    try:
        return camera.render(scene, cam_pos_w, cam_quat_w)
    finally:
        camera.close()


class DepthCamera:
    """Renders a scene every step; keeps the packed primitives and Warp buffers between calls.

    The primitives are (re)packed only when the scene changed: on the first call, for a new
    scene object or layout, or for the envs its :attr:`Scene.edits` log names since the last pack.
    """

    def __init__(self, cfg: CameraCfg):
        self.cfg = check_cfg(cfg)
        k = self.cfg.supersample
        self._size = (self.cfg.height * k, self.cfg.width * k)
        self._focal = focal_px(self.cfg.width * k, self.cfg.hfov_deg)
        self._dirs: Tensor | None = None
        self._scene: Scene | None = None  # held so that its id() cannot be reused by a new scene
        self._layout: tuple | None = None
        self._warp: WarpDepth | None = None
        self._version = 0  # the scene's edits.version the packed primitives reflect

    def render(self, scene: Scene, cam_pos_w: Tensor, cam_quat_w: Tensor) -> Tensor:
        """Normalised depth, (N, 1, H, W) float32; see :func:`render_depth`."""
        _check_pose(scene, cam_pos_w, cam_quat_w)
        device = cam_pos_w.device
        if self._dirs is None or self._dirs.device != device:
            self._dirs = ray_dirs_c(self._size[1], self._size[0], self._focal, device)
        cam_rot_w = quat_to_rotmat(quat_normalize(cam_quat_w.float()))
        if self.cfg.backend is Backend.TORCH:
            check_scene(scene)
            depth = render_torch(pack_prims(_padded(scene)), max(scene.num_prims, 1), scene.ground_z,
                                 cam_pos_w.float(), cam_rot_w, self._dirs, self.cfg.max_depth,
                                 self.cfg.torch_chunk)
        else:
            self._sync_scene(scene)
            depth = self._warp.render(scene.ground_z, cam_pos_w.float(), cam_rot_w, self._dirs,
                                      self.cfg.max_depth)
        depth = (depth / self.cfg.max_depth).clamp_max(1.0).unsqueeze(1)
        k = self.cfg.supersample
        # min-pool: a thin obstacle seen by any sub-ray survives the downsampling
        return depth if k == 1 else -F.max_pool2d(-depth, k)

    def close(self) -> None:
        """Release the worker threads (the object can still render afterwards)."""
        if self._warp is not None:
            self._warp.close()
            self._warp = None
            self._layout = None

    def _sync_scene(self, scene: Scene) -> None:
        """Bring the Warp state up to date with ``scene``: full build or per-env update."""
        from dronerace.sensors.depth_warp import WarpDepth  # Warp is only needed by this backend

        layout = (id(scene), scene.num_envs, scene.num_prims, scene.device)
        if self._warp is None or layout != self._layout:
            check_scene(scene)
            if self._warp is not None:
                self._warp.close()
            padded = _padded(scene)
            self._warp = WarpDepth(pack_prims(padded), scene.num_envs, padded.num_prims, scene.device,
                                   self.cfg.cpu_threads)
            self._scene, self._layout, self._version = scene, layout, scene.edits.version
            return
        if scene.edits.version == self._version:
            return
        env_ids = scene.edits.changed_since(self._version)
        if env_ids is None:  # older than the log: re-pack every env
            env_ids = torch.arange(scene.num_envs)
        env_ids = env_ids.to(scene.device)
        sub = _padded(scene.select(env_ids))
        check_scene(sub)
        self._warp.update(env_ids, pack_prims(sub))
        self._version = scene.edits.version


def _padded(scene: Scene) -> Scene:
    """The scene with one inactive slot if it has none (the kernels index P >= 1 slots per env)."""
    if scene.num_prims:
        return scene
    return dataclasses.replace(Scene.cat([Scene.empty(scene.num_envs, 1, scene.device), scene]),
                               ground_z=scene.ground_z)


def _check_pose(scene: Scene, cam_pos_w: Tensor, cam_quat_w: Tensor) -> None:
    """Raise a DroneraceError for camera poses that do not match the scene (no host sync)."""
    if not isinstance(scene, Scene):
        raise DroneraceError(f"render: scene must be a dronerace Scene, got {type(scene).__name__}")
    n = scene.num_envs
    for name, t, last in (("cam_pos_w", cam_pos_w, 3), ("cam_quat_w", cam_quat_w, 4)):
        if not isinstance(t, Tensor):
            raise DroneraceError(f"render: {name} must be a torch tensor, got {type(t).__name__}")
        if tuple(t.shape) != (n, last):
            raise DroneraceError(f"render: {name} has shape {tuple(t.shape)}, expected ({n}, {last}) "
                                 f"for a scene of {n} envs")
        if not t.dtype.is_floating_point:
            raise DroneraceError(f"render: {name} must be a float tensor, got {t.dtype}")
        if t.device != scene.device:
            raise DroneraceError(f"render: {name} is on {t.device} but the scene is on {scene.device}")
