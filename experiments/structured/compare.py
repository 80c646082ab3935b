"""The structured segment kinds against the shipped chain, stage by stage (issue 34).

Pools evaluation summaries (``dronerace eval ... --seed N --out DIR``: DIR/summary.json, copied
to ``eval/NAME-SUITE-sN.json``, each holding its own seed) of each policy over their seeds, per
case and per suite: successes / trials. Two tables, each between its markers in docs/tracks.md
(rewritten in place): ``structured_stage2`` (stage 2 with and without the kinds) and
``structured_stage4`` (the previous release against stage 4 of the chain with the kinds, from
``eval_chain.sh``, its stage 5, stage 4 resumed for 120 more iterations and the interpolation of
stages 4 and 5 that ships; the previous release's summaries are experiments/eval/release-*, its
level 4 at seeds 1-2 from here). Writes
``compare.json`` next to this file.

    python experiments/structured/compare.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

HERE = Path(__file__).parent
ROOT = HERE.parent.parent
DOC = ROOT / "docs" / "tracks.md"
sys.path.insert(0, str(ROOT / "scripts"))
from sb3_curves import replace_block  # noqa: E402

EVAL = HERE / "eval"
RELEASE = [*(ROOT / "experiments" / "eval" / f"release-depth_union_wide-{s}.json" for s in
             ("structured-seed0", "structured-seed1", "structured-seed2", "hard", "hard-seed1", "hard-seed2",
              "levels", "tracks")),
           *EVAL.glob("release-levels-s*.json")]
TABLES = {
    "structured_stage2": {"stage 2 (previous release, `shipped:depth`)": sorted(EVAL.glob("stage2-*.json")),
                          "stage 2 with kinds (`depth_structured`)": sorted(EVAL.glob("structured2-*.json"))},
    "structured_stage4": {"previous release (`depth_union_wide`)": sorted(RELEASE),
                          "stage 4 with kinds (`depth_union_wide_structured`)":
                              sorted(EVAL.glob("structured4-*.json")),
                          "stage 5: denser, kinds halved (`depth_union_wide_structured_dense`)":
                              sorted(EVAL.glob("structured5-*.json")),
                          "stage 4 resumed to 390 iterations (`train_chain.sh RUNS 4+`)":
                              sorted(EVAL.glob("structured4long-*.json")),
                          "stages 4 and 5 interpolated at 0.5 (`shipped` since 2026-12-25)":
                              sorted(EVAL.glob("soup45-*.json"))},
}
POOLED = ("structured", "hard")
"""Suites whose cases also pool into one row."""


def pooled(summaries: list[Path]) -> dict[str, dict]:
    """case (and ``SUITE, pooled`` for :data:`POOLED`) -> {"successes", "trials", "rate", "seeds"}."""
    out: dict[str, dict] = {}
    counted: set[tuple[str, int]] = set()  # (case, seed): a track in two suites (tracks, hard) counts once
    for path in summaries:
        summary = json.loads(path.read_text())
        for case in summary["cases"]:
            if (case["case"], summary["seed"]) in counted:
                continue
            counted.add((case["case"], summary["seed"]))
            keys = [case["case"]] + ([f"{summary['suite']}, pooled"] if summary["suite"] in POOLED else [])
            for key in keys:
                row = out.setdefault(key, {"successes": 0, "trials": 0, "seeds": []})
                row["successes"] += case["success"]["successes"]
                row["trials"] += case["success"]["trials"]
                row["seeds"] = sorted({*row["seeds"], summary["seed"]})
    for row in out.values():
        row["rate"] = row["successes"] / row["trials"]
    return out


def table(result: dict[str, dict[str, dict]]) -> str:
    """The markdown table of one comparison: a row per case, a column per policy (seeds pooled)."""
    cases = sorted({c for rows in result.values() for c in rows})
    lines = ["| case | " + " | ".join(result) + " |", "|---|" + "---|" * len(result)]
    for c in cases:
        cells = [f"{r[c]['rate']:.2f} ({r[c]['successes']}/{r[c]['trials']}; seeds "
                 f"{','.join(map(str, r[c]['seeds']))})" if c in r else "–" for r in result.values()]
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    result = {name: {label: pooled(files) for label, files in policies.items()}
              for name, policies in TABLES.items()}
    (HERE / "compare.json").write_text(json.dumps(result, indent=1) + "\n")
    text = DOC.read_text()
    for name, rows in result.items():
        text = replace_block(text, name, table(rows), DOC)
        print(f"{name}:\n{table(rows)}\n")
    DOC.write_text(text)


if __name__ == "__main__":
    main()
