"""Turn a user's device string into a ``torch.device``, with a clear error for bad input."""

from __future__ import annotations

import torch

from dronerace.cfg import show
from dronerace.errors import DroneraceError


def resolve_device(device: str | torch.device) -> torch.device:
    """``torch.device`` for 'cpu', 'cuda' or 'cuda:N'; DroneraceError if unknown or unavailable."""
    try:
        dev = torch.device(device)
    except (RuntimeError, TypeError, ValueError):
        raise DroneraceError(f"unknown device {show(device, 60)}; use 'cpu', 'cuda' or 'cuda:N'") from None
    if dev.type == "cuda":
        if not torch.cuda.is_available():
            raise DroneraceError(f"device {show(device, 60)} requested but CUDA is not available on this machine")
        if dev.index is not None and dev.index >= torch.cuda.device_count():
            raise DroneraceError(f"device {show(device, 60)}: only {torch.cuda.device_count()} CUDA device(s) present")
    elif dev.type != "cpu":
        raise DroneraceError(f"unsupported device {show(device, 60)}; use 'cpu', 'cuda' or 'cuda:N'")
    return dev
