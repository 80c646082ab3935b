"""Physics soak: >= 1e9 physics substeps under random, adversarial and policy actions, with zero
non-finite values and the quaternion norm drift measured at every substep.

Run:  python benchmarks/soak.py [--substeps 1e9] [--num-envs 16384] [--policy-substeps 1e8] [--quick]

Three action sources, in the order run:

* ``random``: AETR ~ U(-1, 1), a new draw every env step (the bare simulator, ``sim.backend: warp``,
  which is bit-identical to the eager torch step on CPU; tests/sim/test_step_warp.py);
* ``adversarial``: every env step each env gets one of: full-stick bang-bang (+-1 flipping every
  step), NaN, +-inf, +-1e30, uniform in [-3, 3] (out of range), or the last action held;
* ``policy``: the shipped state policy (``shipped:state``, packaged, deterministic, plus
  N(0, 0.3) noise) flying the ``state`` env (random tracks, resets by the env itself).

In the first two, 1 % of the envs per env step are re-spawned at random positions, attitudes
(uniform on SO(3)), velocities up to 20 m/s and body rates up to 20 rad/s, with fresh mass,
inertia, thrust and motor-lag scales, so the soak covers the whole state space the env can
reach, not one trajectory. Every env step checks every substep's position, attitude, velocity
and body rate (the trace) and the rotor speeds for non-finite values, and records the largest
|‖q‖ - 1| over all substeps.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine_info, write_results  # noqa: E402

from dronerace.env import RacingEnv, load_env_cfg  # noqa: E402
from dronerace.evaluate.policies import resolve_policy  # noqa: E402
from dronerace.learn.shipped import shipped_path  # noqa: E402
from dronerace.sim import Backend, Quadrotor, RotorInit, SimCfg  # noqa: E402
from dronerace.sim.frames import quat_normalize  # noqa: E402

RESPAWN_FRACTION = 0.01
POLICY = str(shipped_path("state"))


class Tally:
    """Counts of one action source: substeps, non-finite values, the largest quaternion drift."""

    def __init__(self) -> None:
        self.substeps = 0
        self.nonfinite = 0
        self.quat_drift = 0.0
        self.max_speed = 0.0
        self.max_rate = 0.0
        self.wall_s = 0.0

    def add(self, pos: torch.Tensor, quat: torch.Tensor, vel: torch.Tensor, rate: torch.Tensor,
            rpm: torch.Tensor) -> None:
        """One env step's trace: (N, S, 3/4) per substep, rotor speeds (N, 4)."""
        self.substeps += pos.shape[0] * pos.shape[1]
        self.nonfinite += int(sum((~x.isfinite()).sum() for x in (pos, quat, vel, rate, rpm)))
        self.quat_drift = max(self.quat_drift, float((quat.norm(dim=-1) - 1.0).abs().max()))
        self.max_speed = max(self.max_speed, float(vel.norm(dim=-1).max()))
        self.max_rate = max(self.max_rate, float(rate.norm(dim=-1).max()))

    def row(self) -> dict:
        return {"substeps": self.substeps, "nonfinite": self.nonfinite, "quat_norm_drift_max": self.quat_drift,
                "max_speed_m_s": self.max_speed, "max_body_rate_rad_s": self.max_rate, "wall_s": self.wall_s,
                "substeps_per_s": self.substeps / max(self.wall_s, 1e-9)}


def respawn(quad: Quadrotor, gen: torch.Generator, count: int) -> None:
    """Re-spawn ``count`` random envs anywhere in the state space, with fresh dynamics scales."""
    n = quad.num_envs
    ids = torch.randperm(n, generator=gen)[:count]
    pos = (torch.rand(count, 3, generator=gen) - 0.5) * 200.0
    quat = quat_normalize(torch.randn(count, 4, generator=gen))
    vel = (torch.rand(count, 3, generator=gen) - 0.5) * 2 * 20.0 / math.sqrt(3)
    rate = (torch.rand(count, 3, generator=gen) - 0.5) * 2 * 20.0 / math.sqrt(3)
    quad.reset(ids, pos, quat, vel, rate)
    quad.randomize_params(ids)


def adversarial(prev: torch.Tensor, t: int, gen: torch.Generator) -> torch.Tensor:
    """(N, 4) actions: per env one of bang-bang, NaN, +-inf, +-1e30, U(-3, 3), the last action held."""
    n = prev.shape[0]
    kind = torch.randint(0, 6, (n, 1), generator=gen)
    sign = torch.where(torch.rand(n, 4, generator=gen) < 0.5, -1.0, 1.0)
    options = torch.stack((
        torch.full((n, 4), 1.0 if t % 2 else -1.0),                  # bang-bang, all sticks
        torch.where(torch.rand(n, 4, generator=gen) < 0.5, math.nan, prev),
        sign * math.inf,
        sign * 1e30,
        (torch.rand(n, 4, generator=gen) - 0.5) * 6.0,
        prev,
    ), dim=1)  # (N, 6, 4)
    return options.gather(1, kind.unsqueeze(-1).expand(n, 1, 4)).squeeze(1)


