"""``dronerace eval``: run a suite with a policy and write the run directory.

The run directory holds ``episodes.csv`` (one row per episode), ``summary.json`` (per-case
success rates with Wilson 95 % intervals and metric distributions; the same policy, seeds and
device give the same file), the figures as PNG and ``report.html`` (everything in one file);
with ``record`` also ``replays/<id>.npz`` and ``replays/<id>.html`` per recorded episode.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from dronerace.app import plots
from dronerace.atomic import write_atomic
from dronerace.cfg import clip, parse_overrides, update
from dronerace.env.config import EnvCfg, load_env_cfg
from dronerace.env.terminations import Termination
from dronerace.errors import DroneraceError
from dronerace.evaluate.metrics import episode_metrics
from dronerace.evaluate.policies import checkpoint_env_cfg, default_policy, policy_file, policy_label
from dronerace.evaluate.pool import fly_cases
from dronerace.evaluate.replay_html import write_replay_html
from dronerace.evaluate.replays import REPLAY_DIR, save_replay, slug
from dronerace.evaluate.report import FigureEntry, ReplayLink, build_report, format_summary_table
from dronerace.evaluate.rollout import CaseRollout, check_case_memory
from dronerace.evaluate.stats import Proportion
from dronerace.evaluate.suites import FULL, QUICK, Case, build_cases
from dronerace.evaluate.summary import episode_rows, summarize_case, summarize_pool, write_episodes_csv
from dronerace.evaluate.training import read_scalars
from dronerace.learn.checkpoint import CHECKPOINT_DIR
from dronerace.learn.shipped import shipped_names
from dronerace.sim.config import Backend

EVAL_SIM = {"backend": Backend.WARP, "compile": False}
"""The physics settings every evaluation starts from (see :func:`_base_cfg`)."""
DEFAULT_OUT = Path("runs")
"""Parent of the default run directories (``runs/eval-...``), relative to the working directory."""


def evaluate(suite: str = "all", policy: str | None = None, out_dir: Path | None = None,
             quick: bool = False, device: str = "cpu", seed: int = 0, episodes: int | None = None,
             tracks_per_level: int | None = None, level: int | None = None, track: str | None = None,
             preset: str | None = None, overrides: list[str] | None = None,
             progress: bool = True, record: int = 0, without_obstacles: bool = False,
             ablate: bool = False, mirror: bool = False, jobs: int = 1) -> Path:
    """Evaluate a policy on a suite and write the run directory.

    Args:
        suite: ``levels``, ``tracks``, ``hard``, ``structured`` or ``all`` (see
            :mod:`dronerace.evaluate.suites`); ignored when ``level`` or ``track`` is given.
        policy: ``shipped`` (the package's shipped policy) or ``shipped:STAGE`` (a stage of its
            chain), ``scripted``, a checkpoint / TorchScript path, or ``module:function``; None =
            ``shipped``.
        out_dir: run directory (created); default ``runs/eval-<suite>[-quick]-<policy>-seed<seed>``.
        quick: a few tracks and episodes per case (minutes on a CPU).
        device: torch device, e.g. ``cpu`` or ``cuda``.
        seed: base seed of tracks and spawns.
        episodes: episodes per random track (levels) or per named track (tracks, hard, structured,
            --track).
        tracks_per_level: random tracks per difficulty level.
        level: evaluate only this difficulty level (1-4) with ``seed``.
        track: evaluate only this shipped track name or track YAML file.
        preset: env preset; default: a training checkpoint's own env config, else ``state``
            (no camera). overrides: dotted ``key=value`` env overrides.
        progress: show a tqdm progress bar.
        record: episodes per case to keep for ``dronerace replay`` (``replays/<id>.npz`` and a
            viewer ``replays/<id>.html`` each, linked from the report); 0 = none.
        without_obstacles: fly the hard or structured tracks or ``track`` with gates only, the
            files' obstacles left out (a diagnosis: geometry or obstacles?).
        ablate: fly ``track`` with gates only, with each of its obstacles alone and with all of them
            (a diagnosis: which obstacle?).
        mirror: fly the track cases' mirror images (y -> -y), names ending in ``-mirror`` (a
            diagnosis: does the policy fly left turns as it flies right ones?).
        jobs: worker processes flying cases in parallel (:mod:`dronerace.evaluate.pool`; the
            results do not depend on it); 1 = this process alone.

    Returns:
        The run directory.

    Raises:
        DroneraceError: unknown suite, track, level or policy name, missing checkpoint, a policy
            that does not fit the env's observations, or an unwritable output directory.
    """
    if record < 0:
        raise DroneraceError(f"--record must be >= 0 episodes per case, got {record}")
    spec = policy if policy is not None else default_policy()
    path = policy_file(spec)  # an unknown policy name or a missing file fails here, before any work
    print(f"dronerace eval: policy {spec}" + ("" if policy is not None else " (default)")
          + (f" = {path}" if spec in shipped_names() else ""))
    cases = build_cases(suite, QUICK if quick else FULL, seed, episodes, tracks_per_level, level, track,
                        without_obstacles, ablate, mirror)
    if ablate:
        label = f"{cases[-1].name}-ablation"
    elif level is not None or track is not None:
        label = cases[0].name
    else:
        label = (f"{suite}-gates-only" if without_obstacles else suite) + ("-mirror" if mirror else "")
    run_dir = Path(out_dir) if out_dir is not None else (
        DEFAULT_OUT / f"eval-{slug(label)}{'-quick' if quick else ''}-{slug(policy_label(spec))}-seed{seed}")
    created = not run_dir.exists()
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DroneraceError(f"cannot create the run directory {clip(str(run_dir))}: "
                             f"{exc.strerror or clip(str(exc))}") from None
    try:
        return _evaluate_into(run_dir, cases, label, spec, preset, overrides, device, seed, quick, progress,
                              record, jobs)
    except BaseException:
        if created and not any(run_dir.iterdir()):  # a failed evaluation leaves no empty folder behind
            run_dir.rmdir()
        raise


def _evaluate_into(run_dir: Path, cases: list[Case], label: str, spec: str, preset: str | None,
                   overrides: list[str] | None, device: str, seed: int, quick: bool, progress: bool,
                   record: int, jobs: int) -> Path:
    """The body of :func:`evaluate` once its run directory exists."""
    base = _base_cfg(spec, preset, overrides)
    for case in cases:  # every case's memory is checked before the first one flies
        check_case_memory(case, base, device, record)

    t0 = time.perf_counter()
    with tqdm(total=sum(c.episodes for c in cases), unit="ep", disable=not progress,
              desc="eval") as bar:
        if jobs > 1:
            bar.set_postfix_str(f"{jobs} jobs")
        rollouts = fly_cases(cases, spec, base, device, jobs, bar.update, record,
                             lambda case: bar.set_postfix_str(case.name))
    wall_s = time.perf_counter() - t0

    summary, all_rows = _summarize(rollouts, label, spec, device, seed, quick)
    write_atomic(run_dir / "summary.json", json.dumps(_json_safe(summary), indent=2) + "\n")
    write_episodes_csv(run_dir / "episodes.csv", all_rows)
    notes = [f"{sum(c.episodes for c in cases)} episodes in {wall_s:.0f} s wall time",
             f"torch {torch.__version__}"]
    entries = _figures(run_dir, rollouts, all_rows, summary, spec, notes)
    links = _write_replays(run_dir, rollouts, spec) if record else []
    build_report(run_dir / "report.html", _json_safe(summary), entries, notes, links)
    print(format_summary_table(_json_safe(summary)))
    return run_dir


def _write_replays(run_dir: Path, rollouts: list[CaseRollout], spec: str) -> list[ReplayLink]:
    """Write every recorded episode as ``replays/<id>.npz`` and its viewer ``replays/<id>.html``."""
    folder = run_dir / REPLAY_DIR
    folder.mkdir(exist_ok=True)
    links = []
    for r in rollouts:
        for rp in r.replays:
            rp = replace(rp, suite=r.case.suite, case=r.case.name, policy=policy_label(spec))
            save_replay(folder / f"{rp.id}.npz", rp)
            html = write_replay_html(rp, folder / f"{rp.id}.html")
            links.append(ReplayLink(rp.suite, rp.case, f"{REPLAY_DIR}/{html.name}",
                                    f"env {rp.env} ep {rp.index}: {rp.termination}"))
    return links


def _base_cfg(spec: str, preset: str | None, overrides: list[str] | None) -> EnvCfg:
    """The env a policy flies in: a preset, else a checkpoint's own training env, else ``state``.

    The physics runs on the Warp backend, uncompiled (:data:`EVAL_SIM`): evaluation flies batches
    of about 100 envs that shrink as envs finish, where the eager torch step pays its per-op
    overhead at every one of ~30 ops and a compiled one would recompile for every batch size;
    Warp is one launch per step and bit-identical to the torch step on the CPU
    (docs/simulator.md). ``sim.backend=torch`` on the command line turns it back (with
    ``sim.compile=true``, compiled).
    """
    trained = checkpoint_env_cfg(spec) if preset is None else None
    cfg = load_env_cfg(preset or "state") if trained is None else trained
    cfg.sim = replace(cfg.sim, **EVAL_SIM)
    return update(cfg, parse_overrides(list(overrides or [])), "command line")


def _summarize(rollouts: list[CaseRollout], label: str, spec: str, device: str, seed: int,
               quick: bool) -> tuple[dict, list[dict]]:
    cases, all_rows = [], []
    for r in rollouts:
        crashed = r.table.termination == Termination.COLLISION
        rows = episode_rows(r.case.columns(), r.table, episode_metrics(r.samples, crashed), r.step_dt,
                            r.part_labels)
        all_rows.append(rows)
        cases.append(summarize_case(rows, r.case.columns()))
    hard = [c for c in cases if c["suite"] == "hard"]
    pools = [summarize_pool("hard", hard)] if hard else []
    summary = {"suite": label, "policy": policy_label(spec), "device": device, "seed": seed,
               "quick": quick, "cases": cases, "pools": pools}
    return summary, all_rows


def _figures(run_dir: Path, rollouts: list[CaseRollout], all_rows: list[dict], summary: dict,
             spec: str, notes: list[str]) -> list[FigureEntry]:
    """The report's figures, written as PNGs; ``notes`` gets a line when the training run of a
    checkpoint has no readable training log (the report then has no training curves)."""
    def drawer(world, env):
        return lambda ax, view: plots.plot_world(ax, world, env, view)

    entries = []
    levels = [(r, rows, c) for r, rows, c in zip(rollouts, all_rows, summary["cases"]) if r.case.level is not None]
    named = [(r, c) for r, c in zip(rollouts, summary["cases"]) if r.case.level is None]
    if levels:
        labels = [str(r.case.level) for r, _, _ in levels]
        values = {k: [rows[k] for _, rows, _ in levels] for k in plots.VIOLIN_PANELS}
        fig = plots.metric_violins(labels, values, [_proportion(c) for _, _, c in levels])
        entries.append(FigureEntry(plots.save_png(fig, run_dir / "levels-metrics.png"), "Metrics by level",
                                   "Per-episode metrics against difficulty level (violins, median line); "
                                   "red: success rate with its 95 % Wilson interval. Safety margin: minimum "
                                   "distance of the body centre to any obstacle, gate or the ground."))
        panels, drawers, trajs = [], [], []
        for r, _, _ in levels:
            for k, env in enumerate(r.plot_envs):
                panels.append(f"level {r.case.level}, track {env}")
                drawers.append(drawer(r.world, k))
                trajs.append([t for t in r.trajectories if t.env == env])
        fig = plots.level_samples_figure(drawers, trajs, panels)
        entries.append(FigureEntry(plots.save_png(fig, run_dir / "levels-samples.png"), "Sample random tracks",
                                   "Top views of sample tracks of each level with every episode flown on "
                                   "them, coloured by speed; x marks a crash or timeout end."))
    if named:
        fig = plots.success_bars([f"{r.case.name} ({r.case.suite})" for r, _ in named],
                                   [_proportion(c) for _, c in named])
        entries.append(FigureEntry(plots.save_png(fig, run_dir / "tracks-success.png"), "Success on full tracks",
                                   "Success rate per track with its 95 % Wilson interval (stress "
                                   "initialization)."))
        for r, c in named:
            rate = c["success"]
            title = f"{r.case.name} ({r.case.suite}): success {rate['successes']}/{rate['trials']}"
            fig = plots.trajectory_figure(drawer(r.world, 0), r.trajectories, title)
            entries.append(FigureEntry(plots.save_png(fig, run_dir / f"{r.case.suite}-{slug(r.case.name)}.png"),
                                       f"Trajectories on {r.case.name}",
                                       "Top and side views, every episode coloured by speed; x marks an "
                                       "episode that did not finish."))
    train_dir = _training_dir(spec)
    if train_dir is not None:
        try:
            scalars = read_scalars(train_dir)
        except DroneraceError as exc:  # the logs are optional: a run copied without tb/ still evaluates
            notes.append(f"no training log found, so no training curves ({exc})")
            scalars = {}
        fig = plots.training_figure(scalars) if scalars else None
        if fig is not None:
            entries.append(FigureEntry(plots.save_png(fig, run_dir / "training.png"), "Training curves",
                                       f"From the training run {train_dir}."))
    return entries


def _training_dir(spec: str) -> Path | None:
    """The training run a checkpoint belongs to: ``RUN/checkpoints/model_*.pt`` -> ``RUN``, if RUN
    holds the run's ``config.yaml``; None for a checkpoint kept anywhere else (e.g. ``policies/``),
    so a report never shows an unrelated run's curves."""
    path = Path(spec)
    if not path.is_file() or path.parent.name != CHECKPOINT_DIR:
        return None
    run = path.parent.parent
    return run if (run / "config.yaml").is_file() else None


def _proportion(case: dict) -> Proportion:
    return Proportion(**case["success"])


def _json_safe(x):
    """NaN and inf become null (strict JSON); numpy scalars become Python numbers."""
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x
