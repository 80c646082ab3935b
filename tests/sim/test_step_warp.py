"""The Warp env step (``sim.backend: warp``) against the torch step, its oracle.

Same inputs to both backends; every output (new state, trace, commanded rates, bad-action
counts) must agree to float32 round-off: over random states and actions (NaN, inf and
out-of-range elements included) with domain-randomized parameters, for each integrator and
config branch, and over several hundred steps of closed-loop flight.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch
from sim_helpers import aetr, make_quad

from dronerace.app.manoeuvre import _fly
from dronerace.cfg import update
from dronerace.errors import ConfigError, DroneraceError
from dronerace.sim import Backend, Integrator, Quadrotor, QuadState, RandomizationCfg, SimCfg
from dronerace.sim.frames import quat_from_euler

N = 512
WIDE_DR = RandomizationCfg(mass_scale=(0.5, 2.0), inertia_scale=(0.5, 2.0), thrust_scale=(0.5, 1.5),
                           motor_tau_scale=(0.3, 3.0))

VARIANTS = {
    "euler": SimCfg(),
    "rk4": SimCfg(integrator=Integrator.RK4),
    "no_extra_delay": replace(SimCfg(), rotors=replace(SimCfg().rotors, extra_step_delay=False)),
    "floor": SimCfg(floor_z=0.0),
    "expo_dt2ms_7substeps": update(SimCfg(), {"dt": 0.002, "substeps": 7, "controller": {"expo": [0.3, 0.5, 1.0]},
                                              "drag": {"c1": [0.1, 0.2, 0.3], "c2": [1.0, 1.0, 2.0],
                                                       "c3": [0.5, 0.5, 0.5]}}, "test"),
}

REL_TOL = 2e-5
"""Largest |warp - torch| / (|torch| + RMS) of one env step from a random state. Measured on CPU: 0 (the
kernel repeats the eager torch step operation by operation); the margin is for FMA contraction on CUDA."""


def _pair(cfg: SimCfg, n: int, device: torch.device) -> tuple[Quadrotor, Quadrotor]:
    """(torch, warp) Quadrotors with the same randomized parameters."""
    quads = []
    for backend in (Backend.TORCH, Backend.WARP):
        quad = Quadrotor(replace(cfg, backend=backend, randomization=WIDE_DR), n, device,
                         torch.Generator(device=device).manual_seed(7))
        quad.randomize_params()
        quads.append(quad)
    torch.testing.assert_close(quads[0].params.mass, quads[1].params.mass, rtol=0, atol=0)
    return quads[0], quads[1]


def _random_state(n: int, device: torch.device, gen: torch.Generator, floor: bool) -> QuadState:
    """Anywhere in the flight envelope and beyond: 30 rad/s, 30 m/s, any rotor speed, saturated I."""
    def u(lo: float, hi: float, *shape: int) -> torch.Tensor:
        return (lo + (hi - lo) * torch.rand(*shape, generator=gen)).to(device)

    quat = torch.randn(n, 4, generator=gen).to(device)
    pos = u(-50.0, 50.0, n, 3)
    if floor:  # around the floor, half of them below it
        pos[:, 2] = u(-0.5, 0.5, n)
    return QuadState(pos_w=pos, quat_w=quat / quat.norm(dim=-1, keepdim=True), vel_w=u(-30, 30, n, 3),
                     ang_vel_b=u(-30, 30, n, 3), rotor_rpm=u(0, 26000, n, 4), rotor_rpm_target=u(0, 26000, n, 4),
                     i_term=u(-5, 5, n, 3), prev_rate=u(-30, 30, n, 3), d_filt=u(-3000, 3000, n, 3),
                     bad_action_count=torch.randint(0, 5, (n,), generator=gen).to(device))


def _random_actions(n: int, device: torch.device, gen: torch.Generator) -> torch.Tensor:
    """AETR in [-1.5, 1.5] with about 8 % NaN, +inf and -inf elements."""
    act = 3.0 * torch.rand(n, 4, generator=gen) - 1.5
    pick = torch.rand(n, 4, generator=gen)
    act[pick < 0.08] = float("nan")
    act[pick < 0.05] = float("inf")
    act[pick < 0.02] = -float("inf")
    return act.to(device)


def _max_errors(ref: tuple[torch.Tensor, ...], got: tuple[torch.Tensor, ...]) -> tuple[float, float]:
    """Max abs error and max error relative to |ref| + the field's RMS, over all fields."""
    abs_err, rel_err = 0.0, 0.0
    for r, g in zip(ref, got):
        assert r.shape == g.shape and r.dtype == g.dtype
        r, g = r.double(), g.double()
        diff = (g - r).abs()
        abs_err = max(abs_err, diff.max().item())
        rel_err = max(rel_err, (diff / (r.abs() + r.pow(2).mean().sqrt() + 1e-12)).max().item())
    return abs_err, rel_err


def _outputs(quad: Quadrotor, actions: torch.Tensor) -> tuple[torch.Tensor, ...]:
    tr = quad.step(actions)
    return (*quad.state.as_tuple(), tr.pos_w, tr.quat_w, tr.vel_w, tr.ang_vel_b, tr.motor_cmd, tr.prev_pos_w,
            tr.prev_quat_w, tr.rate_sp_b)


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_random_states_and_actions_match_torch(variant, device):
    cfg = VARIANTS[variant]
    ref, warp = _pair(cfg, N, device)
    gen = torch.Generator().manual_seed(11)
    for _ in range(3):
        state = _random_state(N, device, gen, floor=cfg.floor_z is not None)
        ref.state = QuadState(*(t.clone() for t in state.as_tuple()))
        warp.state = QuadState(*(t.clone() for t in state.as_tuple()))  # not its own buffer: packed
        actions = _random_actions(N, device, gen)
        expected, got = _outputs(ref, actions), _outputs(warp, actions)
        assert torch.equal(got[9], expected[9])  # bad-action counts, exact
        abs_err, rel_err = _max_errors(expected, got)
        assert rel_err < REL_TOL, f"{variant}: max abs error {abs_err:.3g}, max rel error {rel_err:.3g}"


