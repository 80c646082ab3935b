"""The depth camera: ``render_depth`` and the stateful :class:`DepthCamera` an env keeps.

Output: (N, 1, H, W) float32, ``min(planar_depth / max_depth, 1)``; misses are 1. Planar
depth is measured along the optical axis (camera x), not along the ray. There is no near
plane: a surface at any ``t >= 0`` is seen, and a camera inside a solid (or below the ground)
reads 0. Camera model and frames: :mod:`dronerace.sensors.pinhole`.

Scene changes reach a :class:`DepthCamera` explicitly: the env calls
``scene_changed(env_ids)`` (or passes ``changed_env_ids`` to :meth:`DepthCamera.render`) after it
moved, added or hid primitives of those envs. A different :class:`Scene` object, or one with
another N, P or device, triggers a full rebuild by itself. In-place edits that are not announced
are not seen by the Warp backend (the ground height is read every frame and needs no notice).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import torch
import torch.nn.functional as F
from torch import Tensor

from dronerace.cfg import to_dict, update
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
    """Validate a directly constructed config against the field ranges (raises ConfigError)."""
    if not isinstance(cfg, CameraCfg):
        raise DroneraceError(f"camera: cfg must be a CameraCfg, got {type(cfg).__name__}")
    return update(CameraCfg(), to_dict(cfg), "CameraCfg")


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
    scene object or layout, or for the envs announced via :meth:`scene_changed`.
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
        self._changed: list[Tensor] = []

    def scene_changed(self, env_ids: Tensor | None = None) -> None:
        """Announce that the primitives of ``env_ids`` ((K,) long; None = all envs) changed."""
        if env_ids is None:
            self._layout = None
            return
        if not isinstance(env_ids, Tensor) or env_ids.dim() != 1 or env_ids.dtype.is_floating_point:
            raise DroneraceError("camera: env_ids must be a 1-D integer tensor of env indices")
        self._changed.append(env_ids.long())

    def render(self, scene: Scene, cam_pos_w: Tensor, cam_quat_w: Tensor,
               changed_env_ids: Tensor | None = None) -> Tensor:
        """Normalised depth, (N, 1, H, W) float32; see :func:`render_depth`."""
        _check_pose(scene, cam_pos_w, cam_quat_w)
        if changed_env_ids is not None:
            self.scene_changed(changed_env_ids)
        device = cam_pos_w.device
        if self._dirs is None or self._dirs.device != device:
            self._dirs = ray_dirs_c(self._size[1], self._size[0], self._focal, device)
        cam_rot_w = quat_to_rotmat(quat_normalize(cam_quat_w.float()))
        if self.cfg.backend is Backend.TORCH:
            self._changed = []  # the oracle re-packs the whole scene every call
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
            self._scene, self._layout, self._changed = scene, layout, []
            return
        if not self._changed:
            return
        env_ids = torch.cat(self._changed).to(scene.device).unique()
        self._changed = []
        if bool(((env_ids < 0) | (env_ids >= scene.num_envs)).any()):
            raise DroneraceError(f"camera: changed env ids must lie in [0, {scene.num_envs})")
        sub = _padded(scene.select(env_ids))
        check_scene(sub)
        self._warp.update(env_ids, pack_prims(sub))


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
