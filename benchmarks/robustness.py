"""Robustness: hostile inputs (mutated track files, malformed config overrides, odd CLI arguments)
must be accepted or refused with a clear DroneraceError / usage error, never a traceback.

Each case derives its input from a shipped track or a valid config by random edits
(tests/fuzz_cases.py; the test suite runs the same generators in miniature). Counts per kind:
accepted, refused, defects (any other exception; the first traceback of each kind is printed).

    .venv/bin/python benchmarks/robustness.py [--cases 10000] [--seed 0]

The 1e9-step physics soak is `benchmarks/soak.py` (its own BENCHMARKS.md section).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import random
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
from _common import machine_info, write_results  # noqa: E402
from fuzz_cases import run_case  # noqa: E402

KINDS = {"track": 0.4, "override": 0.4, "cli": 0.2}
"""Share of the cases per kind."""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rows, first = [], {}
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for kind, share in KINDS.items():
            rng = random.Random(f"{args.seed}-{kind}")
            n = round(args.cases * share)
            defects = 0
            for _ in range(n):
                with contextlib.redirect_stderr(io.StringIO()), contextlib.redirect_stdout(io.StringIO()):
                    failure = run_case(kind, rng, Path(tmp))
                if failure is not None:
                    defects += 1
                    first.setdefault(kind, failure)
            rows.append({"kind": kind, "cases": n, "defects": defects})
            print(rows[-1], flush=True)
    for kind, tb in first.items():
        print(f"--- first defect of kind {kind}:\n{tb}")
    wall = time.perf_counter() - t0
    lines = ["## robustness", "",
             f"`benchmarks/robustness.py --cases {args.cases} --seed {args.seed}`: {sum(r['cases'] for r in rows)} "
             f"generated hostile inputs in {wall:.0f} s; a defect is any exception other than a DroneraceError "
             "(ConfigError included) or argparse's usage exit. The physics soak: section soak (benchmarks/soak.py).", "",
             "| kind | cases | defects |", "|---|---|---|"]
    lines += [f"| {r['kind']} | {r['cases']} | {r['defects']} |" for r in rows]
    print(write_results("robustness", {"machine": machine_info("cpu"), "seed": args.seed, "wall_s": wall,
                                       "rows": rows}, "\n".join(lines)))


if __name__ == "__main__":
    main()
