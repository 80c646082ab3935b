"""Gradient quality for analytic policy gradients: through the real simulator, or through the surrogate?

For random flights near hover (N drones, H policy steps of random sticks around the hover
throttle), the loss ``L = sum_t |p_t - goal|`` (m; goal 5 m ahead of each drone) is differentiated
with respect to every stick of every step three ways:

* ``fd``: central finite differences of the real simulator (:mod:`dronerace.sim.pipeline`, float64)
  along ``--directions`` random unit directions of the (N, H, 4) sticks;
* ``sim``: autograd through the real simulator (rate controller, clamps, airmode, rotor lag), float64;
* ``surrogate``: the real simulator forward and the surrogate backward, straight-through
  (:mod:`dronerace.sim.surrogate`, what :mod:`dronerace.learn.analytic` uses).

A second part measures the learner's own gradient, closed loop: the shipped state policy flies
64 envs of the ``state`` task (obstacle-free, no camera) for a window of H policy steps; g is the
gradient of the window's analytic loss (:mod:`dronerace.learn.analytic`) with respect to the
policy's weights. The same window is flown again from the same env state with the weights moved
by ``-eps g / |g|`` and ``+eps g / |g|``; the measured change of the loss, (L(-) - L(+)) / 2, is
compared with the predicted ``-eps |g|``: their ratio is 1 where the loss is linear over that
step and falls toward 0 (or below) where gate passes, resets and chaos make it rough.

Reported per horizon H and stick spread: the cosine between each method's directional derivatives
and the finite differences', the cosine between the ``surrogate`` and ``sim`` gradients, their norm
ratio, and the gradient norm per step back (growth or decay with H); and the cost of one policy
step forward + backward at N = 256, float32, for ``sim`` and ``surrogate``. Writes
results/gradients.json and the ``gradients`` section of BENCHMARKS.md.

    .venv/bin/python benchmarks/gradients.py [--quick]
"""

from __future__ import annotations

import argparse
import math

import torch
from _common import machine_info, median_time, write_results

from dronerace.learn.analytic import straight_through
from dronerace.sim.config import SimCfg
from dronerace.sim.controller import hover_throttle
from dronerace.sim.pipeline import make_step_fn
from dronerace.sim.quadrotor import Quadrotor
from dronerace.sim.rotors import hover_rpm
from dronerace.sim.surrogate import SurrogateConsts, collective_thrust, surrogate_step


def initial(cfg: SimCfg, n: int, gen: torch.Generator, dtype: torch.dtype) -> tuple[tuple, tuple]:
    """Random states near hover (tilt <= 0.4 rad, |v| <= 3 m/s, rotors at hover) and nominal params."""
    quad = Quadrotor(cfg, n)
    params = tuple(p.to(dtype).contiguous() for p in quad.params.as_tuple())
    axis = torch.nn.functional.normalize(torch.randn(n, 3, generator=gen, dtype=dtype), dim=-1)
    half = 0.5 * 0.4 * torch.rand(n, 1, generator=gen, dtype=dtype)
    quat = torch.cat((half.cos(), axis * half.sin()), -1)
    vel = 3.0 * (2.0 * torch.rand(n, 3, generator=gen, dtype=dtype) - 1.0) / math.sqrt(3.0)
    rpm = torch.full((n, 4), hover_rpm(cfg.body.mass * cfg.gravity / 4.0, cfg.rotors), dtype=dtype)
    zeros3 = torch.zeros(n, 3, dtype=dtype)
    state = (torch.zeros(n, 3, dtype=dtype).add_(torch.tensor([0.0, 0.0, 5.0], dtype=dtype)), quat, vel,
             zeros3.clone(), rpm, rpm.clone(), zeros3.clone(), zeros3.clone(), zeros3.clone(),
             torch.zeros(n, dtype=torch.int64))
    return state, params


def rollout(step, state: tuple, params: tuple, sticks: torch.Tensor, k: SurrogateConsts | None) -> torch.Tensor:
    """(N, H, 3) positions after each policy step; gradient through the simulator (k None) or the surrogate."""
    positions = []
    x = None
    if k is not None:
        x = (state[0], state[1], state[2], state[3], collective_thrust(state[4], params[2], k))
    for t in range(sticks.shape[1]):
        a = sticks[:, t]
        if k is None:
            out = step(a, *state, *params)
            state = out[:10]
            positions.append(state[0])
            continue
        with torch.no_grad():
            out = step(a.detach(), *state, *params)
        state = out[:10]
        model = surrogate_step(*x, a, params[0], params[2], k)
        real = (state[0], state[1], state[2], state[3], collective_thrust(state[4], params[2], k))
        x = tuple(straight_through(r, m) for r, m in zip(real, model))
        positions.append(x[0])
    return torch.stack(positions, 1)


