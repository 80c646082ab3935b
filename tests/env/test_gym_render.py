"""render_mode="rgb_array" (chase view beside the depth image) and "depth", and RecordVideo."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from dronerace.env.config import load_env_cfg
from dronerace.env.gym_adapter import RacingGymEnv
from dronerace.env.gym_vector import RacingVectorEnv
from dronerace.gym import ENV_ID
from dronerace.sensors.chase import ChaseCfg

TINY = ["camera.width=16", "camera.height=9", "episode.max_steps=3"]
CHASE = ChaseCfg(width=32, height=18)


def test_rgb_array_is_the_chase_view_beside_the_scaled_depth_image():
    env = RacingGymEnv(load_env_cfg("cpu", TINY), render_mode="rgb_array", chase=CHASE)
    obs, _ = env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (18, 32 + 32, 3) and frame.dtype == np.uint8  # 16x9 depth scaled to 18 rows
    depth_grey = frame[:, 32:, 0].astype(float)
    expected = np.round((1 - np.repeat(np.repeat(obs["depth"][0], 2, 0), 2, 1)) * 255)
    np.testing.assert_array_equal(depth_grey, expected)
    env.close()


def test_depth_mode_returns_the_depth_frame_and_state_preset_renders_the_chase_view_only():
    env = RacingGymEnv(load_env_cfg("cpu", TINY), render_mode="depth")
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(env.render(), obs["depth"][0])
    assert RacingGymEnv(load_env_cfg("state"), render_mode="rgb_array", chase=CHASE).render().shape == (18, 32, 3)
    envs = RacingVectorEnv(load_env_cfg("state"), 3, render_mode="rgb_array", chase=CHASE)
    frames = envs.render()
    assert len(frames) == 3 and frames[0].shape == (18, 32, 3)


def test_checker_passes_with_both_render_modes_through_make():
    env = gym.make(ENV_ID, preset="cpu", render_mode="rgb_array", **{"camera.width": 16, "camera.height": 9,
                                                                      "camera.backend": "torch", "episode.max_steps": 3})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker warns (instead of failing) about most problems
        check_env(env.unwrapped)  # re-makes the env with render_mode="depth" too


def test_record_video_writes_an_mp4(tmp_path):
    pytest.importorskip("moviepy")
    env = RacingGymEnv(load_env_cfg("state", ["episode.max_steps=5"]), render_mode="rgb_array", chase=CHASE)
    env = gym.wrappers.RecordVideo(env, str(tmp_path), episode_trigger=lambda episode: episode == 0,
                                   disable_logger=True)
    env.reset(seed=0)
    for _ in range(5):
        _, _, terminated, truncated, _ = env.step(np.zeros(4, np.float32))
        if terminated or truncated:
            break
    env.close()
    assert [p.suffix for p in tmp_path.iterdir()] == [".mp4"]
