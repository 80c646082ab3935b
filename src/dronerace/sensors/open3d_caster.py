"""Independent cross-check: Open3D's Embree ``RaycastingScene`` on tessellated copies of a scene.

Used by the tests and the render benchmark, never by the env (it needs the optional ``open3d``
package and builds its meshes with a Python loop over envs). All envs go into one Embree
scene, env e shifted by ``ENV_SPACING`` m on a square grid, so one ``cast_rays`` call serves
every ray: a ray that leaves its own env can only reach another env beyond
``ENV_SPACING - 2 * ENV_EXTENT`` m, which is clipped to 1 like any depth past ``max_depth``.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from dronerace.errors import DroneraceError
from dronerace.sensors.config import CameraCfg
from dronerace.sensors.pinhole import focal_px, ray_dirs_c
from dronerace.sensors.tessellate import tessellate_env
from dronerace.sim.frames import quat_normalize, quat_to_rotmat
from dronerace.world.scene import Scene

ENV_SPACING = 400.0
"""m between neighbouring env origins in the shared Embree scene."""
ENV_EXTENT = 100.0
"""m: every primitive and camera must lie within this distance of its env origin (x, y)."""


class Open3DCaster:
    """One Embree scene holding every env, built once; :meth:`render` casts the pixel rays."""

    def __init__(self, scene: Scene, segments: int = 32):
        import open3d as o3d  # optional dependency (the `bench` extra)

        self._o3d = o3d
        n = scene.num_envs
        side = math.ceil(math.sqrt(n))
        idx = torch.arange(n)
        self._offset = torch.stack((idx % side, idx // side, torch.zeros(n)), -1).float() * ENV_SPACING
        cpu = scene.to("cpu")
        reach = (cpu.pos_w[..., :2].abs() + cpu.size.norm(dim=-1, keepdim=True))[cpu.active]
        if reach.numel() and float(reach.max()) > ENV_EXTENT:
            raise DroneraceError(f"Open3DCaster: primitives reach beyond {ENV_EXTENT} m of the env origin")
        self._rc = o3d.t.geometry.RaycastingScene()
        self.num_triangles = 0
        for env in range(n):
            verts, tris = tessellate_env(cpu, env, segments, ground_half_extent=ENV_EXTENT)
            if tris.shape[0]:
                verts = verts + self._offset[env]
                self._rc.add_triangles(o3d.core.Tensor(verts.numpy()),
                                       o3d.core.Tensor(tris.numpy().astype("uint32")))
            self.num_triangles += tris.shape[0]

    def render(self, cam_pos_w: Tensor, cam_quat_w: Tensor, cfg: CameraCfg) -> Tensor:
        """Normalised planar depth like :func:`render_depth`, (N, 1, H, W) float32 on the CPU."""
        if cfg.max_depth >= ENV_SPACING - 2 * ENV_EXTENT:
            raise DroneraceError(f"Open3DCaster: max_depth must stay below {ENV_SPACING - 2 * ENV_EXTENT} m")
        dirs = ray_dirs_c(cfg.width, cfg.height, focal_px(cfg.width, cfg.hfov_deg)).reshape(-1, 3)
        rot = quat_to_rotmat(quat_normalize(cam_quat_w.float().cpu()))
        n, r = rot.shape[0], dirs.shape[0]
        d = torch.einsum("nij,rj->nri", rot, dirs)  # x_c = 1, so Embree's t_hit = planar depth
        o = (cam_pos_w.float().cpu() + self._offset).unsqueeze(1).expand(n, r, 3)
        rays = torch.cat((o, d), dim=-1).reshape(-1, 6).contiguous()
        t = torch.from_numpy(self._rc.cast_rays(self._o3d.core.Tensor(rays.numpy()))["t_hit"].numpy())
        depth = t.reshape(n, 1, cfg.height, cfg.width)
        return (depth / cfg.max_depth).clamp_max(1.0)
