"""Trained checkpoints and exported policies in the evaluation, and their observation checks."""

from pathlib import Path

import pytest
import torch

from dronerace.app.evaluate import _base_cfg, evaluate
from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import list_checkpoints
from dronerace.learn.train import train

TINY_TRAIN = ["num_envs=2", "ppo.num_steps_per_env=4", "ppo.minibatch_size=8", "ppo.num_learning_epochs=1",
              "run.progress_bar=false", "run.iterations=1", "env.sim.compile=false"]


@pytest.fixture(scope="module")
def camera_checkpoint(tmp_path_factory) -> Path:
    """One PPO iteration of the cpu recipe (36x64 depth, the shipped encoder)."""
    run = train("cpu", TINY_TRAIN, run_dir=tmp_path_factory.mktemp("train") / "run")
    return list_checkpoints(run)[-1]


def test_checkpoint_flies_with_its_training_env(camera_checkpoint: Path, tiny_track: Path, tmp_path: Path) -> None:
    run = evaluate(policy=str(camera_checkpoint), out_dir=tmp_path, quick=True, episodes=1, track=str(tiny_track),
                   progress=False)
    text = (run / "summary.json").read_text()
    assert '"policy": "model_000001.pt"' in text
    # the training curves come from the run's TensorBoard events
    assert sorted(p.name for p in run.glob("*.png")) == ["custom-tiny.png", "tracks-success.png", "training.png"]


def test_a_copied_checkpoint_shows_no_unrelated_training_curves(camera_checkpoint: Path, tiny_track: Path,
                                                               tmp_path: Path) -> None:
    """A checkpoint kept outside its run (as the shipped policy is) must not pick up the curves of
    whatever run lies nearby (issue: the report searched any parent for event files)."""
    import shutil

    checkout = tmp_path / "checkout"
    shutil.copytree(camera_checkpoint.parent.parent, checkout / "runs" / "unrelated")
    (checkout / "policies").mkdir()
    policy = shutil.copy(camera_checkpoint, checkout / "policies" / "mine.pt")
    run = evaluate(policy=str(policy), out_dir=tmp_path / "eval", quick=True, episodes=1, track=str(tiny_track),
                   progress=False)
    assert sorted(p.name for p in run.glob("*.png")) == ["custom-tiny.png", "tracks-success.png"]


def test_checkpoint_in_a_different_camera_is_refused(camera_checkpoint: Path, tiny_track: Path,
                                                      tmp_path: Path) -> None:
    with pytest.raises(DroneraceError, match=r"policy expects observation 'depth' of size \(1, 36, 64\), "
                                             r"the env gives \(1, 18, 32\)"):
        evaluate(policy=str(camera_checkpoint), out_dir=tmp_path, quick=True, episodes=1, track=str(tiny_track),
                 overrides=["camera.width=32", "camera.height=18"], progress=False)
    with pytest.raises(DroneraceError, match="needs observation group 'depth'"):
        evaluate(policy=str(camera_checkpoint), out_dir=tmp_path, quick=True, episodes=1, track=str(tiny_track),
                 preset="state", progress=False)


class _Flat(torch.nn.Module):
    def __init__(self, size: int) -> None:
        super().__init__()
        self.w = torch.nn.Parameter(torch.zeros(4, size))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.tanh(x @ self.w.T) - 1.0  # throttle -1: a drone that stays on the ground


def test_training_env_runs_uncompiled_unless_asked(camera_checkpoint: Path, tmp_path: Path) -> None:
    state = torch.load(camera_checkpoint, weights_only=True)
    state["config"]["env"]["sim"]["compile"] = True  # as the shipped train presets
    path = tmp_path / "compiled.pt"
    torch.save(state, path)
    assert _base_cfg(str(path), None, []).sim.compile is False
    assert _base_cfg(str(path), None, ["sim.backend=torch", "sim.compile=true"]).sim.compile is True
    with pytest.raises(ConfigError, match="compile: true applies to backend torch only"):
        _base_cfg(str(path), None, ["sim.compile=true"])  # evaluation flies warp unless told
    assert _base_cfg(str(path), None, []).camera.width == 64  # the rest is the training env


def test_exported_torchscript_policy(tiny_track: Path, tmp_path: Path) -> None:
    torch.jit.script(_Flat(56)).save(str(tmp_path / "flat.pt"))
    run = evaluate(policy=str(tmp_path / "flat.pt"), out_dir=tmp_path / "run", quick=True, episodes=1,
                   track=str(tiny_track), progress=False)
    assert (run / "report.html").is_file()
    torch.jit.script(_Flat(120)).save(str(tmp_path / "wide.pt"))
    with pytest.raises(DroneraceError, match=r"policy failed on the env's observation \(policy \(56,\)"):
        evaluate(policy=str(tmp_path / "wide.pt"), out_dir=tmp_path / "run2", quick=True, episodes=1,
                 track=str(tiny_track), progress=False)


def test_unreadable_policy_file(tmp_path: Path) -> None:
    """A file that is no zip archive is no TorchScript policy either: the checkpoint loader's diagnosis."""
    (tmp_path / "junk.pt").write_bytes(b"not a model")
    with pytest.raises(DroneraceError, match=r"junk.pt: not a readable checkpoint \(UnpicklingError"):
        evaluate(policy=str(tmp_path / "junk.pt"), out_dir=tmp_path / "run", quick=True, episodes=1,
                 track="kebab", progress=False)


