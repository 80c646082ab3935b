"""Asymmetric actor-critic (``policy.critic_geometry``): the critic reads the privileged geometry, the
actor does not; a warm start from a shared-trunk policy hands its value path to the critic."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from fake_env import fake_factory
from tensordict import TensorDict
from torch import Tensor

from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import checkpoint_env, latest_checkpoint, load_checkpoint
from dronerace.learn.config import PolicyCfg, load_train_cfg
from dronerace.learn.models import TrunkModel
from dronerace.learn.policy import Policy, load_policy, policy_from_state
from dronerace.learn.train import train

HW = (3, 4)
GEOMETRY_WIDTH = 5
ASYMMETRIC = ["encoder.kind=flat", "env.obs.geometry=1", "policy.separate_critic=true", "policy.critic_geometry=true"]
"""Overrides of an asymmetric run; ``env.obs.geometry`` only switches the group on: the toy env
(``fake_factory(..., geometry=GEOMETRY_WIDTH)``) decides its width."""


def _obs(n: int) -> TensorDict:
    g = torch.Generator().manual_seed(2)
    return TensorDict({"state": torch.rand(n, 18, generator=g) * 2 - 1, "waypoints": torch.rand(n, 34, generator=g),
                       "last_action": torch.rand(n, 4, generator=g) * 2 - 1,
                       "depth": torch.rand(n, 1, *HW, generator=g),
                       "geometry": torch.rand(n, GEOMETRY_WIDTH, generator=g) * 2 - 1}, batch_size=[n])


def _value(state: dict, obs: TensorDict, policy: Policy) -> Tensor:
    """(N, 1) value of the saved separate critic on ``obs`` (its depth features from ``policy``)."""
    weights = state["critic_state_dict"]
    widths = tuple(weights[f"mlp.0.{2 * i}.bias"].numel() for i in range(len(weights) // 2 - 1))
    groups = ["latent", "state", "waypoints", "last_action", "geometry"]
    inputs = TensorDict({g: obs[g] for g in groups[1:]} | {"latent": policy.encoder(obs["depth"])},
                        batch_size=obs.batch_size)
    critic = TrunkModel(inputs, {"critic": groups}, "critic", 1, PolicyCfg(), torch.Generator().manual_seed(0),
                        stochastic=False, value_head=False, hidden_dims=widths)
    critic.load_state_dict(weights, strict=True)
    with torch.no_grad():
        return critic(inputs)


def _parent_value(policy: Policy, obs: TensorDict) -> Tensor:
    """(N, 1) value of a shared-trunk policy's value head on ``obs``."""
    inputs = TensorDict({g: obs[g] for g in ("state", "waypoints", "last_action")}
                        | {"latent": policy.encoder(obs["depth"])}, batch_size=obs.batch_size)
    with torch.no_grad():
        return policy.actor.value(inputs)


def test_critic_reads_geometry_and_starts_as_the_parents_value(tmp_path: Path, tiny: list[str]) -> None:
    """A shared-trunk flat-depth parent, then an asymmetric child warm-started from it (trunk widened,
    critic of the parent's widths): at the start the child acts as the parent and its critic equals
    the parent's value whatever the geometry holds; the checkpoint's policy never reads the geometry,
    and training makes the critic read it."""
    parent = train("state", tiny + ["encoder.kind=flat", "run.iterations=2"], run_dir=tmp_path / "parent",
                   env_factory=fake_factory(HW))
    parent_ckpt = latest_checkpoint(parent)
    child = tiny + ASYMMETRIC + [f"policy.warm_start={parent_ckpt}", "policy.hidden_dims=[320,160,128,96]",
                                 "policy.critic_hidden_dims=[256,128,128,64]", "run.iterations=1",
                                 "ppo.schedule=fixed"]
    factory = fake_factory(HW, geometry=GEOMETRY_WIDTH)
    start = load_checkpoint(latest_checkpoint(train("state", child + ["ppo.learning_rate=1e-8"],
                                                    run_dir=tmp_path / "start", env_factory=factory)))
    assert "geometry" not in start["obs_dims"] and checkpoint_env(start, "start").obs.geometry == 0
    assert not any(k.startswith("value_head") for k in start["actor_state_dict"])
    obs = _obs(16)
    parent_policy = load_policy(parent_ckpt)
    assert torch.allclose(policy_from_state(start, "start")(obs), parent_policy(obs), atol=1e-5)
    parent_value = _parent_value(parent_policy, obs)
    assert torch.allclose(_value(start, obs, parent_policy), parent_value, atol=1e-5)
    other = obs.clone()
    other["geometry"] = -obs["geometry"]
    assert torch.allclose(_value(start, other, parent_policy), parent_value, atol=1e-5)  # geometry columns start at 0

    trained = load_checkpoint(latest_checkpoint(train("state", child, run_dir=tmp_path / "child", env_factory=factory)))
    geometry_columns = trained["critic_state_dict"]["mlp.0.0.weight"][:, -GEOMETRY_WIDTH:]
    assert geometry_columns.abs().max() > 1e-4
    assert trained["actor_state_dict"]["mlp.0.0.weight"].shape[1] == sum(trained["obs_dims"][g] for g in (
        "latent", "state", "waypoints", "last_action"))


@pytest.mark.parametrize("overrides, message", [
    (["policy.critic_geometry=true", "env.obs.geometry=4"], "critic_geometry: needs policy.separate_critic=true"),
    (["policy.critic_geometry=true", "policy.separate_critic=true"], "critic_geometry: needs env.obs.geometry > 0"),
    (["policy.critic_hidden_dims=[0]"], "critic_hidden_dims"),
    (["policy.critic_geometry=true", "policy.separate_critic=true", "env.obs.geometry=4", "dagger.teacher=runs/t"],
     "critic_geometry: a DAgger round trains no critic"),
])
def test_asymmetric_critic_config_errors(overrides: list[str], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_train_cfg("state", overrides)


def test_a_narrower_critic_or_a_kept_optimizer_is_a_clear_error(tmp_path: Path, tiny: list[str]) -> None:
    parent = train("state", tiny + ["encoder.kind=flat", "run.iterations=1"], run_dir=tmp_path / "parent",
                   env_factory=fake_factory(HW))
    child = tiny + ASYMMETRIC + [f"policy.warm_start={latest_checkpoint(parent)}"]
    factory = fake_factory(HW, geometry=GEOMETRY_WIDTH)
    with pytest.raises(DroneraceError, match="may only widen"):
        train("state", child + ["policy.critic_hidden_dims=[128,128,128,64]"], run_dir=tmp_path / "c0",
              env_factory=factory)
    with pytest.raises(DroneraceError, match="shares its trunk with the critic.*fits the same networks only"):
        train("state", child + ["policy.warm_start_optimizer=true"], run_dir=tmp_path / "c1", env_factory=factory)
