"""The resume-exactness check shared by the learning tests: re-make a run's last checkpoint by resuming."""

from __future__ import annotations

import shutil
from pathlib import Path

from dronerace.learn.checkpoint import list_checkpoints, load_checkpoint
from dronerace.learn.train import train


def resumed(full: Path, part: Path, **train_kw) -> tuple[dict, dict]:
    """Run ``full``'s last checkpoint, and the same iteration's checkpoint made again by resuming a
    copy of ``full`` (at ``part``) from the checkpoint before it. ``train_kw``: for ``train`` (e.g.
    ``env_factory``)."""
    last = list_checkpoints(full)[-1]
    shutil.copytree(full, part)
    (part / "checkpoints" / last.name).unlink()
    train("state", [], resume=part, **train_kw)
    return load_checkpoint(last), load_checkpoint(part / "checkpoints" / last.name)