def loss_of(positions: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """sum over envs and steps of the distance to each env's goal. positions: (N, H, 3); goal: (N, 3)."""
    return (positions - goal.unsqueeze(1)).norm(dim=-1).sum()


def measure(cfg: SimCfg, n: int, horizon: int, spread: float, directions: int, seed: int) -> dict:
    """The gradient-quality numbers of one (horizon, stick spread) case, float64."""
    gen = torch.Generator().manual_seed(seed)
    dtype = torch.float64
    step = make_step_fn(cfg, torch.device("cpu"))
    k = SurrogateConsts.create(cfg)
    state, params = initial(cfg, n, gen, dtype)
    goal = state[0] + torch.tensor([5.0, 0.0, 0.0], dtype=dtype)
    base = torch.zeros(n, horizon, 4, dtype=dtype)
    base[..., 2] = hover_throttle(cfg)
    sticks = (base + spread * torch.randn(n, horizon, 4, generator=gen, dtype=dtype)).clamp(-1.0, 1.0)
    grads = {}
    for name, model in (("sim", None), ("surrogate", k)):
        a = sticks.clone().requires_grad_(True)
        loss_of(rollout(step, state, params, a, model), goal).backward()
        grads[name] = a.grad
    eps = 1e-5
    dirs = torch.nn.functional.normalize(torch.randn(directions, n * horizon * 4, generator=gen, dtype=dtype), dim=-1)
    fd = []
    with torch.no_grad():
        for d in dirs:
            d = d.view_as(sticks)
            up = loss_of(rollout(step, state, params, sticks + eps * d, None), goal)
            down = loss_of(rollout(step, state, params, sticks - eps * d, None), goal)
            fd.append((up - down) / (2 * eps))
    fd = torch.stack(fd)

    def cos(a: torch.Tensor, b: torch.Tensor) -> float:
        return float(torch.nn.functional.cosine_similarity(a.flatten(), b.flatten(), dim=0))

    per_step = {name: g.norm(dim=(0, 2)) for name, g in grads.items()}  # (H,) gradient norm per step
    return {
        "horizon": horizon, "spread": spread,
        "cos_fd_sim": cos(dirs @ grads["sim"].flatten(), fd),
        "cos_fd_surrogate": cos(dirs @ grads["surrogate"].flatten(), fd),
        "cos_sim_surrogate": cos(grads["sim"], grads["surrogate"]),
        "norm_ratio_surrogate_sim": float(grads["surrogate"].norm() / grads["sim"].norm()),
        "first_step_grad_norm": {name: float(v[0]) for name, v in per_step.items()},
        "last_step_grad_norm": {name: float(v[-1]) for name, v in per_step.items()},
    }


def step_cost(cfg: SimCfg, n: int, repeats: int) -> dict:
    """s per policy step, forward + backward of a 10-step window, float32, for each backward path."""
    gen = torch.Generator().manual_seed(0)
    step = make_step_fn(cfg, torch.device("cpu"))
    k = SurrogateConsts.create(cfg)
    state, params = initial(cfg, n, gen, torch.float32)
    goal = state[0] + 5.0
    sticks = torch.zeros(n, 10, 4)
    sticks[..., 2] = hover_throttle(cfg)
    out = {}
    for name, model in (("sim", None), ("surrogate", k)):
        def run() -> None:
            a = sticks.clone().requires_grad_(True)
            loss_of(rollout(step, state, params, a, model), goal).backward()  # noqa: B023 (timed now)
        out[name] = median_time(run, repeats) / 10
    with torch.no_grad():
        out["forward_only"] = median_time(lambda: rollout(step, state, params, sticks, None), repeats) / 10
    return out


def closed_loop(horizon: int, backward: str, decay: float, eps_list: tuple[float, ...], seed: int) -> dict:
    """Measured vs predicted loss change of a step along the learner's gradient (see the module doc)."""
    import copy
    import tempfile
    from pathlib import Path

    from dronerace.learn.config import load_train_cfg
    from dronerace.learn.train import _Session, make_env

    cfg = load_train_cfg("state", ["analytic.enabled=true", f"analytic.backward={backward}", "num_envs=64",
                                   f"ppo.num_steps_per_env={horizon}", f"ppo.minibatch_size={64 * horizon}",
                                   "env.sim.compile=false", f"analytic.horizon={horizon}",
                                   f"analytic.gradient_decay={decay}", "policy.warm_start=shipped:state",
                                   f"run.seed={seed}"])
    with tempfile.TemporaryDirectory() as tmp:
        runner = _Session(cfg, Path(tmp), "cpu", make_env, None).runner
    racing = runner.racing
    with torch.no_grad():
        for _ in range(10):  # into the flight, past the spawn transient
            runner.env.step(runner.alg.actor(runner.env.get_observations()))

    def window_loss() -> torch.Tensor:
        saved = copy.deepcopy(racing.__dict__)
        _, _, window, _ = runner._fly_window(runner._real_state(), runner.env.get_observations())
        racing.__dict__.update(saved)
        return window.sum()

    params = [p for p in runner.alg.actor.parameters() if p.requires_grad]
    loss = window_loss()
    grads = [torch.zeros_like(p) if g is None else g
             for p, g in zip(params, torch.autograd.grad(loss, params, allow_unused=True))]
    norm = torch.sqrt(sum(g.square().sum() for g in grads))
    ratios = {}
    with torch.no_grad():
        for eps in eps_list:
            moved = []
            for sign in (-1.0, 1.0):
                for p, g in zip(params, grads):
                    p.add_(sign * eps * g / norm)
                moved.append(float(window_loss()))
                for p, g in zip(params, grads):
                    p.sub_(sign * eps * g / norm)
            ratios[str(eps)] = ((moved[0] - moved[1]) / 2) / (-eps * float(norm))
    return {"horizon": horizon, "backward": backward, "decay": decay, "grad_norm": float(norm),
            "measured_over_predicted": ratios}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer cases and directions (a smoke run)")
    ap.add_argument("--load", default="idle", help="what else ran on the machine (recorded with the results)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    cfg = SimCfg()
    horizons = (5, 25) if args.quick else (5, 10, 25, 50, 100)
    spreads = (0.1, 0.5)
    directions = 8 if args.quick else 32
    cases = [measure(cfg, 16, h, s, directions, seed=i) for i, (h, s) in
             enumerate((h, s) for s in spreads for h in horizons)]
    cost = step_cost(cfg, 256, 3 if args.quick else 7)
    eps_list = (1e-3, 1e-2, 1e-1)
    loops = [closed_loop(h, b, d, eps_list, seed) for h, b, d in
             ((16, "simulator", 1.0), (16, "surrogate", 1.0)) + (() if args.quick else
             ((32, "simulator", 1.0), (32, "surrogate", 1.0), (32, "surrogate", 0.9), (64, "surrogate", 0.9)))
             for seed in ((0,) if args.quick else (0, 1, 2))]
    payload = {"machine": machine_info(), "load": args.load, "envs": 16, "directions": directions,
               "cases": cases, "step_cost_s_n256": cost, "closed_loop": loops}
    lines = ["## gradients", "",
             "`benchmarks/gradients.py`: d/d(sticks) of L = sum_t |p_t - goal| over random flights near hover "
             "(16 drones, sticks ~ hover + N(0, spread^2), float64). cos = cosine similarity with central finite "
             f"differences of the real simulator along {directions} random directions; sim = autograd through the "
             "real simulator, surrogate = real forward, surrogate backward (what the analytic learner uses).", "",
             "| H | spread | cos(fd, sim) | cos(fd, surrogate) | cos(sim, surrogate) | norm surrogate / sim | "
             "grad norm step 0 / step H-1 (sim) | (surrogate) |",
             "|---|---|---|---|---|---|---|---|"]
    for c in cases:
        f, last = c["first_step_grad_norm"], c["last_step_grad_norm"]
        lines.append(f"| {c['horizon']} | {c['spread']} | {c['cos_fd_sim']:.4f} | {c['cos_fd_surrogate']:.3f} | "
                     f"{c['cos_sim_surrogate']:.3f} | {c['norm_ratio_surrogate_sim']:.2f} | "
                     f"{f['sim']:.3g} / {last['sim']:.3g} | {f['surrogate']:.3g} / {last['surrogate']:.3g} |")
    lines += ["", "Closed loop (the learner's gradient of its window loss w.r.t. the policy weights; shipped state "
              "policy, 64 envs, `state` task): measured / predicted loss change of a step of norm eps along -g, "
              "per seed.", "",
              "| H | backward | decay | |g| | " + " | ".join(f"eps {e:g}" for e in eps_list) + " |",
              "|---|---|---|---|" + "---|" * len(eps_list)]
    for c in loops:
        r = c["measured_over_predicted"]
        lines.append(f"| {c['horizon']} | {c['backward']} | {c['decay']} | {c['grad_norm']:.3g} | "
                     + " | ".join(f"{r[str(e)]:.2f}" for e in eps_list) + " |")
    m = payload["machine"]
    lines += ["", f"One policy step (10 substeps) forward + backward at N = 256, float32, one thread: sim "
              f"{1e3 * cost['sim']:.2f} ms, surrogate {1e3 * cost['surrogate']:.2f} ms (the real forward included), "
              f"real forward alone {1e3 * cost['forward_only']:.2f} ms. {m['cpu']}, {m['date']}, torch {m['torch']}, "
              f"load: {payload['load']}.",
              ""]
    write_results("gradients", payload, "\n".join(lines))


if __name__ == "__main__":
    main()
