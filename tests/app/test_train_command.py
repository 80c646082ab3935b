"""``dronerace train``'s command layer (dronerace.app.train)."""

import pytest

from dronerace.app.train import DEFAULT_CONFIG
from dronerace.cli import main


def test_train_help_names_the_default_config(capsys) -> None:
    """The parser's help states the default preset in words (the CLI imports no torch to print it)."""
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    assert f"(default {DEFAULT_CONFIG};" in " ".join(capsys.readouterr().out.split())


def _refusal(argv: list[str], capsys) -> str:
    """The one error line of ``dronerace <argv>``, which must exit with 2."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: ") and err.count("\n") == 1, err
    return err


@pytest.mark.parametrize("flags, message", [
    (["--config", "x.yaml", "--seed", "1_000"], "--config cannot be given with --resume"),
    (["--run-dir", "elsewhere"], "--run-dir cannot be given with --resume"),
    (["--config", "cpu", "--run-dir", "x"], "--config and --run-dir cannot be given with --resume"),
])
def test_resume_refusals_cut_a_long_run_directory(flags: list[str], message: str, capsys) -> None:
    """Found by the fuzzer: `train --config x.yaml --seed 1_000 --resume <'é' * 400>` quoted the whole
    path in a 2,619-character message."""
    resume = "é" * 400
    err = _refusal(["train", *flags, "--resume", resume], capsys)
    assert err.startswith(f"dronerace: error: {message}: a resumed run keeps its own directory")
    assert resume not in err and "..." in err and len(err) < 600, len(err)


def test_run_dir_with_resume_cuts_a_long_path_in_train_itself() -> None:
    """The library's own refusal (the command refuses first) quoted the path whole too."""
    from dronerace.errors import DroneraceError
    from dronerace.learn.train import train

    with pytest.raises(DroneraceError, match=r"^--run-dir cannot be given with --resume: .*\.\.\.\)") as exc:
        train("state", [], resume="é" * 3000, run_dir="elsewhere")
    assert len(str(exc.value)) < 600


def test_a_long_resume_path_that_is_no_run_is_cut(tmp_path, long_path: str, capsys) -> None:
    """`train --resume <3000 characters of missing folders>` quoted the path whole."""
    err = _refusal(["train", "--resume", str(tmp_path / long_path)], capsys)
    assert err.endswith("...: not a run directory (no config.yaml)\n") and len(err) < 400, len(err)


def test_a_long_run_dir_with_checkpoints_is_cut_in_the_message(tmp_path, long_path: str, capsys) -> None:
    """`train --run-dir D` of a D holding checkpoints quoted D whole, twice (over 6,000 characters)."""
    run = tmp_path / long_path
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "model_000001.pt").write_bytes(b"")
    err = _refusal(["train", "--config", "state", "--run-dir", str(run)], capsys)
    assert "...: already holds checkpoints; continue it with --resume " in err and len(err) < 600, len(err)
