"""Rigid-body integrators: conservation laws, unit quaternions, Euler vs RK4."""

from __future__ import annotations

import torch
from sim_helpers import aetr, make_quad

from dronerace.sim import DragCfg, Integrator, RotorInit, SimCfg, hover_throttle
from dronerace.sim.dynamics import DynamicsConsts, body_drag, euler_step, rk4_step
from dronerace.sim.frames import quat_rotate

NO_DRAG = SimCfg(gravity=0.0, drag=DragCfg(c0=(0.0, 0.0, 0.0)))
INERTIA = torch.tensor([[0.0025, 0.0021, 0.0043]])
MASS = torch.tensor([[0.76]])


def cols(x: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """(N, C) tensor -> C columns of (N,), the integrators' argument form."""
    return x.unbind(-1)


def integrate(step_fn, k: DynamicsConsts, steps: int, p, q, v, w, mass, inertia) -> tuple[torch.Tensor, ...]:
    """``steps`` torque-free, force-free steps from (N, C) tensors; returns (N, C) tensors."""
    z = cols(torch.zeros_like(p))
    state = (cols(p), cols(q), cols(v), cols(w))
    m, j = mass[:, 0], cols(inertia)
    for _ in range(steps):
        state = step_fn(*state, z, z, m, j, k)
    return tuple(torch.stack(c, -1) for c in state)


def _spin(step_fn, steps: int, w0: tuple[float, float, float]) -> tuple[torch.Tensor, ...]:
    k = DynamicsConsts.create(NO_DRAG)
    q = torch.tensor([[1.0, 0.0, 0.0, 0.0]])
    w = torch.tensor([w0])
    l0 = quat_rotate(q, INERTIA * w)
    e0 = (INERTIA * w * w).sum()
    _, q, _, w = integrate(step_fn, k, steps, torch.zeros(1, 3), q, torch.zeros(1, 3), w, MASS, INERTIA)
    return l0, quat_rotate(q, INERTIA * w), e0, (INERTIA * w * w).sum(), q


def test_torque_free_spin_conserves_angular_momentum():
    # 1 s (250 steps) of a torque-free spin at (1, 1, 4) rad/s: the world-frame angular momentum
    # R J w and the energy w.Jw are constants of motion. Tolerances: semi-implicit Euler drifts
    # first-order (measured 0.24 % / 0.31 %), so 1 %; RK4 to float32 round-off, so 1e-5.
    for fn, tol in ((euler_step, 1e-2), (rk4_step, 1e-5)):
        l0, l1, e0, e1, _ = _spin(fn, 250, (1.0, 1.0, 4.0))
        assert ((l1 - l0).norm() / l0.norm()).item() < tol, fn.__name__
        assert abs((e1 / e0).item() - 1.0) < tol, fn.__name__


def test_quaternion_stays_unit_over_1e5_steps():
    # 64 envs x 1563 consecutive Euler steps = 1e5 env-steps with fast tumbling (up to 8 rad/s;
    # batched to keep the eager test short); renormalization keeps |q| = 1 to float32 precision
    # (tolerance 1e-6) without drift.
    k = DynamicsConsts.create(NO_DRAG)
    gen = torch.Generator().manual_seed(3)
    n = 64
    q = torch.zeros(n, 4)
    q[:, 0] = 1.0
    w = (torch.rand(n, 3, generator=gen) * 2 - 1) * 8.0
    p, v = torch.zeros(n, 3), torch.zeros(n, 3)
    inertia, mass = INERTIA.expand(n, 3), MASS.expand(n, 1)
    worst = 0.0
    for _ in range(3):
        p, q, v, w = integrate(euler_step, k, 521, p, q, v, w, mass, inertia)
        worst = max(worst, (q.norm(dim=-1) - 1).abs().max().item())
    assert worst < 1e-6


def test_body_drag_at_20_m_s_forward():
    # 1/2 * 1.204 * 0.015 * 1.04 * 20^2 = 3.757 N opposing the motion; rotational drag is off
    k = DynamicsConsts.create(SimCfg())
    f, t = body_drag(cols(torch.tensor([[20.0, -1.0, 0.0]])), cols(torch.tensor([[5.0, 5.0, 5.0]])), k)
    torch.testing.assert_close(torch.stack(f, -1), torch.tensor([[-3.75648, 0.0093912, 0.0]]), rtol=1e-5, atol=1e-7)
    torch.testing.assert_close(torch.stack(t, -1), torch.zeros(1, 3))


def test_rk4_and_euler_agree_on_a_short_hover(device):
    # 0.4 s from a 1 m/s sideways drift at the hover throttle: both integrators must agree to
    # 1 mm in position and 1e-3 m/s in velocity (their difference is O(dt) ~ 1e-5 here).
    out = []
    for integ in (Integrator.EULER, Integrator.RK4):
        quad = make_quad(device, SimCfg(integrator=integ, rotor_init=RotorInit.HOVER))
        quad.state.vel_w[:, 1] = 1.0
        act = aetr(1, device, t=hover_throttle(SimCfg()))
        for _ in range(10):
            quad.step(act)
        out.append((quad.state.pos_w.clone(), quad.state.vel_w.clone()))
    torch.testing.assert_close(out[0][0], out[1][0], atol=1e-3, rtol=0)
    torch.testing.assert_close(out[0][1], out[1][1], atol=1e-3, rtol=0)
