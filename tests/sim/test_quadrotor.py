"""Whole-stack behaviour of ``Quadrotor``: trims, step responses, resets, bad input, determinism."""

from __future__ import annotations

import math

import pytest
import torch
from sim_helpers import aetr, make_quad, reset_level

from dronerace.errors import DroneraceError
from dronerace.sim import Quadrotor, RandomizationCfg, RotorInit, SimCfg, hover_throttle

HOVER_RPM = 10405.48
IDLE_RPM = 1860.316


def test_hover_throttle_keeps_vertical_acceleration_near_zero(device):
    # At hover RPM with T = -0.4855 the net vertical acceleration over 1 s must stay below
    # 0.02 m/s^2 (the trim inversion is exact; what is left is float32 and bisection error).
    quad = make_quad(device, rpm=HOVER_RPM)
    act = aetr(1, device, t=hover_throttle(SimCfg()))
    for _ in range(25):
        tr = quad.step(act)
    acc_z = quad.state.vel_w[0, 2].item() / 1.0
    assert abs(acc_z) < 0.02
    assert tr.motor_cmd[0, -1].tolist() == pytest.approx([0.30842] * 4, abs=2e-4)


def test_free_fall_at_idle(device):
    # T = -1 -> motor command 0.05 -> 1860.3 RPM -> -0.009326 N per rotor (the thrust polynomial
    # is negative below 2093 RPM): a = -9.81 - 4 * 0.009326 / 0.76 = -9.85908 m/s^2. Over 40 ms
    # drag changes this by < 2e-3 m/s^2, hence the 5e-3 tolerance (plain gravity would fail it).
    quad = make_quad(device, rpm=IDLE_RPM)
    tr = quad.step(aetr(1, device, t=-1.0))
    assert tr.motor_cmd[0, -1].tolist() == pytest.approx([0.05] * 4, abs=1e-6)
    assert quad.state.vel_w[0, 2].item() / 0.04 == pytest.approx(-9.85908, abs=5e-3)
    torch.testing.assert_close(quad.state.vel_w[0, :2], torch.zeros(2, device=device))


def test_full_throttle_acceleration_matches_thrust_to_weight(device):
    # At 24455.47 RPM: 4 * 11.78484 N / 0.76 kg - 9.81 = 52.2155 m/s^2 (thrust/weight 6.32).
    # One 4 ms substep; drag at 0.2 m/s is < 1e-3 m/s^2.
    quad = make_quad(device, SimCfg(substeps=1), rpm=24455.47)
    quad.step(aetr(1, device, t=1.0))
    assert quad.state.vel_w[0, 2].item() / 0.004 == pytest.approx(52.2155, abs=5e-3)


@pytest.mark.parametrize(("channel", "axis", "sign"), [(0, 0, 1.0), (1, 1, -1.0), (3, 2, -1.0)])
def test_rate_step_responses_settle(device, channel, axis, sign):
    # Stick 0.3 = 30 + 51.3 = 81.3 deg/s = 1.41896 rad/s, from hover. FLU signs: +A rolls right
    # (+x), +E pitches nose up (-y), +R yaws nose right (-z). Settled within 3 % after 0.48 s and
    # within 1.5 % after 1 s; the other two axes stay below 0.01 rad/s.
    quad = make_quad(device, SimCfg(rotor_init=RotorInit.HOVER))
    act = aetr(1, device, t=hover_throttle(SimCfg()))
    act[0, channel] = 0.3
    sp = sign * 81.3 * math.pi / 180
    for i in range(25):
        tr = quad.step(act)
        if i == 11:
            assert abs(tr.ang_vel_b[0, -1, axis].item() - sp) < 0.03 * abs(sp)
    assert tr.rate_sp_b[0, axis].item() == pytest.approx(sp, rel=1e-5)
    assert abs(tr.ang_vel_b[0, -1, axis].item() - sp) < 0.015 * abs(sp)
    others = [a for a in range(3) if a != axis]
    assert tr.ang_vel_b[0, -1, others].abs().max().item() < 0.01


def test_airmode_rolls_at_zero_throttle(device):
    # T = -1 with a roll command: airmode raises the throttle, so the drone still rolls.
    quad = make_quad(device, rpm=IDLE_RPM)
    act = aetr(1, device, a=0.5, t=-1.0)
    tr = quad.step(act)
    # first substep: error 3.36 rad/s -> roll output 0.2369 -> airmode throttle 0.2369, so the
    # left rotors (2, 3) get 0.55 while the right ones stay at idle 0.05: roll right
    cmd = tr.motor_cmd[0, 0]
    assert (cmd[2:] - cmd[:2]).min().item() > 0.3
    for _ in range(9):
        tr = quad.step(act)
    assert tr.ang_vel_b[0, -1, 0].item() == pytest.approx(192.5 * math.pi / 180, rel=0.05)


