"""The results tables of README.md and policies/README.md, generated from the committed result files.

    .venv/bin/python scripts/results_tables.py           # rewrite the tables in place
    .venv/bin/python scripts/results_tables.py --check   # exit 1 if a committed table differs

Every number in a table comes from one of the files in :data:`SOURCES` (the ``summary.json`` of a
``dronerace eval`` run, a training run's ``progress.jsonl``, a ``benchmarks/`` result), except the
paper's column, quoted from the paper (:data:`PAPER`), and the project's goals (:data:`GOALS`). A
table sits between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->`` markers;
``tests/test_results_tables.py`` fails when a committed table is not what this script writes.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
SOURCES = {
    "shipped_levels": "policies/eval/shipped-levels.json",
    "shipped_levels_seed1": "policies/eval/shipped-levels-seed1.json",
    "shipped_levels_seed2": "policies/eval/shipped-levels-seed2.json",
    "shipped_tracks": "policies/eval/shipped-tracks.json",
    "shipped_hard": "policies/eval/shipped-hard.json",
    "shipped_hard_seed1": "policies/eval/shipped-hard-seed1.json",
    "shipped_hard_seed2": "policies/eval/shipped-hard-seed2.json",
    "scripted_levels": "policies/eval/scripted-levels.json",
    "scripted_tracks": "policies/eval/scripted-tracks.json",
    "scripted_hard": "policies/eval/scripted-hard.json",
    "stage1": "benchmarks/results/train_curve.json",  # the `state --seed 0` run (stage 1)
    "shipped_hard_mirror": "policies/eval/shipped-hard-mirror.json",
    "shipped_hard_gates_only": "policies/eval/shipped-hard-gates-only.json",
    "shipped_hard_gates_only_mirror": "policies/eval/shipped-hard-gates-only-mirror.json",
    **{f"{who}_structured_seed{s}": f"policies/eval/{who}-structured-seed{s}.json"
       for who in ("shipped", "scripted") for s in (0, 1, 2)},
}
"""Name -> repo-relative result file."""
STAGES = (  # stage, preset, what it learns, progress log and resolved config of the run (None: stage 1, see
    # SOURCES["stage1"]), processes
    (1, "state --seed 0", "gate racing from the state alone, obstacle-free segments", None, None, 1),
    (2, "depth_structured", "to see and avoid obstacles: level-4 worlds, density curriculum; the structured "
     "segment kinds on half the tracks, depth rendered at 4x",
     "policies/two_process/depth_structured.progress.jsonl",
     "src/dronerace/data/policies/depth_structured.config.yaml", 2),
    (3, "depth_long_structured", "to keep racing after two gates: 6-waypoint segments",
     "policies/two_process/depth_long_structured.progress.jsonl",
     "src/dronerace/data/policies/depth_long_structured.config.yaml", 2),
    (4, "depth_union_wide_structured", "obstacles beside, behind and between gates, tight segments, the "
     "ground near the gates; trunk widened to 512-256-128-64",
     "policies/two_process/depth_union_wide_structured.progress.jsonl",
     "src/dronerace/data/policies/depth_union_wide_structured.config.yaml", 2),
    (5, "depth_union_wide_structured_dense", "denser worlds, the kinds on a quarter of the tracks; "
     "the shipped policy is the weight interpolation of stages 4 and 5",
     "policies/two_process/depth_union_wide_structured_dense.progress.jsonl",
     "src/dronerace/data/policies/depth_union_wide_structured_dense.config.yaml", 2),
)
"""The shipped chain (scripts/train_shipped.sh: stage 1 on one process, stages 2-5 on RANKS=2)."""
PAPER = {  # /work/shared/paper/obstacle-aware-drone-racing.tex
    "level-1": "0.90",  # Sec. "Random tracks": "The success rate starts at 0.9 for level 1"
    "level-2": "—",
    "level-3": "—",
    "level-4": "≈ 0.40",  # "... reaching around 0.4 by level 4"
    "hard": "< 0.01",  # Sec. "Hard tracks": "lowering success rates to below 0.01"
    "free": "finishes",  # Fig. test_no_obst: the obstacle-free named tracks, success per track
    "obstacles": "low (no number given)",  # "the success rates are low" (kebab and circle with obstacles)
    "speed": "up to 70 km/h",  # abstract
    "compute": "≈ 50 h wall clock on a GPU (≈ 5.2e8 env steps)",  # Sec. "Training": "about 50 wall-clock hours"
}
GOALS = {  # the project's goals (must, stretch); None: no goal
    "level-1": (0.90, 0.95),
    "level-4": (0.40, 0.60),
    "hard": (0.10, 0.30),
    "free": (0.95, 1.00),  # each obstacle-free named track
    "obstacles": (None, 0.5),  # each named track with obstacles: reported / stretch
    "speed": (50.0, 70.0),  # km/h on a successful lap
    "compute": (180.0, 90.0),  # minutes, at most
    "structured": (0.80, 0.95),  # each structured track, pooled over spawn seeds 0-2 (issue 34)
}
FREE_TRACKS = ("circle", "kebab", "simple_stick", "turns", "wavy_eight")


def load(name: str) -> dict:
    """The JSON of result file ``name`` (:data:`SOURCES`)."""
    return json.loads((ROOT / SOURCES[name]).read_text())


def cases(summary: dict) -> dict[str, dict]:
    """Case name -> case of a ``summary.json``."""
    return {c["case"]: c for c in summary["cases"]}


def progress_end(log: str) -> dict:
    """The last line of a training run's ``progress.jsonl``."""
    lines = (ROOT / log).read_text().splitlines()
    return json.loads(lines[-1])