def test_trace_layout_matches_torch(device):
    ref, warp = _pair(SimCfg(), 4, device)
    act = aetr(4, device, a=0.3, t=0.0)
    for a, b in zip(_outputs(ref, act), _outputs(warp, act)):
        assert a.shape == b.shape and a.stride() == b.stride() and a.dtype == b.dtype


def test_steps_resets_and_randomization_after_steps_match_torch(device):
    # The fast path: the warp state lives in the step's own buffer; reset and randomize_params
    # write into it in place between steps.
    ref, warp = _pair(SimCfg(), 64, device)
    gen = torch.Generator().manual_seed(3)
    ids = torch.arange(0, 64, 3, device=device)
    k = ids.numel()
    quat = quat_from_euler(*(0.5 * torch.randn(3, k, generator=gen).to(device)))
    reset_args = (torch.randn(k, 3, generator=gen).to(device), quat, torch.randn(k, 3, generator=gen).to(device),
                  torch.randn(k, 3, generator=gen).to(device))
    worst = 0.0
    for i in range(40):
        actions = _random_actions(64, device, gen)
        expected, got = _outputs(ref, actions), _outputs(warp, actions)
        worst = max(worst, _max_errors(expected, got)[1])
        if i == 20:
            for quad in (ref, warp):
                quad.randomize_params(ids)
                quad.reset(ids, *reset_args)
    assert worst < 1e-3  # 40 open-loop steps of random, saturating actions from round-off-level differences
    assert torch.equal(ref.state.bad_action_count, warp.state.bad_action_count)


def test_closed_loop_flight_stays_close_to_torch(device):
    # The scripted manoeuvre of `dronerace fly` (take-off from the floor, 360 deg roll, yaw turn,
    # hover) for 300 env steps with randomized parameters: the pilot closes the loop on each backend.
    trajectories = []
    for backend in (Backend.TORCH, Backend.WARP):
        cfg = SimCfg(floor_z=0.0, backend=backend, randomization=WIDE_DR)
        quad = Quadrotor(cfg, 1, device, torch.Generator(device=device).manual_seed(5))
        quad.randomize_params()
        zero = torch.zeros(1, 3, device=device)
        quad.reset(torch.zeros(1, dtype=torch.int64, device=device), zero,
                   quat_from_euler(*torch.tensor([[0.0], [0.0], [0.7]], device=device)), zero, zero)
        log = _fly(quad, cfg, 300 * cfg.dt * cfg.substeps, 0.7)
        trajectories.append((torch.tensor(log["pos"]), torch.tensor(log["cmd"])))
    (pos_t, cmd_t), (pos_w, cmd_w) = trajectories
    assert pos_t.shape == (3000, 3) and pos_t[:, 2].max() > 2.0  # it flew
    assert (pos_w - pos_t).abs().max() < 1e-3  # m
    assert (cmd_w - cmd_t).abs().max() < 1e-2


def test_cpu_threads_split_is_exact(device):
    cfg = replace(SimCfg(), backend=Backend.WARP, randomization=WIDE_DR)
    one, two = (make_quad(device, replace(cfg, warp_cpu_threads=t), n=600) for t in (1, 2))
    for quad in (one, two):
        quad.randomize_params()
    gen = torch.Generator().manual_seed(5)
    for _ in range(3):
        actions = _random_actions(600, device, gen)
        for a, b in zip(_outputs(one, actions), _outputs(two, actions)):
            assert torch.equal(a, b)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_matches_torch():
    cuda = torch.device("cuda")
    ref, warp = _pair(SimCfg(integrator=Integrator.RK4), N, cuda)
    gen = torch.Generator().manual_seed(11)
    state = _random_state(N, cuda, gen, floor=False)
    ref.state = QuadState(*(t.clone() for t in state.as_tuple()))
    warp.state = QuadState(*(t.clone() for t in state.as_tuple()))
    actions = _random_actions(N, cuda, gen)
    assert _max_errors(_outputs(ref, actions), _outputs(warp, actions))[1] < REL_TOL


@pytest.mark.parametrize(("data", "message"), [
    ({"backend": "jax"}, r"backend: 'jax' is not one of torch, warp"),
    ({"warp_cpu_threads": 0}, r"warp_cpu_threads: 0 is out of range \[1, 64\]"),
])
def test_bad_backend_settings_are_rejected(data, message):
    with pytest.raises(ConfigError, match=message):
        update(SimCfg(), data, "test.yaml")


def test_state_fields_of_the_wrong_width_are_rejected(device):
    quad = make_quad(device, SimCfg(backend=Backend.WARP))
    quad.state = replace(quad.state, pos_w=quad.state.pos_w[:, :2])
    with pytest.raises(DroneraceError, match=r"fields with C = \(3, 4, 3, 3, 4, 4, 3, 3, 3\), got \(2, 4,"):
        quad.step(aetr(1, device))


def test_backend_settings_are_read_from_a_config():
    cfg = update(SimCfg(), {"backend": "warp", "warp_cpu_threads": 2}, "test.yaml")
    assert cfg.backend is Backend.WARP and cfg.warp_cpu_threads == 2


def test_compile_with_warp_is_rejected():
    with pytest.raises(ConfigError, match="compile: true applies to backend torch only"):
        Quadrotor(SimCfg(compile=True, backend=Backend.WARP), 1)

