"""The one geometry representation: a batched, padded set of primitives per env, plus the ground.

The renderer, the collision and distance queries, the track files and the plots all read a
:class:`Scene`; no module keeps its own copy of the obstacles. Frames and quaternion order are
defined in :mod:`dronerace.sim.frames`.

Primitive conventions (local frame of each primitive, centred at ``pos_w``):

* ``BOX``: ``size`` = half-extents (hx, hy, hz) along local x, y, z.
* ``CAPSULE``: ``size`` = (radius, half-length of the axis segment along local z, 0); the
  total length is ``2 * half_length + 2 * radius``.
* ``CYLINDER``: ``size`` = (radius, half-height along local z, 0); flat caps.
* ``SPHERE``: ``size`` = (radius, 0, 0).

The ground is the half-space ``z <= ground_z`` (its top surface at ``ground_z``); an env
without ground has ``ground_z = -inf``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field, replace

import torch
from torch import Tensor

from dronerace.world._geom import norm3
from dronerace.world.edits import EditLog


class Kind(enum.IntEnum):
    """Primitive type stored in :attr:`Scene.kind`."""

    BOX = 0
    CAPSULE = 1
    CYLINDER = 2
    SPHERE = 3


class Tag(enum.IntEnum):
    """What a primitive belongs to, for crash reports and plot colours (not used by geometry)."""

    GATE = 0
    """Gate bar or gate frame."""
    TREE = 1
    WALL = 2
    ORBIT = 3
    """Orbiting obstacle of the obstacle manager."""
    TRACK = 4
    """Obstacle placed by a track file."""


@dataclass
class Scene:
    """Per-env primitives. Padding slots and hidden obstacles have ``active = False``.

    Change a scene in place only through :meth:`assign`: it records the envs in :attr:`edits`,
    which is how the renderer's cache learns what to re-pack. (The ground height is read afresh by
    every query and needs no record.)
    """

    kind: Tensor
    """(N, P) int64, a :class:`Kind`."""
    pos_w: Tensor
    """(N, P, 3) m, world frame: primitive centre."""
    quat_w: Tensor
    """(N, P, 4) (w, x, y, z), primitive -> world."""
    size: Tensor
    """(N, P, 3) m, see the module docstring for each kind."""
    active: Tensor
    """(N, P) bool: the primitive exists (is rendered and collides)."""
    tag: Tensor
    """(N, P) int64, a :class:`Tag`."""
    ground_z: Tensor
    """(N,) m, world frame: height of the ground's top surface, -inf for no ground."""
    edits: EditLog = field(default_factory=EditLog, init=False, repr=False, compare=False)
    """The envs changed in place since the scene was built (a new scene starts a fresh log)."""
    _radius: tuple[int, Tensor] | None = field(default=None, init=False, repr=False, compare=False)

    def bounding_radius(self) -> Tensor:
        """Radius of each primitive's bounding sphere about its centre. Returns (N, P) m.

        Cached until the next :meth:`assign` (the broad phase of every collision query reads it).
        """
        if self._radius is None or self._radius[0] != self.edits.version:
            x, y, _ = self.size.unbind(-1)
            radius = torch.where(self.kind == Kind.BOX, norm3(self.size),
                                 torch.where(self.kind == Kind.CAPSULE, x + y,
                                             torch.where(self.kind == Kind.CYLINDER, (x * x + y * y).sqrt(), x)))
            self._radius = (self.edits.version, radius)
        return self._radius[1]

    @property
    def num_envs(self) -> int:
        return self.kind.shape[0]

    @property
    def num_prims(self) -> int:
        return self.kind.shape[1]

    @property
    def device(self) -> torch.device:
        return self.pos_w.device

    @staticmethod
    def empty(num_envs: int, num_prims: int, device: torch.device | str = "cpu") -> Scene:
        """A scene of ``num_prims`` inactive slots per env and no ground."""
        n, p = num_envs, num_prims
        quat = torch.zeros(n, p, 4, device=device)
        quat[..., 0] = 1.0
        return Scene(
            kind=torch.zeros(n, p, dtype=torch.long, device=device),
            pos_w=torch.zeros(n, p, 3, device=device),
            quat_w=quat,
            size=torch.zeros(n, p, 3, device=device),
            active=torch.zeros(n, p, dtype=torch.bool, device=device),
            tag=torch.zeros(n, p, dtype=torch.long, device=device),
            ground_z=torch.full((n,), float("-inf"), device=device),
        )

    @staticmethod
    def cat(scenes: list[Scene]) -> Scene:
        """Concatenate scenes of the same N along the primitive axis (ground from the first)."""
        first = scenes[0]
        return Scene(
            kind=torch.cat([s.kind for s in scenes], 1),
            pos_w=torch.cat([s.pos_w for s in scenes], 1),
            quat_w=torch.cat([s.quat_w for s in scenes], 1),
            size=torch.cat([s.size for s in scenes], 1),
            active=torch.cat([s.active for s in scenes], 1),
            tag=torch.cat([s.tag for s in scenes], 1),
            ground_z=first.ground_z.clone(),
        )

    def select(self, env_ids: Tensor) -> Scene:
        """The sub-scene of some envs (a copy). env_ids: (K,) long."""
        return Scene(
            kind=self.kind[env_ids], pos_w=self.pos_w[env_ids], quat_w=self.quat_w[env_ids],
            size=self.size[env_ids], active=self.active[env_ids], tag=self.tag[env_ids],
            ground_z=self.ground_z[env_ids],
        )

    def gather(self, slots: Tensor) -> Scene:
        """Per env, the primitives of the given slots (a copy, same N). slots: (N, C) long."""
        def pick(x: Tensor) -> Tensor:
            return x.gather(1, slots.view(*slots.shape, *([1] * (x.dim() - 2))).expand(*slots.shape, *x.shape[2:]))
        return Scene(kind=pick(self.kind), pos_w=pick(self.pos_w), quat_w=pick(self.quat_w), size=pick(self.size),
                     active=pick(self.active), tag=pick(self.tag), ground_z=self.ground_z.clone())

    def assign(self, env_ids: Tensor, other: Scene) -> None:
        """Overwrite the envs ``env_ids`` with ``other`` (same P) in place; other envs are untouched."""
        for name in ("kind", "pos_w", "quat_w", "size", "active", "tag", "ground_z"):
            getattr(self, name)[env_ids] = getattr(other, name).to(self.device)
        self.edits.record(env_ids)

    def to(self, device: torch.device | str) -> Scene:
        return replace(self, **{k: getattr(self, k).to(device) for k in
                                ("kind", "pos_w", "quat_w", "size", "active", "tag", "ground_z")})