def stage_compute() -> list[dict]:
    """Per stage of the shipped chain: iterations, wall minutes, samples (from the run's own files)."""
    rows = []
    for stage, preset, what, log, config, ranks in STAGES:
        if log is None:
            end = load("stage1")["points"][-1]
            it, wall_s, samples = end["iteration"], end["wall_s"], end["samples"]
        else:
            end = progress_end(log)
            cfg = yaml.safe_load((ROOT / config).read_text())
            it, wall_s = end["iteration"], end["wall_s"]
            samples = it * cfg["num_envs"] * ranks * cfg["ppo"]["num_steps_per_env"]
        rows.append({"stage": stage, "preset": preset, "what": what, "ranks": ranks, "iterations": it,
                     "minutes": wall_s / 60.0, "samples": samples})
    return rows


def results_table() -> str:
    """Paper vs shipped vs scripted baseline, with the goals (README.md and policies/README.md)."""
    lv, tr, hd = cases(load("shipped_levels")), cases(load("shipped_tracks")), load("shipped_hard")
    sc_lv, sc_tr = cases(load("scripted_levels")), cases(load("scripted_tracks"))
    sc_rate = {t: c["success"]["rate"] for t, c in sc_tr.items()}
    sc_pool = load("scripted_hard")["pools"][0]["success"]
    level_seeds = [lv] + [cases(load(f"shipped_levels_seed{s}")) for s in (1, 2)]
    rows = []
    for lvl in (1, 2, 3, 4):
        key = f"level-{lvl}"
        per_seed = [s[key]["success"] for s in level_seeds]
        rate = sum(p["successes"] for p in per_seed) / sum(p["trials"] for p in per_seed)
        each = ", ".join(f"{p['rate']:.2f}" for p in per_seed)
        shipped = f"**{rate:.2f}** (seeds 0, 1, 2: {each})"
        rows.append((f"level {lvl} success", PAPER[key], shipped, f"{sc_lv[key]['success']['rate']:.2f}",
                     _goal(key, rate)))
    pool = hd["pools"][0]["success"]
    by_track = ", ".join(f"{c['case']} {c['success']['successes']}" for c in hd["cases"] if c["success"]["successes"])
    seeds = " and ".join(str(load(f"shipped_hard_seed{s}")["pools"][0]["success"]["successes"]) for s in (1, 2))
    rows.append(("hard tracks, pooled", PAPER["hard"],
                 f"**{pool['rate']:.2f}** ({pool['successes']} of {pool['trials']}: {by_track}; "
                 f"spawn seeds 1 and 2: {seeds} of {pool['trials']})",
                 f"{sc_pool['rate']:.2f} ({sc_pool['successes']} of {sc_pool['trials']})", _goal("hard", pool["rate"])))
    free = [tr[t]["success"]["rate"] for t in FREE_TRACKS]
    must, stretch = GOALS["free"]
    rows.append(("obstacle-free named tracks", PAPER["free"], ", ".join(f"{t} {r:.2f}" for t, r in zip(FREE_TRACKS, free)),
                 _range([sc_rate[t] for t in FREE_TRACKS]),
                 f"≥ {must:.2f} each / {stretch:.2f} — must met on {sum(r >= must for r in free)} of {len(free)}, "
                 f"stretch on {sum(r >= stretch for r in free)}"))
    obst = [f"{t}_obstacles" for t in FREE_TRACKS if f"{t}_obstacles" in tr]
    rates = [tr[t]["success"]["rate"] for t in obst]
    stretch = GOALS["obstacles"][1]
    rows.append(("named tracks with obstacles", PAPER["obstacles"],
                 ", ".join(f"{t} {r:.2f}" for t, r in zip(obst, rates)), _range([sc_rate[t] for t in obst]),
                 f"reported / ≥ {stretch} each — met on {sum(r >= stretch for r in rates)} of {len(rates)}"))
    rows.append(structured_row())
    speeds = [c["top_speed_kmh"] for c in tr.values()]
    rows.append(("top speed: the fastest moment of any episode, crashes included", PAPER["speed"],
                 f"level 1: {lv['level-1']['top_speed_kmh']:.0f} km/h; named tracks: "
                 f"{min(speeds):.0f}–{max(speeds):.0f} km/h",
                 f"{max(c['top_speed_kmh'] for c in sc_lv.values()):.1f} km/h (levels)",
                 f"≥ {GOALS['speed'][0]:.0f} / ≥ {GOALS['speed'][1]:.0f} km/h on a successful lap — "
                 "not measured (this metric includes crashes)"))
    stages = stage_compute()
    total = sum(s["minutes"] for s in stages)
    parts = " + ".join(f"{s['minutes']:.1f}" for s in stages)
    must, stretch = GOALS["compute"]
    rows.append(("training compute", PAPER["compute"],
                 f"**{total:.1f} min** on 2 CPU cores ({parts}; "
                 f"{sum(s['samples'] for s in stages) / 1e6:.1f} M samples)", "—",
                 f"≤ {must / 60:.0f} h / ≤ {stretch / 60:.1f} h — must {_met(total <= must)}, "
                 f"stretch {_met(total <= stretch)}"))
    head = ("benchmark", "paper's policy", "**dronerace shipped**", "scripted baseline", "goal (must / stretch)")
    return _markdown(head, rows)


