"""Robustness: a property-based fuzzer (hypothesis) over every file format and interface the project
reads, run through the real entry points, with an oracle beyond "no traceback".

Formats (tests/fuzz/formats.py): track YAML, env and train presets, ``key=value`` overrides,
replay ``.npz`` files, checkpoints (``.pt``), run directories (config.yaml, meta.json,
progress.jsonl, checkpoints) on ``train --resume``, command lines of every command, the
Gymnasium envs, and two faults: a full disk (a file-size limit) and a double Ctrl-C. Inputs are
raw text and bytes: duplicate keys, anchors and aliases (billion laughs), merge keys, integers
of thousands of digits, NaN and inf, hostile names (absolute paths, ``../``, NUL, very long),
wrong types, deep nesting, tens of thousands of obstacles, truncated and flipped bytes,
decompression bombs, hostile pickles.

Each case runs in a worker process (tests/fuzz/harness.py) under a memory cap (+2 GiB of address
space) and is judged a defect when it (a) raises anything but a DroneraceError or argparse's
usage exit, (b) is accepted although it breaks a documented rule (tests/fuzz/rules.py: YAML
rules, track schema, config bounds, replay format, finite checkpoints, ...) or refused although
it is valid by construction, (c) runs over its time bound (10 CPU seconds for a loader, 30 for a
command; the machine is shared, so wall time would measure the others' load), prints an error
message over 2,000 characters or more than 1 MiB of output, (d) writes outside the places it may
write (the filesystem of the sandbox is compared before and after), changes an input file, leaves a
partial output file; or runs a pickle's payload.

    nice -n 10 .venv/bin/python benchmarks/robustness.py [--cases 10000] [--budget-min 15] [--formats a,b]

``--against LABEL`` with ``PYTHONPATH=<checkout>/src`` judges another checkout (the oracle's
validation: the code before the fixes of the issue's 20 defects); each run is kept under its
label in benchmarks/results/robustness.json and the BENCHMARKS.md section shows all of them.
The 1e9-step physics soak is `benchmarks/soak.py` (its own section).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
from _common import RESULTS, machine_info, write_results  # noqa: E402
from fuzz import formats  # noqa: E402
from fuzz.campaign import Tally, campaign  # noqa: E402
from fuzz.harness import Case, Runner, Verdict  # noqa: E402
from fuzz.issue36 import CLASSES, classify  # noqa: E402

TODAY = "today"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000, help="cases per format (default 10000)")
    parser.add_argument("--budget-min", type=float, default=15.0, help="wall minutes per format at most (default 15)")
    parser.add_argument("--formats", default=",".join(formats.FORMATS), help="comma-separated formats")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--against", default=TODAY, help="label of the checkout under test (default: today)")
    args = parser.parse_args()
    import dronerace

    source = str(Path(dronerace.__file__).resolve().parent.parent)
    root = Path(tempfile.mkdtemp(prefix="drfuzz-"))
    (root / "canary").mkdir()
    (root / "canary" / "victim.png").write_bytes(b"not to be overwritten")
    (root / "canary" / "victim.yaml").write_text("name: victim\n")
    runner = Runner(root)
    state, answer = runner.call("templates", None, 600)
    if state != "ok":
        raise SystemExit(f"the worker could not make the templates ({state}: {answer})")
    templates = formats.Templates(root=str(root), **answer)
    try:
        for fmt in args.formats.split(","):
            found: dict[int, str] = {}

            def on_case(tally: Tally, case: Case, verdict: Verdict, fmt: str = fmt, found: dict = found) -> None:
                for c in (classify(case, verdict) or [0]) if verdict.defects else []:
                    found.setdefault(c, verdict.detail[:1500])
                if any(tally.defects[kind] == 1 for kind in verdict.defects):  # the first of its kind
                    print(f"  {fmt}: defect {verdict.defects}: {verdict.detail[:2000]}", flush=True)
                if tally.cases % 500 == 0:
                    print(f"  {fmt}: {tally.cases} cases, {tally.defective} defective", flush=True)

            load = os.getloadavg()[0]
            tally = campaign(fmt, formats.FORMATS[fmt](templates), runner, args.cases, args.seed,
                             args.budget_min * 60, on_case)
            row = _row(tally, found) | {"load_1min_before": load, "load_1min_after": os.getloadavg()[0],
                                        "date": time.strftime("%Y-%m-%d %H:%M"), "commit": _commit(source)}
            print(json.dumps({k: v for k, v in row.items() if k != "first"}), flush=True)
            print(_save(args, source, row))  # after each format: a later crash keeps it
    finally:
        runner.close()
        shutil.rmtree(root, ignore_errors=True)


def _commit(source: str) -> str:
    """The short commit of the checkout whose code is under test ("" outside a git checkout)."""
    out = subprocess.run(["git", "-C", source, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return out.stdout.strip() if out.returncode == 0 else ""


def _save(args: argparse.Namespace, source: str, row: dict) -> Path:
    """Put ``row`` (one format) into the run ``args.against`` of the result file (the run's other
    formats are kept) and rewrite the BENCHMARKS.md section."""
    path = RESULTS / "robustness.json"
    payload = {"runs": (json.loads(path.read_text()) if path.exists() else {}).get("runs", {})}
    rows = [r for r in payload["runs"].get(args.against, {}).get("formats", []) if r["format"] != row["format"]]
    rows = sorted([*rows, row], key=lambda r: list(formats.FORMATS).index(r["format"]))
    payload["runs"][args.against] = {
        "label": args.against, "source": source, "machine": machine_info("cpu"), "seed": args.seed,
        "cases_per_format": args.cases, "budget_min_per_format": args.budget_min,
        "hypothesis": metadata.version("hypothesis"), "wall_s": sum(r["wall_s"] for r in rows), "formats": rows,
        "issue_classes_found": sorted({c for r in rows for c in r["issue_classes"]}),
        "new_defects": next((r["new_defect"] for r in rows if r.get("new_defect")), None)}
    return write_results("robustness", payload, markdown(payload))


def _row(tally: Tally, found: dict[int, str]) -> dict:
    return {"format": tally.format, "cases": tally.cases, "accepted": tally.status["accepted"],
            "refused": tally.status["refused"], "defective_cases": tally.defective, "defects": dict(tally.defects),
            "entries": dict(tally.entries), "wall_s": round(tally.wall_s, 1), "case_s": round(tally.case_s, 1),
            "stopped": tally.stopped, "issue_classes": sorted(c for c in found if c),
            "new_defect": found.get(0), "first": tally.first}


def _minutes(budget: float | str) -> str:
    """A run's per-format budget: minutes, or a range of them for a run merged from several."""
    return f"{budget:g}" if isinstance(budget, (int, float)) else str(budget)


