"""Analytic policy gradients against PPO on the same clock: validation score vs wall time and samples.

Reads the ``validation`` rows (results/validation.json, written by ``benchmarks/validate.py``) of
the warm start (``--start``: a run directory holding the state policy as ``model_000000.pt``) and of
two runs of stage 2 from the same starting point (the state policy): ``depth`` (PPO) and
``depth_analytic`` (the analytic learner), and each run's progress log (wall time and samples per
iteration, ``experiments/analytic/<run>.progress.jsonl``). Writes results/analytic_vs_ppo.json, the
figure results/analytic_vs_ppo.png and the ``analytic_vs_ppo`` section of BENCHMARKS.md.

    .venv/bin/python benchmarks/analytic_vs_ppo.py PPO_RUN ANALYTIC_RUN [--start RUN] [--episodes 128]
"""

from __future__ import annotations

import argparse
import json

from _common import RESULTS, ROOT, write_results

LOGS = ROOT / "experiments" / "analytic"
LEVELS = (0.06, 0.09, 0.20)
"""Validation scores whose first crossing the table reports (time and samples)."""


def rows_of(run: str, episodes: int) -> dict[int, dict]:
    """A run's six-set validation rows of ``episodes`` episodes per set, by iteration."""
    points = json.loads((RESULTS / "validation.json").read_text())["points"]
    return {p["iteration"]: p for p in points if p["run"] == run and p["episodes"] == episodes and p["sets"] == 6}


def curve(run: str, episodes: int, start: dict) -> list[dict]:
    """(iteration, wall min, samples, score) of a run's validated checkpoints after ``start``, the
    validation row of the warm start both runs begin from (iteration 0, no time, no samples)."""
    rows = rows_of(run, episodes)
    log = {}
    for line in (LOGS / f"{run}.progress.jsonl").read_text().splitlines():
        d = json.loads(line)
        log[d["iteration"]] = d
    out = [{"iteration": 0, "wall_min": 0.0, "samples": 0, "score": start["score"], "cpu": start["cpu"]}]
    samples = 0.0
    for it in sorted(log):
        samples += log[it]["Perf/samples_per_s"] * (log[it]["Perf/collection_time"] + log[it]["Perf/learning_time"])
        if it in rows:
            out.append({"iteration": it, "wall_min": log[it]["wall_s"] / 60.0, "samples": round(samples),
                        "score": rows[it]["score"], "cpu": rows[it]["cpu"]})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ppo", help="run name of the PPO stage 2 (its validation rows and progress log)")
    ap.add_argument("analytic", nargs="+", help="run names of analytic-gradient stage-2 runs")
    ap.add_argument("--start", default="state-policy",
                    help="run name of the warm start's validation row (its iteration 0)")
    ap.add_argument("--episodes", type=int, default=128)
    args = ap.parse_args()
    start = rows_of(args.start, args.episodes)[0]
    curves = {run: curve(run, args.episodes, start) for run in (args.ppo, *args.analytic)}

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for name, pts in curves.items():
        axes[0].plot([p["wall_min"] for p in pts], [p["score"] for p in pts], "o-", label=name)
        axes[1].plot([p["samples"] / 1e6 for p in pts], [p["score"] for p in pts], "o-", label=name)
    axes[0].set_xlabel("training wall time, min (2 processes)")
    axes[1].set_xlabel("samples, millions")
    for ax in axes:
        ax.set_ylabel(f"validation score ({args.episodes} episodes per set)")
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(f"stage 2 from the state policy: PPO ({args.ppo}) vs analytic gradients")
    fig.tight_layout()
    png = RESULTS / "analytic_vs_ppo.png"
    fig.savefig(png, dpi=110)

    def first(pts: list[dict], level: float) -> str:
        hit = next((p for p in pts if p["score"] >= level), None)
        return "not reached" if hit is None else f"{hit['wall_min']:.1f} min, {hit['samples'] / 1e6:.1f} M"

    lines = ["## analytic_vs_ppo", "",
             f"`benchmarks/analytic_vs_ppo.py {args.ppo} {' '.join(args.analytic)}`: stage 2 from the state policy "
             f"(`{args.start}`, iteration 0), PPO (`{args.ppo}`) and analytic policy gradients, each on two processes; "
             "the runs' configs and logs are in experiments/analytic/; validation "
             f"score (`benchmarks/validate.py`, six sets, {args.episodes} episodes each) of the checkpoints vs "
             f"the run's wall time and samples ([figure](benchmarks/results/analytic_vs_ppo.png)).", "",
             "| run | iteration | wall min | samples (M) | score |", "|---|---|---|---|---|"]
    for name, pts in curves.items():
        lines += [f"| {name} | {p['iteration']} | {p['wall_min']:.1f} | {p['samples'] / 1e6:.1f} | {p['score']:.3f} |"
                  for p in pts]
    lines += ["", "| run | " + " | ".join(f"score ≥ {lv:.2f}" for lv in LEVELS) + " |",
              "|---|" + "---|" * len(LEVELS)]
    lines += [f"| {name} | " + " | ".join(first(pts, lv) for lv in LEVELS) + " |" for name, pts in curves.items()]
    write_results("analytic_vs_ppo", {"ppo": args.ppo, "analytic": args.analytic, "start": args.start,
                                      "episodes": args.episodes, "curves": curves}, "\n".join(lines))


if __name__ == "__main__":
    main()
