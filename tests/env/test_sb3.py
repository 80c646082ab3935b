"""The Stable-Baselines3 VecEnv wrapper and examples/sb3_ppo.py in miniature (skipped without SB3)."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from dronerace.env.config import load_env_cfg  # noqa: E402
from dronerace.env.gym_vector import RacingVectorEnv  # noqa: E402
from dronerace.env.sb3_vec_env import Sb3VecEnv  # noqa: E402
from dronerace.errors import DroneraceError  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "sb3_ppo.py"


def test_wrapper_maps_same_step_autoreset_to_sb3_infos():
    envs = Sb3VecEnv(RacingVectorEnv(load_env_cfg("state", ["episode.max_steps=2"]), 3))
    envs.seed(4)
    obs = envs.reset()
    assert obs["state"].shape == (3, 18)
    envs.step(np.zeros((3, 4), np.float32))
    obs, reward, dones, infos = envs.step(np.zeros((3, 4), np.float32))
    assert reward.dtype == np.float32 and dones.all()
    ended = envs.envs.env.last_terminations
    for i, info in enumerate(infos):
        assert info["TimeLimit.truncated"] == bool(ended.timeout[i])
        assert info["is_success"] == bool(ended.finish[i])
        assert not np.allclose(info["terminal_observation"]["state"], obs["state"][i])
    with pytest.raises(DroneraceError, match="RacingVectorEnv"):
        Sb3VecEnv(object())
    with pytest.raises(DroneraceError, match="not supported"):
        envs.set_attr("x", 1)


def test_example_trains_saves_and_reports_success_in_miniature(tmp_path):
    spec = importlib.util.spec_from_file_location("sb3_ppo", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    result = example.main(["--steps", "256", "--num-envs", "8", "--n-steps", "16", "--eval-episodes", "4",
                           "--out", str(tmp_path)])
    assert (tmp_path / "model.zip").is_file()
    assert json.loads((tmp_path / "result.json").read_text()) == result
    assert result["env_steps"] >= 256 and 0.0 <= result["success"] <= 1.0
    assert result["success"] + result["crash"] + result["timeout"] == pytest.approx(1.0)
