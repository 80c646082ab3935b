"""Train presets and the TrainCfg loader."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
import textwrap
from pathlib import Path

import pytest
import yaml

from dronerace.cfg import RETIRED_AT_COMMIT, data_path, load_yaml, to_dict
from dronerace.errors import ConfigError
from dronerace.learn.config import (
    MAX_BASE_DEPTH,
    Schedule,
    TrainCfg,
    load_train_cfg,
    load_train_preset,
    preset_names,
    train_cfg_from_dict,
)
from dronerace.world.kind_config import SegmentKindsCfg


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
    with pytest.raises(ConfigError, match="episode.mirror: applies to mode track only"):
        load_train_cfg("state", ["env.episode.mirror=true"])
    with pytest.raises(ConfigError, match="ppo.lr_min: 0.1 is above lr_max 0.01"):
        load_train_cfg("state", ["ppo.lr_min=0.1"])
    with pytest.raises(ConfigError, match="policy.activation: 'gelu' is not one of elu, relu, tanh"):
        load_train_cfg("state", ["policy.activation=gelu"])


EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
LOST = ("depth_block", "depth_bounds", "depth_cage", "depth_close", "depth_ground", "depth_mix", "depth_slalom",
        "depth_union")
"""The presets of lost experiments and of the previous release, not installed: experiments/configs/NAME.yaml."""


def _preset(name: str) -> str:
    """A train preset by name: a shipped one, or a lost experiment's file in experiments/configs/."""
    return str(EXPERIMENTS / "configs" / f"{name}.yaml") if name in LOST else name


def test_the_package_ships_the_chain_and_the_open_issues_presets_only() -> None:
    assert preset_names() == ["cpu", "depth", "depth_analytic", "depth_long", "depth_long_structured", "depth_structured",
                              "depth_union_wide", "depth_union_wide_structured", "depth_union_wide_structured_dense",
                              "paper", "state"]
    assert not set(LOST) & set(preset_names())


def test_every_preset_loads_and_the_close_stages_differ_from_long_only_in_their_worlds() -> None:
    cfgs = {name: load_train_cfg(_preset(name)) for name in [*preset_names(), *LOST]}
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
    assert mix.policy.warm_start == "experiments/two_process/stage4.pt"
    # the sixth stage is depth_mix with the ground nearer the gates, from depth_mix's end, 60 iterations
    ground = cfgs["depth_ground"]
    assert ground.env.world == dataclasses.replace(
        mix.env.world, obstacles=dataclasses.replace(mix.env.world.obstacles, ground_dist=(-1.5, 2.0)))
    assert (ground.ppo, ground.env.episode, ground.encoder) == (mix.ppo, mix.env.episode, mix.encoder)
    assert ground.curriculum == dataclasses.replace(mix.curriculum, start=0.5) and ground.run.iterations == 60
    assert ground.policy.warm_start == "experiments/two_process/stage5.pt"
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
    assert union.policy == dataclasses.replace(ground.policy, warm_start="shipped:depth_long")
    # the shipped stage 4: depth_union with a wider trunk, for the 270 iterations that fit the budget
    wide = cfgs["depth_union_wide"]
    assert wide.policy == dataclasses.replace(union.policy, hidden_dims=(512, 256, 128, 64))
    assert wide.run.iterations == 270 and dataclasses.replace(wide, policy=union.policy, run=union.run) == union


def test_the_structured_preset_is_depth_with_half_its_envs_on_the_structured_kinds_and_a_4x_camera() -> None:
    depth, structured = load_train_cfg("depth"), load_train_cfg("depth_structured")
    shares = structured.env.world.generator.kinds.shares()
    assert sum(shares) == pytest.approx(0.5) and min(shares) > 0.0  # every kind, half the envs in all
    assert (structured.env.camera.supersample, depth.env.camera.supersample) == (4, 2)
    world = structured.env.world
    paper = dataclasses.replace(world, generator=dataclasses.replace(world.generator, kinds=SegmentKindsCfg()))
    env = dataclasses.replace(structured.env, world=paper, camera=depth.env.camera)
    assert dataclasses.replace(structured, env=env) == depth


# --- options retired with their lost experiments ---------------------------------------------------

ASKING_FOR_RETIRED = {
    "depth_block_opt": "policy.warm_start_optimizer", "depth_ground_opt": "policy.warm_start_optimizer",
    "depth_union_sym": "ppo.mirror_augment", "depth_union_sym_loss": "ppo.mirror_augment",
    "depth_union_wide_pcritic": "env.obs.geometry", "depth_union_wide_pcritic_ft": "env.obs.geometry",
}
"""The saved configs of lost experiments that used a retired option, and the first one they set."""