def structured_row() -> tuple[str, ...]:
    """The structured suite's tracks, each pooled over the spawn seeds 0, 1 and 2."""
    shipped, scripted = (_structured_rates(who) for who in ("shipped", "scripted"))
    must, stretch = GOALS["structured"]
    per = cases(load("shipped_structured_seed0"))[next(iter(shipped))]["success"]["trials"]
    return (f"structured tracks ({per} episodes x spawn seeds 0-2 each)", "—",
            ", ".join(f"{t} {r:.2f}" for t, r in shipped.items()),
            ", ".join(f"{t} {r:.2f}" for t, r in scripted.items()),
            f"≥ {must:.2f} each / ≥ {stretch:.2f} — must met on {sum(r >= must for r in shipped.values())} of "
            f"{len(shipped)}, stretch on {sum(r >= stretch for r in shipped.values())}")


def _structured_rates(who: str) -> dict[str, float]:
    """track -> success rate of ``who`` (shipped, scripted) on the structured suite, seeds 0-2 pooled."""
    runs = [cases(load(f"{who}_structured_seed{s}")) for s in (0, 1, 2)]
    return {t: sum(r[t]["success"]["successes"] for r in runs) / sum(r[t]["success"]["trials"] for r in runs)
            for t in runs[0]}


def compute_table() -> str:
    """The shipped chain's stages with their iterations, samples and wall time (policies/README.md)."""
    rows = [(str(s["stage"]), f"`{s['preset']}`", s["what"], str(s["ranks"]), str(s["iterations"]),
             f"{s['samples'] / 1e6:.1f} M", f"{s['minutes']:.1f} min") for s in stage_compute()]
    total = stage_compute()
    rows.append(("", "", "**all stages**", "", "", f"{sum(s['samples'] for s in total) / 1e6:.1f} M",
                 f"**{sum(s['minutes'] for s in total):.1f} min**"))
    return _markdown(("stage", "preset", "what it learns", "processes", "iterations", "samples", "wall"), rows)


