"""Evaluation wall time: ``dronerace eval`` end to end, per case, with the scripted baseline.

Run:  python benchmarks/eval.py [--device cuda] [--quick]

Full: the whole ``all`` suite at paper size (4 levels x 100 tracks x 10 episodes, 100 episodes
on each shipped track), the number behind "the full suite in under an hour". ``--quick``: the
``--quick`` suite (minutes). The scripted pilot flies state-only; a camera policy adds the
depth rendering and the encoder to every step.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import machine_info, write_results  # noqa: E402

from dronerace.app.evaluate import evaluate  # noqa: E402
from dronerace.evaluate import rollout  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()

    per_case: list[tuple[str, int, float, float]] = []
    fly = rollout.fly_case

    def timed(case, *a, **k):  # wall and CPU time of each case's rollout (figures excluded)
        t0, c0 = time.perf_counter(), time.process_time()
        out = fly(case, *a, **k)
        per_case.append((case.name, case.episodes, time.perf_counter() - t0, time.process_time() - c0))
        print(f"{case.name}: {case.episodes} episodes, {per_case[-1][2]:.1f} s wall, "
              f"{per_case[-1][3]:.1f} s CPU, load {os.getloadavg()[0]:.1f}", flush=True)
        return out

    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        import dronerace.app.evaluate as run_mod

        run_mod.fly_case = timed
        t0, c0 = time.perf_counter(), time.process_time()
        run_dir = evaluate("all", "scripted", Path(tmp) / "run", quick=args.quick, device=args.device,
                           progress=False)
        total, cpu = time.perf_counter() - t0, time.process_time() - c0
        summary = json.loads((run_dir / "summary.json").read_text())
    load_after = os.getloadavg()[0]

    info = machine_info(args.device)
    episodes = sum(n for _, n, _, _ in per_case)
    payload = {"machine": info, "quick": args.quick, "total_s": total, "cpu_s": cpu, "episodes": episodes,
               "cases": [{"case": c, "episodes": n, "rollout_s": s, "cpu_s": u} for c, n, s, u in per_case],
               "load_before": load_before, "load_after": load_after,
               "success": {c["case"]: c["success"]["rate"] for c in summary["cases"]}}
    rows = "\n".join(f"| {c} | {n} | {s:.1f} | {u:.1f} | {n / s:.1f} |" for c, n, s, u in per_case)
    loaded = max(load_before, load_after) > 1.5
    md = (f"## eval\n\n`python benchmarks/eval.py{' --quick' if args.quick else ''}`: `dronerace eval "
          f"--suite all{' --quick' if args.quick else ''} --policy scripted` end to end, "
          f"**{total / 60:.1f} min** wall ({cpu / 60:.1f} min CPU of this process) for {episodes} "
          "episodes (rollouts, exact clearances, figures, report); a case flown by two suites runs "
          "once.\n\n"
          "| case | episodes | rollout wall s | rollout CPU s | episodes/s (wall) |\n|---|---|---|---|---|\n"
          + rows +
          f"\n\nMachine: {info['cpu']}, {info['cores']} cores, torch {info['torch']} "
          f"({info['torch_threads']} threads), device {args.device}, {info['date']}; 1-min load average "
          f"{load_before:.2f} before / {load_after:.2f} after" + (" (taken under load: rerun)." if loaded else "."))
    print(md)
    if not args.quick:  # --quick only checks the script
        write_results("eval", payload, md)


if __name__ == "__main__":
    main()
