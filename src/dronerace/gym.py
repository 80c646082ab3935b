"""Gymnasium registration: importing this module registers ``dronerace/Race-v0``.

Gymnasium 1.x has no plugin entry points (0.26-0.29's ``gymnasium.envs`` entry-point group was
removed in 1.0), so the ids exist once this module is imported::

    import gymnasium as gym
    import dronerace.gym  # noqa: F401  (registers dronerace/Race-v0)

    env = gym.make("dronerace/Race-v0", preset="cpu", track="kebab_obstacles")
    envs = gym.make_vec("dronerace/Race-v0", num_envs=256, vectorization_mode="vector_entry_point")

or without the import, ``gym.make("dronerace.gym:dronerace/Race-v0", ...)``. Keywords: ``preset``
(an env preset name or YAML path, default ``cpu``), ``track`` (fly a track file: sets
``episode.mode=track`` and ``episode.track``), ``device``, ``seed``, ``render_mode``, and every
env config field, either as a section mapping (``episode={"max_steps": 100}``) or dotted
(``**{"episode.max_steps": 100}``); ``max_episode_steps`` sets ``episode.max_steps`` in
``make_vec`` (``gym.make`` applies its own TimeLimit wrapper for it).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import gymnasium as gym

from dronerace.cfg import set_dotted, update
from dronerace.env.config import EnvCfg, load_env_cfg
from dronerace.env.gym_adapter import RacingGymEnv
from dronerace.env.gym_vector import RacingVectorEnv

ENV_ID = "dronerace/Race-v0"
"""The registered id."""
SOURCE = "gymnasium.make"
"""How configuration errors name the keywords."""


def env_cfg(preset: str = "cpu", track: str | None = None, max_episode_steps: int | None = None,
            **fields: Any) -> EnvCfg:
    """The env config of ``gymnasium.make`` keywords: the preset, then ``track``, then the fields.

    Raises:
        ConfigError: unknown preset, unknown field (with the closest name) or out-of-range value.
    """
    data: dict = {}
    if track is not None:
        fields = {"episode.mode": "track", "episode.track": track, **fields}
    if max_episode_steps is not None:
        fields = {"episode.max_steps": max_episode_steps, **fields}
    for key, value in fields.items():
        for leaf, leaf_value in _leaves(key, value):
            set_dotted(data, leaf, leaf_value, SOURCE)
    return update(load_env_cfg(preset), data, SOURCE)


def _leaves(key: str, value: Any) -> Iterator[tuple[str, Any]]:
    """A keyword's (dotted key, value) leaves: a non-empty dict value (``episode={...}``) is a section."""
    if isinstance(value, dict) and value:
        for sub, sub_value in value.items():
            yield from _leaves(f"{key}.{sub}", sub_value)
    else:
        yield key, value


def make_env(preset: str = "cpu", track: str | None = None, device: str = "cpu", seed: int = 0,
             render_mode: str | None = None, **fields: Any) -> RacingGymEnv:
    """``gymnasium.make`` entry point: one env (see the module docstring for the keywords)."""
    return RacingGymEnv(env_cfg(preset, track, **fields), device=device, seed=seed, render_mode=render_mode)


def make_vector_env(num_envs: int = 1, preset: str = "cpu", track: str | None = None, device: str = "cpu",
                    seed: int = 0, render_mode: str | None = None, **fields: Any) -> RacingVectorEnv:
    """``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``: N envs stepped together."""
    return RacingVectorEnv(env_cfg(preset, track, **fields), num_envs, device=device, seed=seed,
                           render_mode=render_mode)


def register() -> None:
    """Register :data:`ENV_ID` (idempotent)."""
    if ENV_ID not in gym.registry:
        gym.register(ENV_ID, entry_point=make_env, vector_entry_point=make_vector_env)


register()
