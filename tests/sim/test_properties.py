"""Property tests of the controller invariants (hypothesis, small example counts)."""

from __future__ import annotations

import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from dronerace.sim import SimCfg
from dronerace.sim.controller import ControllerConsts, mix, rate_curve, throttle_curve

K = ControllerConsts.create(SimCfg())
unit = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-5.0, 5.0, allow_nan=False), min_size=3, max_size=3), st.floats(0.0, 1.0))
def test_mixer_output_stays_in_idle_to_one_and_keeps_the_rpy_differential(rpy, throttle):
    out = torch.tensor([rpy])
    cmd = torch.stack(mix(out.unbind(-1), torch.tensor([throttle]), K), -1)
    assert cmd.min().item() >= 0.05 - 1e-6 and cmd.max().item() <= 1.0 + 1e-6
    # airmode never flips the sign of a rotor differential: ordering follows the RPY mix
    u_rpy = (out.T * torch.tensor(K.mix)).sum(0)
    order = torch.argsort(u_rpy)
    assert (cmd[0, order].diff() >= -1e-6).all()


@settings(max_examples=60, deadline=None)
@given(unit, unit)
def test_rate_curve_is_odd_monotonic_and_bounded(a, b):
    x = torch.tensor([[a, a, a], [b, b, b]])
    r = torch.stack(rate_curve(x.unbind(-1), K), -1)
    torch.testing.assert_close(torch.stack(rate_curve((-x).unbind(-1), K), -1), -r)
    assert r.abs().max().item() <= 670 * torch.pi / 180 + 1e-5
    if a < b:
        assert (r[0] <= r[1] + 1e-7).all()


@settings(max_examples=40, deadline=None)
@given(unit, unit)
def test_throttle_curve_is_monotonic_in_unit_interval(a, b):
    t = throttle_curve(torch.tensor([min(a, b), max(a, b)]), K)
    assert 0.0 <= t[0].item() <= t[1].item() <= 1.0 + 1e-7
