"""Checkpoint files: atomic replace, discovery, pruning."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import (
    atomic_save,
    checkpoint_path,
    latest_checkpoint,
    list_checkpoints,
    prune_checkpoints,
)


def test_atomic_save_leaves_old_file_when_writing_fails(tmp_path: Path) -> None:
    path = tmp_path / "checkpoints" / "model_000001.pt"
    atomic_save({"a": torch.ones(2)}, path)

    class Unpicklable:
        def __reduce__(self):
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        atomic_save({"a": Unpicklable()}, path)
    assert torch.equal(torch.load(path, weights_only=True)["a"], torch.ones(2))
    assert [p.name for p in path.parent.iterdir()] == ["model_000001.pt"]  # no temp file left


def test_discovery_and_pruning(tmp_path: Path) -> None:
    for it in (2, 10, 1):
        atomic_save({"iter": it}, checkpoint_path(tmp_path, it))
    (tmp_path / "checkpoints" / ".model_000011.pt.x.tmp").write_bytes(b"partial")
    assert [p.name for p in list_checkpoints(tmp_path)] == ["model_000001.pt", "model_000002.pt", "model_000010.pt"]
    assert latest_checkpoint(tmp_path).name == "model_000010.pt"
    prune_checkpoints(tmp_path, keep=2)
    assert [p.name for p in list_checkpoints(tmp_path)] == ["model_000002.pt", "model_000010.pt"]
    with pytest.raises(DroneraceError, match="no checkpoint"):
        latest_checkpoint(tmp_path / "empty")
