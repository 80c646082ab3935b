"""Where a PPO iteration of the shipped stage-4 recipe spends its time, per part.

Runs ``dronerace.learn.train.train`` on one process's share of ``depth_union_wide`` (the shipped
policy's stage 4 as it ran on two torchrun processes: 256 envs x 200 steps, minibatch 12,800, five
epochs; full obstacle density, the curriculum off) and times each part of every iteration after the
first by wrapping the methods that do it (CPU ops are synchronous, so wall time per call is exact):

* collection: env step (with the env's own sections: physics, collision, waypoints, reward, reset,
  render, observation), depth features, policy inference (``act``: actor and critic forward, action
  sampling), rollout storage (``process_env_step``), episode statistics, world renewal;
* learning: returns (GAE), the update's forward passes, backward, gradient clipping, optimizer step;
* around: the per-iteration snapshot of the state (divergence check) and the log line.

The update's arithmetic rate is set beside what the same core does in bare matrix products, measured
in the same run: the update's own layer shapes (the minibatch through the trunk's linear layers) and
a 2048 x 2048 product. FLOPs count 2 per multiply-add, from the trained actor's weight shapes; the
backward pass computes weight and input gradients of every layer but the first's input.

    .venv/bin/python benchmarks/train_profile.py [--iterations 3] [--threads 1] [--set key=value ...]

``--set`` adds train overrides (e.g. to measure a change alone); ``--name`` picks the result file
(default train_profile). Writes results/NAME.json and the NAME section of BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path

import torch
from _common import machine_info, median_time, write_results

from dronerace.env.racing_env import TIMED_SECTIONS, RacingEnv
from dronerace.learn import encoded_env, ppo, run_dir, runner, train
from dronerace.learn.checkpoint import list_checkpoints, load_checkpoint
from dronerace.learn.run_dir import load_run_cfg

PRESET = "depth_union_wide"
ONE_RANK = ["num_envs=256", "ppo.minibatch_size=12800", "curriculum.enabled=false"]
"""one of the two processes the shipped stage 4 ran on (``per_rank_overrides``), at full density."""

PARTS: dict[str, tuple[object, str]] = {
    "env step": (runner.RandomizingRunner, "env_step"),
    "depth features": (encoded_env.EncodedEnv, "encode"),
    "policy inference": (ppo.RacingPPO, "act"),
    "rollout storage": (ppo.RacingPPO, "process_env_step"),
    "episode statistics": (runner._EpisodeTracker, "add"),
    "world renewal": (runner.RandomizingRunner, "renew_worlds"),
    "returns (GAE)": (ppo.RacingPPO, "compute_returns"),
    "update": (ppo.RacingPPO, "update"),
    "update: forward": (ppo.RacingPPO, "_distribution_and_value"),
    "update: optimizer step": (torch.optim.Adam, "step"),
    "snapshot": (train._Session, "_checkpoint"),
    "log line": (run_dir.RunLog, "write"),
}
"""part -> (class, method) whose calls are timed. ``env step`` is the env call inside the rollout loop."""


class Timers:
    """Accumulated wall time and call counts per part, reset at each iteration's start."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = defaultdict(float)
        self.per_iteration: list[dict[str, float]] = []

    def wrap(self, part: str, fn: Callable) -> Callable:
        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.totals[part] += time.perf_counter() - t0
        return timed

    def close_iteration(self, extra: dict[str, float]) -> None:
        self.per_iteration.append(dict(self.totals) | extra)
        self.totals.clear()


def instrument(timers: Timers) -> None:
    """Wrap every part's method; the env step is timed at the runner's call of ``env.step``."""
    for part, (cls, name) in PARTS.items():
        if name == "env_step":
            continue
        setattr(cls, name, timers.wrap(part, getattr(cls, name)))
    original_backward = torch.Tensor.backward
    torch.Tensor.backward = timers.wrap("update: backward", original_backward)
    original_clip = torch.nn.utils.clip_grad_norm_
    torch.nn.utils.clip_grad_norm_ = timers.wrap("update: gradient clipping", original_clip)
    original_step = encoded_env.EncodedEnv.step

    def env_step(self, actions):
        t0 = time.perf_counter()
        obs, rew, done, extras = original_step(self, actions)
        timers.totals["env step"] += time.perf_counter() - t0
        return obs, rew, done, extras
    encoded_env.EncodedEnv.step = env_step
    original_iterate = runner.RandomizingRunner.iterate

    def iterate(self):
        racing: RacingEnv = self.env.env.env
        racing.profile = True
        racing.timings = dict.fromkeys(TIMED_SECTIONS, 0.0)
        t0 = time.perf_counter()
        stats = original_iterate(self)
        wall = time.perf_counter() - t0
        timers.close_iteration({"iteration": wall, "collection": stats.collect_time,
                                "learning": stats.learn_time}
                               | {f"env: {k}": v for k, v in racing.timings.items()})
        return stats
    runner.RandomizingRunner.iterate = iterate


def update_flops(actor: dict[str, torch.Tensor], samples: int, epochs: int) -> dict[str, float]:
    """FLOPs per iteration of the update's forward and backward passes (``actor``: the actor's state
    dict, its 2-D weights the trunk's and heads' linear layers, the first one the input layer)."""
    weights = [w for k, w in actor.items() if k.endswith("weight") and w.dim() == 2]
    macs, passes = sum(w.numel() for w in weights), samples * epochs
    return {"forward": 2 * macs * passes, "backward": 2 * (2 * macs - weights[0].numel()) * passes}


