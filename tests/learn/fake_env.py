"""A toy point-mass racing env with the racing env's observation groups, for learning tests.

The drone is a point with velocity control; the "gate" is a random point 2-4 m ahead. Episode ends
on reaching it (success, +5), leaving a 6 m box (crash, -5) or after ``max_steps`` (time-out).
"""

from __future__ import annotations

import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict
from torch import Tensor


class PointMassEnv(VecEnv):
    """Batched toy env; ``randomize()`` draws new goals and respawns every env."""

    def __init__(self, num_envs: int, device: str = "cpu", seed: int = 0, depth_hw: tuple[int, int] | None = None,
                 max_steps: int = 40) -> None:
        self.num_envs, self.num_actions, self.device = num_envs, 4, device
        self.max_episode_length = max_steps
        self.cfg = {"toy": True}
        self.depth_hw = depth_hw
        self.generator = torch.Generator(device).manual_seed(seed)
        self.goal = torch.zeros(num_envs, 3, device=device)
        self.pos = torch.zeros(num_envs, 3, device=device)
        self.last_action = torch.zeros(num_envs, 4, device=device)
        self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long, device=device)
        self.randomize_calls = self.reset_calls = 0

    def randomize(self, env_ids: Tensor | None = None) -> None:
        ids = torch.arange(self.num_envs, device=self.device) if env_ids is None else env_ids
        u = torch.rand(len(ids), 3, generator=self.generator, device=self.device)
        self.goal[ids] = torch.stack([2.0 + 2.0 * u[:, 0], 2.0 * u[:, 1] - 1.0, 2.0 * u[:, 2] - 1.0], -1)
        self._respawn(ids)
        self.randomize_calls += 1

    def reset(self) -> None:
        """Re-spawn every env at its current goal."""
        self._respawn(torch.arange(self.num_envs, device=self.device))
        self.reset_calls += 1

    def _respawn(self, ids: Tensor) -> None:
        self.pos[ids] = 0.1 * torch.randn(len(ids), 3, generator=self.generator, device=self.device)
        self.last_action[ids] = 0.0
        self.episode_length_buf[ids] = 0

    def get_observations(self) -> TensorDict:
        rel = self.goal - self.pos
        groups = {"state": torch.cat([self.pos / 6.0, torch.zeros(self.num_envs, 15, device=self.device)], -1),
                  "waypoints": torch.cat([rel / 6.0, torch.zeros(self.num_envs, 31, device=self.device)], -1),
                  "last_action": self.last_action.clone()}
        if self.depth_hw is not None:
            h, w = self.depth_hw
            ramp = torch.linspace(0.0, 1.0, w, device=self.device)
            img = (ramp.view(1, 1, 1, w) * rel[:, 1].view(-1, 1, 1, 1)).sigmoid()
            groups["depth"] = img.expand(self.num_envs, 1, h, w).contiguous()
        return TensorDict(groups, batch_size=[self.num_envs], device=self.device)

    def step(self, actions: Tensor) -> tuple[TensorDict, Tensor, Tensor, dict]:
        actions = actions.clamp(-1.0, 1.0)
        before = (self.goal - self.pos).norm(dim=-1)
        self.pos += 0.25 * actions[:, :3]
        self.last_action = actions
        self.episode_length_buf += 1
        dist = (self.goal - self.pos).norm(dim=-1)
        success = dist < 0.5
        crash = (self.pos.abs() > 6.0).any(-1) & ~success
        timeout = (self.episode_length_buf >= self.max_episode_length) & ~success & ~crash
        reward = (before - dist) + 5.0 * success.float() - 5.0 * crash.float()
        dones = success | crash | timeout
        extras = {"time_outs": timeout, "log": {"Episode_Termination/success": success.float().sum(),
                                                "Episode_Reward/progress": (before - dist).mean()}}
        done_ids = dones.nonzero().squeeze(-1)
        self._respawn(done_ids)
        return self.get_observations(), reward, dones, extras


def fake_factory(depth_hw: tuple[int, int] | None = None):
    """An env_factory for dronerace.learn.train.train."""
    def make(cfg, num_envs: int, device: str, seed: int) -> tuple[PointMassEnv, torch.Generator]:
        env = PointMassEnv(num_envs, device, seed, depth_hw=depth_hw)
        return env, env.generator
    return make
