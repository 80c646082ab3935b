"""A Gymnasium adapter for one racing env (numpy observations in a Dict space).

For tools that expect ``gymnasium.Env``; the batched :class:`dronerace.env.gym_vector.RacingVectorEnv`
steps many envs at once. An episode reset is a new world (a new random segment, or the same track
in track mode; new camera mount and, if enabled, dynamics): the wrapped env draws it inside the
step that ends an episode, so ``step`` returns that episode's final observation and the
following ``reset()`` (without a seed) returns the already drawn start of the next one.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict

from dronerace.cfg import MAX_SEED, show
from dronerace.env.config import EnvCfg
from dronerace.env.gym_render import RENDER_MODES, check_render_mode, render_frames
from dronerace.env.observations import ACTION_DIM, NUM_OBS_WAYPOINTS, STATE_DIM, WAYPOINT_DIM
from dronerace.env.racing_env import RacingEnv
from dronerace.errors import DroneraceError
from dronerace.sensors.chase import ChaseCamera, ChaseCfg

GROUPS = ("state", "waypoints", "last_action", "depth")
"""The observation groups in the Gymnasium spaces (``depth`` only with the camera)."""


def check_seed(seed: Any, who: str) -> int | None:
    """``seed`` as an int in [0, 2^62] (``dronerace.cfg.MAX_SEED``, the range of every dronerace seed), or
    None; a DroneraceError says what was given (``reset(seed=2**64)`` overflowed inside torch)."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise DroneraceError(f"{who}: seed must be an int or None, got {type(seed).__name__} {show(seed, 40)}")
    if not 0 <= int(seed) <= MAX_SEED:
        raise DroneraceError(f"{who}: seed {show(int(seed), 40)} is out of range [0, 2^62]")
    return int(seed)


def observation_space(cfg: EnvCfg) -> gym.spaces.Dict:
    """One env's observation space: float32 Boxes ``state`` (18), ``waypoints`` (34), ``last_action`` (4),
    and ``depth`` (1, H, W) in [0, 1] when ``cfg.obs.camera``."""
    spaces = {
        "state": gym.spaces.Box(-1.0, 1.0, (STATE_DIM,), np.float32),
        "waypoints": gym.spaces.Box(-1.0, 1.0, (NUM_OBS_WAYPOINTS * WAYPOINT_DIM,), np.float32),
        "last_action": gym.spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32),
    }
    if cfg.obs.camera:
        spaces["depth"] = gym.spaces.Box(0.0, 1.0, (1, cfg.camera.height, cfg.camera.width), np.float32)
    return gym.spaces.Dict(spaces)


def action_space() -> gym.spaces.Box:
    """One env's action space: AETR sticks, Box(-1, 1, (4,)) float32."""
    return gym.spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)


def to_numpy(obs: TensorDict, space: gym.spaces.Dict) -> dict[str, np.ndarray]:
    """The groups of ``space`` from a batch [K] of observations, each a (K, ...) float32 array."""
    return {k: obs[k].cpu().numpy() for k in GROUPS if k in space.spaces}


def episode_info(log: dict[str, torch.Tensor]) -> dict[str, np.ndarray]:
    """The env's per-episode log (``Episode_Reward/<term>``, ``Episode_Termination/<reason>``, ...) as
    (K,) float64 arrays, one entry per ended env."""
    return {k: v.double().cpu().numpy() for k, v in log.items()}


def check_actions(action: np.ndarray, shape: tuple[int, ...], who: str) -> np.ndarray:
    """``action`` as a float32 array of ``shape``; a DroneraceError names the expected and the given shape,
    or what was given instead of numbers (a string, a sparse matrix or tensor, an object, complex values)."""
    if getattr(action, "layout", torch.strided) != torch.strided or hasattr(action, "toarray"):
        raise DroneraceError(f"{who}: action must be a dense array of {shape} numbers, got a sparse "
                             f"{type(action).__name__} (convert it with .to_dense() or .toarray())")
    try:
        raw = np.asarray(action)
    except (TypeError, ValueError, RuntimeError, NotImplementedError) as exc:
        raise DroneraceError(f"{who}: action must be an array of {shape} numbers, got a {type(action).__name__} "
                             f"that numpy cannot read ({exc})") from None
    if raw.dtype.kind not in "fiu":
        got = {"U": "text", "S": "bytes", "O": "Python objects", "c": "complex numbers", "b": "booleans"}.get(
            raw.dtype.kind, f"dtype {raw.dtype}")
        raise DroneraceError(f"{who}: action must be an array of {shape} real numbers, got {got} "
                             f"({type(action).__name__} {show(action, 60)})")
    act = raw.astype(np.float32)
    if act.shape != shape:
        raise DroneraceError(f"{who}: action must have shape {shape}, got {act.shape}")
    return act


class RacingGymEnv(gym.Env):
    """One :class:`RacingEnv` as a ``gymnasium.Env``: Dict observations, Box(-1, 1, (4,)) actions.

    ``render_mode``: None, ``rgb_array`` (the chase view beside the depth image, (H, W, 3) uint8) or
    ``depth`` ((H, W) float32 in [0, 1]; needs the camera). ``chase``: the chase camera.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 25}

    def __init__(self, cfg: EnvCfg, device: str = "cpu", seed: int = 0, render_mode: str | None = None,
                 chase: ChaseCfg | None = None):
        check_render_mode(render_mode, cfg.obs.camera)
        seed = check_seed(seed, "RacingGymEnv")
        self.env = RacingEnv(cfg, num_envs=1, device=device, seed=seed, world_per_episode=True,
                             keep_final_obs=True)
        self.render_mode = render_mode
        self.chase = ChaseCamera(chase) if render_mode == "rgb_array" else None
        self.metadata = {**self.metadata, "render_fps": round(1.0 / cfg.sim.step_dt)}
        self.observation_space = observation_space(cfg)
        self.action_space = action_space()
        self._next_episode_drawn = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        """A new world and spawn (same seed -> same world and spawn).

        Without a seed right after an episode ended, the start drawn by that step is returned.
        """
        seed = check_seed(seed, "RacingGymEnv.reset")
        super().reset(seed=seed)
        if seed is not None:
            self.env.seed(seed)
        obs = self.env.get_observations() if self._next_episode_drawn and seed is None else self.env.randomize()
        self._next_episode_drawn = False
        return {k: v[0] for k, v in to_numpy(obs, self.observation_space).items()}, {}

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        """One policy step. Returns (obs, reward, terminated, truncated, info); at an episode's end
        ``obs`` is its final observation and ``info`` holds the episode's log entries (floats)."""
        act = check_actions(action, (ACTION_DIM,), "RacingGymEnv.step")
        obs, reward, done, extras = self.env.step(torch.from_numpy(act).to(self.env.device).unsqueeze(0))
        ended = bool(done[0])
        truncated = bool(extras["time_outs"][0])
        info = {k: float(v[0]) for k, v in episode_info(extras["log"]).items()}
        self._next_episode_drawn = ended
        obs = to_numpy(extras["step"].final_obs if ended else obs, self.observation_space)
        return {k: v[0] for k, v in obs.items()}, float(reward[0]), ended and not truncated, truncated, info

    def render(self) -> np.ndarray | None:
        """The current frame of ``render_mode`` (None without one)."""
        if self.render_mode is None:
            return None
        return render_frames(self.env, self.render_mode, self.chase)[0]

    def close(self) -> None:
        self.env.close()
        if self.chase is not None:
            self.chase.close()