def soak_bare(mode: str, substeps: int, n: int, seed: int) -> Tally:
    cfg = SimCfg(backend=Backend.WARP, rotor_init=RotorInit.HOVER)
    gen = torch.Generator().manual_seed(seed)
    quad = Quadrotor(cfg, n, "cpu", torch.Generator().manual_seed(seed + 1))
    quad.randomize_params()
    respawn(quad, gen, n)
    tally, act = Tally(), torch.zeros(n, 4)
    steps = math.ceil(substeps / (n * cfg.substeps))
    t0 = time.perf_counter()
    with torch.no_grad():
        for t in range(steps):
            act = (torch.rand(n, 4, generator=gen) * 2 - 1) if mode == "random" else adversarial(act, t, gen)
            tr = quad.step(act)
            tally.add(tr.pos_w, tr.quat_w, tr.vel_w, tr.ang_vel_b, quad.state.rotor_rpm)
            respawn(quad, gen, max(1, int(RESPAWN_FRACTION * n)))
    tally.wall_s = time.perf_counter() - t0
    return tally


def soak_policy(substeps: int, n: int, seed: int) -> Tally:
    cfg = load_env_cfg("state")
    cfg = replace(cfg, sim=replace(cfg.sim, backend=Backend.WARP, compile=False))
    env = RacingEnv(cfg, n, "cpu", seed=seed)
    policy = resolve_policy(POLICY, env, "cpu")
    gen = torch.Generator().manual_seed(seed)
    obs, tally = env.get_observations(), Tally()
    steps = math.ceil(substeps / (n * cfg.sim.substeps))
    t0 = time.perf_counter()
    with torch.no_grad():
        for _ in range(steps):
            act = policy(obs) + 0.3 * torch.randn(n, 4, generator=gen)
            obs, _, _, extras = env.step(act.clamp(-1.0, 1.0))
            tr = extras["step"].trace
            tally.add(tr.pos_w, tr.quat_w, tr.vel_w, tr.ang_vel_b, env.quad.state.rotor_rpm)
    tally.wall_s = time.perf_counter() - t0
    env.close()
    return tally


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--substeps", type=float, default=1e9, help="physics substeps in total")
    parser.add_argument("--policy-substeps", type=float, default=1e8, help="of which flown by the policy")
    parser.add_argument("--num-envs", type=int, default=16384, help="envs of the bare-simulator parts")
    parser.add_argument("--policy-envs", type=int, default=1024)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="1e6 substeps, to validate the script")
    args = parser.parse_args()
    torch.set_num_threads(1)
    total, policy_n = (1e6, 1e5) if args.quick else (args.substeps, args.policy_substeps)
    bare = int((total - policy_n) / 2)
    n = 256 if args.quick else args.num_envs
    rows = {"random": soak_bare("random", bare, n, args.seed).row(),
            "adversarial": soak_bare("adversarial", bare, n, args.seed + 10).row(),
            "policy": soak_policy(int(policy_n), 64 if args.quick else args.policy_envs, args.seed + 20).row()}
    for name, row in rows.items():
        print(name, row, flush=True)
    all_sub = sum(r["substeps"] for r in rows.values())
    bad = sum(r["nonfinite"] for r in rows.values())
    drift = max(r["quat_norm_drift_max"] for r in rows.values())
    lines = ["## soak", "",
             f"`python benchmarks/soak.py`: {all_sub:.3g} physics substeps (250 Hz) under three action sources "
             "(module docstring: U(-1, 1) sticks; bang-bang, NaN, +-inf, +-1e30, out-of-range or held actions; "
             f"the state policy with noise on random tracks), 1 % of the bare-simulator envs re-spawned per step "
             "anywhere in the state space with fresh dynamics scales, `sim.backend: warp` (bit-identical to the "
             f"eager torch step). **Non-finite values: {bad}. Largest quaternion norm drift: {drift:.2e}** "
             "(goal: 0 and < 1e-5).", "",
             "| actions | substeps | non-finite | max abs(norm(q) - 1) | max speed m/s | max body rate rad/s | wall s |",
             "|---|---|---|---|---|---|---|"]
    lines += [f"| {k} | {r['substeps']:.3g} | {r['nonfinite']} | {r['quat_norm_drift_max']:.2e} | "
              f"{r['max_speed_m_s']:.1f} | {r['max_body_rate_rad_s']:.1f} | {r['wall_s']:.0f} |" for k, r in rows.items()]
    m = machine_info("cpu")
    lines += ["", f"Machine: {m['cpu']}, {m['cores']} cores, torch {m['torch']} (1 thread), warp-lang "
                  f"{m.get('warp-lang', '?')}, python {m['python']}, {m['date']}."]
    print(write_results("soak", {"machine": m, "seed": args.seed, "quick": args.quick,
                                 "cases": rows, "substeps": all_sub, "nonfinite": bad, "quat_norm_drift_max": drift},
                        "\n".join(lines)))


if __name__ == "__main__":
    main()