def _retired_error(option: str) -> str:
    return (rf": {re.escape(option)}: .*: this option was retired with the lost experiment that used it "
            rf"\(experiments/(README|narratives)\.md, .*\); only its default .* is accepted\. Its code is at "
            rf"commit {RETIRED_AT_COMMIT}$")


@pytest.mark.parametrize("path", sorted(EXPERIMENTS.glob("*/*.config.yaml")), ids=lambda p: p.stem)
def test_saved_configs_load_with_retired_options_dropped_or_refused_by_name(path: Path) -> None:
    """A run's resolved config holds every retired option; at its default it is dropped, otherwise
    (the experiment that used it) loading fails naming it, its record and the commit that runs it."""
    data, name = load_yaml(path), path.name.removesuffix(".config.yaml")
    if name in ASKING_FOR_RETIRED:
        with pytest.raises(ConfigError, match=_retired_error(ASKING_FOR_RETIRED[name])):
            train_cfg_from_dict(data, str(path))
    else:
        train_cfg_from_dict(data, str(path))


def test_the_shipped_config_holds_no_retired_option_and_loads_as_written() -> None:
    """shipped.config.yaml is its run's config.yaml less the retired options (at their defaults there;
    shipped.pt's own config still holds them: tests/learn/test_checkpoint.py)."""
    path = data_path("policies", "shipped.config.yaml")
    data = load_yaml(path)
    assert "dagger" not in data and not {"mirror_augment", "mirror_loss_coef"} & set(data["ppo"])
    assert not {"critic", "geometry", "clearance_max"} & set(data["env"]["obs"])
    saved, loaded = _leaves(data), _leaves(to_dict(train_cfg_from_dict(data, str(path))))
    assert saved == {k: loaded[k] for k in saved}


@pytest.mark.parametrize("override, option", [
    ("ppo.mirror_augment=true", "ppo.mirror_augment"), ("ppo.mirror_loss_coef=1.0", "ppo.mirror_loss_coef"),
    ("policy.warm_start_optimizer=true", "policy.warm_start_optimizer"),
    ("policy.critic_hidden_dims=[64]", "policy.critic_hidden_dims"),
    ("policy.privileged_critic=true", "policy.privileged_critic"), ("dagger.teacher=runs/t", "dagger"),
    ("env.obs.geometry=16", "env.obs.geometry"),
    ("env.rewards.weights.proximity=-0.5", "env.rewards.weights.proximity"),
])
def test_a_retired_option_on_the_command_line_is_refused_at_any_value_but_its_default(override: str,
                                                                                        option: str) -> None:
    with pytest.raises(ConfigError, match=_retired_error(option)):
        load_train_cfg("state", [override])
    key = override.split("=")[0]
    assert load_train_cfg("state", [f"{key}={_default_text(key)}"]) == load_train_cfg("state")


def _default_text(key: str) -> str:
    """The retired option ``key``'s default as a command-line value."""
    return {"policy.critic_hidden_dims": "[]", "dagger.teacher": "''", "env.obs.geometry": "0",
            "ppo.mirror_loss_coef": "0.0", "env.rewards.weights.proximity": "0.0"}.get(key, "false")


@pytest.mark.parametrize("name", ["teacher", "student", "depth_union_sym", "depth_union_wide_pcritic"])
def test_the_lost_experiments_presets_are_records_refused_by_name(name: str) -> None:
    path = EXPERIMENTS / "configs" / f"{name}.yaml"
    assert path.read_text().startswith(f"# Needs the code at commit {RETIRED_AT_COMMIT}"), "its header names the commit"
    option = {"teacher": "env.obs.geometry", "student": "env.obs.geometry", "depth_union_sym": "ppo.mirror_augment",
              "depth_union_wide_pcritic": "env.obs.geometry"}[name]
    with pytest.raises(ConfigError, match=_retired_error(option)):
        load_train_cfg(str(path))


def _leaves(tree: dict, prefix: str = "") -> dict:
    """Dotted leaf -> value of a nested mapping."""
    out: dict = {}
    for key, value in tree.items():
        out |= _leaves(value, f"{prefix}{key}.") if isinstance(value, dict) else {f"{prefix}{key}": value}
    return out


def test_per_rank_overrides_split_envs_and_minibatch() -> None:
    from dronerace.learn.config import per_rank_overrides

    block = load_train_cfg(_preset("depth_block"))  # 512 envs, minibatches of 25600
    assert per_rank_overrides(block, "depth_block", 2) == ["num_envs=256", "ppo.minibatch_size=12800"]
    assert per_rank_overrides(block, "depth_block", 1) == ["num_envs=512", "ppo.minibatch_size=25600"]
    with pytest.raises(ConfigError, match="depth_block's num_envs 512 and ppo.minibatch_size 25600 must both divide"):
        per_rank_overrides(block, "depth_block", 3)


