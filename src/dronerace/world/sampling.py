"""Random draws shared by the track generator, the obstacle manager and the tree builder.

Every draw takes an explicit ``torch.Generator``; samples are drawn on the generator's device and
moved to ``device``, so a CPU generator gives the same numbers for CPU and CUDA worlds.
"""

from __future__ import annotations

import torch
from torch import Tensor


def uniform(generator: torch.Generator, shape: tuple[int, ...], lo: float | Tensor, hi: float | Tensor,
            device: torch.device | str) -> Tensor:
    """U(lo, hi) samples of ``shape``; lo, hi broadcast against it."""
    u = torch.rand(shape, generator=generator, device=generator.device).to(device)
    return lo + (hi - lo) * u


def normal(generator: torch.Generator, shape: tuple[int, ...], mean: Tensor, std: Tensor,
           device: torch.device | str) -> Tensor:
    """N(mean, std^2) samples of ``shape``; mean, std broadcast against it."""
    return mean + std * torch.randn(shape, generator=generator, device=generator.device).to(device)


def uniform_raised(generator: torch.Generator, least: Tensor, lo: float | Tensor, hi: float | Tensor,
                   device: torch.device | str) -> Tensor:
    """U(a, max(a, hi)) with a = max(least, lo), of ``least``'s shape: a range raised to a floor (the
    distance between consecutive waypoints, raised so that their gates never overlap)."""
    lo, hi = (torch.as_tensor(x, dtype=least.dtype, device=least.device) for x in (lo, hi))
    raised = torch.maximum(least, lo)
    return uniform(generator, tuple(least.shape), raised, torch.maximum(raised, hi), device)
