"""``EnvState``: the per-env mutable state of a :class:`~dronerace.env.racing_env.RacingEnv`
besides the drone (``Quadrotor.state``) and its world (``World``).

Everything here changes with the episode (spawn, target, sums) or with ``randomize`` (camera
mount). Only the env's step, resets and randomization write it; the scripted pilot and the
Gymnasium renderer read ``target``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.env.observations import ACTION_DIM
from dronerace.env.rewards import TERMS


@dataclass
class EnvState:
    """N envs' episode bookkeeping and camera mounts."""

    episode_length_buf: Tensor
    """(N,) long: steps taken in the current episode."""
    spawn_pos_w: Tensor
    """(N, 3) m, world frame: where the current episode started (the state observation's origin)."""
    target: Tensor
    """(N,) long: index of the next waypoint to pass (1 at spawn; ``num_tracked`` = finished)."""
    target_dist: Tensor
    """(N,) m: drone centre to the target waypoint centre after the previous step (progress reward)."""
    last_action: Tensor
    """(N, 4) AETR in [-1, 1]: the action applied in the previous step (the random initial command
    after a reset)."""
    episode_sums: dict[str, Tensor]
    """reward term name -> (N,): the weighted term summed over the current episode."""
    spawn_fallbacks: Tensor
    """(N,) long: resets whose spawn collided on every draw and fell back to waypoint 0's centre."""
    mount_pos_b: Tensor
    """(N, 3) m, body frame (FLU): camera position on the drone."""
    mount_tilt: Tensor
    """(N,) rad: up-tilt of the camera's optical axis."""

    @classmethod
    def zeros(cls, num_envs: int, mount_pos_b: Tensor, mount_tilt: Tensor) -> EnvState:
        """A state before the first reset (target 1, everything else 0) with the given mounts."""
        n, dev = num_envs, mount_pos_b.device
        return cls(episode_length_buf=torch.zeros(n, dtype=torch.long, device=dev),
                   spawn_pos_w=torch.zeros(n, 3, device=dev), target=torch.ones(n, dtype=torch.long, device=dev),
                   target_dist=torch.zeros(n, device=dev), last_action=torch.zeros(n, ACTION_DIM, device=dev),
                   episode_sums={name: torch.zeros(n, device=dev) for name in TERMS},
                   spawn_fallbacks=torch.zeros(n, dtype=torch.long, device=dev),
                   mount_pos_b=mount_pos_b, mount_tilt=mount_tilt)

    def begin_episode(self, ids: Tensor, spawn_pos_w: Tensor, target_dist: Tensor, action: Tensor) -> None:
        """Start a new episode in envs ``ids`` ((K,) long): target waypoint 1, zero length and sums.

        Args:
            spawn_pos_w: (K, 3) m, world frame.
            target_dist: (K,) m, spawn to waypoint 1's centre.
            action: (K, 4) AETR, the initial command.
        """
        self.spawn_pos_w[ids] = spawn_pos_w
        self.target[ids] = 1
        self.target_dist[ids] = target_dist
        self.last_action[ids] = action
        self.episode_length_buf[ids] = 0
        for total in self.episode_sums.values():
            total[ids] = 0.0
