"""The learning-rate rule of examples/sb3_ppo.py in its runs' SB3 logs (issue 38).

Reads the SB3 stdout logs (``verbose=1`` tables, gzipped) of the 12.5 M-step runs and counts, per
run and env-step window, the updates whose learning rate ended below 1e-4 (the rule cut it by
1.5 per minibatch from ~1e-3) and the updates whose logged KL (the mean over the update's 20
minibatches of the KL the rule reads) exceeded 0.05 (3 x desired_kl). Writes ``kl_rule.json``
next to this file and its table between ``<!-- kl_rule:begin -->`` and ``<!-- kl_rule:end -->`` in
docs/gymnasium.md.

    python experiments/sb3/kl_rule.py
"""

from __future__ import annotations

import gzip
import json
import re
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).parent
DOC = HERE.parent.parent / "docs" / "gymnasium.md"
sys.path.insert(0, str(HERE.parent.parent / "scripts"))
from sb3_curves import replace_block  # noqa: E402
RUNS = {  # label -> (the KL the rule read, log)
    "approx_kl seed 0": ("approx_kl", HERE / "approx_kl" / "seed0.sb3.log.gz"),
    "approx_kl seed 1": ("approx_kl", HERE / "approx_kl" / "seed1.sb3.log.gz"),
    "approx_kl seed 2": ("approx_kl", HERE / "approx_kl" / "seed2.sb3.log.gz"),
    "exact seed 0": ("kl_exact", HERE / "clipped_value" / "seed0" / "sb3.log.gz"),
    "exact seed 1": ("kl_exact", HERE / "clipped_value" / "seed1" / "sb3.log.gz"),
    "exact seed 2": ("kl_exact", HERE / "clipped_value" / "seed2" / "sb3.log.gz"),
}
WINDOWS = ((0.0, 2.5e6), (2.5e6, 6e6), (6e6, 9e6), (9e6, 12.6e6))
"""env steps: the windows counted (hovering begins near 2.5 M; the approx_kl runs of seeds 1 and 2 stop near 9 M)."""
LOW_LR, HIGH_KL = 1e-4, 0.05
ROW = re.compile(r"\|\s+(\w+)\s+\|\s+([-\d.e+]+)\s+\|")


def updates(path: Path) -> list[dict[str, float]]:
    """One dict per logged update (SB3 prints a table after each), numeric fields only."""
    tables = gzip.open(path, "rt").read().split("-----------------------------------------")
    rows = [{k: float(v) for k, v in ROW.findall(t)} for t in tables]
    return [r for r in rows if "learning_rate" in r and "total_timesteps" in r]


def summarize(kl_key: str, rows: list[dict[str, float]]) -> list[dict]:
    out = []
    for lo, hi in WINDOWS:
        sel = [r for r in rows if lo <= r["total_timesteps"] < hi]
        if not sel:
            continue
        out.append({"from_M": lo / 1e6, "to_M": hi / 1e6, "updates": len(sel),
                    "lr_below_1e-4": sum(r["learning_rate"] < LOW_LR for r in sel),
                    "kl_above_0.05": sum(r[kl_key] > HIGH_KL for r in sel),
                    "median_lr": statistics.median(r["learning_rate"] for r in sel),
                    "max_kl": max(r[kl_key] for r in sel)})
    return out


def main() -> None:
    result = {label: summarize(key, updates(path)) for label, (key, path) in RUNS.items() if path.exists()}
    (HERE / "kl_rule.json").write_text(json.dumps(result, indent=1) + "\n")
    lines = ["| run | env steps | updates | lr < 1e-4 | KL > 0.05 | median lr | max KL |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {label} | {w['from_M']:g}-{w['to_M']:g} M | {w['updates']} | {w['lr_below_1e-4']} | "
              f"{w['kl_above_0.05']} | {w['median_lr']:.1e} | {w['max_kl']:.3f} |"
              for label, windows in result.items() for w in windows]
    DOC.write_text(replace_block(DOC.read_text(), "kl_rule", "\n".join(lines), DOC))
    print("\n".join(lines))

if __name__ == "__main__":
    main()
