"""The memory estimate's primitive count is the scene the env builds."""

from __future__ import annotations

import pytest

from dronerace.env.memory import scene_prims
from dronerace.env.racing_env import RacingEnv
from dronerace.learn.config import load_train_cfg


@pytest.mark.parametrize("preset", ["depth_union_wide", "depth_structured"])
def test_scene_prims_counts_every_slot_of_the_random_worlds(preset: str) -> None:
    """With the structured kinds on, their line poles and frames take slots too (the estimate had
    counted the paper's obstacles only)."""
    cfg = load_train_cfg(preset, ["env.sim.compile=false"]).env
    env = RacingEnv(cfg, 2, "cpu", seed=0)
    assert scene_prims(cfg) == env.world.scene.num_prims
