"""Faults around an evaluation (issue "Hostile inputs and faults, second round"): a training run
without logs, a full disk, NaN weights, an unsafe pickle, a batch too large for the machine."""

import errno
import os
import pickle
import resource
import shutil
import signal
from pathlib import Path

import pytest
import torch

from dronerace.app.evaluate import evaluate
from dronerace.atomic import write_atomic
from dronerace.cli import main
from dronerace.errors import DroneraceError
from dronerace.evaluate.policies import shipped_path
from dronerace.evaluate.report import build_report


def _tiny_eval(policy: str, track: Path, out: Path) -> Path:
    return evaluate(policy=policy, out_dir=out, quick=True, episodes=1, track=str(track), progress=False)


def test_a_checkpoint_of_a_run_without_training_logs_still_evaluates(tiny_track: Path, tmp_path: Path) -> None:
    """Issue: a run's checkpoint without its tb/ folder flew every episode, then exited 2 with no report."""
    run = tmp_path / "train-run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "config.yaml").write_text("# the run's config\n")
    checkpoint = shutil.copy(shipped_path(), run / "checkpoints" / "model_000001.pt")
    out = _tiny_eval(str(checkpoint), tiny_track, tmp_path / "eval")
    report = (out / "report.html").read_text()
    assert "no training curves" in report and "no TensorBoard event file and no CSV training log" in report
    assert not (out / "training.png").exists()


# ---------------------------------------------------------------- full disk


def _enospc_on(name: str, monkeypatch) -> None:
    """Make the fsync of a file whose name holds ``name`` fail as on a full disk (ENOSPC)."""
    real = os.fsync

    def fsync(fd: int) -> None:
        if name in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)


