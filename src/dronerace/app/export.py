"""``dronerace export``: a policy (``shipped`` or a training checkpoint) as an ONNX graph and its contract."""

from __future__ import annotations

from pathlib import Path

from dronerace.evaluate.policies import SHIPPED, shipped_path
from dronerace.learn.export import export_onnx


def export_policy(policy: str, onnx: Path) -> tuple[Path, Path]:
    """Write ``policy`` (``shipped``: the policy that ships in the package; else a checkpoint path) as
    :func:`dronerace.learn.export.export_onnx` does: ``onnx`` and its contract beside it (``.json``).
    Returns both paths."""
    return export_onnx(shipped_path() if policy == SHIPPED else Path(policy), onnx)
