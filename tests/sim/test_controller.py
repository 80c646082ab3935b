"""Rate controller pieces against hand-computed values (original-system.md section 4)."""

from __future__ import annotations

import math

import pytest
import torch

from dronerace.sim import SimCfg, hover_throttle
from dronerace.sim.controller import ControllerConsts, mix, pid, rate_curve, stick_for_rate, throttle_curve

K = ControllerConsts.create(SimCfg())
DEG = math.pi / 180


def cols(x: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """(N, C) tensor -> C columns of (N,), the controller's argument form."""
    return x.unbind(-1)


def mat(c: tuple[torch.Tensor, ...]) -> torch.Tensor:
    """C columns of (N,) -> (N, C)."""
    return torch.stack(c, -1)


def test_rate_curve_values():
    # rate = sgn(x) (100 |x| + 570 x^2) deg/s with center 100, max 670, expo 0
    sticks = torch.tensor([[0.0, 0.5, 1.0], [-0.25, -1.0, 0.1]])
    expected = torch.tensor([[0.0, 192.5, 670.0], [-60.625, -670.0, 15.7]]) * DEG
    torch.testing.assert_close(mat(rate_curve(cols(sticks), K)), expected, rtol=1e-6, atol=1e-6)


def test_rate_curve_expo():
    # expo 0.5 at x = 0.5: 100 * 0.5 + 570 * (0.5 * 0.25 + 0.5 * 0.015625) = 125.703125 deg/s
    cfg = SimCfg()
    cfg.controller.expo = (0.5, 0.5, 0.5)
    k = ControllerConsts.create(cfg)
    assert rate_curve(cols(torch.tensor([[0.5, 0.5, 0.5]])), k)[0][0].item() == pytest.approx(125.703125 * DEG, rel=1e-6)


def test_stick_for_rate_inverts_the_curve():
    sticks = torch.tensor([[0.3, -0.7, 0.05]])
    torch.testing.assert_close(mat(stick_for_rate(rate_curve(cols(sticks), K), K)), sticks, atol=1e-6, rtol=0)


def test_throttle_curve_linearization_step_one():
    # T = 0 -> t = 0.5 -> 0.5 / (1 + 0.32 * 0.25) = 0.462963; T = -1 -> 0; T = 1 -> 1
    out = throttle_curve(torch.tensor([-1.0, 0.0, 1.0]), K)
    torch.testing.assert_close(out, torch.tensor([0.0, 0.5 / 1.08, 1.0]))


def test_pid_one_rad_s_roll_error_gives_0_07():
    z = cols(torch.zeros(1, 3))
    sp = cols(torch.tensor([[1.0, 0.0, 0.0]]))
    out, i_term, d_filt = (mat(c) for c in pid(sp, z, z, z, z, K))
    # kp 70 * 1 + ki 0.5 * (sum of errors = 1) = 70.5, / 1000
    torch.testing.assert_close(out, torch.tensor([[0.0705, 0.0, 0.0]]))
    torch.testing.assert_close(i_term, torch.tensor([[1.0, 0.0, 0.0]]))
    torch.testing.assert_close(d_filt, torch.zeros(1, 3))


def test_pid_integral_clamps_at_5_and_d_acts_on_measurement_one_step_late():
    z = cols(torch.zeros(1, 3))
    i_term = cols(torch.tensor([[4.5, 0.0, 0.0]]))
    rate = cols(torch.tensor([[0.0, 0.004, 0.0]]))  # pitch rate rose by 0.004 rad/s in 4 ms: 1 rad/s^2
    sp = cols(torch.tensor([[1.0, 0.004, 0.0]]))
    out, i_term, d_filt = pid(sp, rate, i_term, z, z, K)
    assert i_term[0].item() == pytest.approx(5.0)  # 4.5 + 1 clamped
    assert out[1].item() == pytest.approx(0.0)  # zero error and the D filter output was still 0
    # the filter moved by alpha = 1 / (1 + 1 / (2 pi 1000 0.004)) = 0.961734 of the 1 rad/s^2 step
    assert d_filt[1].item() == pytest.approx(0.961734, rel=1e-5)
    out2, _, _ = pid(sp, rate, i_term, rate, d_filt, K)
    # next step: -kd * 0.961734 = -0.961734, / 1000
    assert out2[1].item() == pytest.approx(-0.961734e-3, rel=1e-4)


def test_mixer_table_and_idle():
    # Pure +roll (right wing down, FRD): left rotors (2, 3) get +1, right rotors (0, 1) -1, each
    # scaled by 0.1; at throttle 0.5: u = 0.5 -+ 0.1 then u (1 + 0.4 (1 - u)^2), then 0.05 + 0.95 u.
    cmd = mat(mix(cols(torch.tensor([[0.1, 0.0, 0.0]])), torch.tensor([0.5]), K))

    def shape(u: float) -> float:
        return 0.05 + 0.95 * u * (1 + 0.4 * (1 - u) ** 2)

    torch.testing.assert_close(cmd, torch.tensor([[shape(0.4), shape(0.4), shape(0.6), shape(0.6)]]))
    # Pitch entries are +-x/y = +-0.809784 (front rotors 1, 3 up for nose up); yaw -zeta.
    assert K.mix[1] == pytest.approx((-0.809784, 0.809784, -0.809784, 0.809784), abs=1e-6)
    assert K.mix[2] == (-1.0, 1.0, 1.0, -1.0)


def test_mixer_range_normalization():
    # roll 0.8 gives a range of 1.6 > 1: scaled by 1/1.6 to -+0.5, throttle raised to 0.5
    cmd = mat(mix(cols(torch.tensor([[0.8, 0.0, 0.0]])), torch.tensor([0.0]), K))
    torch.testing.assert_close(cmd, torch.tensor([[0.05, 0.05, 1.0, 1.0]]))


def test_airmode_keeps_rpy_authority_at_zero_throttle():
    # throttle 0 and roll 0.2: airmode lifts the throttle to 0.2 so the differential is kept
    # u = (0, 0, 0.4, 0.4); shaped: 0.4 * (1 + 0.4 * 0.36) = 0.4576; 0.05 + 0.95 * 0.4576 = 0.48472
    cmd = mat(mix(cols(torch.tensor([[0.2, 0.0, 0.0]])), torch.tensor([0.0]), K))
    torch.testing.assert_close(cmd, torch.tensor([[0.05, 0.05, 0.48472, 0.48472]]), atol=1e-5, rtol=0)
    # and at full throttle it pulls the throttle down instead
    cmd = mat(mix(cols(torch.tensor([[0.2, 0.0, 0.0]])), torch.tensor([1.0]), K))
    torch.testing.assert_close(cmd[0, 2:], torch.tensor([1.0, 1.0]))
    assert cmd[0, 0].item() < 1.0


def test_hover_throttle_matches_hand_inversion():
    # hover: 10405.5 RPM -> u_m = 0.3084 -> (u_m - 0.05)/0.95 = 0.2720 -> step 2 inverse 0.2185
    # -> step 1 inverse 0.2572 -> T = 2 t - 1 = -0.4855 (original-system.md: "about -0.49")
    assert hover_throttle(SimCfg()) == pytest.approx(-0.4855, abs=5e-4)
