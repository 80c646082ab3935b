"""`dronerace export` on a full disk and with NaN weights (issue "Hostile inputs and faults, second round")."""

import errno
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
    import os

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
