"""Physics throughput: env-steps/s of ``Quadrotor.step`` (10 substeps incl. the rate controller),
torch eager, torch.compile and the Warp kernel (``sim.backend: warp``), against crazyflow's
simulator per physics step.

Run:  python benchmarks/physics.py [--compile] [--device cuda] [--quick] [--no-crazyflow] [--threads 2]

What each side computes per physics step:

* dronerace (250 Hz substep): action sanitizing and stick curves once per env step, then per
  substep the Betaflight-style rate PID + Quad-X mixer + airmode + thrust linearization, the
  first-order rotor lag, thrust/torque polynomials with rotor-inertia reaction, body drag, and
  a semi-implicit Euler rigid-body step; the per-substep trace (pos, quat, vel, body rate, motor
  commands) is stacked and returned every env step. The same work runs as torch ops (eager or
  torch.compile) or as one Warp kernel with a thread per env (``backend: warp``).
* crazyflow (500 Hz sim step, ``Sim(control="body_rate", dynamics="first_principles",
  integrator="euler", freq=500)`` with the body-rate and force/torque controllers at 500 Hz):
  Mellinger body-rate controller -> force/torque -> rotor speed allocation, rotor-speed
  dynamics, thrust/torque curves, linear drag, propeller gyroscopic torque, explicit Euler and a
  floor clip, jitted by XLA; stepped with ``step(data, n_steps=10)`` from ``build_step_fn()``
  (no MJX collision in the step). It runs in a subprocess so JAX and torch do not share threads.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine_info, median_time, write_results  # noqa: E402

from dronerace.sim import Backend, Quadrotor, RotorInit, SimCfg, hover_throttle  # noqa: E402

SIZES = (1, 64, 1024, 4096, 16384)
QUICK_SIZES = (1, 64)
SUBSTEPS = 10
TARGET_S = 1.0  # s of timed work per size and mode (0.1 with --quick)


def bench_ours(n: int, device: torch.device, mode: str, quick: bool) -> dict:
    """Median env-steps/s of one ``Quadrotor.step`` over N envs (hovering with a roll command).

    mode: 'eager', 'compiled' (torch.compile) or 'warp' (backend warp, ``torch.get_num_threads()``
    CPU threads). ``first_call_s`` includes building the Quadrotor (Warp: loading its kernel).
    """
    cfg = SimCfg(compile=mode == "compiled", rotor_init=RotorInit.HOVER, substeps=SUBSTEPS,
                 backend=Backend.WARP if mode == "warp" else Backend.TORCH, warp_cpu_threads=torch.get_num_threads())
    t0 = time.perf_counter()
    quad = Quadrotor(cfg, n, device, torch.Generator(device=device).manual_seed(0))
    quat = torch.zeros(n, 4, device=device)
    quat[:, 0] = 1.0
    zeros = torch.zeros(n, 3, device=device)
    quad.reset(torch.arange(n, device=device), zeros, quat, zeros, zeros)
    act = torch.tensor([[0.1, 0.0, hover_throttle(cfg), 0.0]], device=device).repeat(n, 1)
    sync = torch.cuda.synchronize if device.type == "cuda" else None
    with torch.no_grad():
        trace = quad.step(act)
        if sync:
            sync()
        first_s = time.perf_counter() - t0
        diff = None
        if mode != "eager":  # compiled and warp must reproduce the eager step
            ref = Quadrotor(replace(cfg, compile=False, backend=Backend.TORCH), n, device)
            ref.reset(torch.arange(n, device=device), zeros, quat, zeros, zeros)
            diff = (ref.step(act).pos_w - trace.pos_w).abs().max().item()
        one = median_time(lambda: quad.step(act), repeats=3, warmup=1, sync=sync)
        repeats = max(5, int((0.1 if quick else TARGET_S) / max(one, 1e-6)))
        t = median_time(lambda: quad.step(act), repeats=repeats, warmup=2, sync=sync)
    return {"n": n, "s_per_step": t, "env_steps_per_s": n / t, "substeps_per_s": n * SUBSTEPS / t,
            "first_call_s": first_s, "repeats": repeats, "max_abs_pos_diff_vs_eager_m": diff}


def profile_ours(n: int, device: torch.device, compiled: bool, steps: int = 20) -> list[dict]:
    """Top ops by self CPU time over ``steps`` env steps (torch.profiler)."""
    cfg = SimCfg(compile=compiled, rotor_init=RotorInit.HOVER)
    quad = Quadrotor(cfg, n, device)
    quat = torch.zeros(n, 4, device=device)
    quat[:, 0] = 1.0
    zeros = torch.zeros(n, 3, device=device)
    quad.reset(torch.arange(n, device=device), zeros, quat, zeros, zeros)
    act = torch.tensor([[0.1, 0.0, hover_throttle(cfg), 0.0]], device=device).repeat(n, 1)
    with torch.no_grad():
        for _ in range(3):
            quad.step(act)
        with torch.profiler.profile(activities=[torch.profiler.ProfilerActivity.CPU]) as prof:
            for _ in range(steps):
                quad.step(act)
    total = sum(e.self_cpu_time_total for e in prof.key_averages())
    rows = sorted(prof.key_averages(), key=lambda e: e.self_cpu_time_total, reverse=True)[:10]
    return [{"op": e.key, "calls_per_step": e.count / steps, "self_us_per_step": e.self_cpu_time_total / steps,
             "share": e.self_cpu_time_total / total} for e in rows]


def bench_crazyflow(sizes: tuple[int, ...], quick: bool) -> dict:
    """Run the crazyflow worker in a subprocess; returns {n: result} or {'error': why}."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--crazyflow-worker", ",".join(map(str, sizes))]
    cmd += ["--quick"] if quick else []
    env = dict(os.environ, JAX_PLATFORMS="cpu")
    try:  # in a temporary folder: MuJoCo writes MUJOCO_LOG.TXT into the working directory
        with tempfile.TemporaryDirectory() as tmp:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=1800, env=env, cwd=tmp)
    except subprocess.TimeoutExpired:
        return {"error": "crazyflow worker timed out after 1800 s"}
    for line in reversed(out.stdout.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    tail = (out.stderr or out.stdout).strip().splitlines()[-3:]
    return {"error": f"crazyflow worker failed (exit {out.returncode}): {' | '.join(tail)}"}


def crazyflow_worker(sizes: tuple[int, ...], quick: bool) -> None:
    """Measure crazyflow physics steps/s per N and print one JSON line."""
    try:
        from importlib import metadata

        import jax
        import jax.numpy as jnp
        from crazyflow.sim import Sim
    except ImportError as exc:
        print(json.dumps({"error": f"crazyflow is not importable: {exc}"}))
        return
    res: dict = {"version": metadata.version("crazyflow"), "jax": jax.__version__, "freq_hz": 500}
    for n in sizes:
        sim = Sim(n_worlds=n, n_drones=1, control="body_rate", dynamics="first_principles",
                  integrator="euler", freq=500, body_rate_freq=500, force_torque_freq=500, device="cpu")
        sim.reset()
        hover_n = float(jnp.ravel(sim.data.params.mass)[0]) * 9.81  # N, collective thrust to hover
        sim.body_rate_control(jnp.zeros((n, 1, 4)).at[..., 0].set(0.3).at[..., 3].set(hover_n))
        step = sim.build_step_fn()
        data = sim.data
        t0 = time.perf_counter()
        data = jax.block_until_ready(step(data, n_steps=SUBSTEPS))
        first_s = time.perf_counter() - t0
        state = {"data": data}

        def run() -> None:
            state["data"] = jax.block_until_ready(step(state["data"], n_steps=SUBSTEPS))  # noqa: B023 (timed now)

        one = median_time(run, repeats=3, warmup=1)
        repeats = max(5, int((0.1 if quick else TARGET_S) / max(one, 1e-6)))
        t = median_time(run, repeats=repeats, warmup=2)
        res[str(n)] = {"s_per_10_steps": t, "steps_per_s": n * SUBSTEPS / t, "first_call_s": first_s,
                       "repeats": repeats}
    print(json.dumps(res))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--compile", action="store_true", help="also measure torch.compile (slow first call)")
    parser.add_argument("--quick", action="store_true", help="small sizes, short timings: checks the script")
    parser.add_argument("--no-crazyflow", action="store_true")
    parser.add_argument("--threads", type=int, default=2, help="torch threads and warp_cpu_threads (default 2)")
    parser.add_argument("--crazyflow-worker", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--markdown-only", action="store_true", help="re-render BENCHMARKS.md from the saved JSON")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    if args.markdown_only:
        rewrite_markdown()
        return
    if args.crazyflow_worker is not None:
        crazyflow_worker(tuple(int(s) for s in args.crazyflow_worker.split(",")), args.quick)
        return
    device = torch.device(args.device)
    sizes = QUICK_SIZES if args.quick else SIZES
    load_before = os.getloadavg()[0]
    rows = []
    for n in sizes:
        row = {"n": n, "warp": bench_ours(n, device, "warp", args.quick),
               "eager": bench_ours(n, device, "eager", args.quick)}
        if args.compile:
            row["compiled"] = bench_ours(n, device, "compiled", args.quick)
        rows.append(row)
        print(json.dumps(row), flush=True)
    cf = {"error": "not run (--no-crazyflow)"} if args.no_crazyflow else bench_crazyflow(sizes, args.quick)
    print(json.dumps({"crazyflow": cf}), flush=True)
    profile = None
    ref = next((r for r in rows if r["n"] == 4096), rows[-1])
    best = ref.get("compiled", ref["eager"])["env_steps_per_s"]
    if best < 1e6:
        profile = {"n": ref["n"], "compiled": "compiled" in ref,
                   "top_ops": profile_ours(ref["n"], device, "compiled" in ref)}
    load_after = os.getloadavg()[0]
    payload = {"machine": machine_info(args.device), "substeps": SUBSTEPS, "dt_s": 0.004, "quick": args.quick,
               "load_average_1min": [load_before, load_after], "rows": rows, "crazyflow": cf, "profile": profile}
    write_results("physics", payload, _markdown(payload))


def _markdown(p: dict) -> str:
    m = p["machine"]
    cf = p["crazyflow"]
    lines = [
        "## physics",
        "",
        "`python benchmarks/physics.py --compile`: one env step = 10 physics substeps of 4 ms incl. the rate "
        "controller. Backends: torch eager, torch compiled (`compile: true`), warp (`backend: warp`, one Warp "
        "kernel per env step, `warp_cpu_threads` = torch threads). crazyflow column: its physics steps/s (500 Hz "
        "sim step, body-rate control, first-principles dynamics, Euler); ratios = our substeps/s / crazyflow "
        "steps/s at the same N (torch: compiled if measured, else eager).",
        "",
        "| N | eager env-steps/s | compiled env-steps/s | warp env-steps/s | crazyflow steps/s | torch ratio "
        "| warp ratio |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in p["rows"]:
        n = r["n"]
        eager = r["eager"]["env_steps_per_s"]
        comp = r.get("compiled", {}).get("env_steps_per_s")
        warp = r.get("warp", {}).get("env_steps_per_s")
        theirs = cf.get(str(n), {}).get("steps_per_s") if "error" not in cf else None

        def ratio(env_steps: float | None) -> str:
            return f"{env_steps * p['substeps'] / theirs:.2f}" if env_steps and theirs else "-"  # noqa: B023

        lines.append(f"| {n} | {eager:,.0f} | {f'{comp:,.0f}' if comp else '-'} | {f'{warp:,.0f}' if warp else '-'} | "
                     f"{f'{theirs:,.0f}' if theirs else '-'} | {ratio(comp or eager)} | {ratio(warp)} |")
    warp_rows = [r for r in p["rows"] if "warp" in r]
    if warp_rows:
        first = warp_rows[0]["warp"]
        diff = max(r["warp"]["max_abs_pos_diff_vs_eager_m"] for r in warp_rows)
        lines += ["", f"warp: building the Quadrotor and its first step took {first['first_call_s']:.2f} s at "
                  f"N = {warp_rows[0]['n']} (kernel loaded from Warp's on-disk cache; no per-process compile); "
                  f"max |warp - eager| of the positions {diff:g} m."]
    lines.append("")
    if "error" in cf:
        lines.append(f"crazyflow: {cf['error']}")
    else:
        lines.append(f"crazyflow {cf['version']} (jax {cf['jax']}, CPU, subprocess).")
    la = p["load_average_1min"]
    lines.append(f"Machine: {m['cpu']}, {m['cores']} cores, torch {m['torch']} ({m['torch_threads']} threads), "
                 f"python {m['python']}, device {m['device']}, {m['date']}; 1-min load average "
                 f"{la[0]:.2f} before / {la[1]:.2f} after{' (taken under load: rerun)' if max(la) > 1.5 else ''}.")
    if p["profile"]:
        pr = p["profile"]
        top = pr["top_ops"][0]
        lines += ["", f"Below 1M env-steps/s at N={pr['n']} ({'compiled' if pr['compiled'] else 'eager'}). Profile "
                  f"(torch.profiler, self CPU time per env step): `{top['op'][:40]}` {top['share']:.0%} "
                  f"({top['self_us_per_step']:,.0f} µs/step)."]
        if pr["compiled"] and top["share"] > 0.9:
            lines.append("The compiled step is one fused inductor C++ kernel (about 30 OpenMP loops over N per "
                         "env step, vectorized along N); the profiler cannot look inside it. Python/dispatch "
                         "overhead outside it is < 1 %. Under load the OpenMP barriers dominate (see "
                         "docs/simulator.md, performance notes).")
        else:
            lines += ["", "| op | calls/step | self µs/step | share |", "|---|---|---|---|"]
            for o in pr["top_ops"]:
                lines.append(f"| `{o['op']}` | {o['calls_per_step']:.0f} | {o['self_us_per_step']:.0f} | {o['share']:.0%} |")
    return "\n".join(lines)


def rewrite_markdown() -> None:
    """Re-render the BENCHMARKS.md section from benchmarks/results/physics.json (no new measurement)."""
    from _common import RESULTS
    payload = json.loads((RESULTS / "physics.json").read_text())
    write_results("physics", payload, _markdown(payload))


if __name__ == "__main__":
    main()
