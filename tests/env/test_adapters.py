"""The Gymnasium and rsl_rl adapters, and the camera following randomize()."""

import numpy as np
import torch
from gymnasium.utils.env_checker import check_env
from rsl_rl.env import VecEnv

from dronerace.env.config import load_env_cfg
from dronerace.env.gym_adapter import RacingGymEnv
from dronerace.env.racing_env import RacingEnv
from dronerace.env.vec_env import RslRlVecEnv
from dronerace.sensors.camera import render_depth
from dronerace.sensors.pinhole import camera_pose_w

TINY_CAMERA = ["camera.width=16", "camera.height=9"]


def test_gymnasium_checker_passes_state_only_and_with_depth():
    check_env(RacingGymEnv(load_env_cfg("state")), skip_render_check=True)
    env = RacingGymEnv(load_env_cfg("cpu", [*TINY_CAMERA, "camera.backend=torch"]))
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=1)
    assert obs["depth"].shape == (1, 9, 16) and obs["depth"].dtype == np.float32


def test_gym_step_reports_truncation_at_the_time_limit():
    env = RacingGymEnv(load_env_cfg("state", ["episode.max_steps=1", "init.lateral_max=0"]))
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0, -0.45, 0.0], np.float32))
    assert isinstance(reward, float)
    assert truncated != terminated  # one step with max_steps = 1 always ends the episode
    assert truncated == (info["Episode_Termination/timeout"] == 1.0)


def test_rsl_rl_adapter_contract():
    env = RslRlVecEnv(RacingEnv(load_env_cfg("state"), 3, "cpu", 0))
    assert isinstance(env, VecEnv)
    assert (env.num_envs, env.num_actions, env.max_episode_length) == (3, 4, 150)
    obs = env.get_observations()
    assert obs["policy"].shape == (3, 56)
    env.episode_length_buf = torch.tensor([5, 6, 7])
    assert env.env.episode_length_buf.tolist() == [5, 6, 7]
    obs, reward, done, extras = env.step(torch.zeros(3, 4))
    assert reward.shape == (3,) and done.shape == (3,) and extras["time_outs"].shape == (3,)
    assert env.cfg["episode"]["max_steps"] == 150


def test_rsl_rl_runner_trains_one_iteration(tmp_path):
    from rsl_rl.runners import OnPolicyRunner

    env = RslRlVecEnv(RacingEnv(load_env_cfg("state"), 4, "cpu", 0))
    train_cfg = {
        "num_steps_per_env": 4, "save_interval": 100, "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
        "algorithm": {"class_name": "PPO", "learning_rate": 1e-3, "num_learning_epochs": 1, "num_mini_batches": 1,
                      "schedule": "fixed", "entropy_coef": 0.0, "gamma": 0.99, "lam": 0.95},
        "actor": {"class_name": "MLPModel", "hidden_dims": [16], "activation": "elu",
                  "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 1.0}},
        "critic": {"class_name": "MLPModel", "hidden_dims": [16], "activation": "elu"},
    }
    runner = OnPolicyRunner(env, train_cfg, log_dir=None, device="cpu")
    runner.learn(1)


def test_randomize_tells_the_warp_camera_which_scenes_changed():
    env = RacingEnv(load_env_cfg("cpu", TINY_CAMERA), 3, "cpu", 0)
    env.randomize(torch.tensor([1]))
    s = env.quad.state
    cam_pos, cam_quat = camera_pose_w(s.pos_w, s.quat_w, env.state.mount_pos_b, env.state.mount_tilt)
    expected = render_depth(env.world.scene, cam_pos, cam_quat,
                            load_env_cfg("cpu", [*TINY_CAMERA, "camera.backend=torch"]).camera)
    torch.testing.assert_close(env.get_observations()["depth"], expected, atol=1e-3, rtol=0)
    env.close()
