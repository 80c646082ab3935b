"""Train presets and the TrainCfg loader."""

from __future__ import annotations

import dataclasses

import pytest

from dronerace.errors import ConfigError
from dronerace.learn.config import Schedule, load_train_cfg, preset_names


def test_paper_preset_is_the_paper() -> None:
    cfg = load_train_cfg("paper")
    assert cfg.env_preset == "paper" and cfg.num_envs == 512
    ppo = cfg.ppo
    assert (ppo.num_steps_per_env, ppo.minibatch_size, ppo.num_learning_epochs) == (1024, 32768, 8)
    assert (ppo.learning_rate, ppo.schedule, ppo.desired_kl) == (1e-3, Schedule.ADAPTIVE, 0.016)
    assert (ppo.gamma, ppo.lam, ppo.clip_param, ppo.value_loss_coef) == (0.99, 0.95, 0.2, 2.0)
    assert (ppo.entropy_coef, ppo.max_grad_norm, ppo.reward_scale, ppo.bounds_loss_coef) == (0.0, 1.0, 0.1, 1e-4)
    assert cfg.policy.hidden_dims == (256, 128, 128, 64) and not cfg.policy.separate_critic
    assert cfg.run.iterations == 1000 and not cfg.run.naive
    assert (cfg.env.camera.width, cfg.env.camera.height) == (480, 270)


def test_every_preset_loads() -> None:
    assert set(preset_names()) >= {"paper", "cpu", "state"}
    assert (load_train_cfg("cpu").env.camera.height, load_train_cfg("cpu").env.camera.width) == (36, 64)
    assert load_train_cfg("state").env.obs.camera is False


def test_overrides_reach_env_and_ppo() -> None:
    cfg = load_train_cfg("state", ["env.episode.max_steps=99", "ppo.learning_rate=3.0e-4", "run.naive=true"])
    assert cfg.env.episode.max_steps == 99 and cfg.ppo.learning_rate == 3e-4 and cfg.run.naive
    assert load_train_cfg("state", ["env_preset=cpu"]).env.camera.width == 64


