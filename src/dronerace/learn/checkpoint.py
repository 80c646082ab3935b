"""Checkpoint files: atomic writes, discovery of the newest one, safe loading, finite weights.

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
import warnings
import zipfile
from pathlib import Path

import torch

from dronerace.atomic import temp_glob, write_atomic, write_error
from dronerace.cfg import clip, show, update
from dronerace.env.config import EnvCfg
from dronerace.errors import DroneraceError

CHECKPOINT_DIR = "checkpoints"
RUN_FILES = ("config.yaml", "meta.json", "progress.jsonl")
"""The files of a run directory that are rewritten atomically (temporary files: :func:`dronerace.atomic.temp_glob`)."""
_NAME = re.compile(r"^model_(\d{6,})\.pt$")
LOAD_ERRORS = (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, OSError, AttributeError, TypeError,
               struct.error, KeyError, IndexError, OverflowError, NotImplementedError, zipfile.BadZipFile,
               AssertionError)
"""What ``torch.load`` raises for a truncated, foreign or unsafe file (a few junk bytes: struct.error;
flipped bytes in the pickle: KeyError for a memo entry never stored, IndexError for an empty stack,
AssertionError for a tensor's storage reference that is not a tuple, torch's own check)."""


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
    stale = sorted(folder.glob(temp_glob("model_*.pt", folder))) if folder.is_dir() else []
    if run_dir.is_dir():  # the run's atomically written small files (config.yaml, meta.json, ...)
        stale += sorted(p for name in RUN_FILES for p in run_dir.glob(temp_glob(name, run_dir)))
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
        with warnings.catch_warnings():  # torch warns of pickle protocols it may not read: the error says it
            warnings.simplefilter("ignore", UserWarning)
            data = torch.load(path, map_location=device, weights_only=True)
    except LOAD_ERRORS as exc:  # truncated, not a torch file, or unsafe pickle content
        if isinstance(exc, pickle.UnpicklingError) and "unsupported global" in str(exc).lower():
            raise DroneraceError(f"{path}: unsafe checkpoint, refused: it holds Python objects other than tensors "
                                 "and plain containers (possibly code), which dronerace never unpickles") from None
        raise DroneraceError(f"{path}: not a readable checkpoint ({_load_problem(path, exc)})") from None
    missing = [k for k in REQUIRED_KEYS if not isinstance(data, dict) or k not in data]
    if missing:
        raise DroneraceError(f"{path}: not a dronerace training checkpoint (no {', '.join(map(repr, missing))}; "
                             "a plain rsl_rl checkpoint lacks the env config and the observation sizes)")
    problem = _contents_problem(data)
    if problem:
        raise DroneraceError(f"{path}: not a dronerace training checkpoint, or a damaged one: {problem}")
    return data


MAX_OBS_DIM = 1 << 18
"""Largest observation group a checkpoint may declare (a full 270x480 depth image is 129,600 values;
the policy's first layer is built from these sizes before its weights are loaded)."""


def _contents_problem(data: dict) -> str:
    """What is wrong with the fields every reader of a checkpoint uses (a hand-edited or foreign
    file), or "": the weights a mapping of names to tensors, the config a mapping with ``env`` and
    ``policy`` sections, the observation sizes positive integers, the iteration a count, and the
    encoder's weights and resolution (when present) of the same kinds."""
    def tensors(value: object) -> bool:
        return isinstance(value, dict) and all(isinstance(k, str) and isinstance(v, torch.Tensor)
                                               for k, v in value.items())

    def count(value: object, lo: int, hi: int | None = None) -> bool:
        return isinstance(value, int) and not isinstance(value, bool) and value >= lo and (hi is None or value <= hi)

    config, dims = data["config"], data["obs_dims"]
    if not tensors(data["actor_state_dict"]) or not data["actor_state_dict"]:
        return f"actor_state_dict must map parameter names to tensors, got {show(data['actor_state_dict'], 60)}"
    if not isinstance(config, dict) or not all(isinstance(config.get(k), dict) for k in ("env", "policy")):
        return "config must be a mapping with the env and policy sections of its training run"
    if not isinstance(dims, dict) or not dims or not all(isinstance(k, str) and count(v, 1, MAX_OBS_DIM)
                                                         for k, v in dims.items()):
        return f"obs_dims must map observation groups to sizes in [1, {MAX_OBS_DIM}], got {show(dims, 80)}"
    if not count(data["iter"], 0):
        return f"iter must be an iteration count, got {show(data['iter'], 40)}"
    if "encoder_state_dict" in data:
        resolution = data.get("encoder_resolution")
        if not tensors(data["encoder_state_dict"]):
            return "encoder_state_dict must map parameter names to tensors"
        if not (isinstance(resolution, (list, tuple)) and len(resolution) == 2
                and all(count(v, 1, 4096) for v in resolution)):
            return f"encoder_resolution must be [height, width] in pixels, got {show(resolution, 40)}"
    if "depth_features" in data and not isinstance(data["depth_features"], dict):
        return f"depth_features must be a mapping, got {show(data['depth_features'], 40)}"
    return ""


def _load_problem(path: Path, exc: Exception) -> str:
    """Why ``torch.load`` could not read ``path``, in one short line: a raw pickle (``pickle.dump``, not
    ``torch.save``) by its protocol, else the error's first line, never torch's advice to load with
    ``weights_only=False`` (which would run whatever code the file holds)."""
    try:
        with open(path, "rb") as f:
            head = f.read(4)
        raw = len(head) > 2 and head[0] == 0x80 and head[2] != 0x8A and not zipfile.is_zipfile(path)
    except OSError:
        raw = False
    if raw:  # torch's legacy format also starts with PROTO, then LONG1 (0x8a) of its magic number
        return f"a raw pickle of protocol {head[1]}, not a file written by torch.save"
    text = str(exc)
    if "WeightsUnpickler error:" in text:
        text = text.split("WeightsUnpickler error:", 1)[1]
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return clip(f"{type(exc).__name__}: {lines[0] if lines else ''}".rstrip(": "), 200)


def checkpoint_env(state: dict, source: str) -> EnvCfg:
    """The env config a loaded checkpoint's policy flies in, the one it was trained with (``source``
    names it in errors)."""
    return update(EnvCfg(), state["config"]["env"], f"{source}: config.env")


def check_finite_weights(module: torch.nn.Module, source: str) -> None:
    """Refuse a policy whose parameters or buffers hold NaN or inf (a diverged training run): it
    would fly NaN actions, or export a graph that outputs them.

    Raises:
        DroneraceError: naming ``source``, the first non-finite tensor and how many entries are bad.
    """
    for name, tensor in [*module.named_parameters(), *module.named_buffers()]:
        if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
            bad = int((~torch.isfinite(tensor)).sum())
            raise DroneraceError(f"{source}: the policy's weights hold NaN or inf ({bad} of {tensor.numel()} "
                                 f"entries of {name}); the training run diverged, use an earlier checkpoint")


REQUIRED_KEYS = ("actor_state_dict", "config", "obs_dims", "iter")
"""What every dronerace checkpoint holds besides the optimizer and generator states."""