def markdown(payload: dict) -> str:
    """The BENCHMARKS.md section, from the result file."""
    lines = ["## robustness", "",
             "`benchmarks/robustness.py` (hypothesis; tests/fuzz/): hostile raw inputs for every format the project "
             "reads, through the real entry points (loaders, and for a sample the commands `track show`, `eval "
             "--quick`, `export`, `replay`, `train` for one tiny iteration, `train --resume`), each case in a worker "
             "under a memory cap (+2 GiB). A **defect** is (a) any exception but a DroneraceError or a usage exit, "
             "(b) an accepted input that breaks a documented rule (YAML: no duplicate keys, anchors, aliases, merge "
             "keys or integers over 4300 digits; the track schema; config bounds; the replay format; finite "
             "checkpoints; `--config`/`--run-dir` refused with `--resume`, ...) or a refusal of an input valid by "
             "construction, (c) over 10 CPU s (loader) or 30 CPU s (command), an error message over 2,000 characters or "
             "over 1 MiB of output, (d) a write outside the named output, a changed input file, a partial output "
             "file (a full disk), a pickle's payload that ran. The physics soak: section soak (benchmarks/soak.py).",
             ""]
    for label, run in payload["runs"].items():
        m = run["machine"]
        title = "today's code" if label == TODAY else f"`{label}` (PYTHONPATH={run['source']})"
        loads = [x for r in run["formats"] for x in (r["load_1min_before"], r["load_1min_after"])]
        lines += [f"**{title}**: {sum(r['cases'] for r in run['formats'])} cases in {run['wall_s'] / 60:.0f} min on "
                  f"{m['cpu']} ({m['cores']} cores, shared with other work: 1-min load {min(loads):.1f}-"
                  f"{max(loads):.1f}), torch {m['torch']}, python {m['python']}, hypothesis {run['hypothesis']}; "
                  f"seed {run['seed']}, at most {run['cases_per_format']} cases or {_minutes(run['budget_min_per_format'])} "
                  "min per format.", "",
                  "| format | cases | accepted | refused | defective cases | defect kinds | cases/s | date | note |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in run["formats"]:
            kinds = ", ".join(f"{k} {n}" for k, n in sorted(r["defects"].items())) or "-"
            rate = r["cases"] / r["wall_s"] if r["wall_s"] else 0
            # a row merged from runs in parallel (seeds) says so in its own note
            note = r.get("note") or ("" if r["stopped"] == "all cases ran" else r["stopped"])
            lines.append(f"| {r['format']} | {r['cases']} | {r['accepted']} | {r['refused']} | "
                         f"{r['defective_cases']} | {kinds} | {rate:.1f} | {r['date']}"
                         f"{' at ' + r['commit'] if r.get('commit') else ''} | {note} |")
        found = run["issue_classes_found"]
        if label != TODAY or found:
            lines += ["", f"Defect classes of the issue found: **{len(found)} of {len(CLASSES)}**"
                      + (": " + "; ".join(f"{c}. {CLASSES[c]}" for c in found) if found else "") + "."]
            missed = [c for c in CLASSES if c not in found]
            if missed:
                lines.append("Not found: " + "; ".join(f"{c}. {CLASSES[c]}" for c in missed) + ".")
        if run.get("new_defects"):
            lines.append(f"Defects outside the issue's classes, first one: `{run['new_defects'][:300]}`")
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
