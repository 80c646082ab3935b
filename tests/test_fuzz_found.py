"""Defects the fuzzer (benchmarks/robustness.py) found in the code after the issue's fixes, each
with the case that found it."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
import torch

from dronerace import cfg as cfgmod
from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import load_checkpoint


@pytest.mark.parametrize("text", ["[" * 500 + "]" * 500, "{a: " * 500 + "1" + "}" * 500, "\n" + "- " * 400 + "1"])
def test_yaml_nested_too_deep_is_a_clear_error(tmp_path: Path, text: str) -> None:
    """Found: `nope={a: {a: ...` 10,000 deep as an override, a list nested 500 deep in a track:
    RecursionError tracebacks from the YAML composer."""
    path = tmp_path / "deep.yaml"
    path.write_text(f"a: {text}\n")
    with pytest.raises(ConfigError, match=r"deep.yaml: line \d+: YAML nested more than 50 deep"):
        cfgmod.load_yaml(path)
    with pytest.raises(ConfigError, match=r"command line: override a: YAML nested more than 50 deep"):
        cfgmod.parse_overrides([f"a={text}"])
    path.write_text("a: " + "[" * 50 + "]" * 50 + "\n")  # 50 levels (below the top mapping) still read
    assert cfgmod.load_yaml(path)["a"] is not None


def test_a_checkpoint_with_flipped_bytes_is_not_a_readable_checkpoint(tmp_path: Path) -> None:
    """Found: flipped bytes in the pickle of a checkpoint made torch.load raise a KeyError (an unknown
    memo index), a traceback from `eval --policy`."""
    path = tmp_path / "model.pt"
    torch.save({"actor_state_dict": {"w": torch.zeros(2)}, "config": {}, "obs_dims": {}, "iter": 1}, path)
    data = bytearray(path.read_bytes())
    start = data.index(b"data.pkl") + len(b"data.pkl")
    pkl = data.index(b"\x80\x02", start)  # the pickle's PROTO opcode
    data[pkl + 2:pkl + 3] = b"h"  # BINGET of a memo index never put
    path.write_bytes(bytes(data))
    with pytest.raises(DroneraceError, match=r"model.pt: not a readable checkpoint \(KeyError"):
        load_checkpoint(path)


def test_a_checkpoint_whose_storage_reference_is_not_a_tuple_is_not_a_readable_checkpoint(tmp_path: Path) -> None:
    """Found (checkpoint fuzzer, 2026-12-25, case 'bytes flipped' on `eval --policy`): torch.load's own
    check of a tensor's storage reference raised AssertionError ('saved_id must be a tuple'), a traceback."""
    path = tmp_path / "model.pt"
    torch.save({"actor_state_dict": {"w": torch.zeros(2)}, "config": {}, "obs_dims": {}, "iter": 1}, path)
    data = bytearray(path.read_bytes())
    pid = data.index(b"Q", data.index(b"storage"))  # BINPERSID: the storage reference (a tuple) is loaded
    assert data[pid - 5:pid - 2] == b"K\x02t"  # ... numel 2, TUPLE, (BINPUT), BINPERSID
    data[pid - 5:pid - 2] = b"tK\x02"  # the tuple built one item early: the reference read is the int 2
    path.write_bytes(bytes(data))
    with pytest.raises(DroneraceError, match=r"model.pt: not a readable checkpoint \(AssertionError: saved_id must be a "
                                             r"tuple"):
        load_checkpoint(path)


@pytest.mark.parametrize("protocol", [3, 4, 5])
def test_a_raw_pickle_is_not_a_readable_checkpoint_in_one_short_line(tmp_path: Path, protocol: int, capsys) -> None:
    """A protocol-4 raw pickle (not a torch.save file) was "not a readable checkpoint" followed by
    torch's 700 characters advising weights_only=False, which would run the file's code."""
    path = tmp_path / "raw.pt"
    path.write_bytes(pickle.dumps({"actor_state_dict": {}, "config": {}, "obs_dims": {}, "iter": 1}, protocol=protocol))
    with pytest.raises(DroneraceError) as err:
        load_checkpoint(path)
    message = str(err.value)
    assert message.startswith(f"{path}: not a readable checkpoint (a raw pickle")
    assert "weights_only" not in message and "\n" not in message and len(message) < 300
    assert capsys.readouterr().err == ""  # no torch warning about the pickle protocol


def _edited_checkpoint(tmp_path: Path, edit) -> Path:
    from dronerace.evaluate.policies import shipped_path

    state = torch.load(shipped_path(), weights_only=True)
    edit(state)
    path = tmp_path / "edited.pt"
    torch.save(state, path)
    return path


