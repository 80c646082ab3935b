"""A world: the waypoints to fly, the scene of solid primitives, and the out-of-bounds box, per env."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.sim.frames import mirror_y, quat_mirror_y
from dronerace.world.scene import Scene
from dronerace.world.waypoints import Waypoints


@dataclass
class World:
    """Everything the env needs about one track per env; built by ``random_world`` or ``TrackSpec.to_world``."""

    waypoints: Waypoints
    """G waypoints per env."""
    scene: Scene
    """Gate bars / frames and obstacles (P primitives per env) and the ground."""
    bounds_lo_w: Tensor
    """(N, 3) m, world frame: lower corner of the virtual walls (leaving the box is a crash)."""
    bounds_hi_w: Tensor
    """(N, 3) m, world frame: upper corner of the virtual walls."""
    obstacle_free_radius: Tensor
    """(N, G) m: radius of each waypoint's obstacle-free sphere (the drone may spawn inside the first)."""
    kind: Tensor
    """(N,) long :class:`~dronerace.world.kind_config.SegmentKind` of each env's segment chain, as the
    generator drew it (``PAPER`` = 0: the paper's segments, every env with the kinds off and every env
    of a track file), so the training log can tell the kinds apart."""

    @property
    def num_envs(self) -> int:
        return self.bounds_lo_w.shape[0]

    @property
    def device(self) -> torch.device:
        return self.bounds_lo_w.device

    def select(self, env_ids: Tensor) -> World:
        """The worlds of some envs (a copy). env_ids: (K,) long."""
        return World(
            waypoints=self.waypoints.select(env_ids), scene=self.scene.select(env_ids),
            bounds_lo_w=self.bounds_lo_w[env_ids], bounds_hi_w=self.bounds_hi_w[env_ids],
            obstacle_free_radius=self.obstacle_free_radius[env_ids], kind=self.kind[env_ids],
        )

    def assign(self, env_ids: Tensor, other: World) -> None:
        """Overwrite the envs ``env_ids`` with ``other`` (same G and P) in place; other envs are untouched."""
        if other.scene.num_prims != self.scene.num_prims:
            raise ValueError(f"assign: a scene of {other.scene.num_prims} primitives into {self.scene.num_prims}")
        self.waypoints.assign(env_ids, other.waypoints)
        self.scene.assign(env_ids, other.scene)
        self.bounds_lo_w[env_ids] = other.bounds_lo_w.to(self.device)
        self.bounds_hi_w[env_ids] = other.bounds_hi_w.to(self.device)
        self.obstacle_free_radius[env_ids] = other.obstacle_free_radius.to(self.device)
        self.kind[env_ids] = other.kind.to(self.device)

    def mirrored(self) -> World:
        """The mirror image in the world xz-plane (y -> -y; a copy): every primitive kind here
        (box, capsule, cylinder, sphere) is symmetric in its own xz-plane, so mirroring its centre
        and attitude mirrors its shape, and a gate's corners stay a gate's corners."""
        wp, sc = self.waypoints, self.scene
        lo, hi = self.bounds_lo_w, self.bounds_hi_w
        return World(
            waypoints=Waypoints(pos_w=mirror_y(wp.pos_w), quat_w=quat_mirror_y(wp.quat_w), width=wp.width.clone(),
                                height=wp.height.clone(), gate=wp.gate.clone()),
            scene=Scene(kind=sc.kind.clone(), pos_w=mirror_y(sc.pos_w), quat_w=quat_mirror_y(sc.quat_w),
                        size=sc.size.clone(), active=sc.active.clone(), tag=sc.tag.clone(),
                        ground_z=sc.ground_z.clone()),
            bounds_lo_w=torch.stack((lo[:, 0], -hi[:, 1], lo[:, 2]), -1),
            bounds_hi_w=torch.stack((hi[:, 0], -lo[:, 1], hi[:, 2]), -1),
            obstacle_free_radius=self.obstacle_free_radius.clone(), kind=self.kind.clone(),
        )

    def to(self, device: torch.device | str) -> World:
        return World(
            waypoints=self.waypoints.to(device), scene=self.scene.to(device),
            bounds_lo_w=self.bounds_lo_w.to(device), bounds_hi_w=self.bounds_hi_w.to(device),
            obstacle_free_radius=self.obstacle_free_radius.to(device), kind=self.kind.to(device),
        )
