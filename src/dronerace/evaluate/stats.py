"""Suite-level statistics: success rate with a Wilson 95 % interval (widened for episodes that
share a track), and metric distributions."""

from __future__ import annotations

import math
from collections.abc import Sequence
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
    effective_trials: float | None = None
    """Trials the interval is worth when episodes share a track (:func:`clustered_interval`);
    None: every trial independent."""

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
    low, high = _wilson_bounds(p, trials, z)
    # the bounds are exactly 0 / 1 at k = 0 / k = n; pin them against rounding
    return Proportion(successes, trials, p, 0.0 if successes == 0 else low, 1.0 if successes == trials else high)


def _wilson_bounds(p: float, n: float, z: float) -> tuple[float, float]:
    """Wilson score bounds of rate p over n (possibly effective, non-integer) trials."""
    z2n = z * z / n
    # centre = (p + z^2/2n) / (1 + z^2/n);  half = z / (1 + z^2/n) * sqrt(p(1-p)/n + z^2/4n^2)
    centre = (p + z2n / 2) / (1 + z2n)
    half = z / (1 + z2n) * math.sqrt(p * (1 - p) / n + z2n / (4 * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def clustered_interval(successes: Sequence[int], trials: Sequence[int], z: float = Z_95) -> Proportion:
    """Success rate over clusters of correlated trials (the episodes flown on one random track).

    Episodes on one track are not independent (a track the policy cannot fly fails all its
    episodes), so the binomial interval of all episodes is too narrow. The design effect is the
    cluster-robust variance of the pooled rate p over its binomial variance,
    ``deff = max(1, sum_c (k_c - p m_c)^2 / (n p (1 - p)))`` over C clusters of k_c successes in
    m_c trials (n = sum m_c), and the Wilson interval is taken at the effective sample size
    ``n / deff`` (Kish). One trial per cluster gives deff = 1 (the plain Wilson interval);
    clusters that all succeed or all fail give n / deff = C.
    """
    k = [int(x) for x in successes]
    m = [int(x) for x in trials]
    if len(k) != len(m) or not k:
        raise ValueError("clustered_interval: need one (successes, trials) pair per cluster, at least one")
    n, total = sum(m), sum(k)
    if n <= 0 or any(t <= 0 or not 0 <= s <= t for s, t in zip(k, m)):
        raise ValueError("clustered_interval: every cluster needs trials > 0 and 0 <= successes <= trials")
    p = total / n
    deff = 1.0
    if 0.0 < p < 1.0:
        deff = max(1.0, sum((s - p * t) ** 2 for s, t in zip(k, m)) / (n * p * (1.0 - p)))
    if deff == 1.0:
        plain = wilson_interval(total, n, z)
        return Proportion(total, n, p, plain.ci_low, plain.ci_high, float(n))
    return Proportion(total, n, p, *_wilson_bounds(p, n / deff, z), n / deff)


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
