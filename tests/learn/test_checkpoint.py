"""Checkpoint files: atomic replace, discovery, pruning; every kept checkpoint loads."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from dronerace.atomic import atomic_path
from dronerace.cfg import RETIRED_AT_COMMIT, data_path, to_dict
from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import (
    atomic_save,
    checkpoint_env,
    checkpoint_path,
    latest_checkpoint,
    list_checkpoints,
    load_checkpoint,
    prune_checkpoints,
    remove_partial_saves,
)
from dronerace.learn.policy import policy_from_state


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



def test_remove_partial_saves_long_name(tmp_path: Path) -> None:
    long_ckpt = checkpoint_path(tmp_path, 10**240)  # a 250-byte checkpoint name: its temporary name is cut
    assert len(long_ckpt.name) == 250
    atomic_save({"iter": 1}, checkpoint_path(tmp_path, 1))
    saving = atomic_path(long_ckpt)  # a save that a kill -9 cut off: entered, never left
    orphan = saving.__enter__()
    orphan.write_bytes(b"partial")
    run_orphan = tmp_path / ".config.yaml.abc12345.tmp.yaml"
    others = [tmp_path / "checkpoints" / name for name in
              (".notes.txt.abc12345.tmp.txt", ".model_000001.pt.bak", "model_000001.pt")]
    others += [tmp_path / ".other.yaml.abc12345.tmp.yaml", tmp_path / "config.yaml"]
    for path in (run_orphan, *others):
        path.touch()
    assert remove_partial_saves(tmp_path) == [orphan, run_orphan]
    assert all(path.exists() for path in others)  # not ours: untouched

ROOT = Path(__file__).resolve().parents[2]
KEPT = sorted([*ROOT.glob("experiments/*/*.pt"), *ROOT.glob("policies/**/*.pt"), *data_path("policies").glob("*.pt")])
"""Every checkpoint the repository keeps, saved by older code: their configs hold options retired since."""


@pytest.mark.parametrize("path", KEPT, ids=lambda p: str(p.relative_to(p.parents[1])))
def test_every_kept_checkpoint_loads_its_policy_and_env(path: Path) -> None:
    """Retired options at their defaults are dropped; the policy is built from its network fields only,
    so stage4opt.pt and stage6c.pt (``policy.warm_start_optimizer: true``) load too."""
    state = load_checkpoint(path)
    env = to_dict(checkpoint_env(state, str(path)))
    assert "geometry" not in env["obs"] and "proximity" not in env["rewards"]["weights"]
    assert policy_from_state(state, str(path)).groups


def test_a_checkpoint_env_with_a_retired_option_set_is_refused_by_name() -> None:
    state = load_checkpoint(data_path("policies", "shipped.pt"))
    obs = state["config"]["env"]["obs"]
    obs["geometry"] = 0  # as checkpoints from before the option was retired hold it: its default is dropped
    assert "geometry" not in to_dict(checkpoint_env(state, "s"))["obs"]
    obs["geometry"] = 16  # a DAgger student's env computed a teacher's group
    with pytest.raises(ConfigError, match=rf"shipped: config.env: obs.geometry: 16: this option was retired with "
                                          rf"the lost experiment that used it \(experiments/README.md, rows teacher "
                                          rf"→ student and `depth_union_wide_pcritic`\); only its default 0 is "
                                          rf"accepted. Its code is at commit {RETIRED_AT_COMMIT}$"):
        checkpoint_env(state, "shipped")
