"""``dronerace interpolate``: a policy between two checkpoints of one lineage (learn/interpolate.py)."""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from pathlib import Path

import pytest
import torch
from fake_env import PointMassEnv, fake_factory

from dronerace.cli import main
from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import list_checkpoints, load_checkpoint
from dronerace.learn.interpolate import PROVENANCE, interpolate_actors
from dronerace.learn.policy import load_policy
from dronerace.learn.train import train

RUN = ["num_envs=4", "ppo.num_steps_per_env=8", "ppo.minibatch_size=16", "ppo.num_learning_epochs=1",
       "run.progress_bar=false", "env.sim.compile=false", "run.iterations=2", "run.save_interval=1"]
"""Two iterations of milliseconds on the toy env (as conftest's ``tiny``), a checkpoint after each: a lineage."""


@pytest.fixture(scope="module")
def lineage(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A run's checkpoints after iterations 1 and 2 (the second trained on from the first)."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        run = train("state", RUN, run_dir=tmp_path_factory.mktemp("lineage") / "r", env_factory=fake_factory())
    finally:
        torch.set_num_threads(before)
    first, second = list_checkpoints(run)
    return first, second


@pytest.fixture
def outdir(tmp_path: Path) -> Iterator[Path]:
    """An empty folder for the output; a refused command must leave it empty (no partial file)."""
    folder = tmp_path / "out"
    folder.mkdir()
    yield folder


def _refusal(argv: list[str], capsys) -> str:
    """The one error line of ``dronerace <argv>`` (exit 2), without its ``dronerace: error:`` prefix."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: ") and err.count("\n") == 1, err
    return err.removeprefix("dronerace: error: ").rstrip("\n")


def _edited(source: Path, dest: Path, edit) -> Path:
    state = torch.load(source, weights_only=True)
    edit(state)
    torch.save(state, dest)
    return dest


# ------------------------------------------------------------------ the pure function


def test_hand_computed_values_at_a_quarter() -> None:
    start = {"w": torch.tensor([[0.0, 4.0], [8.0, -2.0]]), "b": torch.tensor([1.0, -1.0])}
    tuned = {"w": torch.tensor([[4.0, 0.0], [8.0, 2.0]]), "b": torch.tensor([3.0, 1.0])}
    mixed = interpolate_actors(start, tuned, 0.25)  # (1 - 0.25) * start + 0.25 * tuned
    assert torch.equal(mixed["w"], torch.tensor([[1.0, 3.0], [8.0, -1.0]]))
    assert torch.equal(mixed["b"], torch.tensor([1.5, -0.5]))
    assert list(mixed) == ["w", "b"]


def test_the_ends_are_the_inputs_exactly(gen: torch.Generator) -> None:
    start = {"w": torch.randn(64, 56, generator=gen), "b": torch.randn(64, generator=gen) * 1e3}
    tuned = {"w": torch.randn(64, 56, generator=gen), "b": torch.randn(64, generator=gen) * 1e-3}
    for alpha, expected in ((0.0, start), (1.0, tuned), (0, start), (1, tuned)):
        mixed = interpolate_actors(start, tuned, alpha)
        assert all(torch.equal(mixed[k], expected[k]) for k in expected)


@pytest.mark.parametrize("start, tuned, message", [
    ({"w": torch.zeros(2)}, {"w": torch.zeros(3)}, r"^the actors differ: w is \(2,\) in START, \(3,\) in TUNED$"),
    ({"w": torch.zeros(2), "v": torch.zeros(1)}, {"w": torch.zeros(2)}, r"^the actors differ: only START has v$"),
    ({"w": torch.zeros(2)}, {"w": torch.zeros(2, dtype=torch.float64)}, r"w is torch.float32 in START, torch.float64"),
    ({"w": torch.zeros(2, dtype=torch.int64)}, {"w": torch.zeros(2, dtype=torch.int64)}, "floating-point weights"),
    ({"w": torch.tensor([float("nan"), 0.0])}, {"w": torch.zeros(2)}, r"NaN or inf \(1 of 2 entries of w\)"),
    ({"w": torch.tensor([-3e38])}, {"w": torch.tensor([3e38])}, "NaN or inf"),  # 3e38 - -3e38 overflows float32
])
def test_actors_that_cannot_be_interpolated_are_refused(start: dict, tuned: dict, message: str) -> None:
    with pytest.raises(DroneraceError, match=message):
        interpolate_actors(start, tuned, 0.5)


@pytest.mark.parametrize("alpha", [float("nan"), float("inf"), -1.0, -1e-9, 1.0000001, True, "0.5", None])
def test_alpha_is_a_finite_number_in_the_unit_interval(alpha: object) -> None:
    w = {"w": torch.zeros(2)}
    with pytest.raises(DroneraceError, match=r"^--alpha .*: must be a finite number in \[0, 1\] \(0 gives START's"):
        interpolate_actors(w, w, alpha)


# ------------------------------------------------------------------ the command, end to end


def test_a_checkpoint_with_itself_is_itself(lineage: tuple[Path, Path], outdir: Path, capsys) -> None:
    _, tuned = lineage
    out = outdir / "mixed.pt"
    assert main(["interpolate", str(tuned), str(tuned), "--alpha", "0.5", "--out", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}\n"
    given, mixed = torch.load(tuned, weights_only=True), torch.load(out, weights_only=True)  # still weights-only
    assert all(torch.equal(mixed["actor_state_dict"][k], v) for k, v in given["actor_state_dict"].items())
    assert mixed[PROVENANCE] == {"start": str(tuned), "tuned": str(tuned), "alpha": 0.5}
    assert set(mixed) == set(given) | {PROVENANCE}
    assert os.listdir(outdir) == ["mixed.pt"]  # no temporary file beside it


def test_the_output_is_tuned_with_the_interpolated_actor(lineage: tuple[Path, Path], outdir: Path, capsys) -> None:
    start, tuned = lineage
    out = outdir / "mixed.pt"
    assert main(["interpolate", str(start), str(tuned), "--alpha", "0.25", "--out", str(out)]) == 0
    a, b, mixed = (load_checkpoint(p) for p in (start, tuned, out))  # the project's safe loader takes it
    assert any(not torch.equal(a["actor_state_dict"][k], v) for k, v in b["actor_state_dict"].items())
    for key, value in b["actor_state_dict"].items():
        assert torch.equal(mixed["actor_state_dict"][key], torch.lerp(a["actor_state_dict"][key], value, 0.25))
    for key in ("config", "obs_dims", "iter"):
        assert mixed[key] == b[key]
    for key in ("critic_state_dict", "value_normalizer_state_dict"):
        assert all(torch.equal(mixed[key][k], v) for k, v in b[key].items())
    assert mixed[PROVENANCE] == {"start": str(start), "tuned": str(tuned), "alpha": 0.25}
    policy = load_policy(out)
    actions = policy(PointMassEnv(3).get_observations())
    assert actions.shape == (3, 4) and bool(torch.isfinite(actions).all())


def test_the_output_warm_starts_a_run_and_exports(lineage: tuple[Path, Path], outdir: Path, tiny: list[str],
                                                  capsys) -> None:
    """The extra provenance field breaks neither ``policy.warm_start`` nor ``dronerace export``."""
    start, tuned = lineage
    out = outdir / "mixed.pt"
    assert main(["interpolate", str(start), str(tuned), "--alpha", "0.5", "--out", str(out)]) == 0
    run = train("state", tiny + ["run.iterations=1", f"policy.warm_start={out}"], run_dir=outdir / "warm",
                env_factory=fake_factory())
    assert len(list_checkpoints(run)) == 1
    pytest.importorskip("onnx")
    assert main(["export", str(out), "--onnx", str(outdir / "mixed.onnx")]) == 0
    assert (outdir / "mixed.onnx").is_file() and (outdir / "mixed.json").is_file()


def test_shipped_names_resolve_as_in_the_other_commands(outdir: Path, capsys) -> None:
    out = outdir / "shipped.pt"
    assert main(["interpolate", "shipped", "shipped", "--alpha", "1", "--out", str(out)]) == 0
    assert torch.load(out, weights_only=True)[PROVENANCE] == {"start": "shipped", "tuned": "shipped", "alpha": 1.0}


# ------------------------------------------------------------------ every bad input: one line, nothing written


def _bad_file(kind: str, folder: Path, good: Path) -> Path:
    """A file interpolate must refuse, beside ``good`` (a valid checkpoint of the lineage)."""
    path = folder / f"{kind}.pt"
    if kind == "random":
        path.write_bytes(os.urandom(300))
    elif kind == "torchscript":
        torch.jit.script(torch.nn.Linear(56, 4)).save(str(path))
    elif kind == "foreign":
        torch.save({"model": torch.zeros(3)}, path)
    elif kind == "unsafe":
        class Payload:
            def __reduce__(self):
                return os.mkdir, (str(folder / "pwned"),)

        state = torch.load(good, weights_only=True)
        state["actor_state_dict"] = Payload()
        torch.save(state, path)
    elif kind == "nan":
        _edited(good, path, lambda s: s["actor_state_dict"]["mlp.1.bias"].view(-1).__setitem__(0, float("nan")))
    elif kind == "obs_dims":
        _edited(good, path, lambda s: s["obs_dims"].update(policy=56))
    elif kind == "depth_features":
        _edited(good, path, lambda s: s.update(depth_features={"kind": "flat", "resolution": [9, 16],
                                                               "max_depth": 20.0, "near": 0.5}))
    elif kind == "activation":
        _edited(good, path, lambda s: s["config"]["policy"].update(activation="tanh"))
    return path


BAD_FILES = {
    "missing": r"missing\.pt: checkpoint not found$",
    "random": r"random\.pt: not a readable checkpoint \(",
    "torchscript": r"torchscript\.pt: a TorchScript policy, not a dronerace training checkpoint \(",
    "foreign": r"foreign\.pt: not a dronerace training checkpoint \(no 'actor_state_dict', 'config'",
    "unsafe": r"unsafe\.pt: unsafe checkpoint, refused: it holds Python objects",
    "nan": r"nan\.pt: the policy's weights hold NaN or inf \(1 of 4 entries of actor\.mlp\.1\.bias\)",
    "obs_dims": r"cannot be interpolated: their observation sizes differ \(obs_dims \{.*\} vs \{.*'policy': 56\}\); "
                r"interpolate needs a fine-tuned checkpoint and the one its run was warm-started from, of the same "
                r"layers and inputs \(a warm start that widened the layers or added an input cannot be interpolated\)$",
    "depth_features": r"cannot be interpolated: their depth features differ \(None vs \{'kind': 'flat'",
    "activation": r"cannot be interpolated: their trunk activations differ \('elu' vs 'tanh'\)",
}
"""TUNED files interpolate refuses (START: a valid checkpoint of the lineage), and the refusal's text."""
NAMED_FIRST = ("missing", "random", "torchscript", "foreign", "unsafe", "nan")
"""The refusals of one file, which name it first; the others name both, START first."""


@pytest.mark.parametrize("kind", list(BAD_FILES))
def test_a_bad_input_file_is_one_clear_line(kind: str, lineage: tuple[Path, Path], tmp_path: Path,
                                            outdir: Path, capsys) -> None:
    start, tuned = lineage
    bad = tmp_path / "missing.pt" if kind == "missing" else _bad_file(kind, tmp_path, tuned)
    out = outdir / "mixed.pt"
    err = _refusal(["interpolate", str(start), str(bad), "--alpha", "0.5", "--out", str(out)], capsys)
    assert err.startswith(str(bad if kind in NAMED_FIRST else start))
    assert re.search(BAD_FILES[kind], err), err
    assert os.listdir(outdir) == []
    assert not (tmp_path / "pwned").exists()


def test_actors_of_another_structure_are_refused(lineage: tuple[Path, Path], tmp_path: Path, outdir: Path,
                                                 capsys) -> None:
    """A run of other layer widths (not one warm-started from the other) is no lineage."""
    start, _ = lineage
    other = train("state", RUN + ["policy.hidden_dims=[32, 32, 32, 16]"], run_dir=tmp_path / "other",
                  env_factory=fake_factory())
    tuned = list_checkpoints(other)[-1]
    out = outdir / "mixed.pt"
    err = _refusal(["interpolate", str(start), str(tuned), "--alpha", "0.5", "--out", str(out)], capsys)
    assert err == (f"{start} and {tuned} cannot be interpolated: their actors differ: mlp.0.0.weight is (256, 56) "
                   "in START, (32, 56) in TUNED; interpolate needs a fine-tuned checkpoint and the one its run was "
                   "warm-started from, of the same layers and inputs (a warm start that widened the layers or added "
                   "an input cannot be interpolated)")
    assert os.listdir(outdir) == []


def test_depth_encoders_must_be_the_same(tmp_path: Path, outdir: Path, capsys) -> None:
    run = train("state", RUN, run_dir=tmp_path / "depth", env_factory=fake_factory((36, 64)))
    start, tuned = list_checkpoints(run)
    capsys.readouterr()  # train's warning of a random encoder
    other = _edited(tuned, tmp_path / "other.pt",
                    lambda s: next(iter(s["encoder_state_dict"].values())).view(-1).__setitem__(0, 7.0))
    err = _refusal(["interpolate", str(start), str(other), "--alpha", "0.5", "--out", str(outdir / "m.pt")], capsys)
    assert err.endswith("cannot be interpolated: their depth encoders differ (encoder_state_dict or "
                        "encoder_resolution); interpolate needs a fine-tuned checkpoint and the one its run was "
                        "warm-started from, of the same layers and inputs (a warm start that widened the layers or "
                        "added an input cannot be interpolated)")
    assert main(["interpolate", str(start), str(tuned), "--alpha", "0.5", "--out", str(outdir / "m.pt")]) == 0


@pytest.mark.parametrize("alpha", ["nan", "-1", "1e400", "1.5", "inf", "9" * 5000])
def test_an_alpha_out_of_range_is_refused_before_a_file_is_read(alpha: str, tmp_path: Path, outdir: Path,
                                                                capsys) -> None:
    missing = str(tmp_path / "nope.pt")
    err = _refusal(["interpolate", missing, missing, "--alpha", alpha, "--out", str(outdir / "m.pt")], capsys)
    assert err.startswith("--alpha ") and err.endswith(": must be a finite number in [0, 1] (0 gives START's actor, "
                                                       "1 TUNED's)")
    assert len(err) < 150
    assert os.listdir(outdir) == []


def test_an_alpha_that_is_no_number_is_a_usage_error_cut(outdir: Path, capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["interpolate", "a.pt", "b.pt", "--alpha", "x" * 5000, "--out", str(outdir / "m.pt")])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and "argument --alpha: not a number: 'xxx" in err and len(err) < 600
    assert os.listdir(outdir) == []


def test_bad_outputs_are_refused_before_a_file_is_read(tmp_path: Path, capsys, long_path: str) -> None:
    missing = str(tmp_path / "nope.pt")
    err = _refusal(["interpolate", missing, missing, "--alpha", "0.5", "--out", str(tmp_path / "p.onnx")], capsys)
    assert err == f"--out {tmp_path / 'p.onnx'}: the file name must end in .pt (interpolate writes a training " \
                  "checkpoint)"
    out = tmp_path / "no" / "p.pt"
    err = _refusal(["interpolate", missing, missing, "--alpha", "0.5", "--out", str(out)], capsys)
    assert err == f"--out {out}: the folder {out.parent} does not exist"
    err = _refusal(["interpolate", missing, missing, "--alpha", "0.5", "--out", str(tmp_path / long_path / "p.pt")],
                   capsys)
    assert err.endswith("does not exist") and "..." in err and len(err) < 450
    assert sorted(os.listdir(tmp_path)) == []


@pytest.mark.parametrize("role", ["START", "TUNED"])
def test_an_output_that_is_an_input_is_refused(role: str, lineage: tuple[Path, Path], tmp_path: Path,
                                               capsys) -> None:
    """It would overwrite the checkpoint it reads; also through another spelling of the path."""
    start, tuned = (tmp_path / "a.pt", tmp_path / "b.pt")
    start.write_bytes(lineage[0].read_bytes())
    tuned.write_bytes(lineage[1].read_bytes())
    target = start if role == "START" else tuned
    before = target.read_bytes()
    (tmp_path / "sub").mkdir()
    out = tmp_path / "sub" / ".." / target.name
    err = _refusal(["interpolate", str(start), str(tuned), "--alpha", "0.5", "--out", str(out)], capsys)
    assert err == f"--out {out}: is {role} {target}; interpolate never overwrites its inputs (give another --out)"
    assert target.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["a.pt", "b.pt", "sub"]