def endings_table() -> str:
    """How the shipped policy's episodes end, per case (policies/README.md, failure modes)."""
    groups = ("gate", "tree", "wall", "orbit", "track", "ground")
    rows = []
    for name in ("shipped_levels", "shipped_tracks", "shipped_hard"):
        for c in load(name)["cases"]:
            t, w = c["terminations"], c["crash_with"]
            if name == "shipped_hard" and c["case"] in cases(load("shipped_tracks")):
                continue  # wavy_eight_obstacles is in both suites, the same episodes
            if t["finished"] == c["episodes"]:
                continue
            rows.append((c["case"], str(c["episodes"]), str(t["finished"]), str(t["timeout"] + t["out_of_bounds"]),
                         *(str(w[g]) if w[g] else "" for g in groups)))
    head = ("case", "episodes", "finished", "timeout / out of bounds", "crash: gate bar", "tree", "wall",
            "orbit shape", "track obstacle", "ground")
    return _markdown(head, rows)


def hard_table() -> str:
    """The shipped policy's hard tracks with and without their obstacles, and mirrored (y -> -y)."""
    cols = ("shipped_hard", "shipped_hard_mirror", "shipped_hard_gates_only", "shipped_hard_gates_only_mirror")
    found = [{c["case"].split("-")[0]: c["success"] for c in load(name)["cases"]} for name in cols]
    rows = [(f"`{track}`", *(f"{f[track]['successes']} of {f[track]['trials']}" for f in found))
            for track in found[0]]
    head = ("hard track", "with obstacles", "mirrored", "gates only (`--without-obstacles`)", "gates only, mirrored")
    return _markdown(head, rows)


TABLES: dict[str, dict[str, Callable[[], str]]] = {
    "README.md": {"results": results_table},
    "policies/README.md": {"results": results_table, "compute": compute_table, "endings": endings_table,
                           "hard": hard_table},
}
"""File -> marker name -> the function that writes its table."""


def render(path: str, text: str) -> str:
    """``text`` (the file at ``path``) with every table of :data:`TABLES` rewritten."""
    for name, make in TABLES[path].items():
        begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
        head, sep, rest = text.partition(begin)
        _, sep2, tail = rest.partition(end)
        if not sep or not sep2:
            raise SystemExit(f"{path}: no {begin} ... {end} markers")
        text = f"{head}{begin}\n<!-- generated by scripts/results_tables.py from {_sources(make)}; do not edit -->\n{make()}{end}{tail}"
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if a committed table differs")
    args = parser.parse_args(argv)
    stale = []
    for path in TABLES:
        old = (ROOT / path).read_text()
        new = render(path, old)
        if new != old:
            stale.append(path)
            if not args.check:
                (ROOT / path).write_text(new)
    if args.check and stale:
        print(f"stale results tables in {', '.join(stale)}: run scripts/results_tables.py", file=sys.stderr)
        return 1
    print(f"{'rewrote' if stale else 'up to date:'} {', '.join(stale) or ', '.join(TABLES)}")
    return 0


def _sources(make: Callable[[], str]) -> str:
    if make is results_table:
        return "policies/eval/, benchmarks/results/eval.json, train_curve.json and the stages' progress logs"
    if make is compute_table:
        return "benchmarks/results/train_curve.json and policies/two_process/*.progress.jsonl"
    if make is hard_table:
        return "policies/eval/shipped-hard*.json"
    return "policies/eval/shipped-{levels,tracks,hard}.json"


def _goal(key: str, value: float) -> str:
    if key not in GOALS:
        return "—"
    must, stretch = GOALS[key]
    return f"≥ {must:.2f} / ≥ {stretch:.2f} — must {_met(value >= must)}, stretch {_met(value >= stretch)}"


def _met(ok: bool) -> str:
    return "met" if ok else "missed"


def _range(values: list[float]) -> str:
    lo, hi = min(values), max(values)
    return f"{lo:.2f}" if lo == hi else f"{lo:.2f}–{hi:.2f}"


def _markdown(head: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
