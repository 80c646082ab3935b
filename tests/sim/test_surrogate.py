"""The differentiable surrogate: gradients against finite differences, response against the simulator."""

from __future__ import annotations

import torch

from dronerace.sim.config import RotorInit, SimCfg
from dronerace.sim.controller import hover_throttle
from dronerace.sim.pipeline import make_step_fn
from dronerace.sim.quadrotor import Quadrotor
from dronerace.sim.surrogate import SurrogateConsts, collective_thrust, commanded, surrogate_step


def _hovering(n: int = 3) -> tuple[Quadrotor, SimCfg]:
    cfg = SimCfg()
    cfg.rotor_init = RotorInit.HOVER
    quad = Quadrotor(cfg, n)
    ids = torch.arange(n)
    quad.reset(ids, torch.tensor([[0.0, 0.0, 5.0]]).repeat(n, 1), torch.tensor([[1.0, 0.0, 0.0, 0.0]]).repeat(n, 1),
               torch.zeros(n, 3), torch.zeros(n, 3))
    return quad, cfg


def test_hover_sticks_command_the_weight_and_no_rates() -> None:
    quad, cfg = _hovering(1)
    k = SurrogateConsts.create(cfg)
    rate, thrust_ss = commanded(torch.tensor([[0.0, 0.0, hover_throttle(cfg), 0.0]]), quad.params.thrust_scale, k)
    assert torch.equal(rate, torch.zeros(1, 3))
    weight = cfg.body.mass * cfg.gravity
    assert abs(float(thrust_ss) - weight) < 1e-3 * weight
    assert abs(float(collective_thrust(quad.state.rotor_rpm, quad.params.thrust_scale, k)) - weight) < 1e-3 * weight


def test_surrogate_gradient_matches_finite_differences() -> None:
    """float64, a few envs, one policy step: every input's gradient, by torch.autograd.gradcheck."""
    quad, cfg = _hovering(2)
    k = SurrogateConsts.create(cfg)
    gen = torch.Generator().manual_seed(0)
    d = torch.float64
    pos = torch.randn(2, 3, generator=gen, dtype=d)
    quat = torch.nn.functional.normalize(torch.tensor([[1.0, 0.1, -0.2, 0.05], [0.9, -0.1, 0.3, 0.2]], dtype=d), dim=-1)
    vel = torch.randn(2, 3, generator=gen, dtype=d)
    ang = 0.5 * torch.randn(2, 3, generator=gen, dtype=d)
    thrust = torch.tensor([6.0, 9.0], dtype=d)
    act = torch.tensor([[0.2, -0.3, -0.4, 0.1], [-0.5, 0.4, 0.2, -0.6]], dtype=d)
    mass, scale = quad.params.mass.double(), quad.params.thrust_scale.double()
    inputs = tuple(t.requires_grad_(True) for t in (pos, quat, vel, ang, thrust, act))
    assert torch.autograd.gradcheck(lambda *x: surrogate_step(*x, mass, scale, k), inputs, eps=1e-6, atol=1e-5)


def test_surrogate_follows_the_simulators_response() -> None:
    """Body rates and climb after 0.2 s of a roll-pitch-yaw-throttle step: within 10 % of the real step."""
    quad, cfg = _hovering(1)
    k = SurrogateConsts.create(cfg)
    act = torch.tensor([[0.3, -0.2, hover_throttle(cfg) + 0.2, 0.1]])
    s, p = quad.state, quad.params
    x = (s.pos_w.clone(), s.quat_w.clone(), s.vel_w.clone(), s.ang_vel_b.clone(),
         collective_thrust(s.rotor_rpm, p.thrust_scale, k))
    for _ in range(5):
        quad.step(act)
        x = surrogate_step(*x, act, p.mass, p.thrust_scale, k)
    real_rate, model_rate = quad.state.ang_vel_b[0], x[3][0]
    assert ((model_rate - real_rate).abs() <= 0.1 * real_rate.abs()).all()
    climb_real, climb_model = float(quad.state.pos_w[0, 2] - 5.0), float(x[0][0, 2] - 5.0)
    assert abs(climb_model - climb_real) <= 0.1 * climb_real


def test_simulator_step_gradient_matches_finite_differences() -> None:
    """The analytic learner's other backward path: autograd through the real (eager) step, float64."""
    quad, cfg = _hovering(2)
    fn = make_step_fn(cfg, torch.device("cpu"))
    state = [t.double() if t.is_floating_point() else t for t in quad.state.as_tuple()]
    params = [t.double() for t in quad.params.as_tuple()]
    state[2] = torch.tensor([[1.0, -0.5, 0.2], [0.0, 2.0, -1.0]], dtype=torch.float64)
    act = torch.tensor([[0.2, -0.3, -0.4, 0.1], [-0.5, 0.4, 0.2, -0.6]], dtype=torch.float64, requires_grad=True)
    vel = state[2].clone().requires_grad_(True)

    def pos_after(a: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
        out = fn(a, state[0], state[1], v, *state[3:], *params)
        return out[0]

    assert torch.autograd.gradcheck(pos_after, (act, vel), eps=1e-6, atol=1e-6)
