"""The evaluation suites as data: which cases a suite runs, how big, with which seeds.

A *case* is one rollout batch: one difficulty level (N random tracks, one per env, each flown
``episodes_per_env`` times) or one shipped/hand-made track (N drones on the same track, one
episode each, with the stress initialization of the original test scripts).

Suites (paper §IV, reference §14):

* ``levels``: difficulty levels 1-4, 100 random tracks x 10 episodes each (1000 per level).
* ``tracks``: every shipped track tagged ``no_obstacles`` (flown without its obstacles) and
  every one tagged ``obstacles`` (flown with them), 100 episodes each.
* ``hard``: the shipped tracks tagged ``hard``, with obstacles, 100 episodes each.
* ``structured``: the shipped tracks tagged ``structured``, with obstacles, 100 episodes each:
  hand-made kinds of gate sequence the random levels never draw (issue 34: a slalom round
  trunks, S-bends through walls, windows in walls, a low tunnel, a spiral climb, split-S, small
  gates, sharp entries), never used in training.
* ``all``: levels, tracks, hard and structured.
* ``--track FILE|NAME`` or ``--level N --seed S`` replace the suite by that single case.
* ``without_obstacles`` (``--without-obstacles``) flies the hard or structured tracks or ``--track``
  with their gates and bars only, the file's obstacles left out: it separates a track's gate
  geometry from its obstacles when a policy fails there (case names get ``-gates-only``).
* ``ablate`` (``--ablate``) flies ``--track`` once with gates only, once with each of the file's
  obstacles alone (``-only-<i>``, file order from 0) and once with all of them: which obstacle a
  policy fails on.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from dronerace.cfg import show
from dronerace.errors import DroneraceError

SUITES = ("levels", "tracks", "hard", "structured", "all")
MAX_COUNT = 10_000
"""Largest --episodes and --tracks-per-level: 10,000 envs of one case fit in a few GB, while
10^8 ran out of memory with a raw traceback."""
LEVELS = (1, 2, 3, 4)
TAGGED_SUITES = ("hard", "structured")
"""Suites of the shipped tracks that carry the suite's name as a tag, each flown with its obstacles."""


@dataclass(frozen=True)
class SuiteSize:
    """How many tracks and episodes each case runs."""

    tracks_per_level: int = 100
    """random tracks (= envs) per difficulty level."""
    episodes_per_track: int = 10
    """episodes flown on each random track (paper: 10)."""
    episodes_per_named_track: int = 100
    """episodes (= envs, one each) per shipped or hand-made track (paper: 100)."""
    level_timeout_s: float = 20.0
    """s: episode time limit on random tracks (the original tests have none; 20 s is over 3x the
    training episode and far beyond any finishing lap)."""
    track_timeout_s: float = 60.0
    """s: episode time limit on full tracks."""


FULL = SuiteSize()
QUICK = SuiteSize(tracks_per_level=4, episodes_per_track=2, episodes_per_named_track=4)
"""``--quick``: the same cases with a few tracks and episodes, minutes on a CPU."""


@dataclass(frozen=True)
class Case:
    """One rollout batch of a suite."""

    name: str
    """row label: ``level-1``, ``kebab``, ``kebab+obstacles``."""
    suite: str
    """levels, tracks, hard, structured or custom."""
    level: int | None
    """difficulty level of random tracks, None for a track file."""
    track: str | None
    """shipped track name or track file path, None for random tracks."""
    obstacles: bool
    """keep the track file's obstacles."""
    num_envs: int
    """parallel envs: random tracks (levels) or drones on the same track."""
    episodes_per_env: int
    """episodes each env flies back to back (random tracks: same track, no re-randomization)."""
    seed: int
    """seed of the env's generator (tracks, spawns)."""
    timeout_s: float
    """s: episode time limit."""
    only_obstacles: tuple[int, ...] | None = None
    """with ``obstacles``: the track file's obstacles kept (file order, from 0); None = all."""
    mirror: bool = False
    """fly the track's mirror image (y -> -y); track files only."""

    @property
    def episodes(self) -> int:
        return self.num_envs * self.episodes_per_env

    def columns(self) -> dict:
        """The case's values in the episode table and the summary."""
        return {"suite": self.suite, "case": self.name, "level": self.level, "track": self.track,
                "obstacles": self.obstacles, "mirror": self.mirror, "seed": self.seed}


