"""Suite-level statistics: success rate with a Wilson 95 % interval, and metric distributions."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import torch
from torch import Tensor

Z_95 = 1.959963984540054
"""Two-sided 97.5 % standard-normal quantile: the z of a 95 % interval."""


@dataclass(frozen=True)
class Proportion:
    """A success rate and its Wilson score interval."""

    successes: int
    trials: int
    rate: float
    """successes / trials, in [0, 1]."""
    ci_low: float
    ci_high: float

    def as_dict(self) -> dict:
        return asdict(self)


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> Proportion:
    """Success rate with its Wilson score interval (95 % for the default z).

    Wilson rather than the normal approximation: it stays inside [0, 1] and keeps its coverage
    for rates near 0 or 1 (the hard tracks, level 1), where the paper's numbers sit.
    """
    if trials <= 0:
        raise ValueError(f"wilson_interval: trials must be positive, got {trials}")
    if not 0 <= successes <= trials:
        raise ValueError(f"wilson_interval: successes {successes} not in [0, {trials}]")
    p = successes / trials
    z2n = z * z / trials
    # centre = (p + z^2/2n) / (1 + z^2/n);  half = z / (1 + z^2/n) * sqrt(p(1-p)/n + z^2/4n^2)
    centre = (p + z2n / 2) / (1 + z2n)
    half = z / (1 + z2n) * math.sqrt(p * (1 - p) / trials + z2n / (4 * trials))
    # the bounds are exactly 0 / 1 at k = 0 / k = n; pin them against rounding
    low = 0.0 if successes == 0 else centre - half
    high = 1.0 if successes == trials else centre + half
    return Proportion(successes, trials, p, low, high)


def describe(values: Tensor) -> dict[str, float]:
    """Mean, spread and quantiles of the finite entries of ``values`` (any shape).

    Non-finite entries (metrics undefined for an episode, e.g. the lap time of a crash) are
    ignored; ``n`` says how many were used. With no finite entry, every statistic is NaN.
    """
    v = values.detach().flatten().double().cpu()
    v = v[torch.isfinite(v)]
    n = int(v.numel())
    if n == 0:
        nan = float("nan")
        return {"n": 0, "mean": nan, "std": nan, "min": nan, "q25": nan, "median": nan,
                "q75": nan, "max": nan}
    q = torch.quantile(v, torch.tensor([0.25, 0.5, 0.75], dtype=v.dtype))
    return {
        "n": n,
        "mean": float(v.mean()),
        "std": float(v.std(unbiased=False)),
        "min": float(v.min()),
        "q25": float(q[0]),
        "median": float(q[1]),
        "q75": float(q[2]),
        "max": float(v.max()),
    }
