"""Learning per sample in float32 and bfloat16 (``policy.train_precision``): the ``state`` preset from
scratch, the same seeds, the two precisions side by side.

Inputs (committed): each run's ``progress.jsonl`` in ``experiments/precision/state-s{SEED}-{PRECISION}``
(``dronerace train --config state --seed SEED run.iterations=200 run.torch_threads=1
policy.train_precision=PRECISION``) and the deterministic success of its last checkpoints on 256 fresh
segments, ``results/prec_s{SEED}_{PRECISION}.json`` (``benchmarks/train.py --curve RUN --every 2
--name prec_s{SEED}_{PRECISION}``). Writes results/precision.json, results/precision.png and the
precision section of BENCHMARKS.md: rollout success (the stochastic policy on each iteration's new
segments) every 20 iterations, deterministic success at the last checkpoints, and s per iteration.

    .venv/bin/python benchmarks/precision.py
"""

from __future__ import annotations

import json
import statistics

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from _common import RESULTS, ROOT, write_results  # noqa: E402

RUNS = ROOT / "experiments" / "precision"
PRECISIONS = ("float32", "bfloat16")
EVERY = 20


def load(seed: int, precision: str) -> dict | None:
    log = RUNS / f"state-s{seed}-{precision}" / "progress.jsonl"
    if not log.is_file():
        return None
    lines = [json.loads(x) for x in log.read_text().splitlines()]
    curve = json.loads((RESULTS / f"prec_s{seed}_{precision}.json").read_text())
    return {"seed": seed, "precision": precision,
            "iteration": [x["iteration"] for x in lines],
            "rollout_success": [x.get("Train/first_episode_finish", 0.0) for x in lines],
            "s_per_iteration": statistics.median(x["Perf/collection_time"] + x["Perf/learning_time"] for x in lines),
            "checkpoints": [{"iteration": p["iteration"], "success": p["success"]} for p in curve["points"]]}


def main() -> None:
    runs = [r for s in (0, 1, 2) for p in PRECISIONS if (r := load(s, p)) is not None]
    fig, ax = plt.subplots(figsize=(7, 4))
    for r in runs:
        ax.plot(r["iteration"], r["rollout_success"], ("-" if r["precision"] == "float32" else "--"),
                label=f"seed {r['seed']}, {r['precision']}")
    ax.set_xlabel("iteration (40,960 samples each)")
    ax.set_ylabel("rollout success")
    ax.set_title("state preset from scratch: float32 vs bfloat16 trunk")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(RESULTS / "precision.png", dpi=120)
    marks = list(range(EVERY, max(len(r["iteration"]) for r in runs) + 1, EVERY))
    head = "| seed | precision | " + " | ".join(f"it {m}" for m in marks) + " | deterministic success | s/it |"
    rows = [head, "|" + "---|" * (len(marks) + 4)]
    for r in runs:
        cells = [f"{100 * r['rollout_success'][m - 1]:.0f} %" if m <= len(r["rollout_success"]) else "-"
                 for m in marks]
        det = ", ".join(f"{100 * c['success']:.0f} % @ {c['iteration']}" for c in r["checkpoints"])
        rows.append(f"| {r['seed']} | {r['precision']} | " + " | ".join(cells) + f" | {det} | {r['s_per_iteration']:.1f} |")
    md = ("## precision\n\nLearning per sample with the trunk in float32 and in bfloat16 (`policy.train_precision`): "
          "the `state` preset from scratch, 256 envs x 160 steps per iteration, 1 torch thread, the same seed for both "
          "precisions; rollout success = the stochastic policy's first episodes on each iteration's new segments; "
          "deterministic success = the checkpoint on 256 fresh segments (benchmarks/train.py --curve). The runs shared "
          "the 2-core AMD EPYC with each other and with other agents' jobs (load 5-12), so s/it compares the two "
          "precisions only within a seed. Plot: results/precision.png. Script: benchmarks/precision.py.\n\n"
          + "\n".join(rows))
    write_results("precision", {"runs": runs}, md)
    print(md)


if __name__ == "__main__":
    main()