# --- base: a preset stated as its difference from another ---------------------------------------


def _write(path, text: str):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text))
    return path


def test_base_lies_under_the_child_mappings_merge_and_lists_are_replaced(tmp_path) -> None:
    _write(tmp_path / "base.yaml", """\
        env_preset: state
        num_envs: 64
        env:
          episode:
            max_steps: 99
          world:
            bounds_lo: [-50.0, -50.0, -10.0]
        policy:
          hidden_dims: [64, 64, 32]
          init_log_std: -0.5
        ppo:
          num_steps_per_env: 16
          minibatch_size: 256
        run:
          iterations: 7
        """)
    child = _write(tmp_path / "sub" / "child.yaml", """\
        base: ../base.yaml   # relative to this file
        num_envs: 32
        env:
          world:
            bounds_lo: [-30.0, -30.0, -5.0]
        policy:
          hidden_dims: [128]
        ppo:
          minibatch_size: 128
        """)
    data, source = load_train_preset(child)
    assert data == {"env_preset": "state", "num_envs": 32,
                    "env": {"episode": {"max_steps": 99}, "world": {"bounds_lo": [-30.0, -30.0, -5.0]}},
                    "policy": {"hidden_dims": [128], "init_log_std": -0.5},
                    "ppo": {"num_steps_per_env": 16, "minibatch_size": 128}, "run": {"iterations": 7}}
    assert source == f"{child} (bases: {tmp_path / 'sub' / '../base.yaml'})"
    cfg = load_train_cfg(str(child))
    assert cfg.env_preset == "state" and cfg.env.obs.camera is False  # env_preset from the base
    assert cfg.num_envs == 32 and cfg.env.episode.max_steps == 99
    assert cfg.env.world.bounds_lo == (-30.0, -30.0, -5.0)
    assert cfg.policy.hidden_dims == (128,) and cfg.policy.init_log_std == -0.5  # replaced, not appended
    assert (cfg.ppo.num_steps_per_env, cfg.ppo.minibatch_size, cfg.run.iterations) == (16, 128, 7)
    # a grandchild on a shipped preset name; overrides still come last
    grand = _write(tmp_path / "grand.yaml", "base: sub/child.yaml\nrun:\n  iterations: 9\n")
    assert load_train_cfg(str(grand), ["num_envs=16"]) == dataclasses.replace(
        cfg, num_envs=16, run=dataclasses.replace(cfg.run, iterations=9))
    on_state = _write(tmp_path / "on_state.yaml", "base: state\nrun:\n  iterations: 3\n")
    assert load_train_cfg(str(on_state)) == load_train_cfg("state", ["run.iterations=3"])


def test_base_errors_name_the_file(tmp_path) -> None:
    def child(text: str):
        return str(_write(tmp_path / "child.yaml", text))

    with pytest.raises(ConfigError, match=r"child\.yaml: base: unknown train preset 'nope'; shipped: cpu, depth, "):
        load_train_cfg(child("base: nope\n"))
    with pytest.raises(ConfigError, match=r"child\.yaml: base: .*missing\.yaml: file not found"):
        load_train_cfg(child("base: missing.yaml\n"))
    for value, shown in (("3", "3"), ("[state]", r"\['state'\]"), ("", "None"), ("''", "''"), ("{a: 1}", "{'a': 1}")):
        with pytest.raises(ConfigError, match=rf"child\.yaml: base: expected a train preset name or a YAML path, "
                                              rf"got {shown}$"):
            load_train_cfg(child(f"base: {value}\n"))
    with pytest.raises(ConfigError, match=r"child\.yaml: base: 'child\.yaml' makes a cycle: .*child\.yaml -> "
                                          r".*child\.yaml$"):
        load_train_cfg(child("base: child.yaml\n"))
    _write(tmp_path / "a.yaml", "base: b.yaml\n")
    _write(tmp_path / "b.yaml", "base: a.yaml\n")
    with pytest.raises(ConfigError, match=r"b\.yaml: base: 'a\.yaml' makes a cycle: .*a\.yaml -> .*b\.yaml -> "
                                          r".*a\.yaml$"):
        load_train_cfg(str(tmp_path / "a.yaml"))
    # p0 -> p1 -> ... -> p8 -> state: 9 bases, one more than MAX_BASE_DEPTH; p1 has 8 and loads
    assert MAX_BASE_DEPTH == 8
    for i in range(9):
        _write(tmp_path / f"p{i}.yaml", f"base: p{i + 1}.yaml\n" if i < 8 else "base: state\n")
    assert load_train_cfg(str(tmp_path / "p1.yaml")) == load_train_cfg("state")
    with pytest.raises(ConfigError, match=r"p0\.yaml: base: a chain of more than 8 bases: .*p0\.yaml -> .*p1\.yaml"
                                          r" -> .* -> .*p8\.yaml -> .*state\.yaml$"):
        load_train_cfg(str(tmp_path / "p0.yaml"))
    # a field error inside a base names the chain; a mapping that still holds base: is refused
    _write(tmp_path / "bad_base.yaml", "env_preset: state\nppo:\n  horizon: 3\n")
    with pytest.raises(ConfigError, match=r"child\.yaml \(bases: .*bad_base\.yaml\): ppo\.horizon: unknown field"):
        load_train_cfg(child("base: bad_base.yaml\n"))
    with pytest.raises(ConfigError, match=r"config\.yaml: base: a base preset is resolved when a preset file is read"):
        train_cfg_from_dict({"base": "state"}, "config.yaml")


