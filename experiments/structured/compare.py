"""Stage 2 with the structured segment kinds against the shipped chain's stage 2 (issue 34).

Pools the evaluation summaries (``dronerace eval ... --seed N --out DIR``: DIR/summary.json) of
each policy over seeds 0-2, per case: successes / trials. Writes ``compare.json`` next to this
file and prints the markdown table that docs/tracks.md quotes (between ``<!-- structured_stage2:begin -->``
and ``<!-- structured_stage2:end -->``, rewritten in place).

    python experiments/structured/compare.py
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

HERE = Path(__file__).parent
DOC = HERE.parent.parent / "docs" / "tracks.md"
sys.path.insert(0, str(HERE.parent.parent / "scripts"))
from sb3_curves import replace_block  # noqa: E402
POLICIES = {"stage 2 (shipped chain, `shipped:depth`)": "stage2",
            "stage 2 with kinds (`depth_structured`)": "structured2"}
SUITES = ("structured", "hard", "l4")
SEEDS = (0, 1, 2)


def pooled(name: str) -> dict[str, dict]:
    """case -> {"successes", "trials", "rate", "seeds"} pooled over :data:`SEEDS`."""
    out: dict[str, dict] = {}
    for suite in SUITES:
        for seed in SEEDS:
            path = HERE / "eval" / f"{name}-{suite}-s{seed}.json"
            if not path.exists():
                continue
            for case in json.loads(path.read_text())["cases"]:
                row = out.setdefault(case["case"], {"successes": 0, "trials": 0, "seeds": []})
                row["successes"] += case["success"]["successes"]
                row["trials"] += case["success"]["trials"]
                row["seeds"].append(seed)
    for row in out.values():
        row["rate"] = row["successes"] / row["trials"]
    return out


def main() -> None:
    result = {label: pooled(name) for label, name in POLICIES.items()}
    (HERE / "compare.json").write_text(json.dumps(result, indent=1) + "\n")
    cases = sorted({c for rows in result.values() for c in rows})
    labels = list(result)
    lines = ["| case | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for c in cases:
        cells = [f"{r[c]['rate']:.2f} ({r[c]['successes']}/{r[c]['trials']})" if c in r else "–"
                 for r in result.values()]
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    table = "\n".join(lines)
    DOC.write_text(replace_block(DOC.read_text(), "structured_stage2", table, DOC))
    print(table)


if __name__ == "__main__":
    main()
