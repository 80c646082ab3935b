"""Checkpoint files: atomic writes, discovery of the newest one, safe loading.

A checkpoint is ``<run>/checkpoints/model_<iteration:06d>.pt``: a dict of tensors, numbers and
strings only, so it loads with ``torch.load(weights_only=True)``. It is written to a temporary
file in the same folder, flushed to disk, then renamed over the target (``os.replace``), so a
crash or ``kill -9`` leaves either the previous file or the complete new one. The run directory's
small files (config.yaml, meta.json) are written the same way (:func:`atomic_write_text`); a write
that fails (a full disk) raises :class:`WriteError` naming the file, and leaves the old file.
"""

from __future__ import annotations

import errno
import io
import os
import pickle
import re
import struct
import tempfile
from pathlib import Path

import torch

from dronerace.cfg import update
from dronerace.env.config import EnvCfg
from dronerace.env.observations import GEOMETRY
from dronerace.errors import DroneraceError

CHECKPOINT_DIR = "checkpoints"
RUN_FILES = ("config.yaml", "meta.json", "progress.jsonl")
"""The files of a run directory that are rewritten atomically (their temporary files are ``.<name>.*.tmp``)."""
_NAME = re.compile(r"^model_(\d{6,})\.pt$")
LOAD_ERRORS = (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, OSError, AttributeError, TypeError,
               struct.error)
"""What ``torch.load`` raises for a truncated, foreign or unsafe file (a few junk bytes: struct.error)."""


class WriteError(DroneraceError):
    """A file could not be written (most often: no space left on the device); names the file."""


NO_SPACE = {errno.ENOSPC: "no space left on device", errno.EDQUOT: "disk quota exceeded",
            errno.EFBIG: "file too large for the file system or the process's file-size limit"}
"""The errno values of a full disk (or quota, or file-size limit), and how a message says them."""


def write_error(path: Path, exc: OSError) -> WriteError:
    """The user-facing error for an ``OSError`` raised while writing ``path``."""
    if exc.errno in NO_SPACE:
        return WriteError(f"{NO_SPACE[exc.errno]} writing {path}")
    return WriteError(f"cannot write {path} ({exc.strerror or exc})")


def atomic_write_bytes(data: bytes | memoryview, path: Path) -> Path:
    """Write ``data`` to ``path`` via a temporary file in the same folder + fsync + os.replace.

    Raises:
        WriteError: the folder or the file could not be written (the old ``path``, if any, is kept
            and the temporary file removed).
    """
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; these are ordinary readable files
        os.replace(tmp, path)
    except BaseException as exc:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise write_error(path, exc) from None
        raise
    return path


def atomic_write_text(text: str, path: Path) -> Path:
    """:func:`atomic_write_bytes` of ``text`` as UTF-8."""
    return atomic_write_bytes(text.encode("utf-8"), path)


def append_line(path: Path, line: str) -> None:
    """Append ``line`` (which ends with a newline) to ``path`` whole or not at all: a failed write
    (a full disk) is cut off again, so the file never holds half a line that a later append would
    glue to the next one.

    Raises:
        WriteError: the line could not be written.
    """
    data = memoryview(line.encode("utf-8"))
    try:
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    except OSError as exc:
        raise write_error(path, exc) from None
    try:
        start = os.fstat(fd).st_size
        try:
            while data:
                written = os.write(fd, data)
                if written <= 0:  # no progress: as full as a disk gets
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                data = data[written:]
        except OSError as exc:
            try:
                os.ftruncate(fd, start)
            except OSError:
                pass
            raise write_error(path, exc) from None
    finally:
        os.close(fd)


def atomic_save(obj: object, path: Path) -> Path:
    """``torch.save`` to ``path`` via a temporary file + fsync + os.replace.

    The object is serialized in memory first, so that a full disk is an ``OSError`` of the write
    (a :class:`WriteError` naming ``path``) rather than torch's opaque ``RuntimeError``.
    """
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    return atomic_write_bytes(buffer.getbuffer(), path)


def remove_partial_saves(run_dir: Path) -> list[Path]:
    """Delete the temporary files of saves that never completed (a ``kill -9`` during
    :func:`atomic_save`). Only safe while no other process saves there: call it under the run's
    lock. Returns the deleted paths."""
    folder = run_dir / CHECKPOINT_DIR
    stale = sorted(folder.glob(".model_*.pt.*.tmp")) if folder.is_dir() else []
    if run_dir.is_dir():  # the run's atomically written small files (config.yaml, meta.json, ...)
        stale += sorted(p for name in RUN_FILES for p in run_dir.glob(f".{name}.*.tmp"))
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
    """The env config a loaded checkpoint's policy flies in (``source`` names it in errors): the one
    it was trained with, less the privileged ``geometry`` group when the policy does not read it (a
    DAgger student's env computed it for the teacher only)."""
    cfg = update(EnvCfg(), state["config"]["env"], f"{source}: config.env")
    if GEOMETRY not in state["obs_dims"]:
        cfg.obs.geometry = 0
    return cfg


REQUIRED_KEYS = ("actor_state_dict", "config", "obs_dims", "iter")
"""What every dronerace checkpoint holds besides the optimizer and generator states."""
