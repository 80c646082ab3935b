"""``RacingVectorEnv``: the batched :class:`RacingEnv` as a ``gymnasium.vector.VectorEnv`` (one process).

All N envs step together in one :meth:`RacingEnv.step`. Autoreset is Gymnasium 1.x's
``AutoresetMode.SAME_STEP``: the env resets an ended episode inside the step that ended it, so
that step returns the next episode's first observation, with the ended episode's final
observation in ``info["final_obs"]`` (an object array, None for envs that did not end) and its
log entries in ``info["final_info"]``, each with its ``_`` mask, exactly as
``gymnasium.vector.SyncVectorEnv(..., autoreset_mode=AutoresetMode.SAME_STEP)`` over
:class:`RacingGymEnv` reports them. Each reset draws a new world, as ``RacingGymEnv.reset`` does.

Random streams: the N envs share the env's one ``torch.Generator`` (seeded by ``reset(seed=s)``)
and draw batched tensors from it, whereas ``SyncVectorEnv.reset(seed=s)`` seeds sub-env i with
s + i. Transitions therefore equal SyncVectorEnv's for N = 1 always, and for N > 1 only where the
draws do not matter (a fixed track and a fixed spawn); see docs/gymnasium.md.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from dronerace.env.config import EnvCfg
from dronerace.env.gym_adapter import action_space, check_actions, check_seed, episode_info, observation_space, to_numpy
from dronerace.env.gym_render import RENDER_MODES, check_render_mode, render_frames
from dronerace.env.memory import check_memory, env_bytes, scene_prims
from dronerace.env.observations import ACTION_DIM
from dronerace.env.racing_env import RacingEnv
from dronerace.errors import DroneraceError
from dronerace.sensors.chase import ChaseCamera, ChaseCfg


class RacingVectorEnv(VectorEnv):
    """N racing envs as one Gymnasium vector env: Dict observations (N, ...), actions (N, 4) in [-1, 1].

    ``render()`` returns a tuple of N frames (see :class:`RacingGymEnv` for the modes).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": list(RENDER_MODES), "render_fps": 25}

    def __init__(self, cfg: EnvCfg, num_envs: int, device: str = "cpu", seed: int = 0,
                 render_mode: str | None = None, chase: ChaseCfg | None = None):
        check_render_mode(render_mode, cfg.obs.camera)
        if isinstance(num_envs, int) and not isinstance(num_envs, bool) and num_envs > 0:  # RacingEnv checks the type
            check_memory(env_bytes(cfg, num_envs, scene_prims(cfg)), f"RacingVectorEnv of {num_envs} envs", device,
                         "use fewer envs")
        self.env = RacingEnv(cfg, num_envs, device=device, seed=seed, world_per_episode=True, keep_final_obs=True)
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.chase = ChaseCamera(chase) if render_mode == "rgb_array" else None
        self.metadata = {**self.metadata, "render_fps": round(1.0 / cfg.sim.step_dt)}
        self.single_observation_space = observation_space(cfg)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        """New worlds and spawns for all envs; ``seed`` (an int) restarts the shared random stream."""
        if isinstance(seed, (list, tuple)):
            raise DroneraceError(f"RacingVectorEnv.reset: seed must be an int or None (one stream for all envs), "
                                 f"got {seed!r}")
        seed = check_seed(seed, "RacingVectorEnv.reset")
        super().reset(seed=seed)
        if seed is not None:
            self.env.seed(seed)
        return to_numpy(self.env.randomize(), self.single_observation_space), {}

    def step(self, actions: np.ndarray) -> tuple[dict, np.ndarray, np.ndarray, np.ndarray, dict]:
        """One policy step of every env: (obs, rewards (N,) float64, terminations (N,), truncations (N,), infos)."""
        act = check_actions(actions, (self.num_envs, ACTION_DIM), "RacingVectorEnv.step")
        obs, reward, done, extras = self.env.step(torch.from_numpy(act).to(self.env.device))
        done_np = done.cpu().numpy()
        truncations = extras["time_outs"].cpu().numpy()
        infos: dict[str, Any] = {}
        if done_np.any():
            ended = np.flatnonzero(done_np)
            final = to_numpy(extras["step"].final_obs, self.single_observation_space)
            final_obs = np.full(self.num_envs, None, dtype=object)
            for k, i in enumerate(ended):
                final_obs[i] = {key: value[k] for key, value in final.items()}
            final_info: dict[str, np.ndarray] = {}
            for key, value in episode_info(extras["log"]).items():
                final_info[key] = np.zeros(self.num_envs)
                final_info[key][ended] = value
                final_info[f"_{key}"] = done_np.copy()
            infos = {"final_obs": final_obs, "_final_obs": done_np.copy(),
                     "final_info": final_info, "_final_info": done_np.copy()}
        return (to_numpy(obs, self.single_observation_space), reward.double().cpu().numpy(),
                done_np & ~truncations, truncations, infos)

    def render(self) -> tuple[np.ndarray, ...] | None:
        """Every env's current frame (None without a ``render_mode``)."""
        if self.render_mode is None:
            return None
        return tuple(render_frames(self.env, self.render_mode, self.chase))

    def close_extras(self, **kwargs: Any) -> None:
        self.env.close()
        if self.chase is not None:
            self.chase.close()
