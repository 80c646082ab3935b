"""The oracle's documented rules, written from the docs rather than taken from the code under test.

Each function looks at an input the project accepted (or an output it wrote) and returns the
rules it breaks, as short sentences; an accepted input that breaks one is a silent accept. The
sources: docs/tracks.md (track files, and the YAML rules shared by every YAML file),
``bounded(...)`` ranges of the config dataclasses (cfg.py: "the allowed range is written once"),
docs/evaluation.md (replay files), docs/learning.md (run directories, checkpoints).

Only the standard library, numpy, PyYAML and (lazily) torch are used, so the rules also judge an
older checkout of the project (see benchmarks/robustness.py --against).
"""

from __future__ import annotations

import dataclasses
import json
import math
import struct
import unicodedata
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import yaml

MAX_INT_DIGITS = 4300
"""docs/tracks.md: an integer of more than 4300 digits is refused (in every YAML file and override)."""


# ------------------------------------------------------------------ YAML, every file and override


def yaml_rules(data: bytes | str) -> list[str] | None:
    """The YAML rules ``data`` breaks: anchors or aliases, merge keys, a key given twice in one
    mapping, an integer of more than 4300 digits. None when PyYAML cannot compose the text at all
    (then the loader has nothing to accept)."""
    try:
        text = data.decode("utf-8") if isinstance(data, bytes) else data
        nodes = list(yaml.compose_all(text, Loader=yaml.SafeLoader))
    except (yaml.YAMLError, UnicodeDecodeError, RecursionError, ValueError):
        return None
    broken: set[str] = set()
    seen: set[int] = set()
    constructor = yaml.SafeLoader("")
    stack = [n for n in nodes if n is not None]
    while stack:
        node = stack.pop()
        if id(node) in seen:
            broken.add("YAML anchors and aliases are refused")
            continue
        seen.add(id(node))
        if getattr(node, "anchor", None):
            broken.add("YAML anchors and aliases are refused")
        if isinstance(node, yaml.MappingNode):
            keys: dict[Any, None] = {}
            for key, value in node.value:
                if key.tag == "tag:yaml.org,2002:merge":
                    broken.add("YAML merge keys (<<) are refused")
                elif isinstance(key, yaml.ScalarNode):
                    try:
                        constructed = constructor.construct_object(key, deep=True)
                        if constructed in keys:
                            broken.add("a key given twice in one mapping is refused")
                        keys[constructed] = None
                    except (yaml.YAMLError, TypeError, ValueError):
                        pass
                stack += [key, value]
        elif isinstance(node, yaml.SequenceNode):
            stack += node.value
        elif node.tag == "tag:yaml.org,2002:int" and _int_digits(node.value) > MAX_INT_DIGITS:
            broken.add(f"an integer of more than {MAX_INT_DIGITS} digits is refused")
    return sorted(broken)


def _int_digits(text: str) -> float:
    """Decimal digits of a YAML 1.1 integer scalar (hex, octal and binary forms by their value's size)."""
    body = text.replace("_", "").lstrip("+-")
    if body[:2] in ("0x", "0X"):
        return (len(body) - 2) * math.log10(16)
    if body[:2] in ("0b", "0B"):
        return (len(body) - 2) * math.log10(2)
    if len(body) > 1 and body[0] == "0" and body.isdigit():
        return (len(body) - 1) * math.log10(8)
    return sum(ch.isdigit() for ch in body)


# ------------------------------------------------------------------ track files (docs/tracks.md)

POS_LIMIT = 1000.0
ANGLE_LIMIT = 360.0
WAYPOINT_SIZE = (0.1, 20.0)
OBSTACLE_SIZE = (0.001, 200.0)
MAX_NAME = 100
MAX_WAYPOINTS = 1000
MAX_OBSTACLES = 1000
MAX_PRIMS = 4000
PRIMS = {"box": 1, "capsule": 1, "cylinder": 1, "sphere": 1, "hollow_cuboid": 4, "wireframe": 12, "tree": 13}
"""docs/tracks.md: collision primitives per shape; a gate frame is 4."""
MAX_SEED = 2**62
DEFAULT_BOUNDS = ((-20.0, -20.0, -40.0), (20.0, 20.0, 40.0))


