"""Waypoints: finite rectangles the drone must pass through, one batch of G per env (paper §III-A).

The waypoint frame ``_g`` sits at the rectangle centre: x is the pass-through normal (the valid
direction), y the width axis, z the height axis. Frames and quaternion order: :mod:`dronerace.sim.frames`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import torch
from torch import Tensor

from dronerace.sim.frames import quat_rotate
from dronerace.world.edits import EditLog

_FIELDS = ("pos_w", "quat_w", "width", "height", "gate")

CORNER_SIGNS = ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0))
"""(y, z) signs of the four corners in the waypoint frame: upper-left, upper-right, lower-right,
lower-left as seen by a drone flying along +x (the original's corner order)."""


@dataclass
class Waypoints:
    """G waypoints per env. Change them in place only through :meth:`assign` (it records the envs
    in :attr:`edits`, which derived caches such as the env's gate corners follow)."""

    pos_w: Tensor
    """(N, G, 3) m, world frame: rectangle centre."""
    quat_w: Tensor
    """(N, G, 4) (w, x, y, z), waypoint -> world."""
    width: Tensor
    """(N, G) m: extent of the pass-through region along the waypoint y-axis."""
    height: Tensor
    """(N, G) m: extent along the waypoint z-axis."""
    gate: Tensor
    """(N, G) bool: physical bars surround the waypoint."""
    edits: EditLog = field(default_factory=EditLog, init=False, repr=False, compare=False)
    """The envs changed in place since the waypoints were built."""

    @property
    def num_envs(self) -> int:
        return self.pos_w.shape[0]

    @property
    def num_waypoints(self) -> int:
        return self.pos_w.shape[1]

    @property
    def device(self) -> torch.device:
        return self.pos_w.device

    def normal_w(self) -> Tensor:
        """Pass-through normals (waypoint x-axes). Returns (N, G, 3), world frame."""
        return quat_rotate(self.quat_w, self.pos_w.new_tensor((1.0, 0.0, 0.0)).expand_as(self.pos_w))

    def corners_w(self) -> Tensor:
        """Rectangle corners in the order of :data:`CORNER_SIGNS`. Returns (N, G, 4, 3) m, world frame."""
        signs = self.pos_w.new_tensor(CORNER_SIGNS)  # (4, 2)
        half = torch.stack((self.width, self.height), -1).unsqueeze(-2) * 0.5  # (N, G, 1, 2)
        yz = signs * half  # (N, G, 4, 2)
        local = torch.cat((torch.zeros_like(yz[..., :1]), yz), -1)  # (N, G, 4, 3)
        q = self.quat_w.unsqueeze(-2).expand(local.shape[:-1] + (4,))
        return self.pos_w.unsqueeze(-2) + quat_rotate(q, local)

    def select(self, env_ids: Tensor) -> Waypoints:
        """The waypoints of some envs (a copy). env_ids: (K,) long."""
        return Waypoints(**{k: getattr(self, k)[env_ids] for k in _FIELDS})

    def assign(self, env_ids: Tensor, other: Waypoints) -> None:
        """Overwrite the envs ``env_ids`` with ``other`` (same G) in place; other envs are untouched."""
        if other.num_waypoints != self.num_waypoints:
            raise ValueError(f"assign: {other.num_waypoints} waypoints into a batch of {self.num_waypoints}")
        for name in _FIELDS:
            getattr(self, name)[env_ids] = getattr(other, name).to(self.device)
        self.edits.record(env_ids)

    def to(self, device: torch.device | str) -> Waypoints:
        return replace(self, **{k: getattr(self, k).to(device) for k in _FIELDS})

    def append_dummy(self, dist: float) -> Waypoints:
        """A copy with one gate-less waypoint ``dist`` m beyond the last one along its x-axis.

        The appended waypoint copies the last one's attitude and size (original §14.1: full tracks
        give the policy a "next-next" waypoint after the finish gate).
        """
        last = slice(-1, None)
        pos = self.pos_w[:, last] + dist * self.normal_w()[:, last]
        return Waypoints(
            pos_w=torch.cat((self.pos_w, pos), 1),
            quat_w=torch.cat((self.quat_w, self.quat_w[:, last]), 1),
            width=torch.cat((self.width, self.width[:, last]), 1),
            height=torch.cat((self.height, self.height[:, last]), 1),
            gate=torch.cat((self.gate, torch.zeros_like(self.gate[:, last])), 1),
        )
