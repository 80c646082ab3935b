"""The Stable-Baselines3 VecEnv wrapper and examples/sb3_ppo.py in miniature (skipped without SB3)."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import torch

pytest.importorskip("stable_baselines3")

from dronerace.env.config import load_env_cfg  # noqa: E402
from dronerace.env.gym_adapter import to_numpy  # noqa: E402
from dronerace.env.gym_vector import RacingVectorEnv  # noqa: E402
from dronerace.env.racing_env import RacingEnv  # noqa: E402
from dronerace.env.sb3_vec_env import Sb3VecEnv  # noqa: E402
from dronerace.env.terminations import Termination  # noqa: E402
from dronerace.errors import DroneraceError  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "sb3_ppo.py"


def test_wrapper_maps_same_step_autoreset_to_sb3_infos():
    envs = Sb3VecEnv(RacingVectorEnv(load_env_cfg("state", ["episode.max_steps=2"]), 3))
    envs.seed(4)
    obs = envs.reset()
    assert obs["state"].shape == (3, 18)
    envs.step(np.zeros((3, 4), np.float32))
    inner, seen = envs.envs.env, []
    racing_step = inner.step

    def keep_step_info(actions):
        out = racing_step(actions)
        seen.append(out[3]["step"])
        return out

    inner.step = keep_step_info
    obs, reward, dones, infos = envs.step(np.zeros((3, 4), np.float32))
    assert reward.dtype == np.float32 and dones.all()
    ended = seen[0]
    for i, info in enumerate(infos):
        assert info["TimeLimit.truncated"] == bool(ended.timed_out[i])
        assert info["is_success"] == bool(ended.termination[i] == Termination.FINISH)
        assert not np.allclose(info["terminal_observation"]["state"], obs["state"][i])
    with pytest.raises(DroneraceError, match="RacingVectorEnv"):
        Sb3VecEnv(object())
    with pytest.raises(DroneraceError, match="not supported"):
        envs.set_attr("x", 1)


def test_wrapper_transitions_equal_racing_env_steps():
    """Same seed, same actions (some beyond the Box): observations, rewards, dones and terminal
    observations equal the bare RacingEnv's, episode ends and autoresets included."""
    cfg, n = load_env_cfg("state", ["episode.max_steps=7"]), 4
    ref = RacingEnv(cfg, n, seed=3, world_per_episode=True, keep_final_obs=True)
    ref.seed(3)
    envs = Sb3VecEnv(RacingVectorEnv(cfg, n, seed=3))
    envs.seed(3)
    space = envs.observation_space

    def same(a: dict, b: dict) -> bool:
        return all(np.allclose(a[k], b[k]) for k in b)

    assert same(to_numpy(ref.randomize(), space), envs.reset())
    rng, ends = np.random.default_rng(0), 0
    for _ in range(16):
        actions = rng.normal(0.0, 0.9, (n, 4)).astype(np.float32)
        ref_obs, ref_reward, ref_done, extras = ref.step(torch.from_numpy(actions))
        obs, reward, dones, infos = envs.step(actions)
        assert same(to_numpy(ref_obs, space), obs)
        assert np.allclose(reward, ref_reward.numpy()) and (dones == ref_done.numpy()).all()
        final = to_numpy(extras["step"].final_obs, space) if dones.any() else {}
        for k, i in enumerate(np.flatnonzero(dones)):
            assert same({key: value[k] for key, value in final.items()}, infos[i]["terminal_observation"])
            assert np.allclose(infos[i]["terminal_observation"]["last_action"], np.clip(actions[i], -1, 1))
            ends += 1
    assert ends >= n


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
