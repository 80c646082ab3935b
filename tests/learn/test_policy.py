"""load_policy: deterministic mean actions from a checkpoint, with and without a depth encoder."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from fake_env import PointMassEnv, fake_factory
from tensordict import TensorDict

from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import list_checkpoints, load_checkpoint
from dronerace.learn.encoder import VAE
from dronerace.learn.models import TrunkModel
from dronerace.learn.policy import load_policy
from dronerace.learn.train import train


def _obs(env: PointMassEnv) -> TensorDict:
    env.randomize()
    return env.get_observations()


def test_policy_is_the_actor_mean_with_latent_mean(tmp_path: Path, tiny: list[str]) -> None:
    run = train("state", tiny + ["run.iterations=1"], run_dir=tmp_path / "r", env_factory=fake_factory((36, 64)))
    policy = load_policy(run)  # a run directory means its newest checkpoint
    obs = _obs(PointMassEnv(3, depth_hw=(36, 64)))
    actions = policy(obs)
    assert actions.shape == (3, 4)
    assert torch.equal(actions, policy(obs))  # deterministic: mean action, latent mean
    state = load_checkpoint(list_checkpoints(run)[-1])
    encoder = VAE(36, 64).encoder
    encoder.load_state_dict(state["encoder_state_dict"])
    with torch.no_grad():
        latent = encoder(obs["depth"])[0]
    torch.testing.assert_close(policy.actor.mlp(torch.cat([latent, obs["state"], obs["waypoints"],
                                                           obs["last_action"]], -1)), actions)
    assert isinstance(policy.actor, TrunkModel)


def test_policy_errors(tmp_path: Path, tiny: list[str]) -> None:
    run = train("state", tiny + ["run.iterations=1"], run_dir=tmp_path / "r", env_factory=fake_factory())
    policy = load_policy(list_checkpoints(run)[-1])
    obs = _obs(PointMassEnv(2))
    del obs["waypoints"]
    with pytest.raises(DroneraceError, match=r"needs observation groups \['waypoints'\]"):
        policy(obs)
    with pytest.raises(DroneraceError, match="checkpoint not found"):
        load_policy(tmp_path / "nope.pt")
    (tmp_path / "bad.pt").write_bytes(b"\x00\x01")
    with pytest.raises(DroneraceError, match="not a readable checkpoint"):
        load_policy(tmp_path / "bad.pt")
    torch.save({"x": torch.zeros(1)}, tmp_path / "other.pt")
    with pytest.raises(DroneraceError, match="not a dronerace training checkpoint"):
        load_policy(tmp_path / "other.pt")


def test_unsafe_and_foreign_checkpoints_are_named_as_such(tmp_path: Path) -> None:
    """A blocked pickle payload was reported as a corrupted file, a plain rsl_rl file as a KeyError (issue)."""
    import os
    import pickle

    class Payload:
        def __reduce__(self):
            return (os.system, ("echo never",))

    (tmp_path / "evil.pt").write_bytes(pickle.dumps({"actor_state_dict": Payload()}, protocol=2))
    with pytest.raises(DroneraceError, match="evil.pt: unsafe checkpoint, refused"):
        load_policy(tmp_path / "evil.pt")
    torch.save({"actor_state_dict": {}, "optimizer_state_dict": {}, "iter": 5}, tmp_path / "rsl_rl.pt")
    with pytest.raises(DroneraceError, match=r"not a dronerace training checkpoint \(no 'config', 'obs_dims'; a plain "
                                             r"rsl_rl checkpoint"):
        load_policy(tmp_path / "rsl_rl.pt")