def track_rules(spec: Any) -> list[str]:
    """The documented rules an accepted track (a ``TrackSpec``) breaks."""
    broken = []

    def number(x: Any, lo: float, hi: float, what: str) -> None:
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or not lo <= x <= hi:
            broken.append(f"{what} is a finite number in [{lo:g}, {hi:g}] (got {_short(x)})")

    name = spec.name
    if not isinstance(name, str) or not 1 <= len(name) <= MAX_NAME:
        got = len(name) if isinstance(name, str) else _short(name)
        broken.append(f"a track name has 1 to {MAX_NAME} characters (got {got})")
    elif any(unicodedata.category(ch) in ("Cc", "Cs") for ch in name):
        broken.append("a track name holds no control characters")
    if not isinstance(spec.description, str):
        broken.append("description is a string")
    if spec.ground is not None:
        number(spec.ground, -POS_LIMIT, POS_LIMIT, "ground")
    lo, hi = spec.bounds or DEFAULT_BOUNDS
    for axis in range(3):
        number(lo[axis], -POS_LIMIT, POS_LIMIT, f"bounds.lo[{axis}]")
        number(hi[axis], -POS_LIMIT, POS_LIMIT, f"bounds.hi[{axis}]")
        if not lo[axis] < hi[axis]:
            broken.append("bounds.lo < bounds.hi on every axis")
    if not 2 <= len(spec.waypoints) <= MAX_WAYPOINTS:
        broken.append(f"a track has 2 to {MAX_WAYPOINTS} waypoints (got {len(spec.waypoints)})")
    if len(spec.obstacles) > MAX_OBSTACLES:
        broken.append(f"a track has at most {MAX_OBSTACLES} obstacles (got {len(spec.obstacles)})")
    points = [(w.pos, f"waypoints[{i}]") for i, w in enumerate(spec.waypoints)] + [(spec.start.pos, "start")]
    for i, w in enumerate(spec.waypoints[:MAX_WAYPOINTS + 1]):
        for k in range(3):
            number(w.pos[k], -POS_LIMIT, POS_LIMIT, f"waypoints[{i}].position")
            number(w.rpy_deg[k], -ANGLE_LIMIT, ANGLE_LIMIT, f"waypoints[{i}].rpy_deg")
        number(w.width, *WAYPOINT_SIZE, f"waypoints[{i}].size")
        number(w.height, *WAYPOINT_SIZE, f"waypoints[{i}].size")
        before = spec.waypoints[i - 1].pos if i else None
        if before is not None and _finite(w.pos) and _finite(before) and math.dist(w.pos, before) < 0.1:
            broken.append("consecutive waypoints are at least 0.1 m apart")
    for k in range(3):
        number(spec.start.rpy_deg[k], -ANGLE_LIMIT, ANGLE_LIMIT, "start.rpy_deg")
    number(spec.start.spread, 0.0, 50.0, "start.spread")
    for pos, where in points[:MAX_WAYPOINTS + 2]:
        if _finite(pos) and not all(lo[k] < pos[k] < hi[k] for k in range(3)):
            broken.append(f"{where} lies inside the bounds")
        if _finite(pos) and spec.ground is not None and pos[2] <= spec.ground:
            broken.append(f"{where} lies above the ground")
    prims = 4 * sum(bool(w.gate) for w in spec.waypoints)
    for i, o in enumerate(spec.obstacles[:MAX_OBSTACLES + 1]):
        if o.shape not in PRIMS:
            broken.append(f"obstacles[{i}].shape is one of {', '.join(PRIMS)}")
            continue
        prims += PRIMS[o.shape]
        for k in range(3):
            number(o.pos[k], -POS_LIMIT, POS_LIMIT, f"obstacles[{i}].position")
            number(o.rpy_deg[k], -ANGLE_LIMIT, ANGLE_LIMIT, f"obstacles[{i}].rpy_deg")
        for field, value in o.params.items():
            if o.shape == "tree":
                if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_SEED:
                    broken.append(f"obstacles[{i}].seed is an integer in [0, 2^62] (got {_short(value)})")
            else:
                for x in (value if isinstance(value, (list, tuple)) else [value]):
                    number(x, *OBSTACLE_SIZE, f"obstacles[{i}].{field}")
    if prims > MAX_PRIMS:
        broken.append(f"a track has at most {MAX_PRIMS} collision primitives (got {prims})")
    return sorted(set(broken))


def same_track(a: Any, b: Any) -> list[str]:
    """How two loaded tracks differ (every field but the file path); [] when they are the same."""
    fields = ("name", "description", "suite", "waypoints", "obstacles", "ground", "bounds", "start")
    return [f"{f} differs" for f in fields if getattr(a, f) != getattr(b, f)]


