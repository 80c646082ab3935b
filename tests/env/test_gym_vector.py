"""The Gymnasium vector env against SyncVectorEnv over the single-env adapter, and registration."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import dronerace.gym  # noqa: F401  (registers dronerace/Race-v0)
from dronerace.env.config import load_env_cfg
from dronerace.env.gym_adapter import RacingGymEnv
from dronerace.env.gym_vector import RacingVectorEnv
from dronerace.env.racing_env import RacingEnv
from dronerace.errors import ConfigError, DroneraceError
from dronerace.gym import ENV_ID, env_cfg

TINY_CAMERA = ["camera.width=16", "camera.height=9"]
# every random draw is degenerate: one track, a fixed spawn and camera mount (SyncVectorEnv seeds its
# sub-envs s, s+1, ... while the batched env shares one stream, so only such draws can match for N > 1)
FIXED = ["episode.mode=track", "episode.track=kebab", "episode.max_steps=6", "init.along_line=[0, 0]",
         "init.lateral_max=0", "init.line_attitude_prob=1", "init.roll_max=0", "init.lin_vel_max=0",
         "init.ang_vel_max=0", "init.aer_max=0", "init.throttle=[-1, -1]", "camera.mount_pos_range=[0, 0, 0]",
         "camera.tilt_range_deg=0"]


def assert_same(x, y, exact: bool) -> None:
    """Equal nested dicts / arrays / object arrays; floats within 1e-6 unless ``exact``."""
    if isinstance(x, dict):
        assert sorted(x) == sorted(y)
        for key in x:
            assert_same(x[key], y[key], exact)
    elif isinstance(x, np.ndarray) and x.dtype == object:
        assert [v is None for v in x] == [v is None for v in y]
        for u, v in zip(x, y, strict=True):
            if u is not None:
                assert_same(u, v, exact)
    elif exact or not np.issubdtype(np.asarray(x).dtype, np.floating):
        np.testing.assert_equal(x, y)
    else:
        np.testing.assert_allclose(x, y, rtol=1e-6, atol=1e-6)


def assert_same_transitions(cfg, num_envs: int, steps: int, seed: int = 3) -> int:
    """Step RacingVectorEnv and SyncVectorEnv(SAME_STEP) of RacingGymEnv with the same random actions;
    returns the number of autoresets seen. N = 1 is bit-exact; for N > 1 batched float kernels may
    round the last bit differently (seen: rewards 1 ulp apart), so floats match within 1e-6."""
    exact = num_envs == 1
    ours = RacingVectorEnv(cfg, num_envs)
    sync = SyncVectorEnv([lambda: RacingGymEnv(cfg) for _ in range(num_envs)], autoreset_mode=AutoresetMode.SAME_STEP)
    assert ours.single_observation_space == sync.single_observation_space
    assert ours.observation_space == sync.observation_space and ours.action_space == sync.action_space
    obs_a, info_a = ours.reset(seed=seed)
    obs_b, info_b = sync.reset(seed=seed)
    assert_same(obs_a, obs_b, exact)
    assert info_a == info_b == {}
    rng = np.random.default_rng(0)
    resets = 0
    for _ in range(steps):
        actions = rng.uniform(-1, 1, (num_envs, 4)).astype(np.float32)
        a, b = ours.step(actions), sync.step(actions)
        for x, y in zip(a, b, strict=True):
            assert_same(x, y, exact)
        assert a[1].dtype == b[1].dtype and a[2].dtype == b[2].dtype == np.bool_
        resets += int(a[4]["_final_obs"].sum()) if a[4] else 0
    ours.close()
    sync.close()
    return resets


def test_one_env_equals_sync_vector_env_with_random_worlds_depth_and_autoresets():
    cfg = load_env_cfg("cpu", [*TINY_CAMERA, "episode.max_steps=4"])
    assert assert_same_transitions(cfg, 1, 14) >= 3


def test_batched_env_equals_sync_vector_env_when_the_draws_do_not_matter():
    cfg = load_env_cfg("state", FIXED)
    assert assert_same_transitions(cfg, 3, 14) >= 6


def test_metadata_spaces_and_the_final_observation():
    envs = RacingVectorEnv(load_env_cfg("state", ["episode.max_steps=2"]), 4)
    assert envs.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
    assert envs.single_action_space.shape == (4,) and envs.action_space.shape == (4, 4)
    assert envs.observation_space["waypoints"].shape == (4, 34)
    obs, _ = envs.reset(seed=0)
    assert envs.observation_space.contains(obs)
    envs.step(np.zeros((4, 4), np.float32))
    obs, _, terminated, truncated, info = envs.step(np.zeros((4, 4), np.float32))
    assert (terminated | truncated).all() and info["_final_obs"].all()
    # the returned observation is the next episode's first; the final one is the ended episode's last
    assert not np.allclose(info["final_obs"][0]["state"], obs["state"][0])
    assert envs.single_observation_space.contains(info["final_obs"][0])


def test_make_and_make_vec_reach_every_config_field():
    env = gym.make(ENV_ID, preset="state", track="circle", episode={"max_steps": 7}, **{"rewards.weights.progress": 0.5})
    cfg = env.unwrapped.env.cfg
    assert (cfg.episode.mode.value, cfg.episode.track, cfg.episode.max_steps) == ("track", "circle", 7)
    assert cfg.rewards.weights.progress == 0.5 and not cfg.obs.camera
    env.close()
    envs = gym.make_vec(ENV_ID, num_envs=5, vectorization_mode="vector_entry_point", preset="state",
                        max_episode_steps=9)
    assert isinstance(envs, RacingVectorEnv) and envs.num_envs == 5 and envs.env.cfg.episode.max_steps == 9
    envs.close()
    assert gym.make(f"dronerace.gym:{ENV_ID}", preset="state").unwrapped.env.cfg.obs.camera is False


@pytest.mark.parametrize("kwargs, message", [
    ({"preset": "nope"}, "unknown env preset 'nope'"),
    ({"episode": {"max_stepz": 3}}, "did you mean 'max_steps'"),
    ({"camera.widht": 3}, "did you mean 'width'"),
    ({"wrold": {}}, "did you mean 'world'"),
    ({"episode": {"max_steps": 0}}, "max_steps"),
    ({"episode": {"max_steps": 5}, "episode.max_steps": 6}, "given twice"),
])
def test_bad_keywords_are_config_errors(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        env_cfg(**{"preset": "state", **kwargs})


def test_unknown_track_and_bad_inputs_raise_clear_errors():
    with pytest.raises(DroneraceError, match="nope"):
        gym.make(ENV_ID, preset="state", track="nope")
    envs = RacingVectorEnv(load_env_cfg("state"), 2)
    envs.reset(seed=0)
    with pytest.raises(DroneraceError, match=r"shape \(2, 4\), got \(4,\)"):
        envs.step(np.zeros(4, np.float32))
    with pytest.raises(DroneraceError, match="seed must be an int"):
        envs.reset(seed=[0, 1])
    env = RacingGymEnv(load_env_cfg("state"))
    env.reset(seed=0)
    with pytest.raises(DroneraceError, match=r"shape \(4,\), got \(2, 4\)"):
        env.step(np.zeros((2, 4), np.float32))
    with pytest.raises(DroneraceError, match="render_mode must be one of"):
        RacingVectorEnv(load_env_cfg("state"), 2, render_mode="human")
    with pytest.raises(DroneraceError, match="needs the depth camera"):
        RacingGymEnv(load_env_cfg("state"), render_mode="depth")


def test_final_obs_equals_the_observation_the_env_would_have_shown_without_the_reset():
    ended = RacingEnv(load_env_cfg("cpu", [*TINY_CAMERA, "episode.max_steps=2"]), 4, keep_final_obs=True)
    going = RacingEnv(load_env_cfg("cpu", [*TINY_CAMERA, "episode.max_steps=3"]), 4)
    for _ in range(2):
        actions = torch.zeros(4, 4)
        _, _, done, extras = ended.step(actions)
        obs, _, going_done, _ = going.step(actions)
    final_obs = extras["step"].final_obs
    assert done.all() and final_obs.batch_size == torch.Size([4])
    keep = ~going_done  # envs that crashed in both runs were re-spawned in the reference too
    assert keep.any()
    for key in ("policy", "depth"):
        torch.testing.assert_close(final_obs[key][keep], obs[key][keep])


def test_track_and_section_keywords_merge():
    cfg = env_cfg(preset="state", track="kebab", episode={"max_steps": 7}, max_episode_steps=None)
    assert (cfg.episode.mode.value, cfg.episode.track, cfg.episode.max_steps) == ("track", "kebab", 7)
    with pytest.raises(ConfigError, match="episode.track is given twice"):
        env_cfg(preset="state", track="kebab", episode={"track": "turns"})
