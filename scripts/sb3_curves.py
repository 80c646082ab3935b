"""The Stable-Baselines3 example's results (examples/sb3_ppo.py), generated from its runs' logs.

    .venv/bin/python scripts/sb3_curves.py experiments/sb3/seed0 experiments/sb3/seed1 experiments/sb3/seed2 \
        --before experiments/sb3/clipped_value/seed0 ... --before-label "3d6cb5a (clipped value)"

Each run directory holds what the example writes: ``curve.jsonl`` (one line per rollout: env steps,
the rollout's finish share, mean return and length) and ``result.json`` (the deterministic policy on
256 fresh segments). ``--before`` adds the runs of an earlier version of the example, labelled
``--before-label`` in the table and dashed in the figure. Writes :data:`RESULT` (per run: the result and the curve's milestones),
:data:`FIGURE` (rollout success and mean return vs env steps, one line per seed) and the
table between ``<!-- sb3_curves:begin -->`` and ``<!-- sb3_curves:end -->`` in :data:`DOC`. No
number in that table is typed by hand.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULT = ROOT / "benchmarks" / "results" / "sb3_state.json"
FIGURE = ROOT / "benchmarks" / "results" / "sb3_state.png"
DOC = ROOT / "docs" / "gymnasium.md"
MARKER = "sb3_curves"
"""The table sits between ``<!-- sb3_curves:begin -->`` and ``<!-- sb3_curves:end -->``."""
MILESTONES = (1e6, 2e6, 4e6, 6e6, 8e6, 10e6, 12.5e6)
"""Env steps at which the table quotes each run's rollout success."""
SMOOTH = 5
"""Rollouts averaged (trailing) for the milestones and the figure: one rollout's share is noisy."""


def read_run(run: Path, example: str) -> dict:
    """A run directory's ``result.json`` and ``curve.jsonl`` (rows in order of env steps), labelled
    with the version of the example that ran (``example``)."""
    rows = [json.loads(line) for line in (run / "curve.jsonl").read_text().splitlines() if line.strip()]
    return {"dir": str(run), "example": example, "result": json.loads((run / "result.json").read_text()),
            "curve": rows}


def smoothed(rows: list[dict], key: str) -> list[float | None]:
    """``key`` averaged over the trailing :data:`SMOOTH` rollouts, weighted by their episodes."""
    out: list[float | None] = []
    for i in range(len(rows)):
        window = [r for r in rows[max(0, i - SMOOTH + 1):i + 1] if r[key] is not None]
        episodes = sum(r["episodes"] for r in window)
        out.append(sum(r[key] * r["episodes"] for r in window) / episodes if episodes else None)
    return out


def at_steps(rows: list[dict], key: str, steps: float) -> float | None:
    """The smoothed ``key`` of the last rollout that ended at or before ``steps`` env steps."""
    values = smoothed(rows, key)
    before = [i for i, r in enumerate(rows) if r["env_steps"] <= steps]
    return values[before[-1]] if before else None


def first_reaching(rows: list[dict], share: float) -> int | None:
    """Env steps at which the smoothed rollout success first reaches ``share`` (None: never)."""
    for row, value in zip(rows, smoothed(rows, "success")):
        if value is not None and value >= share:
            return row["env_steps"]
    return None


def summary(runs: list[dict]) -> dict:
    """The result file: per run its example version, its result and the milestones of its curve (the
    curves stay in the runs' ``curve.jsonl``)."""
    return {"source": "examples/sb3_ppo.py runs; written by scripts/sb3_curves.py", "smooth_rollouts": SMOOTH,
            "runs": [{"dir": run["dir"], "example": run["example"], **run["result"],
                      "rollout_success_at": {f"{s / 1e6:g}M": at_steps(run["curve"], "success", s)
                                             for s in MILESTONES},
                      "steps_to_rollout_success": {f"{p:g}": first_reaching(run["curve"], p)
                                                   for p in (0.1, 0.5, 0.8)}} for run in runs]}


def pct(value: float | None) -> str:
    return "—" if value is None else f"{100 * value:.0f} %"


def steps_m(value: int | None) -> str:
    return "never" if value is None else f"{value / 1e6:.1f} M"


def table(data: dict) -> str:
    """The markdown table of :func:`summary`: success on fresh segments, then rollout success milestones."""
    runs = data["runs"]
    head = ["example", "seed", "env steps", "success / crash / time-out (256 fresh segments)",
            "rollout success 10 % / 50 % / 80 % at", *(f"{s / 1e6:g} M" for s in MILESTONES)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for run in runs:
        reach = run["steps_to_rollout_success"]
        cells = [run["example"], str(run["seed"]), f"{run['env_steps'] / 1e6:.1f} M",
                 f"**{pct(run['success'])}** / {pct(run['crash'])} / {pct(run['timeout'])}",
                 " / ".join(steps_m(reach[p]) for p in ("0.1", "0.5", "0.8")),
                 *(pct(v) for v in run["rollout_success_at"].values())]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def figure(data: dict, curves: list[list[dict]], path: Path) -> None:
    """Rollout success and mean episode return vs env steps, one line per run (earlier versions dashed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_s, ax_r) = plt.subplots(1, 2, figsize=(10, 3.6))
    now = data["runs"][0]["example"]
    for run, rows in zip(data["runs"], curves):
        steps = [r["env_steps"] / 1e6 for r in rows]
        style = {"color": f"C{run['seed']}", "ls": "-" if run["example"] == now else "--"}
        name = f"seed {run['seed']}" + ("" if run["example"] == now else f", {run['example']}")
        ax_s.plot(steps, [None if v is None else 100 * v for v in smoothed(rows, "success")],
                  label=f"{name}: {pct(run['success'])} on fresh segments", **style)
        ax_r.plot(steps, smoothed(rows, "return_mean"), label=name, **style)
    ax_s.axhline(80, color="grey", lw=0.8, ls="--")
    ax_s.set(xlabel="env steps (M)", ylabel="rollout success (%)", ylim=(0, 100),
             title=f"success of the episodes ended per rollout ({SMOOTH}-rollout mean)")
    ax_r.set(xlabel="env steps (M)", ylabel="mean episode return", title="mean return of those episodes")
    for ax in (ax_s, ax_r):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ax_s.title.set_fontsize(9)
    ax_r.title.set_fontsize(9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def replace_block(text: str, name: str, block: str, doc: Path = DOC) -> str:
    """``text`` (the file ``doc``) with the lines between ``name``'s begin and end markers replaced by ``block``."""
    pattern = re.compile(rf"(<!-- {name}:begin -->\n)(?:.*?\n)?(<!-- {name}:end -->)", re.S)
    if not pattern.search(text):
        raise SystemExit(f"{doc}: no <!-- {name}:begin --> ... <!-- {name}:end --> markers")
    return pattern.sub(lambda m: m.group(1) + block + "\n" + m.group(2), text)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories of examples/sb3_ppo.py")
    parser.add_argument("--label", default="now", help="the runs' example version, in the table")
    parser.add_argument("--before", nargs="*", type=Path, default=[],
                        help="run directories of an earlier version of the example, for comparison")
    parser.add_argument("--before-label", default="before", help="that version, in the table and figure")
    args = parser.parse_args(argv)
    runs = [read_run(run, args.label) for run in args.runs] + [read_run(run, args.before_label) for run in args.before]
    data = summary(runs)
    RESULT.write_text(json.dumps(data, indent=1) + "\n")
    figure(data, [run["curve"] for run in runs], FIGURE)
    DOC.write_text(replace_block(DOC.read_text(), MARKER, table(data)))
    print(table(data))


if __name__ == "__main__":
    main()