def test_write_atomic_on_a_full_disk_keeps_the_old_file(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "report.html"
    target.write_text("the previous report\n")
    _enospc_on("report.html", monkeypatch)
    with pytest.raises(DroneraceError, match=f"no space left on device writing {target}"):
        write_atomic(target, "x" * 100_000)
    assert target.read_text() == "the previous report\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]  # no temporary file left


@pytest.fixture
def file_size_limit():
    """Set RLIMIT_FSIZE (writes beyond it fail midway with EFBIG, as a full disk fails them with
    ENOSPC) for the test's body; SIGXFSZ ignored so the write fails instead of killing pytest."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    handler = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)

    def limit(n: int | None) -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft if n is None else n, hard))

    try:
        yield limit
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
        signal.signal(signal.SIGXFSZ, handler)


def test_a_report_cut_off_midway_leaves_no_truncated_file(tmp_path: Path, file_size_limit) -> None:
    """Issue: `eval` on a full disk left a truncated report.html."""
    from dronerace.evaluate.report import FigureEntry

    png = tmp_path / "big.png"
    png.write_bytes(os.urandom(200_000))
    summary = {"suite": "s", "policy": "p", "device": "cpu", "seed": 0, "quick": True, "cases": [], "pools": []}
    report = tmp_path / "report.html"
    report.write_text("the previous report\n")
    file_size_limit(64 * 1024)  # the report (270 kB of base64) is cut off after 64 kB
    with pytest.raises(DroneraceError, match=f"^file too large for the file system or the process's file-size limit "
                                             f"writing {report}$"):
        build_report(report, summary, [FigureEntry(png, "t", "c")])
    file_size_limit(None)
    assert report.read_text() == "the previous report\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.png", "report.html"]


def test_eval_on_a_full_disk_is_a_one_line_error_and_no_report(tiny_track: Path, tmp_path: Path, monkeypatch,
                                                               capsys) -> None:
    _enospc_on("report.html", monkeypatch)
    out = tmp_path / "eval"
    assert main(["eval", "--policy", "scripted", "--quick", "--episodes", "1", "--track", str(tiny_track),
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err  # the progress bar's lines, then the error's one line
    last = err.rstrip("\n").split("\n")[-1]
    assert "Traceback" not in err and last.startswith("dronerace: error: ")
    assert f"no space left on device writing {out / 'report.html'}" in last
    assert not (out / "report.html").exists() and (out / "summary.json").is_file()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_a_long_run_directory_that_cannot_be_made_is_one_short_line(long_path: str, capsys) -> None:
    """Issue 36: the message held the 3000-character path twice (the folder, then the OSError's text)."""
    assert main(["eval", "--policy", "scripted", "--quick", "--track", "kebab", "--out", f"/proc/{long_path}"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: cannot create the run directory /proc/abcdefghi/")
    assert err.endswith("...: No such file or directory\n") and len(err) < 300


# ---------------------------------------------------------------- NaN weights, unsafe pickles


def _nan_checkpoint(tmp_path: Path) -> Path:
    state = torch.load(shipped_path(), weights_only=True)
    state["actor_state_dict"]["mlp.0.0.weight"][0, 0] = float("nan")
    path = tmp_path / "diverged.pt"
    torch.save(state, path)
    return path


def test_eval_refuses_a_checkpoint_with_nan_weights(tiny_track: Path, tmp_path: Path) -> None:
    """Before, the NaN policy flew every episode (invalid_action each time) and wrote a report."""
    with pytest.raises(DroneraceError, match=r"diverged.pt: the policy's weights hold NaN or inf \(1 of \d+ "
                                             r"entries of actor.mlp.0.0.weight\)"):
        _tiny_eval(str(_nan_checkpoint(tmp_path)), tiny_track, tmp_path / "eval")
    assert not (tmp_path / "eval").exists()


def test_eval_refuses_a_torchscript_policy_with_nan_weights(tiny_track: Path, tmp_path: Path) -> None:
    module = torch.nn.Linear(56, 4)
    with torch.no_grad():
        module.bias[2] = float("inf")
    torch.jit.script(module).save(str(tmp_path / "flat.pt"))
    with pytest.raises(DroneraceError, match=r"flat.pt: the policy's weights hold NaN or inf \(1 of 4 entries of bias\)"):
        _tiny_eval(str(tmp_path / "flat.pt"), tiny_track, tmp_path / "eval")


class _Payload:
    def __reduce__(self):
        return (print, ("this must never run",))


@pytest.mark.parametrize("how", ["torch.save", "pickle"])
def test_eval_calls_an_unsafe_pickle_unsafe(how: str, tiny_track: Path, tmp_path: Path, capsys) -> None:
    """Issue: eval said "neither a dronerace training checkpoint nor a TorchScript policy"; export, warm
    start and resume say "unsafe"."""
    path = tmp_path / "evil.pt"
    if how == "torch.save":
        torch.save({"actor_state_dict": _Payload()}, path)
    else:
        path.write_bytes(pickle.dumps({"actor_state_dict": _Payload()}, protocol=2))
    assert main(["eval", "--policy", str(path), "--quick", "--episodes", "1", "--track", str(tiny_track),
                 "--out", str(tmp_path / "eval")]) == 2
    captured = capsys.readouterr()
    assert "unsafe checkpoint, refused" in captured.err and captured.err.count("\n") == 1
    assert "this must never run" not in captured.out


# ---------------------------------------------------------------- memory


def test_a_case_larger_than_the_memory_limit_is_refused_before_allocating(tiny_track: Path, tmp_path: Path,
                                                                           monkeypatch, capsys) -> None:
    """Issue: `eval --track T --episodes 10000` on a large track ended in an allocation traceback."""
    from dronerace.env import memory

    monkeypatch.setattr(memory, "machine_memory", lambda: 4 * 2**30)  # a 4 GiB machine: the limit is 3 GiB
    assert main(["eval", "--policy", "scripted", "--episodes", "10000", "--track", "rmua",
                 "--out", str(tmp_path / "eval")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "case rmua (10000 envs x 1 episodes of up to 60 s) needs about" in err
    assert "more than the limit of 3.0 GiB (75% of this machine's 4.0 GiB of RAM)" in err
    assert not (tmp_path / "eval").exists()
    # the default suites fit a small machine
    from dronerace.env.config import load_env_cfg
    from dronerace.evaluate.rollout import case_memory
    from dronerace.evaluate.suites import FULL, build_cases

    base = load_env_cfg("cpu")
    assert max(case_memory(c, base, 10) for c in build_cases("all", FULL, 0)) < 2**30