def gemm_rates(actor: dict[str, torch.Tensor], minibatch: int, repeats: int = 5) -> dict[str, float]:
    """FLOP/s of bare float32 products on this thread: the minibatch through the actor's layer shapes
    (forward only, no bias or activation) and one 2048 x 2048 product."""
    weights = [w.float() for k, w in actor.items() if k.endswith("weight") and w.dim() == 2]
    inputs = [torch.randn(minibatch, w.shape[1]) for w in weights]
    layers = median_time(lambda: [x @ w.T for x, w in zip(inputs, weights, strict=True)], repeats)
    a, b = torch.randn(2048, 2048), torch.randn(2048, 2048)
    square = median_time(lambda: a @ b, repeats)
    return {"layer_shapes": 2 * minibatch * sum(w.numel() for w in weights) / layers,
            "square_2048": 2 * 2048**3 / square}


def summarize(per_iteration: list[dict[str, float]], samples: int) -> dict:
    """Medians over the measured iterations (the first, warm-up, dropped)."""
    kept = per_iteration[1:]
    keys = sorted({k for row in kept for k in row})
    med = {k: statistics.median(row.get(k, 0.0) for row in kept) for k in keys}
    return {"median_s": med, "samples_per_iteration": samples,
            "samples_per_s": samples / (med["collection"] + med["learning"]), "iterations_measured": len(kept)}


ORDER = ("collection", "env step", *(f"env: {s}" for s in TIMED_SECTIONS), "depth features", "policy inference",
         "rollout storage", "episode statistics", "world renewal", "learning", "returns (GAE)", "update",
         "update: forward", "update: backward", "update: gradient clipping", "update: optimizer step",
         "snapshot", "log line", "iteration")


def markdown(result: dict, info: dict, name: str, overrides: list[str], load: float, beside: str) -> str:
    med = result["median_s"]
    total = med["collection"] + med["learning"]
    rows = [f"| {k} | {med[k]:.3f} | {100 * med[k] / total:.0f} % |" for k in ORDER if k in med]
    return "\n".join([
        f"## {name}", "",
        f"One process's share of the shipped stage 4 (`{PRESET}`, {' '.join(ONE_RANK + overrides)}), "
        f"{info['torch_threads']} torch thread(s), median of {result['iterations_measured']} iterations after one "
        f"warm-up; {info['cpu']} ({', '.join(info.get('cpu_flags', [])) or 'CPU flags not recorded'}), torch {info['torch']}, 1-min load {load:.1f} at start; beside it: {beside}. "
        f"{result['samples_per_iteration']:,} samples per iteration: **{result['samples_per_s']:,.0f} samples/s** "
        "for this process. Parts nest: the env's sections are inside *env step*, the update's inside *update*; "
        "share = of collection + learning. Script: benchmarks/train_profile.py.", "",
        "| part | s per iteration | share |", "|---|---|---|", *rows, "",
        *_rates(result)])


def _rates(result: dict) -> list[str]:
    """The update's FLOP rate against bare products of the same run (lines of the section)."""
    if "gflops" not in result:
        return []
    g = result["gflops"]
    return ["| float32 arithmetic on this thread | GFLOP/s | of the 2048² product |", "|---|---|---|",
            *(f"| {label} | {g[key]:.0f} | {g[key] / g['square_2048']:.2f} |" for key, label in (
                ("update_forward", "update: forward"), ("update_backward", "update: backward"),
                ("layer_shapes", "the minibatch through the layer shapes, bare"),
                ("square_2048", "2048 x 2048 product")))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=3, help="measured iterations (one more runs first)")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--set", nargs="*", default=[], dest="overrides", metavar="KEY=VALUE")
    parser.add_argument("--name", default="train_profile")
    parser.add_argument("--beside", default="not recorded (--beside)", help="what else ran, for the record")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    timers = Timers()
    instrument(timers)
    overrides = [*ONE_RANK, f"run.iterations={args.iterations + 1}", "run.progress_bar=false",
                 f"run.save_interval={10**6}", f"run.torch_threads={args.threads}", *args.overrides]
    with tempfile.TemporaryDirectory() as tmp:
        run = train.train(PRESET, overrides, run_dir=Path(tmp) / "run", seed=0)
        actor = load_checkpoint(list_checkpoints(run)[-1])["actor_state_dict"]
        cfg = load_run_cfg(run, [])
    result = summarize(timers.per_iteration, 256 * 200)
    flops = update_flops(actor, result["samples_per_iteration"], cfg.ppo.num_learning_epochs)
    med = result["median_s"]
    result["gflops"] = {f"update_{k}": v / med[f"update: {k}"] / 1e9 for k, v in flops.items()} | {
        k: v / 1e9 for k, v in gemm_rates(actor, cfg.ppo.minibatch_size).items()}
    info = machine_info()
    result |= {"preset": PRESET, "overrides": ONE_RANK + args.overrides, "load_1min_at_start": load,
               "beside": args.beside, "machine": info}
    print(json.dumps(result["median_s"], indent=1))
    print(f"samples/s {result['samples_per_s']:.0f}; GFLOP/s {json.dumps(result['gflops'])}")
    write_results(args.name, result, markdown(result, info, args.name, args.overrides, load, args.beside))


if __name__ == "__main__":
    main()
