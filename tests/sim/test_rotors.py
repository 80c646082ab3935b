"""Rotor model against hand-computed values (original-system.md section 3.3)."""

from __future__ import annotations

import math

import pytest
import torch
from sim_helpers import aetr, make_quad

from dronerace.sim import RotorCfg, SimCfg
from dronerace.sim.rotors import drag_torque, hover_rpm, lag_step, rotor_positions_frd, steady_rpm, thrust

ROT = SimCfg().rotors


def test_steady_rpm_and_thrust_at_full_and_idle_command():
    cmd = torch.tensor([1.0, 0.05])
    rpm = steady_rpm(cmd, ROT)
    # -13421.95 + 37877.42 = 24455.47; idle: -13421.95 * 0.0025 + 37877.42 * 0.05 = 1860.316
    torch.testing.assert_close(rpm, torch.tensor([24455.47, 1860.316]), rtol=1e-6, atol=0.01)
    # 2.1549e-8 * 24455.47^2 - 4.5101e-5 * 24455.47 = 11.7848 N; at idle slightly negative: -0.009326 N
    torch.testing.assert_close(thrust(rpm, ROT), torch.tensor([11.78484, -0.0093259]), rtol=1e-4, atol=1e-6)
    # torque coefficients are exactly 0.022 x the thrust coefficients
    torch.testing.assert_close(drag_torque(rpm, ROT), 0.022 * thrust(rpm, ROT), rtol=1e-4, atol=1e-8)


def test_thrust_to_weight_at_full_throttle_is_6_3():
    total = 4 * thrust(torch.tensor(24455.47), ROT)
    assert total / (0.76 * 9.81) == pytest.approx(6.3227, abs=1e-3)


def test_hover_rpm_carries_the_weight():
    # solves 2.1549e-8 W^2 - 4.5101e-5 W = 0.76 * 9.81 / 4 -> W = 10405.48 RPM
    w = hover_rpm(0.76 * 9.81 / 4, ROT)
    assert w == pytest.approx(10405.48, abs=0.05)


def test_rotor_positions_are_quad_x_102_deg():
    # 0.125 * (cos 51 deg, sin 51 deg) = (0.078665, 0.097143); order RR, FR, RL, FL in FRD
    expected = ((-0.078665, 0.097143), (0.078665, 0.097143), (-0.078665, -0.097143), (0.078665, -0.097143))
    for (x, y), (ex, ey) in zip(rotor_positions_frd(SimCfg().body), expected):
        assert (x, y) == pytest.approx((ex, ey), abs=1e-6)


def test_lag_reaches_63_percent_in_33_ms():
    # alpha = exp(-0.004 / 0.033) = 0.885846; fraction after n steps = 1 - alpha^n
    alpha = torch.full((1, 1), math.exp(-0.004 / 0.033))
    rpm = torch.zeros(1, 4)
    target = torch.full((1, 4), 20000.0)
    fractions = []
    for _ in range(10):
        rpm = rpm + lag_step(rpm, target, alpha, alpha)
        fractions.append(rpm[0, 0].item() / 20000.0)
    assert fractions[7] == pytest.approx(0.620802, abs=1e-5)  # 32 ms
    assert fractions[8] == pytest.approx(0.664089, abs=1e-5)  # 36 ms
    # linear interpolation of the 1 - 1/e crossing between 32 and 36 ms: 33.0 ms (+-0.3 ms)
    t_cross = 32.0 + 4.0 * (1 - math.exp(-1) - fractions[7]) / (fractions[8] - fractions[7])
    assert t_cross == pytest.approx(33.0, abs=0.3)


def test_lag_uses_separate_up_and_down_constants():
    up, down = torch.full((1, 1), 0.5), torch.full((1, 1), 0.9)
    d = lag_step(torch.tensor([[100.0, 100.0, 100.0, 100.0]]), torch.tensor([[200.0, 0.0, 100.0, 300.0]]), up, down)
    torch.testing.assert_close(d, torch.tensor([[50.0, -10.0, 0.0, 100.0]]))


def test_quadrotor_rotor_lag_has_one_extra_step_of_delay(device):
    # Through the whole stack with 1 substep per action: full throttle from 0 RPM. The original
    # tracks the previous substep's steady speed, so substep k reaches 1 - alpha^(k - 1).
    quad = make_quad(device, SimCfg(substeps=1), rpm=0.0)
    alpha = math.exp(-0.004 / 0.033)
    for k in range(1, 6):
        quad.step(aetr(1, device, t=1.0))
        expected = 24455.47 * (1 - alpha ** (k - 1))
        assert quad.state.rotor_rpm[0, 0].item() == pytest.approx(expected, rel=1e-4, abs=0.05)


def test_quadrotor_rotor_lag_without_delay(device):
    quad = make_quad(device, SimCfg(substeps=1, rotors=RotorCfg(extra_step_delay=False)), rpm=0.0)
    alpha = math.exp(-0.004 / 0.033)
    quad.step(aetr(1, device, t=1.0))
    assert quad.state.rotor_rpm[0, 0].item() == pytest.approx(24455.47 * (1 - alpha), rel=1e-4)
