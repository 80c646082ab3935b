"""Left-right mirror symmetry of the racing POMDP, for symmetric data augmentation in PPO.

Mirroring the world in its xz-plane (y -> -y) and the drone's body in its own xz-plane (FLU: left
<-> right) maps every state, observation and action of the racing task to another valid one with
the same reward: the Quad-X airframe, the camera (its pixel grid is symmetric about the optical
axis) and the random track generator are all left-right symmetric. A policy trained on a
symmetric distribution can still fly a left turn differently from its mirror image, and it does:
the shipped policy finishes ``rmua`` without obstacles 64 % of the time and the mirrored track
100 % (docs/recipes.md, *Left and right*). PPO with ``ppo.mirror_augment`` learns from every
sample and its mirror image (Mittal et al., "Symmetry Considerations for Learning Task Symmetric
Robot Policies", ICRA 2024).

Every group's mirror is a signed permutation of its entries (:class:`SignedPermutation`):

* ``state`` (18): relative position, y-component negated; body axes x_B, z_B in world, y-component
  negated, and y_B = (x, y, z) -> (-x, y, -z) (the body's left axis becomes its right one, seen
  from the mirrored world); world velocity, y negated; body rates (FLU), roll and yaw negated.
* ``waypoints`` (2 x 17): the cosine stays; the corners, in the order (+y,+z), (-y,+z), (-y,-z),
  (+y,-z) of the gate frame, swap left with right (order 1, 0, 3, 2) in the distances and in the
  body-frame unit vectors, whose y-component is negated.
* ``last_action`` and actions (AETR): aileron (roll rate) and rudder (yaw rate) negated.
* ``latent`` of the ``flat`` depth features (H x W nearness, row-major): columns reversed. A DCE
  latent has no such map, so mirroring refuses it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from tensordict import TensorDict
from torch import Tensor

from dronerace.env.observations import ACTION_DIM, NUM_OBS_WAYPOINTS, STATE_DIM, WAYPOINT_DIM
from dronerace.errors import ConfigError
from dronerace.learn.encoded_env import LATENT

_STATE_SIGN = (1, -1, 1,  # position relative to the spawn
               1, -1, 1, -1, 1, -1, 1, -1, 1,  # body axes x_B, y_B, z_B in world
               1, -1, 1,  # world velocity
               -1, 1, -1)  # body rates (roll, pitch, yaw)
ACTION_SIGN = (-1, 1, 1, -1)
"""AETR: aileron (roll rate) and rudder (yaw rate) change sign in the mirror."""
_CORNER_SWAP = (1, 0, 3, 2)
"""Gate corners (+y,+z), (-y,+z), (-y,-z), (+y,-z): each trades places with its mirror image."""


@dataclass(frozen=True)
class SignedPermutation:
    """x -> x[..., index] * sign on the last dimension; an involution for every mirror here."""

    index: Tensor
    """(D,) long."""
    sign: Tensor
    """(D,) float, +-1."""

    def __call__(self, x: Tensor) -> Tensor:
        return x[..., self.index.to(x.device)] * self.sign.to(x.device, x.dtype)

    @staticmethod
    def of(index: Sequence[int], sign: Sequence[float]) -> SignedPermutation:
        return SignedPermutation(torch.tensor(list(index), dtype=torch.long),
                                 torch.tensor(list(sign), dtype=torch.float32))


def _waypoint_mirror() -> tuple[list[int], list[float]]:
    """Index and sign of one 17-value waypoint block: [cosine, 4 distances, 4 x 3 unit vectors]."""
    index, sign = [0], [1.0]
    index += [1 + c for c in _CORNER_SWAP]
    sign += [1.0] * 4
    for c in _CORNER_SWAP:
        index += [5 + 3 * c + k for k in range(3)]
        sign += [1.0, -1.0, 1.0]
    return index, sign


def state_mirror() -> SignedPermutation:
    """The mirror of the 18-d drone state."""
    return SignedPermutation.of(range(STATE_DIM), _STATE_SIGN)


def waypoints_mirror() -> SignedPermutation:
    """The mirror of the waypoint group (two 17-value blocks)."""
    index, sign = [], []
    block_index, block_sign = _waypoint_mirror()
    for b in range(NUM_OBS_WAYPOINTS):
        index += [b * WAYPOINT_DIM + i for i in block_index]
        sign += block_sign
    return SignedPermutation.of(index, sign)


def action_mirror() -> SignedPermutation:
    """The mirror of an AETR action (and of the ``last_action`` group)."""
    return SignedPermutation.of(range(ACTION_DIM), ACTION_SIGN)


def flat_depth_mirror(height: int, width: int) -> SignedPermutation:
    """The mirror of a row-major H x W image flattened to H * W values: each row reversed."""
    index = [r * width + (width - 1 - c) for r in range(height) for c in range(width)]
    return SignedPermutation.of(index, [1.0] * (height * width))


class ObservationMirror:
    """Mirrors the observation groups a policy reads (and the actions), one map per group."""

    def __init__(self, groups: Sequence[str], depth_resolution: tuple[int, int] | None) -> None:
        """Args:
            groups: the groups to mirror, e.g. the actor's.
            depth_resolution: (H, W) px of the ``flat`` depth features behind the ``latent`` group, or
                None when the latent is not a flat depth image (then a ``latent`` group is refused).

        Raises:
            ConfigError: a group with no mirror (the DCE latent, the privileged groups).
        """
        maps = {"state": state_mirror(), "waypoints": waypoints_mirror(), "last_action": action_mirror()}
        if depth_resolution is not None:
            maps[LATENT] = flat_depth_mirror(*depth_resolution)
        unknown = [g for g in groups if g not in maps]
        if unknown:
            raise ConfigError(f"ppo.mirror_augment: no mirror image of the observation group(s) {unknown} "
                              f"(mirrorable: {sorted(maps)}; the latent only for encoder.kind flat)")
        self.groups = list(groups)
        self.maps = {g: maps[g] for g in self.groups}
        self.actions = action_mirror()

    def observations(self, obs: TensorDict) -> TensorDict:
        """The mirror image of ``obs``'s groups :attr:`groups` (other groups are left out)."""
        return TensorDict({g: self.maps[g](obs[g]) for g in self.groups}, batch_size=obs.batch_size)
