"""The CLI front door: version, help, user errors without tracebacks."""

import subprocess
import sys

import pytest

from dronerace import __version__
from dronerace.cli import main


def test_version(capsys):
    try:
        main(["--version"])
    except SystemExit as exc:
        assert exc.code == 0
    assert __version__ in capsys.readouterr().out


def test_no_command_prints_help(capsys):
    assert main([]) == 0
    assert "fly" in capsys.readouterr().out


def test_entry_point_runs_as_module():
    out = subprocess.run([sys.executable, "-m", "dronerace.cli", "--version"], capture_output=True, text=True)
    assert out.returncode == 0 and __version__ in out.stdout


@pytest.mark.parametrize("extra", [["--policy", "shipped"], ["--without-obstacles"]])
def test_fly_refuses_track_options_without_a_track(extra, capsys):
    """fly --policy X (or --without-obstacles) without --track flew the manoeuvre and ignored them."""
    assert main(["fly", "--duration", "0.1", *extra]) == 2
    captured = capsys.readouterr()
    assert "--track" in captured.err and extra[0] in captured.err and captured.out == ""


@pytest.mark.parametrize("argv", [["eval", "--seed", "-1"], ["fly", "--track", "kebab", "--seed", str(2**64)],
                                  ["track", "show", "--level", "1", "--seed", "1e3"], ["train", "--seed", "-5"],
                                  ["pretrain-encoder", "--seed", str(2**63)]])
def test_out_of_range_seeds_are_usage_errors(argv, capsys):
    """A seed >= 2^64 overflowed in torch with a raw traceback, and eval accepted -1 (issue)."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--seed" in err and ("out of range [0, 2^62]" in err or "not an integer" in err)


def test_pretrain_flags_set_the_config_fields(monkeypatch, capsys, tmp_path):
    """The old flags map to PretrainCfg fields: preset, then flags, then dotted overrides."""
    from dronerace.app import pretrain
    from dronerace.learn.config import PretrainCfg

    seen = []
    monkeypatch.setattr(pretrain, "pretrain",
                        lambda cfg, out_dir, device: seen.append((cfg, out_dir, device)) or out_dir / "encoder.pt")
    argv = ["pretrain-encoder", "--config", "dce_cpu_36x64", "--epochs", "3", "--beta", "2", "--seed", "7",
            "--num-images", "100", "--profile", "paper", "--out", str(tmp_path), "epochs=4"]
    assert main(argv) == 0
    cfg, out_dir, device = seen[0]
    assert cfg == PretrainCfg(profile="paper", num_images=100, epochs=4, beta=2.0, robot_radius=0.22, seed=7)
    assert (out_dir, device) == (tmp_path, "cpu")
    assert main(["pretrain-encoder", "robot_radius=9"]) == 2
    assert "command line: robot_radius: 9.0 is out of range [0, 5]" in capsys.readouterr().err



def test_eval_and_fly_step_the_env_on_one_torch_thread_unless_told(monkeypatch, capsys):
    """eval and fly set torch's threads before they step the env: 1 by default, --threads N on request;
    0 is a usage error (the commands' work is stubbed: only the thread setting is under test)."""
    from pathlib import Path

    import torch

    import dronerace.app.evaluate as app_eval
    import dronerace.app.manoeuvre as app_manoeuvre

    seen: list[int] = []
    monkeypatch.setattr(app_eval, "evaluate", lambda **kw: seen.append(torch.get_num_threads()) or Path("x"))
    monkeypatch.setattr(app_manoeuvre, "fly_manoeuvre", lambda **kw: seen.append(torch.get_num_threads()))
    monkeypatch.setattr(app_manoeuvre, "format_summary", lambda summary: "")
    before = torch.get_num_threads()
    try:
        for command in (["eval", "--quick"], ["fly"]):
            torch.set_num_threads(2)
            assert main(command) == 0 and seen[-1] == 1
            torch.set_num_threads(1)
            assert main(command + ["--threads", "2"]) == 0 and seen[-1] == 2
            with pytest.raises(SystemExit) as exc:
                main(command + ["--threads", "0"])
            assert exc.value.code == 2 and "--threads" in capsys.readouterr().err
    finally:
        torch.set_num_threads(before)


@pytest.mark.parametrize("command", [["track", "show"], ["replay"]])
def test_a_system_refusal_is_worded_as_the_commands_errors(command, tmp_path, capsys):
    """Issue 36: an OSError of a path (here a name over 255 bytes) printed Python's
    ``[Errno 36] File name too long: '<path>'``; now ``<path, cut>: File name too long``."""
    from dronerace.cfg import clip

    path = tmp_path / ("x" * 300)
    assert main([*command, str(path)]) == 2
    assert capsys.readouterr().err == f"dronerace: error: {clip(str(path))}: File name too long\n"


def test_an_os_error_without_a_path_is_its_text_cut():
    from dronerace.cli import _os_error_line

    assert _os_error_line(OSError("x" * 1000)) == "x" * 397 + "..."
    assert _os_error_line(OSError(13, "Permission denied", "a", None, "b")) == "a -> b: Permission denied"


def test_the_console_script_keeps_ctrl_c_ignored_to_its_exit(monkeypatch, capsys):
    """A third Ctrl-C in quick succession, after main had given Python's default handler back, ended
    the console script in a KeyboardInterrupt traceback; the process ends next, so it keeps SIGINT
    ignored instead. A library caller of main gets its handler back."""
    import signal

    from dronerace.cli import console

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        assert main([]) == 0
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        monkeypatch.setattr(sys, "argv", ["dronerace"])
        with pytest.raises(SystemExit) as done:
            console()
        assert done.value.code == 0
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_a_ctrl_c_while_main_handles_the_first_is_ignored(monkeypatch, capsys):
    """`train` raises its interrupt with its own handler and gives main's back as it unwinds; a second
    Ctrl-C that reached main's handler inside main's own `except KeyboardInterrupt` escaped as a
    traceback (the interrupt fuzzer at d174a18: SIGINTs 10 ms apart). Here the first interrupt comes
    from the command and the second lands as main's except block starts."""
    import signal

    from dronerace import cli

    real = signal.signal

    def second_ctrl_c_first(sig, handler):
        if handler is signal.SIG_IGN and sys._getframe(1).f_code.co_name == "_run":
            signal.raise_signal(signal.SIGINT)  # handled now, by the handler in place (main's)
        return real(sig, handler)

    def interrupted_command():
        raise KeyboardInterrupt

    previous = real(signal.SIGINT, signal.default_int_handler)
    try:
        monkeypatch.setattr(cli, "build_parser", interrupted_command)
        monkeypatch.setattr(signal, "signal", second_ctrl_c_first)
        assert cli.main([]) == 130
    finally:
        monkeypatch.undo()
        real(signal.SIGINT, previous)
    assert "interrupted" in capsys.readouterr().err
