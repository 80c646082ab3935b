"""Weight interpolation between two checkpoints of one training lineage (WiSE-FT, Wortsman et al. 2022).

A fine-tuned stage starts from the checkpoint before it (``policy.warm_start``) and moves its
weights a short way on its own training. Both actors then lie in one basin of the loss, so the
straight line between them is a line of working policies, and a point on it (``alpha`` = 0.5) can
keep what each end learned: the start's flying on what it was trained for, the tuned stage's on
its new training. Two actors trained apart have no such line (their hidden units are permuted
against each other; the midpoint of two basins is no policy), so both files must be one lineage:
the same layers and shapes, the same observation contract (observation sizes, depth features,
depth encoder). Those are checked; that one file was really warm-started from the other cannot be,
and is the caller's to know.

The output is the tuned checkpoint with its actor replaced by ``torch.lerp(start, tuned, alpha)``
per tensor, plus the field :data:`PROVENANCE`; all else (config, observation sizes, depth features,
value normalizer, critic, optimizer, generators) is the tuned run's. It is a checkpoint to
evaluate, export or warm-start from, not a training state to resume (its optimizer moments belong
to the tuned weights).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import torch
from torch import Tensor

from dronerace.atomic import check_output_folder, check_suffix
from dronerace.cfg import clip, show
from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import (
    atomic_save,
    check_finite_weights,
    checkpoint_env,
    latest_checkpoint,
    load_checkpoint,
)
from dronerace.learn.policy import policy_from_state

PROVENANCE = "interpolated"
"""The output's field naming its inputs: ``{"start": str, "tuned": str, "alpha": float}`` (plain values,
so the file still loads with ``torch.load(weights_only=True)``)."""
LINEAGE = ("interpolate needs a fine-tuned checkpoint and the one its run was warm-started from, of the same "
           "layers and inputs (a warm start that widened the layers or added an input cannot be interpolated)")
"""How a refusal of two checkpoints that are no lineage ends."""


def interpolate_actors(start: dict[str, Tensor], tuned: dict[str, Tensor], alpha: float) -> dict[str, Tensor]:
    """``torch.lerp(start[k], tuned[k], alpha)`` for every tensor ``k``: ``(1 - alpha) * start + alpha * tuned``,
    exactly ``start`` at 0 and exactly ``tuned`` at 1.

    Args:
        start: actor state dict, parameter name -> floating-point tensor.
        tuned: actor state dict of the same names, shapes and dtypes.
        alpha: weight of ``tuned``, a finite number in [0, 1].

    Returns:
        The interpolated state dict, in ``tuned``'s key order.

    Raises:
        DroneraceError: ``alpha`` out of range, the two differ in names, shapes or dtypes, or the result
            holds NaN or inf (a non-finite input, or an overflow of the dtype's range).
    """
    alpha = _checked_alpha(alpha)
    problem = _actor_difference(start, tuned)
    if problem:
        raise DroneraceError(f"the actors differ: {problem}")
    mixed = {key: torch.lerp(start[key], value, alpha) for key, value in tuned.items()}
    for key, value in mixed.items():
        if not bool(torch.isfinite(value).all()):
            bad = int((~torch.isfinite(value)).sum())
            raise DroneraceError(f"the interpolated actor holds NaN or inf ({bad} of {value.numel()} entries of {key})")
    return mixed


def interpolate_checkpoints(start: Path, tuned: Path, alpha: float, out: Path,
                            names: tuple[str, str] | None = None) -> Path:
    """Write ``out``: the ``tuned`` checkpoint with its actor at ``alpha`` between ``start``'s and its own
    (:func:`interpolate_actors`) and the field :data:`PROVENANCE`. Returns ``out``.

    Args:
        start: the checkpoint ``tuned``'s run was warm-started from (a file, or a run directory: its newest).
        tuned: the fine-tuned checkpoint, whose every other field the output keeps.
        alpha: weight of ``tuned``, a finite number in [0, 1].
        out: the output file, ``.pt``, in an existing folder; never ``start`` or ``tuned`` themselves.
        names: how the caller named the two (``shipped:depth_long``), for the messages and the
            provenance; default the paths.

    Raises:
        DroneraceError: an ``out`` not ending in ``.pt``, in a missing folder, or naming an input, or
            ``alpha`` out of range (all before a checkpoint is read); a missing, unreadable, unsafe or
            foreign file; weights holding NaN or inf; two checkpoints of different observation
            contracts or actor structures; an unwritable output (written atomically: no partial file).
    """
    start, tuned, out = Path(start), Path(tuned), Path(out)
    check_suffix(out, (".pt",), "--out", "interpolate writes a training checkpoint")
    check_output_folder(out, "--out")
    alpha = _checked_alpha(alpha)
    names = names if names is not None else (str(start), str(tuned))
    files = (_checkpoint_file(start), _checkpoint_file(tuned))
    for role, name, file in zip(("START", "TUNED"), names, files):
        if out.exists() and os.path.samefile(out, file):
            raise DroneraceError(f"--out {clip(str(out))}: is {role} {clip(name)}; interpolate never overwrites "
                                 "its inputs (give another --out)")
    states = [_load(file, name) for file, name in zip(files, names)]
    for state, name in zip(states, names):
        check_finite_weights(policy_from_state(state, clip(name)), clip(name))  # a diverged run, as eval refuses it
    checkpoint_env(states[1], clip(names[1]))  # the output flies in TUNED's env config
    problem = _lineage_problem(*states)
    if problem:
        raise DroneraceError(f"{clip(names[0])} and {clip(names[1])} cannot be interpolated: {problem}; {LINEAGE}")
    actor = interpolate_actors(states[0]["actor_state_dict"], states[1]["actor_state_dict"], alpha)
    provenance = {"start": names[0], "tuned": names[1], "alpha": alpha}
    return atomic_save(states[1] | {"actor_state_dict": actor, PROVENANCE: provenance}, out)


def _checked_alpha(alpha: float) -> float:
    """``alpha`` as a float, refused unless it is a finite number in [0, 1] (a bool is no number here)."""
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float)) or not math.isfinite(alpha) \
            or not 0.0 <= alpha <= 1.0:
        raise DroneraceError(f"--alpha {show(alpha, 60)}: must be a finite number in [0, 1] "
                             "(0 gives START's actor, 1 TUNED's)")
    return float(alpha)


def _actor_difference(start: dict[str, Tensor], tuned: dict[str, Tensor]) -> str:
    """How two actor state dicts differ in structure, "" when they match: names only one holds, else
    the first tensor of another shape or dtype, or one that holds no floating-point weights."""
    only_start, only_tuned = sorted(set(start) - set(tuned)), sorted(set(tuned) - set(start))
    if only_start or only_tuned:
        parts = [f"only {who} has {', '.join(keys[:3])}{' ...' if len(keys) > 3 else ''}"
                 for who, keys in (("START", only_start), ("TUNED", only_tuned)) if keys]
        return clip("; ".join(parts), 300)
    for key, value in tuned.items():
        other = start[key]
        if other.shape != value.shape:
            return clip(f"{key} is {tuple(other.shape)} in START, {tuple(value.shape)} in TUNED", 300)
        if other.dtype != value.dtype or not value.is_floating_point():
            return clip(f"{key} is {other.dtype} in START, {value.dtype} in TUNED (floating-point weights of "
                        "one dtype are interpolated)", 300)
    return ""


def _checkpoint_file(path: Path) -> Path:
    """The checkpoint file ``path`` names (a run directory: its newest checkpoint), refused when missing."""
    if path.is_dir():
        return latest_checkpoint(path)
    if not path.is_file():
        raise DroneraceError(f"{clip(str(path))}: checkpoint not found")
    return path


def _load(file: Path, name: str) -> dict:
    """:func:`load_checkpoint`, a TorchScript policy (what ``eval --policy`` also flies) named as such."""
    try:
        return load_checkpoint(file)
    except DroneraceError as exc:
        if "TorchScript" not in str(exc) or "not a readable checkpoint" not in str(exc):
            raise
        raise DroneraceError(f"{clip(name)}: a TorchScript policy, not a dronerace training checkpoint (interpolate "
                             "reads the training checkpoints of two runs, whose actors are named tensors)") from None


def _lineage_problem(start: dict, tuned: dict) -> str:
    """Why two loaded checkpoints cannot be interpolated, "" when they can: a different observation
    contract (sizes, depth features, depth encoder), trunk activation or actor structure."""
    if start["obs_dims"] != tuned["obs_dims"]:
        return (f"their observation sizes differ (obs_dims {show(start['obs_dims'], 150)} vs "
                f"{show(tuned['obs_dims'], 150)})")
    if start.get("depth_features") != tuned.get("depth_features"):
        return (f"their depth features differ ({show(start.get('depth_features'), 100)} vs "
                f"{show(tuned.get('depth_features'), 100)})")
    if not _same_encoder(start, tuned):
        return "their depth encoders differ (encoder_state_dict or encoder_resolution)"
    activations = [state["config"]["policy"].get("activation", "elu") for state in (start, tuned)]
    if activations[0] != activations[1]:
        return f"their trunk activations differ ({show(activations[0], 40)} vs {show(activations[1], 40)})"
    problem = _actor_difference(start["actor_state_dict"], tuned["actor_state_dict"])
    return f"their actors differ: {problem}" if problem else ""


def _same_encoder(start: dict, tuned: dict) -> bool:
    """Both checkpoints without a depth encoder, or both with equal weights at the same resolution."""
    a, b = start.get("encoder_state_dict"), tuned.get("encoder_state_dict")
    if a is None or b is None:
        return a is None and b is None
    return (list(start["encoder_resolution"]) == list(tuned["encoder_resolution"]) and set(a) == set(b)
            and all(a[k].shape == b[k].shape and a[k].dtype == b[k].dtype and torch.equal(a[k], b[k]) for k in a))
