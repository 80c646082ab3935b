"""A Stable-Baselines3 ``VecEnv`` over :class:`RacingVectorEnv` (import only with SB3 installed).

SB3's API differs from Gymnasium's vector API: ``reset()`` returns only observations,
``step_async``/``step_wait`` return ``(obs, rewards, dones, infos)`` with a list of per-env info
dicts, and an ended env's final observation is ``infos[i]["terminal_observation"]``
(time limits flagged by ``"TimeLimit.truncated"``, finishes by ``"is_success"``). Both reset in
the step that ended the episode (Gymnasium's SAME_STEP), so the mapping is one to one.
Observations stay the Gymnasium Dict (use ``MultiInputPolicy``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from dronerace.env.gym_vector import RacingVectorEnv
from dronerace.errors import DroneraceError


class Sb3VecEnv(VecEnv):
    """``envs``'s N envs as one SB3 ``VecEnv`` (rewards float32, dones bool)."""

    def __init__(self, envs: RacingVectorEnv):
        if not isinstance(envs, RacingVectorEnv):
            raise DroneraceError(f"Sb3VecEnv: envs must be a RacingVectorEnv, got {type(envs).__name__}")
        self.envs = envs
        self.render_mode = envs.render_mode
        super().__init__(envs.num_envs, envs.single_observation_space, envs.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> dict[str, np.ndarray]:
        """New worlds for all envs; a seed set by :meth:`seed` restarts the env's one random stream."""
        obs, _ = self.envs.reset(seed=self._seeds[0])
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise DroneraceError("Sb3VecEnv.step_wait: call step_async first")
        obs, reward, terminated, truncated, info = self.envs.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i] = {"terminal_observation": info["final_obs"][i],
                        "TimeLimit.truncated": bool(truncated[i]),
                        "is_success": bool(info["final_info"]["Episode_Termination/finish"][i] == 1.0)}
        return obs, reward.astype(np.float32), dones, infos

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        """Seed the next :meth:`reset` (all envs share one stream, so only ``seed`` itself is used)."""
        self._seeds = [seed] * self.num_envs
        return self._seeds

    def close(self) -> None:
        self.envs.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return list(self.envs.render() or [None] * self.num_envs)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self.envs, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        raise DroneraceError(f"Sb3VecEnv: the N envs share one RacingEnv; setting {attr_name!r} is not supported")

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        raise DroneraceError(f"Sb3VecEnv: the N envs share one RacingEnv; calling {method_name!r} per env "
                             "is not supported")

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return [False] * len(self._get_indices(indices))