@pytest.mark.parametrize("edit, message", [
    (lambda s: s.update(config=1.5), "config must be a mapping with the env and policy sections"),
    (lambda s: s["config"].pop("env"), "config must be a mapping with the env and policy sections"),
    (lambda s: s.update(actor_state_dict=0), "actor_state_dict must map parameter names to tensors, got 0"),
    (lambda s: s["obs_dims"].update(policy=56.5), r"obs_dims must map observation groups to sizes in \[1, 262144\]"),
    (lambda s: s["obs_dims"].update(policy=10**7), "obs_dims must map"),
    (lambda s: s.update(iter="1"), "iter must be an iteration count, got '1'"),
    (lambda s: s.update(encoder_state_dict={}), "encoder_resolution must be"),
    (lambda s: s.update(depth_features=None), "depth_features must be a mapping"),
    (lambda s: s["actor_state_dict"].pop("mlp.1.bias"), r"the policy's weights do not match the sizes and config "
                                                        r"saved with them \(KeyError"),
    (lambda s: s.update(depth_features={"x": 1}), r"do not match .*\(KeyError: 'resolution'"),
])
def test_a_hand_edited_checkpoint_is_a_clear_error_in_eval(tmp_path: Path, edit, message: str) -> None:
    """Found: a checkpoint whose fields have other types ('config = 1.5', 'actor_state_dict = 0',
    obs_dims of 56.5, an encoder_state_dict without its resolution, ...): TypeError, KeyError and
    'zeros(): argument size' tracebacks from `eval --policy`."""
    from dronerace.evaluate.policies import checkpoint_env_cfg, resolve_policy

    path = _edited_checkpoint(tmp_path, edit)
    with pytest.raises(DroneraceError, match=message):
        checkpoint_env_cfg(str(path))
        resolve_policy(str(path), None, "cpu")


class _Payload:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return Path.mkdir, (self.marker,)


@pytest.mark.parametrize("protocol", [0, 1, 4])
def test_a_hostile_raw_pickle_in_eval_is_not_called_a_torchscript_candidate(tmp_path: Path, protocol: int) -> None:
    """Found: a protocol-0 pickle holding code was "neither a dronerace training checkpoint nor a
    TorchScript policy"; a file that is no zip archive is never TorchScript: the loader's diagnosis."""
    from dronerace.evaluate.policies import resolve_policy

    path = tmp_path / "evil.pt"
    path.write_bytes(pickle.dumps({"actor_state_dict": [_Payload(tmp_path / "pwned")]}, protocol=protocol))
    with pytest.raises(DroneraceError, match=r"evil.pt: (not a readable checkpoint|unsafe checkpoint)"):
        resolve_policy(str(path), None, "cpu")
    assert not (tmp_path / "pwned").exists()


