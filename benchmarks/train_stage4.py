"""Samples/s of the shipped stage-4 recipe, as it trains: today's code beside a baseline commit.

The shipped policy's stage 4 (``depth_union_wide``, warm-started from stage 3) runs on two torchrun
processes of 256 envs x 200 steps each (scripts/train_shipped.sh, ``per_rank_overrides``), one torch
thread per process, full obstacle density (the curriculum off). Each variant trains one warm-up
iteration and ``--iterations`` measured ones; samples/s = both processes' samples / rank 0's
collection + learning time, median over the measured iterations, then median over ``--repeats``
runs, the variants interleaved (A B C A B C ...) so that a change of load hits all of them.

Variants: ``baseline`` (the code at ``--baseline`` commit, from a git worktree), ``float32`` (this
tree, ``policy.train_precision=float32``) and ``bfloat16`` (this tree, the precision the recipe
uses). Learning per sample of the two precisions: docs/learning.md, *Precision*.

    .venv/bin/python benchmarks/train_stage4.py [--baseline d7b7d38] [--iterations 3] [--repeats 2]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from _common import ROOT, machine_info, write_results

PRESET = "depth_union_wide"
PER_RANK = ["num_envs=256", "ppo.minibatch_size=12800"]
SAMPLES = 2 * 256 * 200
VARIANTS = {"baseline": [], "float32": ["policy.train_precision=float32"],
            "bfloat16": ["policy.train_precision=bfloat16"]}


def run_variant(name: str, src: Path, iterations: int) -> dict:
    """One two-process run; rank 0's per-iteration times (the first iteration dropped)."""
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2", "-m",
               "dronerace.cli", "train", "--config", PRESET, "--run-dir", str(run), "--seed", "0",
               f"run.iterations={iterations + 1}", "run.progress_bar=false", "run.save_interval=1000000",
               "curriculum.enabled=false", *PER_RANK, *VARIANTS[name]]
        env = os.environ | {"OMP_NUM_THREADS": "1", "PYTHONPATH": str(src)}
        subprocess.run(cmd, check=True, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
        lines = [json.loads(x) for x in (run / "progress.jsonl").read_text().splitlines()][1:]
    collect = statistics.median(x["Perf/collection_time"] for x in lines)
    learn = statistics.median(x["Perf/learning_time"] for x in lines)
    return {"variant": name, "collection_s": collect, "learning_s": learn, "samples_per_s": SAMPLES / (collect + learn),
            "load_1min_after": os.getloadavg()[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="d7b7d38", help="commit of the code before the throughput work")
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--beside", default="not recorded (--beside)", help="what else ran, for the record")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "baseline"
        subprocess.run(["git", "worktree", "add", "--detach", str(tree), args.baseline], cwd=ROOT, check=True,
                       capture_output=True)
        try:
            sources = {"baseline": tree / "src", "float32": ROOT / "src", "bfloat16": ROOT / "src"}
            runs = []
            for _ in range(args.repeats):
                for name in VARIANTS:
                    runs.append(run_variant(name, sources[name], args.iterations))
                    print(runs[-1], flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(tree)], cwd=ROOT, check=True)
    rows = []
    for name in VARIANTS:
        mine = [r for r in runs if r["variant"] == name]
        rows.append({"variant": name, **{k: statistics.median(r[k] for r in mine)
                                         for k in ("collection_s", "learning_s", "samples_per_s")}})
    base = rows[0]["samples_per_s"]
    for row in rows:
        row["ratio"] = row["samples_per_s"] / base
    info = machine_info()
    payload = {"machine": info, "baseline_commit": args.baseline, "load_1min_at_start": load, "beside": args.beside,
               "iterations": args.iterations, "repeats": args.repeats, "runs": runs, "rows": rows}
    table = ["| code | collection s/it | learning s/it | samples/s (both processes) | ratio to baseline |",
             "|---|---|---|---|---|"]
    label = {"baseline": f"baseline ({args.baseline})", "float32": "today, float32", "bfloat16": "today, bfloat16"}
    table += [f"| {label[r['variant']]} | {r['collection_s']:.2f} | {r['learning_s']:.2f} | {r['samples_per_s']:,.0f} "
              f"| {r['ratio']:.2f} |" for r in rows]
    md = (f"## train_stage4\n\nThe shipped stage 4 (`{PRESET}` from stage 3) on two torchrun processes x 1 torch "
          f"thread, 256 envs x 200 steps each, full density; median of {args.iterations} iterations after one warm-up, "
          f"then of {args.repeats} interleaved runs per variant; {info['cpu']}, {info['cores']} cores, torch "
          f"{info['torch']}; 1-min load {load:.1f} at start; beside it: {args.beside} (each run's load in the JSON). "
          "Script: benchmarks/train_stage4.py.\n\n" + "\n".join(table))
    write_results("train_stage4", payload, md)
    print(md)


if __name__ == "__main__":
    main()
