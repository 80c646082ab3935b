"""`dronerace export` on a full disk and with NaN weights (issue "Hostile inputs and faults, second round")."""

import errno
import hashlib
import json
import os
import re
from pathlib import Path

import pytest
import torch

from dronerace.cli import main
from dronerace.errors import DroneraceError
from dronerace.evaluate.policies import shipped_path
from dronerace.learn.export import export_onnx


def test_export_on_a_full_disk_leaves_no_partial_onnx(tmp_path: Path, monkeypatch, capsys) -> None:
    """Issue: a full disk left a partial .onnx behind."""
    def export(model, args, f, **kwargs) -> None:  # writes half a graph, then the disk is full
        Path(f).write_bytes(b"\x08\x07" * 5000)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(torch.onnx, "export", export)
    out = tmp_path / "policy.onnx"
    assert main(["export", "shipped", "--onnx", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"no space left on device writing {out}" in err
    assert sorted(tmp_path.iterdir()) == []  # no partial graph, no contract, no temporary file


def test_export_keeps_a_previous_graph_when_the_contract_cannot_be_written(tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "policy.onnx"
    out.write_bytes(b"the previous graph")
    real = os.fsync

    def fsync(fd: int) -> None:
        if ".policy.json." in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, "No space left on device")
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    with pytest.raises(DroneraceError, match=f"no space left on device writing {tmp_path / 'policy.json'}"):
        export_onnx(shipped_path(), out)
    assert out.read_bytes() == b"the previous graph"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.onnx"]


@pytest.mark.parametrize("key", ["mlp.0.2.bias", "distribution.log_std_param"])
def test_export_refuses_nan_weights(tmp_path: Path, key: str) -> None:
    """Issue: a checkpoint with NaN weights exported without a word. The fuzzer found the action std
    (not in the exported graph) still let through: a diverged run, which eval refuses too."""
    state = torch.load(shipped_path(), weights_only=True)
    state["actor_state_dict"][key][:] = float("nan")
    checkpoint = tmp_path / "diverged.pt"
    torch.save(state, checkpoint)
    with pytest.raises(DroneraceError, match=r"diverged.pt: the policy's weights hold NaN or inf \(\d+ of \d+ "
                                             rf"entries of \S*{re.escape(key)}\)"):
        export_onnx(checkpoint, tmp_path / "p.onnx")
    assert not (tmp_path / "p.onnx").exists()


@pytest.mark.parametrize("fault", [OSError(errno.EIO, "Input/output error"), KeyboardInterrupt()])
def test_a_failed_last_rename_keeps_the_previous_pair(tmp_path: Path, monkeypatch, capsys, fault) -> None:
    """Issue 36: the contract was renamed into place before the graph, so a failed (or interrupted)
    second rename left a new contract beside the previous graph. Now the graph goes first and the
    contract, which holds the graph's sha256, last; a failure there puts the previous graph back."""
    out, contract_path = tmp_path / "policy.onnx", tmp_path / "policy.json"
    out.write_bytes(b"the previous graph")
    os.chmod(out, 0o600)
    previous = json.dumps({"graph_sha256": hashlib.sha256(b"the previous graph").hexdigest()})
    contract_path.write_text(previous)
    real, renames = os.replace, []

    def replace(src, dst) -> None:
        renames.append(Path(dst).name)
        if len(renames) == 2:  # the last rename of the pair
            raise fault
        real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    status = main(["export", "shipped", "--onnx", str(out)])
    err = capsys.readouterr().err
    assert renames == ["policy.onnx", "policy.json", "policy.onnx"]  # the graph, the contract, the graph put back
    if isinstance(fault, OSError):
        assert status == 2
        assert err == f"dronerace: error: {contract_path}: cannot write the contract (Input/output error)\n"
    else:
        assert status == 130 and err == "dronerace: interrupted\n"
    assert out.read_bytes() == b"the previous graph" and contract_path.read_text() == previous
    assert out.stat().st_mode & 0o777 == 0o600
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.json", "policy.onnx"]  # no temporary file left

    monkeypatch.setattr(os, "replace", real)  # a clean export: the new pair, the contract naming its graph
    assert main(["export", "shipped", "--onnx", str(out)]) == 0
    assert json.loads(contract_path.read_text())["graph_sha256"] == hashlib.sha256(out.read_bytes()).hexdigest()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.json", "policy.onnx"]
