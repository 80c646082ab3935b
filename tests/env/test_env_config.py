"""EnvCfg presets and overrides, and their error messages."""

import pytest

from dronerace.env.config import EnvCfg, Mode, load_env_cfg, preset_names
from dronerace.errors import ConfigError


def test_presets_are_diffs_of_the_defaults():
    assert {"paper", "cpu", "state"} <= set(preset_names())
    assert load_env_cfg("paper") == EnvCfg()
    cpu = load_env_cfg("cpu")
    assert (cpu.camera.width, cpu.camera.height) == (64, 36) and cpu.obs.camera
    state = load_env_cfg("state")
    assert not state.obs.camera
    assert state.world.obstacles.num_trees == 0 and state.world.obstacles.num_walls == 0
    assert state.world.generator.r_range == (2.0, 18.0)


def test_overrides_reach_every_subtree():
    cfg = load_env_cfg("cpu", ["sim.substeps=5", "camera.width=32", "rewards.weights.progress=0.5",
                               "episode.mode=track", "episode.track=circle", "init.along_line=[0.1, 0.2]"])
    assert cfg.sim.substeps == 5 and cfg.camera.width == 32 and cfg.rewards.weights.progress == 0.5
    assert cfg.episode.mode is Mode.TRACK and cfg.episode.track == "circle"
    assert cfg.init.along_line == (0.1, 0.2)


@pytest.mark.parametrize(("preset", "overrides", "message"), [
    ("cpu", ["camera.widht=64"], "camera.widht: unknown field; did you mean 'width'?"),
    ("default", ["rewards.weights.progres=1"], "rewards.weights.progres: unknown field; did you mean 'progress'"),
    ("default", ["sim.substeps=0"], "sim.substeps: 0 is out of range [1, 100]"),
    ("default", ["init.throttle=[-2, 0]"], "init.throttle[0]: -2.0 is out of range [-1, 1]"),
    ("default", ["episode.mode=race"], "episode.mode: 'race' is not one of segment, track"),
    ("default", ["obs.camera=3"], "obs.camera: expected true or false"),
    ("default", ["episode.max_steps"], "must look like key.sub=value"),
    ("nosuch", [], "unknown env preset 'nosuch'"),
])
def test_bad_config_is_rejected_with_a_clear_message(preset, overrides, message):
    with pytest.raises(ConfigError, match=None) as err:
        load_env_cfg(preset, overrides)
    assert message in str(err.value)


def test_bad_preset_file_names_the_file(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("obs:\n  pos_max: -1\n")
    with pytest.raises(ConfigError) as err:
        load_env_cfg(str(path))
    assert str(path) in str(err.value) and "obs.pos_max" in str(err.value)


def test_the_drone_box_is_an_env_config_field():
    cfg = load_env_cfg("cpu", ["drone_box.size=[0.3, 0.3, 0.1]"])
    assert cfg.drone_box.size == (0.3, 0.3, 0.1) and cfg.drone_box.center_b == (0.0, 0.0, 0.015)
    with pytest.raises(ConfigError, match=r"command line: drone_box\.size: expected 3 values, got 2"):
        load_env_cfg("cpu", ["drone_box.size=[0.3, 0.3]"])


def test_env_configs_are_checked_when_built_in_code():
    from dronerace.env.config import InitCfg
    from dronerace.world.config import DroneBox

    with pytest.raises(ConfigError, match=r"^InitCfg: lateral_max: -1.0 is out of range \[0, 20\]$"):
        InitCfg(lateral_max=-1.0)
    with pytest.raises(ConfigError, match=r"^DroneBox: size\[2\]: 0.0 is out of range \[0.001, 5\]$"):
        DroneBox(size=(0.3, 0.3, 0.0))
    with pytest.raises(ConfigError, match=r"cpu\.yaml \+ command line: world\.bounds_lo\[0\]: 30 must be below bounds_hi\[0\]"):
        load_env_cfg("cpu", ["world.bounds_lo=[30, -20, -40]"])


def test_only_obstacles_is_a_list_of_indices_or_null():
    assert load_env_cfg("state").episode.only_obstacles is None
    assert load_env_cfg("state", ["episode.only_obstacles=[2,0]"]).episode.only_obstacles == (2, 0)
    with pytest.raises(ConfigError,
                       match=r"command line: episode\.only_obstacles\[0\]: -1 is out of range \[0, 9999\]"):
        load_env_cfg("state", ["episode.only_obstacles=[-1]"])
    with pytest.raises(ConfigError, match=r"episode\.only_obstacles: expected a list, got 3"):
        load_env_cfg("state", ["episode.only_obstacles=3"])
