"""``dronerace export``: a policy (a shipped name or a training checkpoint) as an ONNX graph and its contract."""

from __future__ import annotations

from pathlib import Path

from dronerace.learn.export import export_onnx
from dronerace.learn.shipped import checkpoint_file


def export_policy(policy: str, onnx: Path) -> tuple[Path, Path]:
    """Write ``policy`` (``shipped`` or ``shipped:STAGE``: a checkpoint that ships in the package; else
    a checkpoint path) as :func:`dronerace.learn.export.export_onnx` does: ``onnx`` and its contract
    beside it (``.json``). Returns both paths."""
    return export_onnx(checkpoint_file(policy), onnx)
