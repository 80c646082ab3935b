"""The flat-depth recipe's pieces: nearness features, warm start, a 2-iteration run, its policy."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from fake_env import fake_factory
from tensordict import TensorDict

from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import latest_checkpoint, load_checkpoint
from dronerace.learn.depth_features import FlatDepth
from dronerace.learn.policy import load_policy
from dronerace.learn.train import train
from dronerace.learn.warm_start import first_layer_columns, widen

HW = (3, 4)


def test_nearness_hand_values() -> None:
    flat = FlatDepth(1, 4, max_depth=20.0, near=0.5)
    # normalized depth 0.01 -> 0.2 m (inside near: 1), 0.05 -> 1 m, 0.25 -> 5 m, 1.0 -> 20 m (far clip)
    depth = torch.tensor([0.01, 0.05, 0.25, 1.0]).view(1, 1, 1, 4)
    assert torch.allclose(flat(depth), torch.tensor([[1.0, 0.5, 0.1, 0.025]]))
    assert flat.out_dim == 4
    assert FlatDepth.from_spec(flat.spec()).spec() == flat.spec()


def test_first_layer_columns_keeps_old_blocks_and_zeros_new_ones() -> None:
    old = torch.arange(2 * 5, dtype=torch.float32).view(2, 5)  # groups a (2 wide) then b (3 wide)
    new = first_layer_columns(old, ["a", "b"], {"a": 2, "b": 3}, ["z", "a", "b"], {"z": 2, "a": 2, "b": 3})
    assert new.shape == (2, 7)
    assert torch.equal(new[:, :2], torch.zeros(2, 2)) and torch.equal(new[:, 2:], old)


@pytest.mark.parametrize("new_groups, new_dims, message", [
    (["a"], {"a": 2}, "does not read"),
    (["a", "b"], {"a": 2, "b": 4}, "has width 3"),
])
def test_first_layer_columns_rejects_incompatible_inputs(new_groups, new_dims, message) -> None:
    old = torch.zeros(2, 5)
    with pytest.raises(DroneraceError, match=message):
        first_layer_columns(old, ["a", "b"], {"a": 2, "b": 3}, new_groups, new_dims)


def _obs(n: int, with_depth: bool) -> TensorDict:
    g = torch.Generator().manual_seed(1)
    groups = {"state": torch.rand(n, 18, generator=g) * 2 - 1, "waypoints": torch.rand(n, 34, generator=g),
              "last_action": torch.rand(n, 4, generator=g) * 2 - 1}
    if with_depth:
        groups["depth"] = torch.rand(n, 1, *HW, generator=g)
    return TensorDict(groups, batch_size=[n])


def test_flat_run_warm_started_acts_as_its_parent(tmp_path: Path, tiny: list[str]) -> None:
    """A state-only parent, then a flat-depth child warm-started from it: at iteration 0 the child's
    actions equal the parent's whatever the image holds; after training the image matters."""
    parent = train("state", tiny + ["run.iterations=2"], run_dir=tmp_path / "parent", env_factory=fake_factory(None))
    parent_ckpt = latest_checkpoint(parent)
    child_overrides = tiny + ["encoder.kind=flat", f"policy.warm_start={parent_ckpt}"]
    start = train("state", child_overrides + ["run.iterations=1", "ppo.learning_rate=1e-8", "ppo.schedule=fixed"],
                  run_dir=tmp_path / "start", env_factory=fake_factory(HW))
    state = load_checkpoint(latest_checkpoint(start))
    assert state["depth_features"]["kind"] == "flat" and state["obs_dims"]["latent"] == HW[0] * HW[1]
    obs = _obs(16, with_depth=True)
    parent_actions = load_policy(parent_ckpt)(obs)
    child = load_policy(latest_checkpoint(start))
    assert torch.allclose(child(obs), parent_actions, atol=1e-5)

    trained = train("state", child_overrides + ["run.iterations=2"], run_dir=tmp_path / "child",
                    env_factory=fake_factory(HW))
    policy = load_policy(latest_checkpoint(trained))
    other = obs.clone()
    other["depth"] = 1.0 - obs["depth"]
    assert not torch.allclose(policy(obs), policy(other))


