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

