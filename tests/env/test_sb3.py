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



LEARNING_STEPS = 6 * 256 * 160
"""Six PPO updates of the example's own configuration (256 envs x 160 steps, eager physics)."""
MIN_LATE_RETURN = -31.6
"""Mean episode return of the 5th and 6th rollouts (seed 0) that learning must reach (see the test)."""


def test_example_learns_in_its_first_updates(tmp_path):
    """A regression guard on learning itself, sized for CI: six updates (246k env steps, about 65 s
    measured on 2 shared cores at load ~10) of examples/sb3_ppo.py from seed 0 on one thread.

    The threshold comes from the curve logs (``curve.jsonl``) of the three 12.5 M-step runs of the
    example (issue 38; experiments/sb3/seed{0,1,2}/): the mean return of the episodes ended in
    rollouts 5-6 was -30.91 (seed 0, what this test flies), -31.97 (seed 1) and -30.44 (seed 2),
    while the same run with the policy frozen (``--lr 0``, seed 0; experiments/sb3/early/) got
    -32.38. :data:`MIN_LATE_RETURN` = -31.6 sits 0.7 below seed 0's value and 0.8 above the frozen
    policy's, so a change to the env, the adapters or the example that stops learning fails here.
    """
    spec = importlib.util.spec_from_file_location("sb3_ppo", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the logs the threshold comes from used one thread
    try:
        example.main(["--steps", str(LEARNING_STEPS), "--seed", "0", "--eval-episodes", "4", "--out", str(tmp_path)])
    finally:
        torch.set_num_threads(threads)
    rows = [json.loads(line) for line in (tmp_path / "curve.jsonl").read_text().splitlines()]
    assert [r["env_steps"] for r in rows] == [256 * 160 * (i + 1) for i in range(6)]
    late = rows[-2:]
    late_return = sum(r["return_mean"] * r["episodes"] for r in late) / sum(r["episodes"] for r in late)
    assert late_return >= MIN_LATE_RETURN, f"mean episode return {late_return:.2f} after {LEARNING_STEPS} env steps"