def test_a_base_name_is_a_preset_beside_the_file_first_then_a_shipped_one(tmp_path) -> None:
    """Presets kept together outside the package (experiments/configs/) name each other as the
    package's do: ``base: NAME`` is NAME.yaml beside the file when there is one."""
    _write(tmp_path / "kept" / "state.yaml", "base: state\nrun:\n  iterations: 5\n")  # shadows the shipped state
    _write(tmp_path / "kept" / "child.yaml", "base: state\nrun:\n  save_interval: 2\n")
    assert load_train_cfg(str(tmp_path / "kept" / "child.yaml")) == load_train_cfg("state", ["run.iterations=5",
                                                                                              "run.save_interval=2"])
    # no state.yaml beside it: the shipped one
    assert load_train_cfg(str(_write(tmp_path / "alone" / "child.yaml", "base: state\n"))) == load_train_cfg("state")
    with pytest.raises(ConfigError, match=r"child\.yaml: base: unknown train preset 'nope'; shipped: cpu, .*, state; "
                                          r"nor is it a file beside this one$"):
        load_train_cfg(str(_write(tmp_path / "alone" / "child.yaml", "base: nope\n")))
    # the lost presets' chains resolve from their own folder: depth_mix -> depth_block -> depth_close
    # (all in experiments/configs/) -> depth_long (shipped)
    _, source = load_train_preset(_preset("depth_mix"))
    folder, shipped = EXPERIMENTS / "configs", data_path("configs", "train")
    assert source == (f"{folder / 'depth_mix.yaml'} (bases: {folder / 'depth_block.yaml'}, "
                      f"{folder / 'depth_close.yaml'}, {shipped / 'depth_long.yaml'}, {shipped / 'depth.yaml'})")


def test_a_run_saves_its_config_resolved_and_resumes_from_it(tmp_path, tiny) -> None:
    from fake_env import fake_factory

    from dronerace.learn.checkpoint import load_checkpoint
    from dronerace.learn.train import train

    child = _write(tmp_path / "child.yaml", "base: state\npolicy:\n  hidden_dims: [32, 16]\n")
    overrides = tiny + ["run.iterations=1", "run.save_interval=1"]
    run = train(str(child), overrides, run_dir=tmp_path / "run", env_factory=fake_factory())
    saved = yaml.safe_load((run / "config.yaml").read_text())
    assert "base" not in saved and saved == to_dict(load_train_cfg(str(child), overrides))
    assert saved["policy"]["hidden_dims"] == [32, 16] and saved["env_preset"] == "state"
    train(str(child), ["run.iterations=2"], resume=run, env_factory=fake_factory())
    state = load_checkpoint(run / "checkpoints" / "model_000002.pt")
    assert state["iter"] == 2 and "base" not in state["config"]


# --- every shipped preset, pinned ------------------------------------------------------------------