def test_preset_file_errors(tmp_path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("env_preset: state\nppo:\n  horizon: 3\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: ppo.horizon: unknown field"):
        load_train_cfg(str(bad))
    with pytest.raises(ConfigError, match="train config file not found"):
        load_train_cfg(str(tmp_path / "missing.yaml"))
    with pytest.raises(ConfigError, match="unknown env preset 'nope'"):
        load_train_cfg("state", ["env_preset=nope"])
    with pytest.raises(ConfigError, match="privileged_critic: needs policy.separate_critic=true"):
        load_train_cfg("state", ["policy.privileged_critic=true"])
    with pytest.raises(ConfigError, match="ppo.mirror_augment: a DAgger round replaces the PPO update"):
        load_train_cfg("state", ["ppo.mirror_augment=true", "dagger.teacher=runs/t/model.pt"])
    with pytest.raises(ConfigError, match="episode.mirror: applies to mode track only"):
        load_train_cfg("state", ["env.episode.mirror=true"])
    with pytest.raises(ConfigError, match="ppo.mirror_loss_coef: needs ppo.mirror_augment=true"):
        load_train_cfg("state", ["ppo.mirror_loss_coef=1.0"])
    with pytest.raises(ConfigError, match="ppo.lr_min: 0.1 is above lr_max 0.01"):
        load_train_cfg("state", ["ppo.lr_min=0.1"])
    with pytest.raises(ConfigError, match="policy.activation: 'gelu' is not one of elu, relu, tanh"):
        load_train_cfg("state", ["policy.activation=gelu"])


def test_every_shipped_preset_loads_and_the_close_stages_differ_from_long_only_in_their_worlds() -> None:
    cfgs = {name: load_train_cfg(name) for name in preset_names()}
    assert {"depth", "depth_long", "depth_close", "depth_block", "depth_slalom", "depth_cage", "depth_mix",
            "depth_ground", "depth_bounds", "depth_union", "depth_union_wide"} <= set(cfgs)
    long, close, block = cfgs["depth_long"], cfgs["depth_close"], cfgs["depth_block"]
    assert close.env.world.obstacles.extra_clearance == 0.0 and long.env.world.obstacles.extra_clearance == 1.0
    assert close.env.world.generator.r_range == (3.0, 18.0) and close.env.world.generator.size_range == (1.0, 2.0)
    assert (close.ppo, close.curriculum, close.env.episode) == (long.ppo, long.curriculum, long.env.episode)
    # the shipped stage 4 is depth_close plus blockers, and runs 62 iterations instead of 45
    assert block.env.world.obstacles.blocker_share == 0.5 and close.env.world.obstacles.blocker_share == 0.0
    assert dataclasses.replace(block.env.world.obstacles, blocker_share=0.0) == close.env.world.obstacles
    assert (block.env.world.generator, block.ppo, block.curriculum) == (close.env.world.generator, close.ppo,
                                                                         close.curriculum)
    assert (block.run.iterations, close.run.iterations) == (62, 45)
    # the slalom attempt (not shipped) is depth_block with short, oblique legs, every segment blocked
    slalom = cfgs["depth_slalom"]
    assert slalom.env.world.generator == dataclasses.replace(block.env.world.generator, r_range=(3.0, 6.0),
                                                             gamma_range=(0.0, 0.6))
    assert slalom.env.world.obstacles == dataclasses.replace(block.env.world.obstacles, blocker_share=1.0)
    assert (slalom.ppo, slalom.curriculum, slalom.env.episode) == (block.ppo, block.curriculum, block.env.episode)
    # the cage attempt (not shipped) is depth_block with cages and poles at half the gates, 55 iterations
    cage = cfgs["depth_cage"]
    dressing = dataclasses.replace(block.env.world.obstacles.dressing, cage_share=0.5, pole_share=0.5)
    assert cage.env.world.obstacles == dataclasses.replace(block.env.world.obstacles, dressing=dressing)
    assert cage.env.world.generator == block.env.world.generator and cage.run.iterations == 55
    assert (cage.ppo, cage.curriculum, cage.env.episode, cage.policy) == (block.ppo, block.curriculum,
                                                                          block.env.episode, block.policy)
    # the fifth stage is depth_block with a tight segment (the mix's default ranges) on half the tracks
    mix = cfgs["depth_mix"]
    tight = dataclasses.replace(block.env.world.generator.mix, share=0.5)
    assert mix.env.world.generator == dataclasses.replace(block.env.world.generator, mix=tight)
    assert (tight.psi_range, tight.theta_range, tight.gamma_range, tight.r_range) == ((-1.57, 1.57), (-0.8, 0.8),
                                                                                      (0.0, 0.8), (3.0, 8.0))
    assert mix.env.world.obstacles == block.env.world.obstacles and mix.run.iterations == 150
    assert (mix.ppo, mix.curriculum, mix.env.episode) == (block.ppo, block.curriculum, block.env.episode)
    assert mix.policy.warm_start == "policies/two_process/stage4.pt"
    # the sixth stage is depth_mix with the ground nearer the gates, from depth_mix's end, 60 iterations
    ground = cfgs["depth_ground"]
    assert ground.env.world == dataclasses.replace(
        mix.env.world, obstacles=dataclasses.replace(mix.env.world.obstacles, ground_dist=(-1.5, 2.0)))
    assert (ground.ppo, ground.env.episode, ground.encoder) == (mix.ppo, mix.env.episode, mix.encoder)
    assert ground.curriculum == dataclasses.replace(mix.curriculum, start=0.5) and ground.run.iterations == 60
    assert ground.policy.warm_start == "policies/two_process/stage5.pt"
    # its variant closes the virtual walls in to 3-8 m beyond the track's outermost waypoints
    bounds = cfgs["depth_bounds"]
    assert bounds.env.world == dataclasses.replace(ground.env.world, bounds_margin=(3.0, 8.0))
    # and starts at a tenth of the default learning rate (from 1e-3 the first update wrecked it)
    assert bounds.ppo == dataclasses.replace(ground.ppo, learning_rate=1e-4)
    assert dataclasses.replace(bounds, env=ground.env, ppo=ground.ppo) == ground
    # stages 4-6 as one: depth_ground's worlds from stage 3, the curriculum from 0, 320 iterations
    union = cfgs["depth_union"]
    assert union.env == ground.env and (union.ppo, union.encoder) == (ground.ppo, ground.encoder)
    assert union.curriculum == dataclasses.replace(ground.curriculum, start=0.0) and union.run.iterations == 320
    assert union.policy == dataclasses.replace(ground.policy, warm_start="policies/two_process/stage3.pt")
    # the shipped stage 4: depth_union with a wider trunk, for the 270 iterations that fit the budget
    wide = cfgs["depth_union_wide"]
    assert wide.policy == dataclasses.replace(union.policy, hidden_dims=(512, 256, 128, 64))
    assert wide.run.iterations == 270 and dataclasses.replace(wide, policy=union.policy, run=union.run) == union
    # its asymmetric-critic variant: the critic (stage 3's widths) reads the 16 nearest primitives
    pcritic = cfgs["depth_union_wide_pcritic"]
    assert pcritic.policy == dataclasses.replace(wide.policy, separate_critic=True, critic_geometry=True,
                                                 critic_hidden_dims=(256, 128, 128, 64))
    assert pcritic.env == dataclasses.replace(wide.env, obs=dataclasses.replace(wide.env.obs, geometry=16))
    assert dataclasses.replace(pcritic, policy=wide.policy, env=wide.env) == wide


def test_teacher_and_student_are_stage_2_with_privileged_geometry_and_dagger() -> None:
    depth, teacher, student = (load_train_cfg(name) for name in ("depth", "teacher", "student"))
    # the teacher: stage 2's worlds, curriculum, PPO and warm start, no camera, the privileged group
    assert teacher.env == dataclasses.replace(depth.env, obs=dataclasses.replace(depth.env.obs, camera=False,
                                                                                 geometry=16))
    assert (teacher.ppo, teacher.curriculum, teacher.policy) == (depth.ppo, depth.curriculum, depth.policy)
    assert not teacher.dagger.teacher
    # the student: stage 2's deployable policy and worlds, trained by DAgger on the teacher's labels
    assert student.env == dataclasses.replace(depth.env, obs=dataclasses.replace(depth.env.obs, geometry=16))
    assert (student.encoder, student.policy, student.curriculum) == (depth.encoder, depth.policy, depth.curriculum)
    assert student.dagger.teacher == "runs/teacher"


def test_per_rank_overrides_split_envs_and_minibatch() -> None:
    from dronerace.learn.config import per_rank_overrides

    block = load_train_cfg("depth_block")  # 512 envs, minibatches of 25600
    assert per_rank_overrides(block, "depth_block", 2) == ["num_envs=256", "ppo.minibatch_size=12800"]
    assert per_rank_overrides(block, "depth_block", 1) == ["num_envs=512", "ppo.minibatch_size=25600"]
    with pytest.raises(ConfigError, match="depth_block's num_envs 512 and ppo.minibatch_size 25600 must both divide"):
        per_rank_overrides(block, "depth_block", 3)