def test_reset_of_some_envs_leaves_the_others_bit_identical(device):
    cfg = SimCfg(randomization=RandomizationCfg(mass_scale=(0.8, 1.2)))
    a = make_quad(device, cfg, n=4, rpm=HOVER_RPM, seed=5)
    b = make_quad(device, cfg, n=4, rpm=HOVER_RPM, seed=5)
    gen = torch.Generator(device=device).manual_seed(9)
    acts = (torch.rand(6, 4, 4, generator=gen, device=device) * 2 - 1)
    for i in range(6):
        a.step(acts[i])
        b.step(acts[i])
        if i == 2:
            ids = torch.tensor([1, 3], device=device)
            a.randomize_params(ids)
            a.reset(ids, torch.ones(2, 3, device=device), torch.tensor([[0.0, 1.0, 0.0, 0.0]] * 2, device=device),
                    torch.zeros(2, 3, device=device), torch.ones(2, 3, device=device))
    keep = [0, 2]
    for name in ("pos_w", "quat_w", "vel_w", "ang_vel_b", "rotor_rpm", "i_term", "d_filt", "prev_rate"):
        assert torch.equal(getattr(a.state, name)[keep], getattr(b.state, name)[keep]), name
    for name in ("pos_w", "quat_w", "vel_w", "ang_vel_b", "rotor_rpm"):  # the reset envs did change
        assert not torch.equal(getattr(a.state, name)[[1, 3]], getattr(b.state, name)[[1, 3]]), name
    assert torch.equal(a.params.mass[keep], b.params.mass[keep])


def test_reset_sets_rotors_and_controller(device):
    quad = make_quad(device, rpm=HOVER_RPM)
    quad.step(aetr(1, device, a=0.5, t=0.0))
    assert quad.state.i_term.abs().sum().item() > 0
    reset_level(quad, ang_vel_b=(0.5, 0.0, 0.0))
    assert quad.state.rotor_rpm.abs().max().item() == 0.0  # rotor_init = zero, as in the original
    assert quad.state.i_term.abs().max().item() == 0.0
    torch.testing.assert_close(quad.state.prev_rate, torch.tensor([[0.5, 0.0, 0.0]], device=device))
    hover = make_quad(device, SimCfg(rotor_init=RotorInit.HOVER))
    assert hover.state.rotor_rpm[0].tolist() == pytest.approx([HOVER_RPM] * 4, abs=0.5)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), 10.0, -10.0])
def test_bad_actions_are_sanitized_and_counted_per_env(device, bad):
    quad = make_quad(device, n=3, rpm=HOVER_RPM)
    ref = make_quad(device, n=3, rpm=HOVER_RPM)
    t = hover_throttle(SimCfg())
    act = aetr(3, device, t=t)
    poisoned = act.clone()
    poisoned[1, 0] = bad
    tr = quad.step(poisoned)
    ref_tr = ref.step(act)
    assert quad.bad_action_count.tolist() == [0, 1, 0]
    assert torch.isfinite(tr.pos_w).all() and torch.isfinite(quad.state.ang_vel_b).all()
    for name in ("pos_w", "quat_w", "vel_w", "ang_vel_b"):  # the other envs never see it
        assert torch.equal(getattr(tr, name)[[0, 2]], getattr(ref_tr, name)[[0, 2]])
    # NaN/inf -> safe value 0 for the aileron; +-10 -> clamped to +-1 (670 deg/s)
    expected = 0.0 if not math.isfinite(bad) else math.copysign(670 * math.pi / 180, bad)
    assert tr.rate_sp_b[1, 0].item() == pytest.approx(expected, abs=1e-5)
    quad.step(poisoned)
    assert quad.bad_action_count.tolist() == [0, 2, 0]
    reset_level(quad)
    assert quad.bad_action_count.tolist() == [0, 0, 0]


def test_nan_throttle_falls_back_to_idle(device):
    quad = make_quad(device, rpm=IDLE_RPM)
    tr = quad.step(aetr(1, device, t=float("nan")))
    assert tr.motor_cmd[0, -1].tolist() == pytest.approx([0.05] * 4, abs=1e-6)


def test_cpu_runs_are_deterministic():
    cfg = SimCfg(randomization=RandomizationCfg(mass_scale=(0.7, 1.3), thrust_scale=(0.9, 1.1),
                                                inertia_scale=(0.8, 1.2), motor_tau_scale=(0.5, 2.0)))
    runs = []
    for _ in range(2):
        quad = make_quad(torch.device("cpu"), cfg, n=3, rpm=HOVER_RPM, seed=11)
        quad.randomize_params()
        acts = torch.rand(5, 3, 4, generator=torch.Generator().manual_seed(2)) * 2 - 1
        for a in acts:
            tr = quad.step(a)
        runs.append((tr.pos_w, tr.quat_w, quad.params.mass))
    for x, y in zip(*runs):
        assert torch.equal(x, y)


