"""Evaluation wall time: ``dronerace eval`` end to end, per case, and the env-steps each case pays for.

Run:  python benchmarks/eval.py [--policy shipped|scripted] [--device cuda] [--quick]
                                [--baseline OLD_CHECKOUT/src] [--threads 1] [--jobs 2]

Full: the whole ``all`` suite at paper size (4 levels x 100 tracks x 10 episodes, 100 episodes
on each shipped track, tagged hard and structured tracks included). ``--quick``: the ``--quick``
suite (minutes; checks the script, writes nothing). ``--baseline``: first run the same suite
with the dronerace sources at that path (e.g. a ``git worktree`` of an older commit) in its own
process, then this checkout's, and tabulate both side by side (the same machine, one after the
other). ``--threads``: torch threads of each run (default 1, the CLI's default). ``--jobs N``:
then this checkout once more with ``--jobs N`` (worker processes; total wall time only, as the
per-case timers live in this process).

Per case it counts the env-steps stepped (the batch size of every ``RacingEnv.step`` call,
summed) and the useful ones (the steps of the kept episodes, the episode table's ``steps``), and
each env's finishing step (the step its last kept episode ended: the sum of its episodes'
steps), whose maximum sets the case's length when every env is stepped to the end.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import ROOT, machine_info, write_results  # noqa: E402


def worker(suite: str, policy: str, device: str, quick: bool, out: Path, run_dir: Path | None,
           threads: int, jobs: int) -> None:
    """Run the suite with the dronerace on ``sys.path`` and write its per-case numbers to ``out``;
    the eval's run directory goes to ``run_dir`` (kept) or a temporary folder."""
    import importlib.util

    import torch

    import dronerace
    import dronerace.app.evaluate as run_mod

    torch.set_num_threads(threads)
    # where fly_case is called: the case pool (eval --jobs), or the app in older checkouts
    fly_mod = (importlib.import_module("dronerace.evaluate.pool")
               if importlib.util.find_spec("dronerace.evaluate.pool") else run_mod)
    from dronerace.env.racing_env import RacingEnv

    stepped = [0]  # env-steps stepped by the case being flown
    calls = [0]
    step = RacingEnv.step

    def counted_step(self, actions):
        stepped[0] += actions.shape[0]
        calls[0] += 1
        return step(self, actions)

    RacingEnv.step = counted_step
    per_case: list[dict] = []
    fly = fly_mod.fly_case

    def timed(case, *a, **k):  # wall and CPU time of each case's rollout and post-processing (no figures)
        stepped[0] = calls[0] = 0
        t0, c0 = time.perf_counter(), time.process_time()
        out_case = fly(case, *a, **k)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        table = out_case.table
        finish = torch.zeros(case.num_envs, dtype=torch.long).scatter_add(0, table.env, table.steps).float()
        row = {"case": case.name, "episodes": case.episodes, "num_envs": case.num_envs,
               "episodes_per_env": case.episodes_per_env, "rollout_s": wall, "cpu_s": cpu,
               "step_calls": calls[0], "env_steps": stepped[0], "useful_env_steps": int(table.steps.sum()),
               "finish_step_p50": float(finish.quantile(0.5)), "finish_step_p90": float(finish.quantile(0.9)),
               "finish_step_max": float(finish.max()), "load": os.getloadavg()[0]}
        per_case.append(row)
        print(f"{case.name}: {case.episodes} episodes, {wall:.1f} s wall, {cpu:.1f} s CPU, "
              f"{row['env_steps']} env-steps stepped, {row['useful_env_steps']} useful, "
              f"load {row['load']:.1f}", flush=True)
        return out_case

    fly_mod.fly_case = timed
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), time.process_time()
        run_dir = run_mod.evaluate(suite, policy, run_dir or Path(tmp) / "run", quick=quick, device=device,
                                   progress=False, **({"jobs": jobs} if jobs > 1 else {}))
        total, cpu = time.perf_counter() - t0, time.process_time() - c0
        summary = json.loads((run_dir / "summary.json").read_text())
    source = Path(dronerace.__file__).resolve().parent.parent
    commit = subprocess.run(["git", "-C", str(source), "describe", "--always", "--dirty"], capture_output=True,
                            text=True).stdout.strip()
    out.write_text(json.dumps({
        "source": str(source), "commit": commit, "total_s": total, "cpu_s": cpu, "threads": threads,
        "jobs": jobs,
        "episodes": sum(c["episodes"] for c in per_case), "cases": per_case,
        "load_before": load_before, "load_after": os.getloadavg()[0],
        "success": {c["case"]: c["success"]["rate"] for c in summary["cases"]}}, indent=2))


def run_variant(src: Path, args: argparse.Namespace, run_dir: Path | None = None, jobs: int = 1) -> dict:
    """One suite run in a child process with ``src`` first on its path (its eval's run directory
    kept in ``run_dir`` if given); its worker's numbers."""
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        out = Path(f.name)
    env = dict(os.environ, PYTHONPATH=str(src))
    cmd = [sys.executable, __file__, "--worker", str(out), "--policy", args.policy, "--device", args.device,
           "--suite", args.suite, "--threads", str(args.threads), "--jobs", str(jobs)] + (
               ["--quick"] if args.quick else []) + (
               ["--run-dir", str(run_dir)] if run_dir is not None else [])
    subprocess.run(cmd, env=env, check=True)
    result = json.loads(out.read_text())
    out.unlink()
    return result


