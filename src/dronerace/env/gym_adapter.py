"""A Gymnasium adapter for one racing env (numpy observations in a Dict space).

For tools that expect ``gymnasium.Env``; training uses the batched :class:`RacingEnv` directly.
The wrapped env resets itself when an episode ends; this adapter reports ``terminated`` /
``truncated`` and the caller calls :meth:`reset` as Gymnasium expects.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch

from dronerace.env.config import EnvCfg
from dronerace.env.observations import ACTION_DIM, NUM_OBS_WAYPOINTS, STATE_DIM, WAYPOINT_DIM
from dronerace.env.racing_env import RacingEnv
from dronerace.errors import DroneraceError

_GROUPS = ("state", "waypoints", "last_action", "depth")


class RacingGymEnv(gym.Env):
    """One :class:`RacingEnv` as a ``gymnasium.Env``: Dict observations, Box(-1, 1, (4,)) actions."""

    metadata = {"render_modes": []}

    def __init__(self, cfg: EnvCfg, device: str = "cpu", seed: int = 0):
        self.env = RacingEnv(cfg, num_envs=1, device=device, seed=seed)
        spaces = {
            "state": gym.spaces.Box(-1.0, 1.0, (STATE_DIM,), np.float32),
            "waypoints": gym.spaces.Box(-1.0, 1.0, (NUM_OBS_WAYPOINTS * WAYPOINT_DIM,), np.float32),
            "last_action": gym.spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32),
        }
        if cfg.obs.camera:
            spaces["depth"] = gym.spaces.Box(0.0, 1.0, (1, cfg.camera.height, cfg.camera.width), np.float32)
        self.observation_space = gym.spaces.Dict(spaces)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        """A new track and spawn (same seed -> same track and spawn)."""
        super().reset(seed=seed)
        if seed is not None:
            self.env.seed(seed)
        return self._numpy(self.env.randomize()), {}

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        """One policy step. Returns (obs, reward, terminated, truncated, info with the log entries)."""
        act = np.asarray(action, dtype=np.float32)
        if act.shape != (ACTION_DIM,):
            raise DroneraceError(f"RacingGymEnv.step: action must have shape (4,), got {act.shape}")
        obs, reward, done, extras = self.env.step(torch.from_numpy(act).to(self.env.device).unsqueeze(0))
        truncated = bool(extras["time_outs"][0])
        info = {k: float(v[0]) for k, v in extras["log"].items()}
        return self._numpy(obs), float(reward[0]), bool(done[0]) and not truncated, truncated, info

    def close(self) -> None:
        self.env.close()

    def _numpy(self, obs) -> dict[str, np.ndarray]:
        return {k: obs[k][0].cpu().numpy() for k in _GROUPS if k in self.observation_space.spaces}
