"""EncodedEnv: the depth group becomes the DCE latent; other groups and randomize pass through."""

from __future__ import annotations

import pytest
import torch
from fake_env import PointMassEnv

from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.encoded_env import EncodedEnv
from dronerace.learn.encoder import VAE
from dronerace.learn.train import train

ENCODER = VAE(36, 64).encoder


def _wrap(sample: bool, seed: int = 0) -> tuple[EncodedEnv, PointMassEnv]:
    env = PointMassEnv(3, depth_hw=(36, 64))
    env.randomize()
    return EncodedEnv(env, ENCODER, sample, torch.Generator().manual_seed(seed), 2), env


def test_latent_replaces_depth() -> None:
    wrapped, env = _wrap(sample=False)
    obs = wrapped.get_observations()
    assert set(obs.keys()) == {"latent", "state", "waypoints", "last_action"}
    raw = env.get_observations()
    with torch.no_grad():
        mean, _ = wrapped.encoder(raw["depth"])
    torch.testing.assert_close(obs["latent"], mean)
    assert torch.equal(obs["state"], raw["state"])
    obs2, reward, _, _ = wrapped.step(torch.zeros(3, 4))
    assert obs2["latent"].shape == (3, 64) and reward.shape == (3,)
    wrapped.randomize()
    assert env.randomize_calls == 2


def test_sampled_latent_is_seeded_and_differs_from_the_mean() -> None:
    a, _ = _wrap(sample=True, seed=5)
    b, _ = _wrap(sample=True, seed=5)
    mean, _ = _wrap(sample=False)
    za, zb = a.get_observations()["latent"], b.get_observations()["latent"]
    assert torch.equal(za, zb)
    assert not torch.allclose(za, mean.get_observations()["latent"])


def test_resolution_mismatch_is_a_config_error() -> None:
    env = PointMassEnv(2, depth_hw=(54, 96))
    with pytest.raises(ConfigError, match="encoder expects 36x64 depth images, the camera renders 54x96"):
        EncodedEnv(env, ENCODER, True, torch.Generator(), 2)
    with pytest.raises(ConfigError, match="no encoder was given"):
        EncodedEnv(env, None, True, torch.Generator(), 2)


def test_unavailable_device_is_a_clear_error(tmp_path) -> None:
    with pytest.raises(DroneraceError, match="unknown device 'gpu0'"):
        train("state", [], run_dir=tmp_path / "r", device="gpu0")