def _total(name: str, r: dict) -> str:
    """One run's totals: wall and CPU time, env-steps (runs timed per case), the load around it."""
    steps = (f" ({r['cpu_s'] / 60:.1f} min CPU), {sum(c['env_steps'] for c in r['cases']):,} env-steps stepped "
             f"for {sum(c['useful_env_steps'] for c in r['cases']):,} useful" if r["cases"] else
             f" ({r.get('jobs', 1)} worker processes)")
    loaded = max(r["load_before"], r["load_after"]) > 1.5
    return (f"{name}: **{r['total_s'] / 60:.1f} min** wall{steps}, 1-min load {r['load_before']:.2f} before / "
            f"{r['load_after']:.2f} after" + (" (**loaded**: other processes shared the cores)" if loaded else ""))


def _waste(r: dict) -> str:
    return f"{1 - r['useful_env_steps'] / r['env_steps']:.0%}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="shipped")
    parser.add_argument("--suite", default="all")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="dronerace sources (the folder holding the dronerace package) to time first")
    parser.add_argument("--baseline-result", type=Path, default=None,
                        help="instead of running --baseline: a JSON an earlier --worker run of it wrote")
    parser.add_argument("--worker", type=Path, default=None,
                        help="run the suite with the dronerace on the path and write its numbers to this JSON")
    parser.add_argument("--run-dir", type=Path, default=None,
                        help="keep the eval's run directory (of this checkout) here")
    parser.add_argument("--threads", type=int, default=1, help="torch threads per run (default 1)")
    parser.add_argument("--jobs", type=int, default=1,
                        help="also run this checkout with eval --jobs N (worker processes)")
    args = parser.parse_args()
    if args.worker is not None:
        worker(args.suite, args.policy, args.device, args.quick, args.worker, args.run_dir, args.threads,
               args.jobs)
        return

    runs = {}
    if args.baseline_result is not None:
        runs["before"] = json.loads(args.baseline_result.read_text())
    elif args.baseline is not None:
        runs["before"] = run_variant(args.baseline.resolve(), args)
    runs["after" if "before" in runs else "this"] = run_variant(ROOT / "src", args, args.run_dir)
    if args.jobs > 1:
        runs[f"--jobs {args.jobs}"] = run_variant(ROOT / "src", args, jobs=args.jobs)
    info = machine_info(args.device)
    payload = {"machine": info, "policy": args.policy, "suite": args.suite, "quick": args.quick, "runs": runs}

    names = [n for n, r in runs.items() if r["cases"]]  # the runs timed per case
    head = " | ".join(f"{n} s | {n} env-steps | {n} waste" for n in names)
    rows = []
    for i, c in enumerate(runs[names[-1]]["cases"]):
        cells = " | ".join(f"{runs[n]['cases'][i]['rollout_s']:.1f} | {runs[n]['cases'][i]['env_steps']:,} | "
                           f"{_waste(runs[n]['cases'][i])}" for n in names)
        rows.append(f"| {c['case']} | {c['episodes']} | {c['num_envs']} x {c['episodes_per_env']} | "
                    f"{c['finish_step_p50']:.0f} / {c['finish_step_p90']:.0f} / {c['finish_step_max']:.0f} | "
                    f"{cells} |")
    totals = "; ".join(_total(n, r) for n, r in runs.items())
    baseline = (f" `before`: the sources at `{runs['before']['source']}` (commit "
                f"{runs['before'].get('commit', '?')}), `after`: this checkout (commit "
                f"{runs[names[-1]].get('commit', '?')}), each in its own process, one after the other."
                if "before" in runs else "")
    cmd = "python benchmarks/eval.py" + (" --quick" if args.quick else "") + (
        f" --policy {args.policy}" if args.policy != "shipped" else "") + (
        " --baseline OLD/src" if "before" in runs else "") + (f" --jobs {args.jobs}" if args.jobs > 1 else "") + (
        f" --threads {args.threads}" if args.threads != 1 else "")
    md = (f"## eval\n\n`{cmd}`: `dronerace eval --suite {args.suite}"
          f"{' --quick' if args.quick else ''} --policy {args.policy}` end to end (rollouts, exact "
          f"clearances, figures, report; a case flown by two suites runs once).{baseline} {totals}.\n\n"
          "Per case: the rollout and its post-processing (figures excluded); finishing step: the env "
          "step at which an env's last kept episode ended (median / p90 / max over the case's envs); "
          "env-steps: envs stepped, summed over the case's steps; waste: the share of them after an "
          "env's last kept episode.\n\n"
          f"| case | episodes | envs x episodes | finishing step p50 / p90 / max | {head} |\n"
          f"|---|---|---|---|{'---|---|---|' * len(names)}\n" + "\n".join(rows) +
          f"\n\nMachine: {info['cpu']}, {info['cores']} cores, torch {info['torch']} "
          f"({args.threads} thread(s) per process), device {args.device}, {info['date']}.")
    print(md)
    if not args.quick:  # --quick only checks the script
        write_results("eval", payload, md)


if __name__ == "__main__":
    main()
