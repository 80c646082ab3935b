"""Checkpoint files: atomic writes, discovery of the newest one, safe loading.

A checkpoint is ``<run>/checkpoints/model_<iteration:06d>.pt``: a dict of tensors, numbers and
strings only, so it loads with ``torch.load(weights_only=True)``. It is written to a temporary
file in the same folder, flushed to disk, then renamed over the target (``os.replace``), so a
crash or ``kill -9`` leaves either the previous file or the complete new one. The run directory's
small files (config.yaml, meta.json) are written the same way (:func:`dronerace.atomic.write_atomic`);
a write that fails (a full disk) raises :class:`~dronerace.atomic.WriteError` naming the file, and
leaves the old file.
"""

from __future__ import annotations

import io
import pickle
import re
import struct
from pathlib import Path

import torch

from dronerace.atomic import write_atomic, write_error
from dronerace.cfg import update
from dronerace.env.config import EnvCfg
from dronerace.errors import DroneraceError

CHECKPOINT_DIR = "checkpoints"
RUN_FILES = ("config.yaml", "meta.json", "progress.jsonl")
"""The files of a run directory that are rewritten atomically (their temporary files are ``.<name>.*.tmp*``)."""
_NAME = re.compile(r"^model_(\d{6,})\.pt$")
LOAD_ERRORS = (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, OSError, AttributeError, TypeError,
               struct.error)
"""What ``torch.load`` raises for a truncated, foreign or unsafe file (a few junk bytes: struct.error)."""


def atomic_save(obj: object, path: Path) -> Path:
    """``torch.save`` to ``path`` via a temporary file + fsync + os.replace.

    The object is serialized in memory first, so that a full disk is an ``OSError`` of the write
    (a :class:`WriteError` naming ``path``) rather than torch's opaque ``RuntimeError``.
    """
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise write_error(path, exc) from None
    return write_atomic(path, buffer.getbuffer())


def remove_partial_saves(run_dir: Path) -> list[Path]:
    """Delete the temporary files of saves that never completed (a ``kill -9`` during
    :func:`atomic_save`). Only safe while no other process saves there: call it under the run's
    lock. Returns the deleted paths."""
    folder = run_dir / CHECKPOINT_DIR
    stale = sorted(folder.glob(".model_*.pt.*.tmp*")) if folder.is_dir() else []
    if run_dir.is_dir():  # the run's atomically written small files (config.yaml, meta.json, ...)
        stale += sorted(p for name in RUN_FILES for p in run_dir.glob(f".{name}.*.tmp*"))
    for path in stale:
        path.unlink(missing_ok=True)
    return stale


def checkpoint_path(run_dir: Path, iteration: int) -> Path:
    """``run_dir/checkpoints/model_<iteration>.pt`` (iteration = completed iterations)."""
    return run_dir / CHECKPOINT_DIR / f"model_{iteration:06d}.pt"


def list_checkpoints(run_dir: Path) -> list[Path]:
    """The run's checkpoints, oldest first (temporary files are ignored)."""
    folder = run_dir / CHECKPOINT_DIR
    if not folder.is_dir():
        return []
    found = [(int(m.group(1)), p) for p in folder.iterdir() if (m := _NAME.match(p.name))]
    return [p for _, p in sorted(found)]


def latest_checkpoint(run_dir: Path) -> Path:
    """The newest checkpoint of a run; DroneraceError when the run has none."""
    found = list_checkpoints(run_dir)
    if not found:
        raise DroneraceError(f"{run_dir}: no checkpoint in {run_dir / CHECKPOINT_DIR} to resume from")
    return found[-1]


def prune_checkpoints(run_dir: Path, keep: int) -> None:
    """Delete all but the ``keep`` newest checkpoints."""
    for path in list_checkpoints(run_dir)[:-keep]:
        path.unlink(missing_ok=True)


def load_checkpoint(path: Path, device: str | torch.device = "cpu") -> dict:
    """``torch.load(weights_only=True)`` with a DroneraceError for a missing or unreadable file."""
    path = Path(path)
    if path.is_dir():
        path = latest_checkpoint(path)
    if not path.is_file():
        raise DroneraceError(f"{path}: checkpoint not found")
    try:
        data = torch.load(path, map_location=device, weights_only=True)
    except LOAD_ERRORS as exc:  # truncated, not a torch file, or unsafe pickle content
        if isinstance(exc, pickle.UnpicklingError) and "unsupported global" in str(exc).lower():
            raise DroneraceError(f"{path}: unsafe checkpoint, refused: it holds Python objects other than tensors "
                                 "and plain containers (possibly code), which dronerace never unpickles") from None
        raise DroneraceError(f"{path}: not a readable checkpoint ({type(exc).__name__}: {exc})") from None
    missing = [k for k in REQUIRED_KEYS if not isinstance(data, dict) or k not in data]
    if missing:
        raise DroneraceError(f"{path}: not a dronerace training checkpoint (no {', '.join(map(repr, missing))}; "
                             "a plain rsl_rl checkpoint lacks the env config and the observation sizes)")
    return data


def checkpoint_env(state: dict, source: str) -> EnvCfg:
    """The env config a loaded checkpoint's policy flies in, the one it was trained with (``source``
    names it in errors)."""
    return update(EnvCfg(), state["config"]["env"], f"{source}: config.env")


REQUIRED_KEYS = ("actor_state_dict", "config", "obs_dims", "iter")
"""What every dronerace checkpoint holds besides the optimizer and generator states."""