def test_the_memory_estimate_keeps_to_the_process_limits() -> None:
    """Found: a vector env of 1,048,576 envs under `ulimit -v` (the machine's RAM was the only limit
    checked) ended in an allocation traceback; so would a run in a container with a memory limit."""
    import subprocess
    import sys

    code = ("import resource\n"
            "from dronerace.env.memory import process_headroom, _status_bytes\n"
            "resource.setrlimit(resource.RLIMIT_AS, (_status_bytes('VmSize') + 2**30, resource.RLIM_INFINITY))\n"
            "from dronerace.env.config import load_env_cfg\n"
            "from dronerace.env.gym_vector import RacingVectorEnv\n"
            "from dronerace.errors import DroneraceError\n"
            "headroom, which = process_headroom()\n"
            "assert 0.9 * 2**30 < headroom <= 2**30 and which.startswith('address-space limit'), (headroom, which)\n"
            "try:\n"
            "    RacingVectorEnv(load_env_cfg('state'), 1 << 20)\n"
            "except DroneraceError as exc:\n"
            "    print(exc)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "RacingVectorEnv of 1048576 envs needs about 17.6 GiB of memory, more than the limit of" in out.stdout
    assert "this process's address-space limit (ulimit -v) leaves" in out.stdout


class _CtrlCWhilePrinting:
    """stderr whose writes deliver a SIGINT: a second Ctrl-C while the first is being reported."""

    def __init__(self) -> None:
        self.text = ""

    def write(self, text: str) -> int:
        import os
        import signal

        self.text += text
        os.kill(os.getpid(), signal.SIGINT)
        return len(text)

    def flush(self) -> None:
        pass


@pytest.mark.parametrize("how", ["raise", "signal"])
def test_a_second_ctrl_c_while_the_first_is_reported_is_ignored(monkeypatch, how: str) -> None:
    """Found (double Ctrl-C 1 ms apart at 50 ms of `dronerace train`, while the config was read): the
    second SIGINT arrived while main printed "interrupted" and escaped as a KeyboardInterrupt traceback."""
    import os
    import signal
    import sys

    from dronerace import cli

    def interrupted(args) -> None:
        if how == "raise":
            raise KeyboardInterrupt
        os.kill(os.getpid(), signal.SIGINT)
        signal.pause()  # not reached: the SIGINT raises at once

    monkeypatch.setattr(cli, "_cmd_track_show", interrupted)
    stderr = _CtrlCWhilePrinting()
    monkeypatch.setattr(sys, "stderr", stderr)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        assert cli.main(["track", "show", "kebab"]) == 130
    finally:
        signal.signal(signal.SIGINT, previous)
    assert stderr.text == "dronerace: interrupted\n"
    assert signal.getsignal(signal.SIGINT) is previous


LONG = "x" * 300
"""A file name of 300 bytes: no file system holds one (the limit is 255), so every stat of it is an
OSError (ENAMETOOLONG) that pathlib's is_file and exists do not swallow."""


def test_a_file_name_too_long_for_the_file_system_is_a_clear_error(tmp_path: Path, capsys) -> None:
    """Found: `train --config x.yaml` with `base: <300 x>`, `fly --plot <300 x>`, `train --resume <300 x>`:
    OSError [Errno 36] tracebacks."""
    from dronerace.cli import main
    from dronerace.learn.config import load_train_cfg

    preset = tmp_path / "p.yaml"
    preset.write_text(f"base: {LONG}\n")
    with pytest.raises(ConfigError, match=r"p.yaml: base: unknown train preset 'x{196}\.\.\."):
        load_train_cfg(str(preset))
    with pytest.raises(ConfigError, match=r"x{50}.*: cannot read it \(File name too long\)"):
        cfgmod.load_yaml(tmp_path / f"{LONG}.yaml")
    for argv in (["fly", "--duration", "1", "--plot", str(tmp_path / f"{LONG}.png")],
                 ["train", "--resume", str(tmp_path / LONG)], ["track", "show", str(tmp_path / f"{LONG}.yaml")]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("dronerace: error: ") and err.count("\n") == 1 and len(err) < 600, err
        assert "File name too long" in err


@pytest.mark.parametrize("argv", [["fly", "--seed", "9" * 5000], ["fly", "--seed", "9" * 4000],
                                  ["eval", "--record", "-" + "9" * 5000], ["eval", "--level", "9" * 5000],
                                  ["eval", "--episodes", "x" * 5000], ["eval", "--tracks-per-level", "9" * 5000],
                                  ["track", "show", "--level", "9" * 5000], ["pretrain", "--epochs", "9" * 5000]])
def test_a_huge_number_on_the_command_line_is_a_short_usage_error(argv: list[str], capsys) -> None:
    """Found: `fly --seed <5000 digits>` printed the 5000 digits back in its usage error (5057 characters);
    then the same for `eval --level <5000 digits>` (5062), whose integers were argparse's ``int``."""
    from dronerace.cli import main

    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "error: argument" in err and len(err) < 400, err


@pytest.mark.parametrize("key, says", [("env_preset", "env_preset: expected a preset name, got 9"),
                                       ("base", "base: expected a train preset name or a YAML path, got 9")])
def test_a_huge_integer_in_a_train_preset_is_shown_cut(tmp_path: Path, key: str, says: str) -> None:
    """Found: `env_preset: <4000 digits>` (4082 characters) and `base: <4000 digits>` (4097) in a train
    preset: the error quoted all of them."""
    from dronerace.learn.config import load_train_cfg

    preset = tmp_path / "p.yaml"
    preset.write_text(f"{key}: " + "9" * 4000 + "\n")
    with pytest.raises(ConfigError) as err:
        load_train_cfg(str(preset))
    assert says in str(err.value) and len(str(err.value)) < 400


@pytest.mark.parametrize("where", ["header", "unclosed header", "name"])
def test_a_garbled_replay_entry_is_quoted_cut(tmp_path: Path, where: str) -> None:
    """Found: `dronerace replay RUN` on a replay with flipped bytes printed an error over 2,000
    characters (numpy's message quotes the whole unparsable .npy header; an unknown entry's name
    was quoted whole). Checking it: a header that is not a Python literal at all made numpy raise
    SyntaxError or tokenize.TokenError, tracebacks."""
    import zipfile

    from dronerace.evaluate import replays

    path = tmp_path / "r.npz"
    with zipfile.ZipFile(path, "w") as z:
        if where != "name":  # every entry present, the first with an unparsable header
            header = b"{'descr': " + (b"'x', " * 1000 + b"}" if where == "header" else b"x" * 5000)
            header += b" " * (-(len(header) + 11) % 64) + b"\n"
            z.writestr("meta.npy", b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header)
            for key in replays._ARRAYS:
                z.writestr(f"{key}.npy", b"")
        else:
            z.writestr("y" * 5000 + ".npy", b"")
    with pytest.raises(DroneraceError) as err:
        replays.load_replay(path)
    assert len(str(err.value)) < 700, len(str(err.value))


def test_a_replay_meta_string_with_a_lone_surrogate_is_a_clear_error(tmp_path: Path) -> None:
    """Found: a replay whose meta JSON held `"case": "\\ud800"` loaded, then `dronerace replay`
    crashed writing the page (UnicodeEncodeError: surrogates not allowed)."""
    import json

    from dronerace.evaluate import replays

    path = tmp_path / "r.npz"
    with pytest.raises(DroneraceError, match=r"r.npz: meta.case: expected a string of Unicode text"):
        replays._check_meta(path, json.dumps({"format": replays.FORMAT, "suite": "s", "case": "x\ud800", "env": 0,
                                              "index": 0, "policy": "p", "termination": "finished",
                                              "crash_with": "none", "gates_passed": 0, "step_dt": 0.04,
                                              "ground_z": 0.0}))


@pytest.mark.parametrize("device", ["", "x" * 5000, "cuda:x"])
def test_a_bad_device_is_a_clear_error_before_the_memory_check(device: str, capsys) -> None:
    """Found: `eval --quick --policy scripted --device ''` raised RuntimeError ("Device string must
    not be empty") from the memory estimate, a traceback; a long device string was quoted whole."""
    from dronerace.cli import main

    assert main(["eval", "--quick", "--policy", "scripted", "--episodes", "1", "--device", device]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: ") and "device" in err and len(err) < 400, err


LONG_NAME = "é" * 5000


@pytest.mark.parametrize("argv", [["eval", "--quick", "--policy", LONG_NAME], ["eval", "--quick", "--suite", LONG_NAME],
                                  ["eval", "--quick", "--track", LONG_NAME], ["eval", "--quick", "--policy", f"m:{LONG_NAME}"],
                                  ["track", "show", LONG_NAME], ["fly", "--track", "kebab", "--policy", LONG_NAME]])
def test_an_unknown_name_is_quoted_cut(argv: list[str], capsys) -> None:
    """Found: `eval --quick --policy <5000 characters>` quoted the whole name back ("unknown policy
    '...'", 5,132 characters); the same held for suites, tracks, levels, views, modules and episodes."""
    from dronerace.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    message = err[err.index("dronerace: error: "):]  # (a module policy is imported after the progress bar starts)
    assert len(message) < 600, message


def test_a_long_plot_directory_is_quoted_cut(tmp_path: Path, capsys) -> None:
    """Found: `fly --plot ../../../...` (a directory given by a 3,700-character path) quoted the path
    twice in full (3,784 characters)."""
    from dronerace.cli import main

    deep = "/".join([str(tmp_path)] + [".."] * 1000 + [str(tmp_path).lstrip("/")])
    assert main(["fly", "--duration", "1", "--plot", deep]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: plot path ") and "is a directory" in err and len(err) < 600, err


@pytest.mark.parametrize("track", [[], ["--track", "kebab"]])
def test_fly_plot_must_be_a_png_path(tmp_path: Path, capsys, track: list[str]) -> None:
    """Found: `fly --plot ../in/policy.pt` overwrote the checkpoint with the plot image; `fly --track T
    --plot <a long name>` (no check of the plot path before flying) quoted it whole in a 2,314-character
    write error."""
    from dronerace.cli import main

    checkpoint = tmp_path / "policy.pt"
    checkpoint.write_bytes(b"a checkpoint")
    assert main(["fly", "--duration", "1", *track, "--plot", str(checkpoint)]) == 2
    assert "policy.pt: the file name must end in .png (the plot is a PNG image)" in capsys.readouterr().err
    assert checkpoint.read_bytes() == b"a checkpoint"
    assert main(["fly", "--duration", "1", *track, "--plot", str(tmp_path / ("x" * 3000 + ".png"))]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: ") and len(err) < 600, err
