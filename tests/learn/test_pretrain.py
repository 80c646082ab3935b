"""DCE pretraining: inflation, collision images, loss by hand, a tiny end-to-end run."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import pytest
import torch
from full_disk import full_disk  # noqa: F401 (a fixture)

from dronerace.app.pretrain import pretrain
from dronerace.env.config import load_env_cfg
from dronerace.errors import ConfigError
from dronerace.learn.collision_image import inflate_scene
from dronerace.learn.config import PretrainCfg, load_pretrain_cfg
from dronerace.learn.encoder import load_dce
from dronerace.learn.pretrain import camera_poses, dce_loss, pretrain_encoder
from dronerace.sensors.camera import render_depth
from dronerace.sensors.config import Backend, CameraCfg
from dronerace.world.scene import Kind, Scene


def _scene() -> Scene:
    scene = Scene.empty(1, 4)
    scene.kind[0] = torch.tensor([Kind.SPHERE, Kind.BOX, Kind.CYLINDER, Kind.CAPSULE])
    scene.size[0] = torch.tensor([[1.0, 0.0, 0.0], [0.5, 0.6, 0.7], [0.3, 2.0, 0.0], [0.2, 1.0, 0.0]])
    scene.active[0] = torch.tensor([True, True, True, False])
    scene.ground_z[0] = -3.0
    return scene


def test_inflation_by_hand() -> None:
    scene = _scene()
    grown = inflate_scene(scene, 0.25)
    expected = torch.tensor([[1.25, 0.0, 0.0], [0.75, 0.85, 0.95], [0.55, 2.25, 0.0], [0.2, 1.0, 0.0]])
    torch.testing.assert_close(grown.size[0], expected)  # the inactive capsule is untouched
    assert float(grown.ground_z[0]) == -2.75
    assert torch.equal(scene.size[0, 0], torch.tensor([1.0, 0.0, 0.0]))  # input unchanged
    no_ground = Scene.empty(1, 1)
    assert math.isinf(float(inflate_scene(no_ground, 0.3).ground_z[0]))


def test_collision_image_of_a_sphere_is_its_depth_minus_the_radius() -> None:
    scene = Scene.empty(1, 1)
    scene.kind[0, 0], scene.active[0, 0] = Kind.SPHERE, True
    scene.pos_w[0, 0] = torch.tensor([5.0, 0.0, 0.0])
    scene.size[0, 0, 0] = 1.0
    cam = CameraCfg(width=9, height=5, backend=Backend.TORCH)
    pos, quat = torch.zeros(1, 3), torch.tensor([[1.0, 0.0, 0.0, 0.0]])
    depth = render_depth(scene, pos, quat, cam)[0, 0, 2, 4]
    collision = render_depth(inflate_scene(scene, 0.22), pos, quat, cam)[0, 0, 2, 4]
    torch.testing.assert_close(depth, torch.tensor(4.0 / 20.0))
    torch.testing.assert_close(collision, torch.tensor(3.78 / 20.0))


def test_dce_loss_by_hand() -> None:
    logits = torch.zeros(1, 1, 1, 3)  # sigmoid = 0.5 everywhere
    target = torch.tensor([[[[0.0, 1.0, 0.25]]]])
    mean, logvar = torch.tensor([[1.0, 0.0]]), torch.zeros(1, 2)
    recon, kl = dce_loss(logits, target, mean, logvar)
    torch.testing.assert_close(recon, torch.tensor(0.25 + 0.0625))  # the 0 pixel is masked out
    torch.testing.assert_close(kl, torch.tensor(0.5))  # 0.5 * mean^2


def test_cameras_look_along_the_track() -> None:
    gen = torch.Generator().manual_seed(0)
    wps = torch.tensor([[[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 10.0, 0.0], [0.0, 10.0, 5.0]]]).repeat(200, 1, 1)
    pos, quat = camera_poses(wps, gen)
    from dronerace.sim.frames import quat_rotate

    axis = quat_rotate(quat, torch.tensor([1.0, 0.0, 0.0]).expand(200, 3))
    # toward the end of the chosen segment: the direction to one of waypoints 1..3 within the noise
    to_wps = torch.nn.functional.normalize(wps[:, 1:] - pos.unsqueeze(1), dim=-1)
    best = (to_wps * axis.unsqueeze(1)).sum(-1).amax(1)
    assert bool((best > math.cos(0.55)).all())


def test_tiny_pretraining_run(tmp_path) -> None:
    out = pretrain(PretrainCfg(num_images=12, epochs=1, batch_size=6, scenes_per_batch=8), tmp_path / "enc")
    vae = load_dce(out)
    assert vae.resolution == (36, 64)
    metrics = json.loads((tmp_path / "enc" / "metrics.json").read_text())
    assert metrics["num_images"] == 12 and metrics["num_holdout"] == 2
    assert 0.0 <= metrics["heldout_mse_masked"] <= 1.0
    assert metrics["kl_weight"] == pytest.approx(3.0 * 64 / (36 * 64))
    assert metrics["robot_radius"] == pytest.approx(load_env_cfg("cpu").drone_box.radius) == pytest.approx(0.2178, abs=1e-4)
    assert (tmp_path / "enc" / "samples.png").stat().st_size > 1000


@pytest.mark.parametrize("build, message", [
    (lambda: PretrainCfg(num_images=0), r"PretrainCfg: num_images: 0 is out of range \[1, 1e\+07\]"),
    (lambda: PretrainCfg(beta=-1.0), r"PretrainCfg: beta: -1.0 is out of range \[0, unbounded\]"),
    (lambda: PretrainCfg(robot_radius=6.0), r"PretrainCfg: robot_radius: 6.0 is out of range \[0, 5\]"),
    (lambda: load_pretrain_cfg(None, ["epochs=0"]), r"command line: epochs: 0 is out of range"),
    (lambda: load_pretrain_cfg(None, ["epoch=3"]), r"command line: epoch: unknown field; did you mean 'epochs'"),
    (lambda: load_pretrain_cfg(None, [], {"learning_rate": 2.0}), r"command line: learning_rate: 2.0 is out of range"),
    (lambda: load_pretrain_cfg("nope"), r"unknown pretrain config 'nope'; shipped: dce_cpu_36x64"),
])
def test_bad_settings_are_config_errors(build, message) -> None:
    with pytest.raises(ConfigError, match=message):
        build()


def test_bad_profiles(tmp_path) -> None:
    with pytest.raises(ConfigError, match="renders no depth"):
        pretrain_encoder(PretrainCfg(profile="state", num_images=4, epochs=1), tmp_path)
    with pytest.raises(ConfigError, match="^PretrainCfg: profile: unknown env preset 'nope'; shipped: default, "):
        PretrainCfg(profile="nope")
    with pytest.raises(ConfigError, match="^command line: profile: unknown env preset 'nope'"):
        load_pretrain_cfg(None, ["profile=nope"])


def test_the_shipped_preset_is_the_shipped_encoders_recipe() -> None:
    """docs/encoder/dce_cpu_36x64.json records the settings the shipped encoder was trained with."""
    recorded = json.loads((Path(__file__).parents[2] / "docs" / "encoder" / "dce_cpu_36x64.json").read_text())
    cfg = load_pretrain_cfg("dce_cpu_36x64")
    for key in ("profile", "num_images", "epochs", "beta", "robot_radius", "learning_rate", "seed"):
        assert getattr(cfg, key) == recorded[key], key
    assert load_pretrain_cfg("dce_cpu_36x64", ["epochs=2"], {"epochs": 5, "seed": 3}) == replace(cfg, epochs=2, seed=3)


def test_a_diverging_pretraining_writes_nothing(tmp_path) -> None:
    """`--beta 1e308` wrote a NaN encoder and exited 0 (issue)."""
    from dronerace.errors import DroneraceError

    with pytest.raises(DroneraceError, match=r"pretrain-encoder diverged at step 1: the loss is (inf|nan) \(beta 1e\+308"):
        pretrain_encoder(PretrainCfg(num_images=12, epochs=1, beta=1e308, batch_size=6, scenes_per_batch=8),
                         tmp_path / "enc")
    assert not (tmp_path / "enc").exists()


def test_an_output_that_is_a_file_is_a_clear_error(tmp_path) -> None:
    from dronerace.errors import DroneraceError

    (tmp_path / "taken").write_text("not a folder")
    with pytest.raises(DroneraceError, match="taken: exists and is not a folder"):
        pretrain_encoder(PretrainCfg(num_images=12, epochs=1), tmp_path / "taken")


def test_every_env_preset_is_a_profile() -> None:
    from dronerace.env.config import preset_names

    for name in ["default", *preset_names()]:
        assert PretrainCfg(profile=name).profile == name


def test_pretraining_runs_whatever_grad_mode_the_thread_is_in(tmp_path) -> None:
    """As training (tests/learn/test_train.py): a grad mode left off by an interrupted ``no_grad``
    entry does not stop the encoder from learning, and is the caller's again afterwards."""
    with torch.no_grad():
        pretrain_encoder(PretrainCfg(num_images=12, epochs=1, batch_size=6, scenes_per_batch=8), tmp_path / "enc")
        assert not torch.is_grad_enabled()
    load_dce(tmp_path / "enc" / "encoder.pt")


def test_a_full_disk_is_a_clear_error_that_keeps_the_old_files(tmp_path, full_disk) -> None:  # noqa: F811
    """A full disk ended pretrain-encoder in torch's RuntimeError traceback, and metrics.json was
    written in place (issue)."""
    import re

    from dronerace.atomic import WriteError

    cfg = PretrainCfg(num_images=12, epochs=1, batch_size=6, scenes_per_batch=8)
    out = tmp_path / "enc"
    pretrain_encoder(cfg, out)
    before = {name: (out / name).read_bytes() for name in ("encoder.pt", "metrics.json")}
    size = len(before["encoder.pt"])
    for free, failed in ((size // 2, "encoder.pt"), (size + 100, "metrics.json")):
        full_disk.free = free
        with pytest.raises(WriteError, match=rf"^no space left on device writing {re.escape(str(out / failed))}$"):
            pretrain_encoder(cfg, out)
        assert (out / failed).read_bytes() == before[failed]
        assert not [p.name for p in out.iterdir() if ".tmp" in p.name]
    load_dce(out / "encoder.pt")