def test_shipped_is_the_package_file_from_any_directory(tmp_path: Path, monkeypatch) -> None:
    """``shipped`` names the checkpoint inside the installed package, never ./policies/shipped.pt
    (issue: `dronerace eval` run elsewhere silently flew the scripted pilot)."""
    import dronerace
    from dronerace.evaluate.policies import SHIPPED, checkpoint_env_cfg, policy_file, resolve_policy, shipped_path

    monkeypatch.chdir(tmp_path)
    (tmp_path / "policies").mkdir()
    (tmp_path / "policies" / "shipped.pt").write_bytes(b"not the shipped policy")  # a decoy in the cwd
    path = policy_file(SHIPPED)
    assert path == shipped_path() and path.is_file()
    assert path.resolve() == (Path(dronerace.__file__).parent / "data" / "policies" / "shipped.pt").resolve()
    assert checkpoint_env_cfg(SHIPPED).obs.camera
    assert resolve_policy(SHIPPED, None, "cpu").obs_dims["depth"] == (1, 9, 16)


def test_the_default_policy_is_shipped(tiny_track: Path, tmp_path: Path, monkeypatch, capsys) -> None:
    from dronerace.evaluate.policies import default_policy, shipped_path

    assert default_policy() == "shipped"
    monkeypatch.chdir(tmp_path)
    run = evaluate(quick=True, episodes=1, track=str(tiny_track), progress=False)
    assert run == Path("runs") / "eval-tiny-quick-shipped-seed0"
    assert '"policy": "shipped"' in (run / "summary.json").read_text()
    assert f"dronerace eval: policy shipped (default) = {shipped_path()}" in capsys.readouterr().out


def test_an_unknown_policy_name_is_a_clear_error(tmp_path: Path, capsys) -> None:
    from dronerace.cli import main
    from dronerace.evaluate.policies import resolve_policy

    with pytest.raises(DroneraceError, match=r"unknown policy 'shiped' \(did you mean 'shipped'\?\): give "
                                             r"'shipped', 'scripted', a checkpoint"):
        evaluate(policy="shiped", out_dir=tmp_path / "run", quick=True, track="kebab", progress=False)
    assert not (tmp_path / "run").exists()
    with pytest.raises(DroneraceError, match="unknown policy 'neural': give 'shipped'"):
        resolve_policy("neural", None, "cpu")
    assert main(["eval", "--policy", "nosuch", "--quick", "--out", str(tmp_path / "cli")]) == 2
    assert main(["fly", "--track", "kebab", "--policy", "nosuch"]) == 2
    assert capsys.readouterr().err.count("dronerace: error: unknown policy 'nosuch'") == 2


def test_a_missing_shipped_file_is_a_clear_error(tmp_path: Path, monkeypatch) -> None:
    from dronerace.evaluate import policies
    from dronerace.learn import shipped

    monkeypatch.setattr(shipped, "shipped_path", lambda stage="depth_union_wide": tmp_path / f"{stage}.pt")
    with pytest.raises(DroneraceError, match="shipped policy .* is missing from the installed dronerace package"):
        policies.policy_file("shipped")
    with pytest.raises(DroneraceError, match=r"the shipped chain's stage 'depth' .*depth\.pt is missing from the "
                                             r"installed dronerace package \(reinstall it\)"):
        shipped.checkpoint_file("shipped:depth")


def test_cli_fly_takes_the_shipped_policy(tiny_track: Path, tmp_path: Path, monkeypatch, capsys) -> None:
    from dronerace.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["fly", "--track", str(tiny_track), "--policy", "shipped"]) == 0
    assert f"track {tiny_track} with the shipped policy" in capsys.readouterr().out


def test_eval_and_fly_take_a_stage_of_the_shipped_chain(tiny_track: Path, tmp_path: Path, monkeypatch,
                                                        capsys) -> None:
    """``--policy shipped:depth`` names the chain's stage-2 checkpoint in the package, as
    ``policy.warm_start`` does (it was read as a module ``shipped`` to import)."""
    from dronerace.cli import main
    from dronerace.learn.shipped import shipped_path

    monkeypatch.chdir(tmp_path)
    assert main(["eval", "--policy", "shipped:depth", "--quick", "--episodes", "1", "--track", str(tiny_track)]) == 0
    assert f"dronerace eval: policy shipped:depth = {shipped_path('depth')}" in capsys.readouterr().out
    run = tmp_path / "runs" / "eval-tiny-quick-shipped_depth-seed0"
    assert '"policy": "shipped:depth"' in (run / "summary.json").read_text()
    assert main(["fly", "--track", str(tiny_track), "--policy", "shipped:depth"]) == 0
    assert f"track {tiny_track} with the shipped:depth policy" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [["eval", "--quick", "--track", "kebab", "--policy"],
                                  ["fly", "--track", "kebab", "--policy"], ["export", "--onnx", "p.onnx"]])
def test_an_unknown_stage_is_one_line_listing_the_shipped_names(argv: list[str], tmp_path: Path, monkeypatch,
                                                                capsys) -> None:
    from dronerace.cli import main

    monkeypatch.chdir(tmp_path)
    assert main([*argv, "shipped:xyz"]) == 2
    assert capsys.readouterr().err == ("dronerace: error: unknown stage 'xyz' of the shipped chain; the shipped "
                                       "checkpoints: shipped, shipped:state, shipped:depth_structured, "
                                       "shipped:depth_long_structured, shipped:depth_union_wide_structured, "
                                       "shipped:depth_union_wide_structured_dense, shipped:depth, shipped:depth_long\n")
    assert not any(tmp_path.iterdir())  # refused before any output


def test_fly_lists_the_policies_it_takes(capsys) -> None:
    """A callable (``module:function``) has no env config to fly it in; the long string is cut."""
    from dronerace.cli import main

    assert main(["fly", "--track", "kebab", "--policy", "os:" + "g" * 3000]) == 2
    err = capsys.readouterr().err
    assert "...: fly needs a shipped name (shipped, shipped:state, shipped:depth_structured, " in err and len(err) < 550
