"""The shipped chain's checkpoints inside the package, and warm starts that name a stage."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from fake_env import fake_factory
from tensordict import TensorDict

import dronerace
from dronerace.cfg import data_path, load_yaml
from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import latest_checkpoint, load_checkpoint
from dronerace.learn.config import load_train_cfg, train_cfg_from_dict
from dronerace.learn.policy import load_policy
from dronerace.learn.shipped import (
    ALPHA,
    CHAIN,
    PREVIOUS,
    SHIPPED,
    STAGES,
    checkpoint_file,
    shipped_names,
    shipped_path,
    shipped_stage,
)
from dronerace.learn.train import train

NAMES = ("shipped", "shipped:state", "shipped:depth_structured", "shipped:depth_long_structured",
         "shipped:depth_union_wide_structured", "shipped:depth_union_wide_structured_dense", "shipped:depth",
         "shipped:depth_long")
UNKNOWN = r"unknown stage 'nope' of the shipped chain; the shipped checkpoints: " + ", ".join(NAMES) + "$"


def test_every_stage_ships_its_checkpoint_and_config_in_the_package(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)  # found through the package, never the working directory
    package = (Path(dronerace.__file__).parent / "data" / "policies").resolve()
    assert CHAIN == ("state", "depth_structured", "depth_long_structured", "depth_union_wide_structured",
                     "depth_union_wide_structured_dense")
    assert STAGES == CHAIN + PREVIOUS == CHAIN + ("depth", "depth_long")
    files = {stage: shipped_path(stage) for stage in (SHIPPED, *STAGES)}
    assert {s: p.resolve() for s, p in files.items()} == {s: package / f"{s}.pt" for s in files}
    for path in files.values():
        state = load_checkpoint(path)
        config = load_yaml(path.with_suffix(".config.yaml"))  # the run's resolved config, beside it
        assert config["policy"]["hidden_dims"] == state["config"]["policy"]["hidden_dims"]
        train_cfg_from_dict(config, str(path))
    # each stage's last iteration (the model card's compute table)
    assert [load_checkpoint(files[s])["iter"] for s in STAGES] == [400, 356, 140, 270, 100, 356, 140]


def test_the_shipped_policy_is_the_interpolation_of_stages_4_and_5() -> None:
    """``shipped.pt``'s actor is ``(1 - ALPHA) * stage 4 + ALPHA * stage 5`` exactly, the rest stage 5's."""
    four, five, shipped = (load_checkpoint(shipped_path(s)) for s in (*CHAIN[-2:], SHIPPED))
    assert ALPHA == 0.5
    for key, weight in shipped["actor_state_dict"].items():
        assert torch.equal(weight, torch.lerp(four["actor_state_dict"][key], five["actor_state_dict"][key], ALPHA))
    assert shipped["config"] == five["config"] and shipped["iter"] == five["iter"]


def test_a_checkpoint_string_names_a_stage_or_a_path() -> None:
    assert shipped_names() == NAMES
    assert shipped_stage("shipped") == "shipped" and shipped_stage("shipped:depth_long") == "depth_long"
    assert checkpoint_file("shipped") == shipped_path() == data_path("policies", "shipped.pt")
    assert checkpoint_file("shipped:depth_long") == data_path("policies", "depth_long.pt")
    for path in ("runs/a/checkpoints/model_000001.pt", "shipped.pt", "policies/shipped:x.pt", "shippedx:y.pt"):
        assert shipped_stage(path) is None and checkpoint_file(path) == Path(path)  # a path, as before
    for bad in ("shipped:nope", "shipped:", "shipped:shipped", "shipped:depth_union_wide"):
        with pytest.raises(DroneraceError, match="of the shipped chain; the shipped checkpoints: shipped, "):
            checkpoint_file(bad)


def test_the_chain_presets_warm_start_from_the_stage_before(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    starts = {name: load_train_cfg(name).policy.warm_start
              for name in (*CHAIN, "depth", "depth_long", "depth_union_wide", "depth_analytic")}
    assert starts == {"state": "", "depth_structured": "shipped:state",
                      "depth_long_structured": "shipped:depth_structured",
                      "depth_union_wide_structured": "shipped:depth_long_structured",
                      "depth_union_wide_structured_dense": "shipped:depth_union_wide_structured",
                      "depth": "shipped:state", "depth_long": "shipped:depth", "depth_union_wide": "shipped:depth_long",
                      "depth_analytic": "shipped:state"}
    assert all(checkpoint_file(s).is_file() for s in starts.values() if s)


def test_an_unknown_stage_is_refused_when_the_config_is_read(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"policy\.warm_start: " + UNKNOWN):
        load_train_cfg("depth", ["policy.warm_start=shipped:nope"])
    preset = tmp_path / "mine.yaml"
    preset.write_text("base: depth\npolicy:\n  warm_start: shipped:nope\n")
    with pytest.raises(ConfigError, match=rf"mine\.yaml \(bases: .*depth\.yaml\): policy\.warm_start: {UNKNOWN}"):
        load_train_cfg(str(preset))


def test_a_run_warm_starts_from_a_stage_in_any_directory(tmp_path: Path, monkeypatch, tiny: list[str]) -> None:
    """``policy.warm_start=shipped:state`` from a directory without policies/: the new run starts as the
    shipped state policy, and its saved config keeps the stage's name."""
    monkeypatch.chdir(tmp_path)
    overrides = tiny + ["run.iterations=1", "ppo.learning_rate=1e-8", "ppo.schedule=fixed",
                        "policy.warm_start=shipped:state"]
    run = train("state", overrides, run_dir=tmp_path / "run", env_factory=fake_factory(None))
    g = torch.Generator().manual_seed(0)
    obs = TensorDict({"state": torch.rand(8, 18, generator=g) * 2 - 1, "waypoints": torch.rand(8, 34, generator=g),
                      "last_action": torch.rand(8, 4, generator=g) * 2 - 1}, batch_size=[8])
    assert torch.allclose(load_policy(latest_checkpoint(run))(obs), load_policy(shipped_path("state"))(obs), atol=1e-5)
    assert load_yaml(run / "config.yaml")["policy"]["warm_start"] == "shipped:state"
