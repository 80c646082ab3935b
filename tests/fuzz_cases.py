"""Hostile-input cases shared by tests/test_robustness.py and ``benchmarks/robustness.py``.

Each case feeds one user-facing loader (a track file, config overrides, a ``--seed``) with data
derived from valid input by random edits; the loader must either accept it or raise a
:class:`~dronerace.errors.DroneraceError` (ConfigError included). Any other exception is a
traceback a user would see, i.e. a defect.
"""

from __future__ import annotations

import copy
import math
import random
from pathlib import Path
from typing import Any

import yaml

NASTY = [None, True, -1, 0, 1e308, -1e308, math.nan, math.inf, "", "x", "1e3", [], {}, [1, 2], {"a": 1},
         2**64, -(2**64), 0.5, "π", [None], [[]], "\x00"]
"""Values that break naive loaders: wrong types, extremes, non-finite numbers, odd strings."""

OVERRIDE_KEYS = ["camera.width", "camera.hfov_deg", "camera.supersample", "episode.max_steps", "sim.dt",
                 "sim.substeps", "world.generator.num_waypoints", "world.generator.r_range",
                 "world.obstacles.num_trees", "world.obstacles.density_scale", "rewards.weights.progress",
                 "init.roll_max", "obs.pos_max", "world.bounds_lo", "nope", "camera", "camera.width.x"]
"""Dotted env-config keys to override (real ones, a container, an unknown one, a bad path)."""


def mutated_track(base: dict, rng: random.Random) -> dict:
    """``base`` with 1-3 random edits: a value replaced by a nasty one, a key dropped or added,
    a list entry duplicated or removed."""
    data = copy.deepcopy(base)
    for _ in range(rng.randint(1, 3)):
        container, key = _random_slot(data, rng)
        action = rng.random()
        if action < 0.6:
            container[key] = rng.choice(NASTY)
        elif action < 0.75 and isinstance(container, dict):
            container.pop(key, None)
        elif action < 0.9 and isinstance(container, list) and container:
            container.insert(rng.randrange(len(container) + 1), copy.deepcopy(rng.choice(container)))
        else:
            target = container if isinstance(container, dict) else data
            target[rng.choice(["extra", "position", "size", "gate", "shape", "bounds"])] = rng.choice(NASTY)
    return data


def _random_slot(data: Any, rng: random.Random) -> tuple[Any, Any]:
    """A (container, key) pair somewhere inside ``data`` (dicts and lists, any depth)."""
    container, key = {"root": data}, "root"
    while isinstance(container[key], (dict, list)) and container[key] and rng.random() < 0.7:
        inner = container[key]
        key = rng.choice(list(inner)) if isinstance(inner, dict) else rng.randrange(len(inner))
        container = inner
    return (container, key) if container is not data or key != "root" else (data, rng.choice(list(data)))


def random_overrides(rng: random.Random) -> list[str]:
    """1-3 ``key=value`` strings, some malformed."""
    items = []
    for _ in range(rng.randint(1, 3)):
        key = rng.choice(OVERRIDE_KEYS)
        value = rng.choice(NASTY)
        text = yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()
        items.append(rng.choice([f"{key}={text}", f"{key}", f"={text}", f"{key}=={text}", f"{key}={text},"]))
    return items


def write_yaml(path: Path, data: Any, rng: random.Random) -> Path:
    """Write ``data`` as YAML, sometimes corrupted (truncated, a non-UTF-8 byte, a tab)."""
    text = yaml.safe_dump(data, allow_unicode=True, default_flow_style=rng.random() < 0.3).encode()
    roll = rng.random()
    if roll < 0.05:
        text = text[: rng.randrange(len(text) + 1)]
    elif roll < 0.08:
        text = text + b"\xff\xfe"
    elif roll < 0.1:
        text = text.replace(b"  ", b"\t", 1)
    path.write_bytes(text)
    return path


def run_case(kind: str, rng: random.Random, tmp: Path) -> str | None:
    """One random case of ``kind`` (``track``, ``override``, ``cli``). Returns None when the input
    was accepted or refused with a DroneraceError (or argparse's usage exit), else the traceback."""
    import traceback

    from dronerace.errors import DroneraceError

    try:
        if kind == "track":
            from dronerace.world.tracks import load_track

            base = yaml.safe_load((_tracks_dir() / rng.choice(_TRACKS)).read_text())
            spec = load_track(write_yaml(tmp / "case.yaml", mutated_track(base, rng), rng))
            spec.to_world(1)
        elif kind == "override":
            from dronerace.env.config import load_env_cfg

            load_env_cfg(rng.choice(["state", "cpu", "depth"]), random_overrides(rng))
        else:
            from dronerace.cli import build_parser

            argv = [rng.choice(["eval", "fly", "train", "track"]), *rng.choice(
                [["--seed", str(rng.choice(NASTY))], ["--episodes", str(rng.choice(NASTY))],
                 ["--level", str(rng.choice(NASTY))], ["--bogus"], [str(rng.choice(NASTY))]])]
            try:
                build_parser().parse_args(argv)
            except SystemExit as exc:
                if exc.code != 2:
                    return f"argparse exit {exc.code} for {argv}"
        return None
    except DroneraceError:
        return None
    except Exception:  # noqa: BLE001  (any other exception is the defect being searched for)
        return traceback.format_exc()


def _tracks_dir() -> Path:
    from dronerace.cfg import data_path

    return data_path("tracks")


_TRACKS = ["kebab_obstacles.yaml", "circle.yaml", "walls.yaml", "simple_stick_obstacles.yaml"]