def test_widen_embeds_the_old_layer_and_zeros_the_new_inputs_of_old_units() -> None:
    old_w, old_b = torch.tensor([[1.0, 2.0], [3.0, 4.0]]), torch.tensor([5.0, 6.0])
    fresh_w, fresh_b = torch.full((3, 4), 9.0), torch.full((3,), 9.0)
    w, b = widen(old_w, fresh_w, "w", Path("p.pt")), widen(old_b, fresh_b, "b", Path("p.pt"))
    assert torch.equal(w, torch.tensor([[1.0, 2.0, 0.0, 0.0], [3.0, 4.0, 0.0, 0.0], [9.0, 9.0, 9.0, 9.0]]))
    assert torch.equal(b, torch.tensor([5.0, 6.0, 9.0]))
    with pytest.raises(DroneraceError, match="may only widen"):
        widen(fresh_w, old_w, "w", Path("p.pt"))


def test_wider_trunk_warm_started_acts_as_its_parent(tmp_path: Path, tiny: list[str]) -> None:
    """A (256, 128, 128, 64) parent grown to (320, 160, 128, 96): same actions and values at the start,
    new units present (nonzero input weights), and training moves the weights from them."""
    parent = train("state", tiny + ["run.iterations=1"], run_dir=tmp_path / "parent", env_factory=fake_factory(None))
    parent_ckpt = latest_checkpoint(parent)
    child = tiny + ["encoder.kind=flat", f"policy.warm_start={parent_ckpt}", "policy.hidden_dims=[320,160,128,96]",
                    "run.iterations=1", "ppo.schedule=fixed"]
    start = train("state", child + ["ppo.learning_rate=1e-8"], run_dir=tmp_path / "start", env_factory=fake_factory(HW))
    grown = load_checkpoint(latest_checkpoint(start))["actor_state_dict"]
    assert grown["mlp.0.0.weight"].shape[0] == 320 and grown["mlp.0.0.weight"][256:].abs().min() > 0
    obs = _obs(16, with_depth=True)
    assert torch.allclose(load_policy(latest_checkpoint(start))(obs), load_policy(parent_ckpt)(obs), atol=1e-5)
    trained = load_checkpoint(latest_checkpoint(train("state", child, run_dir=tmp_path / "child",
                                                      env_factory=fake_factory(HW))))["actor_state_dict"]
    assert trained["mlp.1.weight"][:, 64:].abs().max() > 1e-4  # the head reads the new units now


def test_warm_start_rejects_other_widths(tmp_path: Path, tiny: list[str]) -> None:
    parent = train("state", tiny + ["run.iterations=1"], run_dir=tmp_path / "parent", env_factory=fake_factory(None))
    common = tiny + ["encoder.kind=flat", f"policy.warm_start={latest_checkpoint(parent)}"]
    with pytest.raises(DroneraceError, match="hidden_dims needs as many layers"):
        train("state", common + ["policy.hidden_dims=[256,128]"], run_dir=tmp_path / "c0", env_factory=fake_factory(HW))
    with pytest.raises(DroneraceError, match="hidden_dims may only widen"):
        train("state", common + ["policy.hidden_dims=[256,128,128,32]"], run_dir=tmp_path / "c1",
              env_factory=fake_factory(HW))
    with pytest.raises(DroneraceError, match="not found"):
        train("state", tiny + ["policy.warm_start=nowhere.pt"], run_dir=tmp_path / "c2", env_factory=fake_factory(None))


def test_warm_start_can_restart_the_action_std(tmp_path: Path, tiny: list[str]) -> None:
    parent = train("state", tiny + ["run.iterations=1", "policy.init_log_std=-2.0"], run_dir=tmp_path / "p",
                   env_factory=fake_factory(None))
    common = tiny + ["run.iterations=1", "ppo.learning_rate=1e-8", "ppo.schedule=fixed", "policy.init_log_std=-0.5",
                     "encoder.kind=flat",
                     f"policy.warm_start={latest_checkpoint(parent)}"]
    kept = train("state", common, run_dir=tmp_path / "kept", env_factory=fake_factory(HW))
    reset = train("state", common + ["policy.warm_start_std=false"], run_dir=tmp_path / "reset",
                  env_factory=fake_factory(HW))
    key = "distribution.log_std_param"
    old = load_checkpoint(latest_checkpoint(parent))["actor_state_dict"][key]
    assert torch.allclose(load_checkpoint(latest_checkpoint(kept))["actor_state_dict"][key], old, atol=1e-6)
    assert torch.allclose(load_checkpoint(latest_checkpoint(reset))["actor_state_dict"][key],
                          torch.full((4,), -0.5), atol=1e-6)