PINNED = {
    "cpu": "94765ef76b77d42af1582df443cecd7cd8e900d44cc14ae33ee9de2b23868435",
    "depth": "19a2a8c16297f75b3417d455e3ef3a399b704b8dc1db9c7f22926b39cbd40416",
    "depth_analytic": "f6fd73b26e7c578fd41f641d84c627e2339a887087b865d6598a117eeb12361a",
    "depth_block": "c53d0cc108ae9ad9590531eac2bfa8b38ed937437b155a438778a2af63b61b10",
    "depth_bounds": "b7bd691dfee4177fbd4ccd7532ac35221fbf8b6464bd2941ca914abce475e097",
    "depth_cage": "7c4b9cf620de6bed1a310f6e77c5f088f3970887ca4530fbdbeb2b39fceb4f59",
    "depth_close": "b6750f2d8e53daadc142da5f12fd4aabd42b9f1cd19d9b18b6253a608a05c8e3",
    "depth_ground": "ecb5b95408735ad5c27b91294debeea33b24b9425af39a03b27b4f9545dfb396",
    "depth_long": "a71c6b4e7cbf4ff49f60ad337d3327d2954edb0b62903900821a45cd32fb9175",
    "depth_long_structured": "c12a8ab0d0b458e229127fc24f6ae5341c22be9c2b7879d86a847976f9ee673d",
    "depth_mix": "002e6b969d56e0607888314f73a452a07bbbc8c0e4acc0b0515c5cefaf5de031",
    "depth_slalom": "56ae8e3e299aa17d5392bc5defcbbd017e10cb1bf658017a651b3261e014a5a7",
    "depth_structured": "01e3433bf5622d52b55eaefb034dff17d3451e8842e839341d88899c9fb280a0",
    "depth_union": "03ae09d800ddc73a36bf2f79521a62f83e3fd45b383b28d4b65353339c1cdb35",
    "depth_union_wide": "436835933f5b65177602535dee8322e3f6a092bd2f0a035d0ace46cb2efbe2f5",
    "depth_union_wide_structured": "94dda4b543c099f2c9c856b86252ba686fd33db295177224a06199200060f7b8",
    "depth_union_wide_structured_dense": "ebaf2a12d601314db65a4756ea4d558e5583254bd6454bb55f0b831a00f9da9a",
    "paper": "44136fa355b3678a1146ad16f7e8649e94fb4fc21fe77e8310c060f61caaff8a",
    "state": "3027f109917ab9921d368421064e7326f622c47582e7de6b6377bbab5529c9fe",
}
"""sha256 of each train preset's resolved config (:func:`_stated`; the shipped ones and the lost ones of
experiments/configs/, :data:`LOST`), so that restating a preset (e.g. on a ``base:``) or moving it
cannot change what it trains. After a deliberate change of a preset, an env
preset or a default a preset relies on, re-pin with::

    .venv/bin/python tests/learn/test_train_config.py

and paste the printed mapping here (review the diff: only the presets you meant to change may move).
"""


FORMER_WARM_STARTS = {"shipped:state": "policies/state_obstacle_free.pt",
                      "shipped:depth": "policies/two_process/stage2.pt",
                      "shipped:depth_long": "policies/two_process/stage3.pt"}
"""The repo paths the shipped chain's stages had when the presets warm-started from them, before they
moved into the package unchanged (src/dronerace/data/policies/): :func:`_stated` writes a stage name
back as its path, so that the pins taken then still hold every other value of the presets."""


def _stated(name: str) -> str:
    """Canonical JSON of preset ``name``'s resolved config (``to_dict(load_train_cfg(name))``, env
    included), without the leaves equal to a default ``TrainCfg()``'s: a new field with a default
    leaves every pin as it was, every value a preset, its bases or its env preset set is in it.
    A warm start from a shipped stage is written as that stage's former path (:data:`FORMER_WARM_STARTS`)."""
    def leaves(tree, prefix=""):
        for key, value in tree.items():
            if isinstance(value, dict):
                yield from leaves(value, f"{prefix}{key}.")
            else:
                yield f"{prefix}{key}", value

    defaults = dict(leaves(to_dict(TrainCfg())))
    stated = {k: v for k, v in leaves(to_dict(load_train_cfg(_preset(name)))) if k not in defaults or defaults[k] != v}
    if "policy.warm_start" in stated:
        stated["policy.warm_start"] = FORMER_WARM_STARTS.get(stated["policy.warm_start"], stated["policy.warm_start"])
    return json.dumps(stated, sort_keys=True, separators=(",", ":"))


def _pinned_names() -> list[str]:
    return sorted([*preset_names(), *LOST])


def print_pins() -> None:
    print("{\n" + "".join(f'    "{n}": "{hashlib.sha256(_stated(n).encode()).hexdigest()}",\n'
                          for n in _pinned_names()) + "}")


def test_every_preset_resolves_as_pinned() -> None:
    assert sorted(PINNED) == _pinned_names(), "a new or removed preset: re-pin (PINNED's docstring)"
    moved = [n for n in _pinned_names() if hashlib.sha256(_stated(n).encode()).hexdigest() != PINNED[n]]
    assert not moved, f"these presets now resolve to another config: {moved} (PINNED's docstring)"


if __name__ == "__main__":
    print_pins()
