"""Success-rate interval against hand-computed Wilson bounds; distribution summaries."""

import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from dronerace.evaluate.stats import describe, wilson_interval


@pytest.mark.parametrize("k, n, lo, hi", [
    # p = 0.9: centre = (0.9 + 1.92073/10) / 1.384146 = 0.788991, half = 0.193136
    (9, 10, 0.595850, 0.982127),
    # p = 0: centre = half = 0.192073/1.384146 = 0.138766 -> (0, 0.277533)
    (0, 10, 0.0, 0.277533),
    (10, 10, 0.722467, 1.0),
    # p = 0.4, n = 1000: centre = (0.4 + 0.00192073) / 1.00384146 = 0.400383, half = 0.030308
    (400, 1000, 0.370075, 0.430691),
])
def test_wilson_matches_hand_computed(k: int, n: int, lo: float, hi: float) -> None:
    p = wilson_interval(k, n)
    assert p.rate == pytest.approx(k / n)
    assert p.ci_low == pytest.approx(lo, abs=1e-5)
    assert p.ci_high == pytest.approx(hi, abs=1e-5)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 5000), frac=st.floats(0, 1))
def test_wilson_contains_rate_and_stays_in_unit_interval(n: int, frac: float) -> None:
    k = round(frac * n)
    p = wilson_interval(k, n)
    assert 0.0 <= p.ci_low <= p.rate <= p.ci_high <= 1.0


@pytest.mark.parametrize("k, n, match", [(1, 0, "trials must be positive"), (11, 10, "not in"),
                                         (-1, 10, "not in")])
def test_wilson_rejects_bad_counts(k: int, n: int, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        wilson_interval(k, n)


def test_describe_ignores_non_finite_values() -> None:
    d = describe(torch.tensor([1.0, 2.0, 3.0, 4.0, float("nan"), float("inf")]))
    assert d["n"] == 4
    assert d["mean"] == pytest.approx(2.5)
    assert d["median"] == pytest.approx(2.5)
    assert d["q25"] == pytest.approx(1.75)
    assert d["min"] == 1.0 and d["max"] == 4.0
    assert d["std"] == pytest.approx(math.sqrt(1.25))


def test_describe_of_nothing_is_nan() -> None:
    d = describe(torch.tensor([float("nan")]))
    assert d["n"] == 0 and math.isnan(d["mean"])


def test_clustered_interval_hand_computed() -> None:
    from dronerace.evaluate.stats import clustered_interval

    # 4 tracks x 10 episodes, all-or-nothing: p = 0.5, sum (k - 5)^2 = 100, n p (1 - p) = 10,
    # so deff = 10 and n_eff = 4 (the tracks are the independent units)
    p = clustered_interval([10, 0, 10, 0], [10] * 4)
    assert p.rate == 0.5 and p.effective_trials == pytest.approx(4.0)
    wide = wilson_interval(1, 2)  # Wilson at n = 2 for comparison, and the hand formula at n = 4
    z2n = 1.959963984540054**2 / 4
    half = 1.959963984540054 / (1 + z2n) * math.sqrt(0.25 / 4 + z2n / 16)
    assert p.ci_low == pytest.approx(0.5 - half) and p.ci_high == pytest.approx(0.5 + half)
    assert wide.ci_low < p.ci_low  # fewer effective trials, wider; more, narrower
    # outcomes spread evenly over the tracks, or one episode per track: the plain Wilson interval
    plain = wilson_interval(20, 40)
    for even in (clustered_interval([5, 5, 5, 5], [10] * 4), clustered_interval([1] * 20 + [0] * 20, [1] * 40)):
        assert (even.ci_low, even.ci_high, even.effective_trials) == (plain.ci_low, plain.ci_high, 40.0)


def test_clustered_interval_rejects_bad_clusters() -> None:
    from dronerace.evaluate.stats import clustered_interval

    with pytest.raises(ValueError, match="one .successes, trials. pair"):
        clustered_interval([1], [1, 2])
    with pytest.raises(ValueError, match="trials > 0"):
        clustered_interval([3], [2])
