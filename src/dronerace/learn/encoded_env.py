"""The env as PPO sees it: the ``depth`` group becomes a flat ``latent`` group.

The features are the frozen DCE's 64-d latent (``encoder.kind = dce``, the paper) or the image's
per-pixel nearness (``flat``, :mod:`dronerace.learn.depth_features`). Encoding inside the env
wrapper (as the original, where the DCE is part of the env and not of the rl_games model) means
the rollout storage holds F floats per step instead of an image, and PPO's update sees exactly
the latent the action was computed from (a latent re-sampled in the update would change the
policy input between acting and learning).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from rsl_rl.env import VecEnv
from tensordict import TensorDict
from torch import Tensor

from dronerace.errors import ConfigError
from dronerace.learn.depth_features import FlatDepth
from dronerace.learn.encoder import LATENT_DIM, DepthEncoder, sample_latent

DEPTH = "depth"
LATENT = "latent"
DepthFeatures = DepthEncoder | FlatDepth
"""What turns a depth image into the ``latent`` group: the DCE encoder or the flat nearness map."""


def feature_resolution(features: DepthFeatures) -> tuple[int, int]:
    """(H, W) px of the depth images ``features`` accepts."""
    if isinstance(features, FlatDepth):
        return features.resolution
    return features.layout.height, features.layout.width


def feature_dim(features: DepthFeatures) -> int:
    """Size of the ``latent`` group ``features`` produces."""
    return features.out_dim if isinstance(features, FlatDepth) else LATENT_DIM


class EncodedEnv(VecEnv):
    """Wraps an rsl_rl VecEnv that has ``randomize()``; replaces ``depth`` by ``latent``."""

    def __init__(self, env: VecEnv, encoder: DepthFeatures | None, sample: bool, generator: torch.Generator,
                 batch_size: int = 512) -> None:
        """Args:
            env: the racing env (rsl_rl VecEnv + ``randomize``).
            encoder: frozen DCE encoder or flat nearness map, or None when the env renders no depth.
            sample: True: z ~ N(mean, exp(logvar)) from ``generator``; False: z = mean.
            generator: latent noise, on the env's device.
            batch_size: images per encoder call.
        """
        self.env = env
        self.num_envs = env.num_envs
        self.num_actions = env.num_actions
        self.max_episode_length = env.max_episode_length
        self.device = env.device
        self.cfg = env.cfg
        self.encoder = encoder.eval().requires_grad_(False) if encoder is not None else None
        self.sample = sample
        self.generator = generator
        self.batch_size = batch_size
        obs = env.get_observations()
        if DEPTH in obs:
            if encoder is None:
                raise ConfigError("the env renders a depth group but no encoder was given")
            shape = tuple(obs[DEPTH].shape[-2:])
            height, width = feature_resolution(encoder)
            if shape != (height, width):
                raise ConfigError(f"encoder.weights: encoder expects {height}x{width} "
                                  f"depth images, the camera renders {shape[0]}x{shape[1]} (env.camera.height/width)")

    @property
    def episode_length_buf(self) -> Tensor:
        """(N,) steps since each env's episode start."""
        return self.env.episode_length_buf

    @episode_length_buf.setter
    def episode_length_buf(self, value: Tensor) -> None:
        self.env.episode_length_buf = value

    @property
    def segment_kind(self) -> Tensor:
        """(N,) long :class:`~dronerace.world.kind_config.SegmentKind` of each env's current world."""
        return self.env.segment_kind

    def get_observations(self) -> TensorDict:
        """Current observations with ``latent`` (N, F) in place of ``depth``."""
        return self.encode(self.env.get_observations())

    def step(self, actions: Tensor) -> tuple[TensorDict, Tensor, Tensor, dict]:
        """Step the env; see rsl_rl.env.VecEnv.step."""
        obs, rewards, dones, extras = self.env.step(actions)
        return self.encode(obs), rewards, dones, extras

    def randomize(self) -> None:
        """New tracks, obstacles, camera mounts and spawns for every env."""
        self.env.randomize()

    def reset(self) -> None:
        """New spawns for every env on its current track (``run.respawn``)."""
        self.env.reset()

    def encode(self, obs: TensorDict) -> TensorDict:
        """Replace the (N, 1, H, W) depth group by the (N, F) features; other groups pass through."""
        if DEPTH not in obs:
            return obs
        with torch.no_grad():
            z = latent_of(self.encoder, obs[DEPTH], self.sample, self.generator, self.batch_size)
        groups = {k: v for k, v in obs.items() if k != DEPTH}
        return TensorDict({LATENT: z, **groups}, batch_size=obs.batch_size, device=obs.device)


def latent_of(encoder: DepthFeatures, depth: Tensor, sample: bool, generator: torch.Generator | None,
              batch_size: int) -> Tensor:
    """(N, F) features of (N, 1, H, W) depth: the flat nearness map, or the DCE latent (F = 64) of the
    image resized with nearest to the encoder input if needed."""
    if isinstance(encoder, FlatDepth):
        return encoder(depth)
    size = feature_resolution(encoder)
    if tuple(depth.shape[-2:]) != size:
        depth = F.interpolate(depth, size=size, mode="nearest")
    chunks = []
    for part in depth.split(batch_size):
        mean, logvar = encoder(part)
        chunks.append(sample_latent(mean, logvar, generator) if sample else mean)
    return torch.cat(chunks)
