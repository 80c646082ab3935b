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