def _finite(v: Any) -> bool:
    return all(isinstance(x, (int, float)) and math.isfinite(x) for x in v)


def _short(x: Any) -> str:
    try:
        text = repr(x)
    except ValueError:
        text = f"<{type(x).__name__}>"
    return text if len(text) <= 40 else text[:37] + "..."


# ------------------------------------------------------------------ configs (bounded fields)

_RANGE = "dronerace_range"
_CHOICES = "dronerace_choices"


def cfg_rules(cfg: Any, prefix: str = "") -> list[str]:
    """The ``bounded(...)`` ranges and choices an accepted config tree breaks (values must be
    finite numbers inside the range, or one of the choices)."""
    broken = []
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            broken += cfg_rules(value, f"{name}.")
            continue
        lo, hi = f.metadata.get(_RANGE, (None, None))
        choices = f.metadata.get(_CHOICES)
        for x in (value if isinstance(value, tuple) else (value,)):
            if choices is not None and getattr(x, "value", x) not in choices and x not in choices:
                broken.append(f"{name} is one of {choices} (got {_short(x)})")
            if _RANGE not in f.metadata or isinstance(x, bool) or not isinstance(x, (int, float)):
                continue
            if isinstance(x, float) and not math.isfinite(x):
                broken.append(f"{name} is finite (got {x})")
            elif (lo is not None and x < lo) or (hi is not None and x > hi):
                broken.append(f"{name} lies in [{lo}, {hi}] (got {_short(x)})")
    return broken


# ------------------------------------------------------------------ replay files (docs/evaluation.md)

MAX_REPLAY_BYTES = 64 * 2**20
MAX_REPLAY_PRIMS = 100_000
REPLAY_ARRAYS = {
    "pos_w": ("<f4", ("T", "S", 3)), "quat_w": ("<f4", ("T", "S", 4)), "speed": ("<f4", ("T", "S")),
    "gates": ("<i4", ("T",)), "actions": ("<f4", ("T", 4)), "depth": ("|u1", ("T", "H", "W")),
    "crash_point_w": ("<f4", (3,)), "prim_kind": ("|i1", ("P",)), "prim_pos_w": ("<f4", ("P", 3)),
    "prim_quat_w": ("<f4", ("P", 4)), "prim_size": ("<f4", ("P", 3)), "prim_tag": ("|i1", ("P",)),
    "wp_pos_w": ("<f4", ("G", 3)), "wp_quat_w": ("<f4", ("G", 4)), "wp_size": ("<f4", ("G", 2)),
    "wp_gate": ("|b1", ("G",)), "bounds_w": ("<f4", (2, 3)),
}
"""docs/evaluation.md, *File format*: each array's dtype and shape (letters: sizes shared between arrays)."""
REPLAY_META = {"suite": str, "case": str, "env": int, "index": int, "policy": str, "termination": str,
               "crash_with": str, "gates_passed": int, "step_dt": float, "ground_z": (float, type(None))}
FINITE_ARRAYS = ("prim_pos_w", "prim_quat_w", "prim_size", "wp_pos_w", "wp_quat_w", "wp_size", "bounds_w")