def test_randomize_params_samples_within_ranges(device):
    cfg = SimCfg(randomization=RandomizationCfg(mass_scale=(0.5, 0.6), motor_tau_scale=(2.0, 2.0)))
    quad = make_quad(device, cfg, n=64)
    quad.randomize_params()
    m = quad.params.mass
    assert m.min().item() >= 0.76 * 0.5 - 1e-6 and m.max().item() <= 0.76 * 0.6 + 1e-6
    assert m.std().item() > 0  # really per env
    # tau doubled: alpha = exp(-0.004 / 0.066) = 0.941194
    assert quad.params.alpha_up[0, 0].item() == pytest.approx(0.941194, rel=1e-5)
    torch.testing.assert_close(quad.params.inertia, torch.tensor([[0.0025, 0.0021, 0.0043]], device=device).expand(64, 3))


def test_hover_rotor_init_uses_per_env_mass(device):
    cfg = SimCfg(rotor_init=RotorInit.HOVER, randomization=RandomizationCfg(mass_scale=(1.5, 1.5)))
    quad = make_quad(device, cfg)
    quad.randomize_params()
    reset_level(quad)
    # thrust at the reset speed carries 1.5 * 0.76 kg: 2.1549e-8 W^2 - 4.5101e-5 W = 2.79585 N
    w = quad.state.rotor_rpm[0, 0].item()
    assert 2.1549e-8 * w * w - 4.5101e-5 * w == pytest.approx(1.5 * 0.76 * 9.81 / 4, rel=1e-5)


def test_floor_holds_a_drone_at_rest_until_it_takes_off(device):
    quad = make_quad(device, SimCfg(floor_z=0.0), rpm=0.0)
    for _ in range(5):
        tr = quad.step(aetr(1, device, t=-1.0))
    assert tr.pos_w[0, :, 2].abs().max().item() == 0.0
    for _ in range(10):
        quad.step(aetr(1, device, t=0.0))
    assert quad.state.pos_w[0, 2].item() > 0.1


def test_trace_shapes(device):
    quad = make_quad(device, SimCfg(substeps=7), n=2)
    before = quad.state.pos_w.clone()
    tr = quad.step(aetr(2, device))
    assert tr.pos_w.shape == (2, 7, 3) and tr.quat_w.shape == (2, 7, 4) and tr.vel_w.shape == (2, 7, 3)
    assert tr.ang_vel_b.shape == (2, 7, 3) and tr.motor_cmd.shape == (2, 7, 4)
    assert tr.prev_pos_w.shape == (2, 3) and tr.prev_quat_w.shape == (2, 4) and tr.rate_sp_b.shape == (2, 3)
    assert torch.equal(tr.prev_pos_w, before)
    assert torch.equal(tr.pos_w[:, -1], quad.state.pos_w)


def test_bad_inputs_raise_clear_errors(device):
    quad = make_quad(device, n=2)
    with pytest.raises(DroneraceError, match=r"shape \(2, 4\), got \(3, 4\)"):
        quad.step(torch.zeros(3, 4, device=device))
    with pytest.raises(DroneraceError, match="shape"):
        quad.step([[0.0] * 4] * 2)
    ids = torch.tensor([0], device=device)
    z3, q = torch.zeros(1, 3, device=device), torch.tensor([[1.0, 0, 0, 0]], device=device)
    with pytest.raises(DroneraceError, match=r"pos_w must have shape \(1, 3\)"):
        quad.reset(ids, torch.zeros(2, 3, device=device), q, z3, z3)
    with pytest.raises(DroneraceError, match=r"env_ids must lie in \[0, 1\]"):
        quad.reset(torch.tensor([2], device=device), z3, q, z3, z3)
    with pytest.raises(DroneraceError, match="NaN or inf"):
        quad.reset(ids, z3 * float("nan"), q, z3, z3)
    with pytest.raises(DroneraceError, match="zero quaternion"):
        quad.reset(ids, z3, q * 0, z3, z3)
    with pytest.raises(DroneraceError, match="duplicates"):
        quad.reset(torch.tensor([0, 0], device=device), z3.repeat(2, 1), q.repeat(2, 1), z3.repeat(2, 1), z3.repeat(2, 1))
    with pytest.raises(DroneraceError, match="1-D integer"):
        quad.reset(torch.tensor([0.0], device=device), z3, q, z3, z3)
    with pytest.raises(DroneraceError, match="positive integer"):
        Quadrotor(SimCfg(), 0)
    with pytest.raises(DroneraceError, match="unknown device"):
        Quadrotor(SimCfg(), 1, "gpu7")
