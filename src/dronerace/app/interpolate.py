"""``dronerace interpolate``: a policy between two checkpoints of one lineage (shipped names or paths)."""

from __future__ import annotations

from pathlib import Path

from dronerace.learn.interpolate import interpolate_checkpoints
from dronerace.learn.shipped import checkpoint_file


def interpolate_policy(start: str, tuned: str, alpha: float, out: Path) -> Path:
    """Write ``out`` as :func:`dronerace.learn.interpolate.interpolate_checkpoints` does: ``tuned``'s
    checkpoint with its actor at ``alpha`` (weight of ``tuned``, in [0, 1]) between ``start``'s and its
    own. ``start`` and ``tuned`` are checkpoint strings (``shipped`` or ``shipped:STAGE``: a checkpoint
    that ships in the package; else a path), recorded in the output as given. Returns ``out``."""
    return interpolate_checkpoints(checkpoint_file(start), checkpoint_file(tuned), alpha, out, names=(start, tuned))