def replay_rules(path: Path) -> list[str]:
    """The documented rules of a replay file that ``dronerace replay`` accepted and drew."""
    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
            names = [i.filename for i in infos]
            declared = sum(i.file_size for i in infos)
            if declared > MAX_REPLAY_BYTES:
                return [f"a replay file expands to at most 64 MiB (declares {declared / 2**20:.0f} MiB)"]
            headers = {}
            for info in infos:
                with z.open(info) as member:
                    version = np.lib.format.read_magic(member)
                    read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                            else np.lib.format.read_array_header_2_0)
                    shape, _, dtype = read(member)
                headers[info.filename.removesuffix(".npy")] = (tuple(shape), dtype)
        if sum(math.prod(s) * d.itemsize for s, d in headers.values()) > MAX_REPLAY_BYTES:
            return ["a replay file's arrays declare at most 64 MiB"]
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, struct.error) as exc:
        return [f"an accepted replay file is a readable .npz ({type(exc).__name__})"]
    broken = []
    keys = {n.removesuffix(".npy") for n in names}
    extra = keys - set(REPLAY_ARRAYS) - {"meta"}
    missing = (set(REPLAY_ARRAYS) | {"meta"}) - keys - {"depth"}
    if extra or missing or len(names) != len(set(names)):
        broken.append(f"a replay file holds exactly the documented keys (extra {sorted(extra)}, "
                      f"missing {sorted(missing)})")
        return broken
    sizes: dict[str, int] = {}
    for key, (dtype, want) in REPLAY_ARRAYS.items():
        if key not in headers:
            continue
        shape, got = headers[key]
        if got != np.dtype(dtype) or len(shape) != len(want):
            broken.append(f"{key} is {dtype} of shape {want} (got {got} {shape})")
            continue
        for n, w in zip(shape, want):
            if isinstance(w, int) and n != w:
                broken.append(f"{key} has shape {want} (got {shape})")
            elif isinstance(w, str) and sizes.setdefault(w, n) != n:
                broken.append(f"the sizes {w} of the arrays agree")
    if sizes.get("T", 1) < 1 or sizes.get("S", 1) < 1:
        broken.append("a replay has at least one step and substep")
    if sizes.get("P", 0) > MAX_REPLAY_PRIMS or sizes.get("G", 0) > MAX_REPLAY_PRIMS:
        broken.append("a replay has at most 100,000 primitives and waypoints")
    if broken:
        return broken
    with np.load(path, allow_pickle=False) as f:
        try:
            meta = json.loads(str(f["meta"][()]))
        except ValueError:
            return ["meta is a JSON object"]
        for key in FINITE_ARRAYS:
            if not np.isfinite(f[key]).all():
                broken.append(f"{key} is finite")
    if not isinstance(meta, dict) or meta.get("format") != "dronerace-replay-1":
        return [*broken, "meta is a JSON object of format dronerace-replay-1"]
    fields = set(meta) - {"format"}
    if fields != set(REPLAY_META):
        broken.append(f"meta holds exactly the documented fields (got {sorted(fields)[:12]})")
    for key, kind in REPLAY_META.items():
        value = meta.get(key)
        if key not in meta or isinstance(value, bool) and kind is not bool:
            continue
        if kind is float:
            ok = isinstance(value, (int, float)) and math.isfinite(value) and value > 0
        elif kind is int:
            ok = isinstance(value, int) and value >= 0
        elif isinstance(kind, tuple):
            ok = value is None or (isinstance(value, (int, float)) and math.isfinite(value))
        else:
            ok = isinstance(value, kind)
        if not ok:
            broken.append(f"meta.{key} has its documented type and range (got {_short(value)})")
    return broken


# ------------------------------------------------------------------ checkpoints and outputs


def nonfinite_tensors(state: Any, prefix: str = "") -> list[str]:
    """Names of the floating tensors in a (nested) checkpoint state that hold NaN or inf."""
    import torch

    out = []
    if isinstance(state, torch.Tensor):
        if state.is_floating_point() and not bool(torch.isfinite(state).all()):
            out.append(prefix or "<tensor>")
    elif isinstance(state, dict):
        for k, v in state.items():
            out += nonfinite_tensors(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(state, (list, tuple)):
        for i, v in enumerate(state):
            out += nonfinite_tensors(v, f"{prefix}[{i}]")
    elif isinstance(state, float) and not math.isfinite(state):
        out.append(prefix)
    return out


def incomplete(path: Path) -> str | None:
    """Why an output file is not whole (cut short by a full disk), or None: a PNG ends with its
    IEND chunk, an HTML page with ``</html>``, JSON parses, a CSV or JSON-lines file ends with a
    newline, an ONNX graph parses, a checkpoint loads."""
    suffix = path.suffix.lower()
    try:
        data = path.read_bytes()
    except OSError as exc:
        return f"unreadable ({exc.strerror})"
    if suffix == ".png":
        return None if data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82") else "a cut PNG"
    if suffix == ".html":
        return None if data.rstrip().endswith(b"</html>") else "a cut HTML page"
    if suffix == ".json":
        try:
            json.loads(data)
        except ValueError:
            return "cut JSON"
        return None
    if suffix in (".csv", ".jsonl"):
        return None if not data or data.endswith(b"\n") else "a cut line"
    if suffix == ".onnx":
        try:
            import onnx

            onnx.load_from_string(data)
        except Exception as exc:  # noqa: BLE001  (any parse failure means a partial graph)
            return f"a partial ONNX graph ({type(exc).__name__})"
        return None
    if suffix == ".pt":
        import io

        import torch

        try:
            torch.load(io.BytesIO(data), weights_only=True)
        except Exception as exc:  # noqa: BLE001
            return f"a partial checkpoint ({type(exc).__name__})"
        return None
    return None
