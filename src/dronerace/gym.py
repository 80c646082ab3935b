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

from typing import Any

import gymnasium as gym

from dronerace.cfg import update
from dronerace.env.config import EnvCfg, load_env_cfg
from dronerace.env.gym_adapter import RacingGymEnv
from dronerace.env.gym_vector import RacingVectorEnv
from dronerace.errors import ConfigError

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
    cfg = load_env_cfg(preset)
    data: dict = {}
    if track is not None:
        data["episode"] = {"mode": "track", "track": track}
    if max_episode_steps is not None:
        _merge(data, {"episode": {"max_steps": max_episode_steps}})
    for key, value in fields.items():
        for part in reversed(key.split(".")):
            value = {part: value}
        _merge(data, value)
    return update(cfg, data, SOURCE)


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


def _merge(into: dict, data: dict) -> None:
    """Deep-merge nested dict ``data`` into ``into``; a leaf set twice is a ConfigError."""
    for key, value in data.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _merge(into[key], value)
        elif key in into:
            raise ConfigError(f"{SOURCE}: {key} is given twice")
        else:
            into[key] = value


register()
