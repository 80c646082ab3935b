"""The ``rsl_rl.env.VecEnv`` adapter (rsl-rl-lib 5.5.1): the only module that imports rsl_rl.

Observation groups go to rsl_rl as a TensorDict (``policy``, ``state``, ``waypoints``,
``last_action``, ``depth``); the runner's ``obs_groups`` picks them. Done envs are
reset inside :meth:`RacingEnv.step`; ``extras["time_outs"]`` marks truncations for bootstrapping.
"""

from __future__ import annotations

import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from dronerace.cfg import to_dict
from dronerace.env.racing_env import RacingEnv


class RslRlVecEnv(VecEnv):
    """Wraps a :class:`RacingEnv` for ``rsl_rl.runners.OnPolicyRunner``."""

    def __init__(self, env: RacingEnv):
        self.env = env
        self.num_envs = env.num_envs
        self.num_actions = env.num_actions
        self.max_episode_length = env.max_episode_length
        self.device = env.device
        self.cfg = to_dict(env.cfg)

    @property
    def episode_length_buf(self) -> torch.Tensor:
        """(N,) long: steps taken in the current episode (the env's own buffer)."""
        return self.env.episode_length_buf

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:
        # rsl_rl's init_at_random_ep_len assigns a new tensor; copy it into the env's buffer
        self.env.episode_length_buf.copy_(value.to(self.env.episode_length_buf))

    @property
    def segment_kind(self) -> torch.Tensor:
        """(N,) long :class:`~dronerace.world.kind_config.SegmentKind` of each env's current world."""
        return self.env.world.kind

    def get_observations(self) -> TensorDict:
        """The current observation groups, batch size [N]."""
        return self.env.get_observations()

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict]:
        """One policy step: (observations, rewards (N,), dones (N,) float, extras)."""
        obs, reward, done, extras = self.env.step(actions)
        return obs, reward, done.float(), extras

    def randomize(self) -> TensorDict:
        """New tracks for every env (call before each rollout, as the paper does)."""
        return self.env.randomize()

    def reset(self) -> TensorDict:
        """Re-spawn every env on its current track (the naive ablation with ``run.respawn``)."""
        return self.env.reset()