def build_cases(suite: str, size: SuiteSize, seed: int, episodes: int | None = None,
                tracks_per_level: int | None = None, level: int | None = None,
                track: str | None = None, without_obstacles: bool = False, ablate: bool = False,
                mirror: bool = False) -> list[Case]:
    """The cases of a suite, or the single case ``--track`` / ``--level`` asks for.

    Args:
        suite: one of :data:`SUITES` (ignored when ``level`` or ``track`` is given).
        size: full or quick sizes.
        seed: base seed; level L uses ``seed * 100 + L`` (``--level`` uses ``seed`` itself), track
            cases use ``seed``.
        episodes: overrides the episodes per random track (levels) or per named track.
        tracks_per_level: overrides the random tracks per level.
        without_obstacles: fly the track cases without their files' obstacles (``hard``,
            ``structured`` or ``track`` only).
        ablate: ``track`` with gates only, with each of its obstacles alone, and with all of them.
        mirror: every case flies its track's mirror image (``tracks``, ``hard``, ``structured`` or
            ``track`` only).

    Raises:
        DroneraceError: unknown suite or level, both ``level`` and ``track``, a bad count, or
            ``without_obstacles`` with random levels or a suite other than ``hard`` or
            ``structured``, ``ablate`` without ``track``, with ``without_obstacles``, or on a
            track without obstacles, or ``mirror`` with random levels.
    """
    for name, value in (("episodes", episodes), ("tracks_per_level", tracks_per_level)):
        if value is not None and not 1 <= value <= MAX_COUNT:
            raise DroneraceError(f"{name} must lie in [1, {MAX_COUNT}], got {value} (a case flies its envs in one "
                                 "batch; split a larger evaluation over several seeds)")
    if level is not None and track is not None:
        raise DroneraceError("give either --level or --track, not both")
    if without_obstacles and (level is not None or (track is None and suite not in TAGGED_SUITES)):
        raise DroneraceError("--without-obstacles applies to --suite hard or structured, or --track only (random "
                             "levels draw their own obstacles; --suite tracks already flies the obstacle-free "
                             "named tracks)")
    if ablate and (track is None or without_obstacles):
        raise DroneraceError("--ablate applies to --track only, without --without-obstacles (it flies the "
                             "gates-only case itself)")
    if mirror and (level is not None or (track is None and suite not in ("tracks", *TAGGED_SUITES))):
        raise DroneraceError("--mirror applies to named tracks only (--suite tracks, hard or structured, or "
                             "--track): random levels are left-right symmetric in distribution already")
    cases = _cases(suite, size, seed, episodes, tracks_per_level, level, track)
    if ablate:
        cases = _ablation(cases[0])
    elif without_obstacles:
        cases = [_gates_only(c) for c in cases]
    return [replace(c, name=f"{c.name}-mirror", mirror=True) for c in cases] if mirror else cases


def _cases(suite: str, size: SuiteSize, seed: int, episodes: int | None, tracks_per_level: int | None,
           level: int | None, track: str | None) -> list[Case]:
    per_level = tracks_per_level or size.tracks_per_level
    per_track = episodes or size.episodes_per_track
    per_named = episodes or size.episodes_per_named_track
    if level is not None:
        _check_level(level)
        return [Case(f"level-{level}", "custom", level, None, True, per_level, per_track, seed,
                     size.level_timeout_s)]
    if track is not None:
        return [Case(_track_label(track), "custom", None, track, True, per_named, 1, seed,
                     size.track_timeout_s)]
    if suite not in SUITES:
        raise DroneraceError(f"unknown suite {show(suite, 60)}; choose one of {', '.join(SUITES)} "
                             "(or give --track FILE|NAME, or --level N --seed S)")
    cases: list[Case] = []
    if suite in ("levels", "all"):
        cases += [Case(f"level-{lv}", "levels", lv, None, True, per_level, per_track, seed * 100 + lv,
                       size.level_timeout_s) for lv in LEVELS]
    if suite in ("tracks", "all"):
        for name, tags in _shipped_tracks():
            both = "no_obstacles" in tags and "obstacles" in tags  # one file flown both ways
            if "no_obstacles" in tags:
                cases.append(Case(name, "tracks", None, name, False, per_named, 1, seed, size.track_timeout_s))
            if "obstacles" in tags:
                cases.append(Case(f"{name}+obstacles" if both else name, "tracks", None, name, True,
                                  per_named, 1, seed, size.track_timeout_s))
    for tagged in TAGGED_SUITES:
        if suite in (tagged, "all"):
            cases += [Case(name, tagged, None, name, True, per_named, 1, seed, size.track_timeout_s)
                      for name, tags in _shipped_tracks() if tagged in tags]
    if not cases:
        raise DroneraceError(f"suite {show(suite, 60)} has no case: no shipped track is tagged for it")
    return cases


def _ablation(case: Case) -> list[Case]:
    """``case`` (a track file) with gates only, with each of its obstacles alone, and with all."""
    from dronerace.world.tracks import load_track

    n = len(load_track(case.track).obstacles)
    if n == 0:
        raise DroneraceError(f"--ablate: the track {case.track} has no obstacles to leave out")
    return ([_gates_only(case)] + [replace(case, name=f"{case.name}-only-{i}", only_obstacles=(i,))
                                   for i in range(n)] + [case])


def _gates_only(case: Case) -> Case:
    """``case`` without its track file's obstacles (name ``<name>-gates-only``)."""
    return replace(case, name=f"{case.name}-gates-only", obstacles=False)


def _check_level(level: int) -> None:
    if level not in LEVELS:
        raise DroneraceError(f"unknown difficulty level {level}; choose one of {', '.join(map(str, LEVELS))}")


def _track_label(track: str) -> str:
    return Path(track).stem if track.endswith((".yaml", ".yml")) else track


def _shipped_tracks() -> list[tuple[str, tuple[str, ...]]]:
    from dronerace.world.tracks import list_tracks, load_track

    return [(name, load_track(name).suite) for name in list_tracks()]
