"""Recorded episodes for the replay viewer: which episodes are kept, the ``.npz`` file format.

``dronerace eval --record N`` keeps the first N episodes of every case, taken round-robin over
the envs (episode 0 of env 0, 1, ..., then episode 1 of each env ...; so on random tracks the
first N episodes lie on N different tracks), and writes each one as ``RUN/replays/<id>.npz``
(``numpy.savez_compressed``) with ``id = <suite>-<case>-env<E>-ep<K>``. A file holds the
episode at physics rate and everything needed to draw its scene; the keys are the fields of
:class:`Replay` (``depth`` is absent when the env has no camera, ``meta`` is a JSON string
with the scalar fields).
"""

from __future__ import annotations

import hashlib
import json
import math
import tokenize
import zipfile
import zlib
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

from dronerace.atomic import write_atomic
from dronerace.cfg import clip, show
from dronerace.env.terminations import Termination
from dronerace.errors import DroneraceError
from dronerace.evaluate.metrics import CRASH_WITH_NAMES, OUTCOME_NAMES
from dronerace.evaluate.recording import EpisodeTable, Recording, episode_index
from dronerace.world.scene import Kind, Tag
from dronerace.world.world import World

REPLAY_DIR = "replays"
"""Sub-directory of a run directory that holds the recorded episodes."""
FORMAT = "dronerace-replay-1"
"""``meta["format"]`` of a replay file."""
MAX_DEPTH_WIDTH = 64
"""px: wider depth frames are kept subsampled by the integer stride ceil(W / 64) along both axes
(480x270 -> 60x34), which bounds a frame to 64 x ceil(H / stride) bytes."""


@dataclass
class Replay:
    """One recorded episode on the CPU: T env steps of S physics substeps, P primitives, G waypoints."""

    suite: str
    case: str
    env: int
    """env (= random track) index within the case."""
    index: int
    """episode number within its env."""
    policy: str
    termination: str
    """the evaluation's name of its :class:`Termination` (``finished``, ``crashed``, ...; ``OUTCOME_NAMES``)."""
    crash_with: str
    """what a crash touched first (``ground``, ``gate``, ...), ``none`` otherwise."""
    gates_passed: int
    step_dt: float
    """s per env step (policy rate); the substep is ``step_dt / S``."""
    pos_w: np.ndarray
    """(T, S, 3) float32 m, world frame: body origin after each substep."""
    quat_w: np.ndarray
    """(T, S, 4) float32 (w, x, y, z), body -> world, after each substep."""
    speed: np.ndarray
    """(T, S) float32 m/s: world-frame speed after each substep."""
    gates: np.ndarray
    """(T,) int32: waypoints passed in the episode after each step."""
    actions: np.ndarray
    """(T, 4) float32 AETR in [-1, 1]: the action of each step."""
    depth: np.ndarray | None
    """(T, H, W) uint8: the depth frame the policy saw before each step's action,
    ``round(255 * min(planar depth / max_depth, 1))`` (255 = far or no hit), subsampled to at most
    :data:`MAX_DEPTH_WIDTH` px wide; None without camera."""
    crash_point_w: np.ndarray
    """(3,) float32 m, world frame: body origin at the substep of the first contact; NaN unless crashed."""
    prim_kind: np.ndarray
    """(P,) int8, a :class:`dronerace.world.scene.Kind`: the active primitives of the episode's scene."""
    prim_pos_w: np.ndarray
    """(P, 3) float32 m, world frame: primitive centres."""
    prim_quat_w: np.ndarray
    """(P, 4) float32 (w, x, y, z), primitive -> world."""
    prim_size: np.ndarray
    """(P, 3) float32 m, per kind as in :mod:`dronerace.world.scene`."""
    prim_tag: np.ndarray
    """(P,) int8, a :class:`dronerace.world.scene.Tag`."""
    wp_pos_w: np.ndarray
    """(G, 3) float32 m, world frame: waypoint (gate) centres."""
    wp_quat_w: np.ndarray
    """(G, 4) float32 (w, x, y, z), waypoint -> world (x = pass-through normal)."""
    wp_size: np.ndarray
    """(G, 2) float32 m: width (waypoint y) and height (waypoint z) of the pass-through rectangle."""
    wp_gate: np.ndarray
    """(G,) bool: physical bars surround the waypoint."""
    ground_z: float
    """m, world frame: top of the ground, -inf for no ground."""
    bounds_w: np.ndarray
    """(2, 3) float32 m, world frame: lower and upper corner of the virtual walls."""

    @property
    def id(self) -> str:
        """The episode id of ``dronerace replay --episode`` and the file stem."""
        return f"{self.suite}-{slug(self.case)}-env{self.env}-ep{self.index}"


_META = ("suite", "case", "env", "index", "policy", "termination", "crash_with", "gates_passed", "step_dt",
         "ground_z")
_ARRAYS = tuple(f.name for f in fields(Replay) if f.name not in _META)


def replay_episodes(count: int, num_envs: int, episodes_per_env: int) -> list[tuple[int, int]]:
    """The (env, episode index) pairs of the first ``count`` episodes, round-robin over the envs."""
    total = min(count, num_envs * episodes_per_env)
    return [(k % num_envs, k // num_envs) for k in range(total)]


def cut_replays(rec: Recording, table: EpisodeTable, episodes_per_env: int, world: World,
                step_dt: float, count: int) -> list[Replay]:
    """The first ``count`` episodes of a rollout as replays (suite, case and policy left empty).

    Args:
        rec: the rollout on the CPU, with ``actions`` (and ``depth`` if the env has a camera)
            recorded for envs 0..K-1, K = min(count, N).
        table: its episode table (:func:`dronerace.evaluate.recording.split_episodes`).
        world: the rollout's worlds on the CPU, all N envs (one track per env for the whole case).
    """
    if rec.actions is None:
        raise ValueError("cut_replays: the rollout recorded no actions (record=0)")
    episode_id, active = episode_index(rec.done, episodes_per_env)
    out = []
    for env, index in replay_episodes(count, rec.done.shape[0], episodes_per_env):
        row = env * episodes_per_env + index
        steps = (active[env] & (episode_id[env] == row)).nonzero().squeeze(-1)
        termination = Termination(int(table.termination[row]))
        crash = np.full(3, np.nan, dtype=np.float32)
        if termination == Termination.COLLISION:
            last = int(steps[-1])
            crash = rec.pos_w[env, last, max(int(rec.crash_substep[env, last]), 0)].numpy().astype(np.float32)
        scene, wps = world.scene, world.waypoints
        live = scene.active[env]
        out.append(Replay(
            suite="", case="", env=env, index=index, policy="", termination=OUTCOME_NAMES[termination],
            crash_with=CRASH_WITH_NAMES[int(table.crash_with[row])], gates_passed=int(table.gates_passed[row]),
            step_dt=step_dt, pos_w=_f32(rec.pos_w[env, steps]), quat_w=_f32(rec.quat_w[env, steps]),
            speed=_f32(rec.speed[env, steps]), gates=rec.gates_passed[env, steps].numpy().astype(np.int32),
            actions=_f32(rec.actions[env, steps]),
            depth=None if rec.depth is None else rec.depth[env, steps].numpy(),
            crash_point_w=crash, prim_kind=scene.kind[env, live].numpy().astype(np.int8),
            prim_pos_w=_f32(scene.pos_w[env, live]), prim_quat_w=_f32(scene.quat_w[env, live]),
            prim_size=_f32(scene.size[env, live]), prim_tag=scene.tag[env, live].numpy().astype(np.int8),
            wp_pos_w=_f32(wps.pos_w[env]), wp_quat_w=_f32(wps.quat_w[env]),
            wp_size=_f32(torch.stack((wps.width[env], wps.height[env]), -1)), wp_gate=wps.gate[env].numpy(),
            ground_z=float(scene.ground_z[env]),
            bounds_w=_f32(torch.stack((world.bounds_lo_w[env], world.bounds_hi_w[env])))))
    return out


def save_replay(path: Path, replay: Replay) -> Path:
    """Write ``replay`` as a compressed ``.npz`` (see the module docstring), atomically."""
    meta = {k: getattr(replay, k) for k in _META}
    meta["ground_z"] = None if not math.isfinite(replay.ground_z) else replay.ground_z
    meta["format"] = FORMAT
    arrays = {k: getattr(replay, k) for k in _ARRAYS if getattr(replay, k) is not None}
    return write_atomic(path, lambda f: np.savez_compressed(f, meta=np.array(json.dumps(meta)), **arrays))


MAX_REPLAY_BYTES = 64 * 2**20
"""Most bytes the arrays of one replay file may expand to when loaded (64 MiB; an eval replay of a
60 s episode with the 60x34 depth frames is about 4 MB). The limit is checked on the sizes the
file declares, before anything is decompressed: a 1 MB hand-made file once expanded to a 1.6 GB page."""
MAX_REPLAY_PRIMS = 100_000
"""Most scene primitives or waypoints of a replay file (each becomes a JSON object of the page)."""

_F32, _I32, _I8, _U8, _BOOL = (np.dtype(t) for t in ("<f4", "<i4", "i1", "u1", "?"))
_SPEC: dict[str, tuple[np.dtype, tuple[str | int, ...]]] = {
    "pos_w": (_F32, ("T", "S", 3)), "quat_w": (_F32, ("T", "S", 4)), "speed": (_F32, ("T", "S")),
    "gates": (_I32, ("T",)), "actions": (_F32, ("T", 4)), "depth": (_U8, ("T", "H", "W")),
    "crash_point_w": (_F32, (3,)), "prim_kind": (_I8, ("P",)), "prim_pos_w": (_F32, ("P", 3)),
    "prim_quat_w": (_F32, ("P", 4)), "prim_size": (_F32, ("P", 3)), "prim_tag": (_I8, ("P",)),
    "wp_pos_w": (_F32, ("G", 3)), "wp_quat_w": (_F32, ("G", 4)), "wp_size": (_F32, ("G", 2)),
    "wp_gate": (_BOOL, ("G",)), "bounds_w": (_F32, (2, 3)),
}
"""Each array of a replay file: its dtype and shape (letters: sizes shared between arrays)."""
assert set(_SPEC) == set(_ARRAYS)
_OPTIONAL = ("depth",)
_FINITE = ("prim_pos_w", "prim_quat_w", "prim_size", "wp_pos_w", "wp_quat_w", "wp_size", "bounds_w")
"""Arrays the viewer writes as JSON numbers (NaN or inf would break the page)."""
_META_TYPES = {"suite": str, "case": str, "env": int, "index": int, "policy": str, "termination": str,
               "crash_with": str, "gates_passed": int, "step_dt": float, "ground_z": float}


def load_replay(path: Path) -> Replay:
    """Read a replay file written by :func:`save_replay`, checking it first: its entries (no unknown,
    none missing), the sizes its arrays declare (at most :data:`MAX_REPLAY_BYTES` in all, before
    any is decompressed), each array's dtype and shape and that the shared sizes (steps, substeps,
    primitives, waypoints) agree, and the ``meta`` fields and their types.

    Raises:
        DroneraceError: not a readable replay file; the message names the file and the problem.
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as z:
            headers = _check_entries(path, z)
        with np.load(path, allow_pickle=False) as f:
            meta_text = str(f["meta"][()])
            arrays = {k: f[k] if k in headers else None for k in _ARRAYS}
    except DroneraceError:
        raise
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error, NotImplementedError,
            RuntimeError, SyntaxError, tokenize.TokenError) as exc:  # the last two: numpy parsing a garbled header
        raise DroneraceError(f"{path}: cannot read the replay file, truncated or not a replay "
                             f"({type(exc).__name__}: {clip(str(exc), 300)})") from None
    meta = _check_meta(path, meta_text)
    _check_values(path, arrays)
    return Replay(**meta, **arrays)


def _check_entries(path: Path, z: zipfile.ZipFile) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """The (shape, dtype) each entry of an open replay archive declares, all checked."""
    infos = z.infolist()
    names = [i.filename for i in infos]
    allowed = {f"{k}.npy" for k in ("meta", *_ARRAYS)}
    unknown = sorted({n for n in names if n not in allowed})
    if unknown:
        raise DroneraceError(f"{path}: not a dronerace replay file: unknown entries {', '.join(show(n, 60) for n in unknown[:5])}")
    if len(set(names)) != len(names):
        raise DroneraceError(f"{path}: not a dronerace replay file: an entry appears twice")
    missing = [k for k in ("meta", *_ARRAYS) if f"{k}.npy" not in names and k not in _OPTIONAL]
    if missing:
        raise DroneraceError(f"{path}: not a complete dronerace replay file: no {', '.join(missing)}")
    declared = sum(i.file_size for i in infos)
    if declared > MAX_REPLAY_BYTES:
        raise DroneraceError(f"{path}: the replay file expands to {_mib(declared)}, more than the limit of "
                             f"{_mib(MAX_REPLAY_BYTES)} for a replay file (refused before decompressing)")
    headers: dict[str, tuple[tuple[int, ...], np.dtype]] = {}
    total = 0
    for info in infos:
        key = info.filename[:-4]
        with z.open(info) as member:
            version = np.lib.format.read_magic(member)
            read = {(1, 0): np.lib.format.read_array_header_1_0,
                    (2, 0): np.lib.format.read_array_header_2_0}.get(version)
            if read is None:
                raise DroneraceError(f"{path}: {key}: unsupported .npy format version {show(version, 40)}")
            shape, fortran, dtype = read(member)
            header_end = member.tell()
        nbytes = math.prod(shape) * dtype.itemsize
        total += nbytes
        if total > MAX_REPLAY_BYTES:
            raise DroneraceError(f"{path}: its arrays declare more than {_mib(MAX_REPLAY_BYTES)}, the limit of a "
                                 "replay file (refused before decompressing)")
        if header_end + nbytes > info.file_size:
            raise DroneraceError(f"{path}: {key}: truncated (declares {nbytes} bytes of data, the entry holds "
                                 f"{max(info.file_size - header_end, 0)})")
        headers[key] = (tuple(shape), dtype)
    mshape, mdtype = headers.pop("meta")
    if mshape != () or mdtype.kind != "U":
        raise DroneraceError(f"{path}: meta: expected a JSON string, got a {clip(str(mdtype), 80)} array of shape {show(mshape, 80)}")
    _check_shapes(path, headers)
    return headers


def _check_shapes(path: Path, headers: dict[str, tuple[tuple[int, ...], np.dtype]]) -> None:
    sizes: dict[str, tuple[int, str]] = {}  # letter -> (size, the array it came from)
    for key, (shape, dtype) in headers.items():
        want_dtype, want = _SPEC[key]
        if dtype != want_dtype:
            raise DroneraceError(f"{path}: {key}: expected dtype {want_dtype.name}, got {clip(str(dtype), 80)}")
        if len(shape) != len(want):
            raise DroneraceError(f"{path}: {key}: expected shape ({', '.join(map(str, want))}), got {show(shape, 80)}")
        for axis, (n, w) in enumerate(zip(shape, want)):
            if isinstance(w, int):
                if n != w:
                    raise DroneraceError(f"{path}: {key}: expected shape ({', '.join(map(str, want))}), got {show(shape, 80)}")
            elif w in sizes and sizes[w][0] != n:
                raise DroneraceError(f"{path}: {key}: axis {axis} has {n} entries, {sizes[w][1]} has {sizes[w][0]} "
                                     f"({w} must agree)")
            else:
                sizes.setdefault(w, (n, key))
    for letter, what in (("T", "steps"), ("S", "substeps"), ("H", "depth rows"), ("W", "depth columns")):
        if letter in sizes and sizes[letter][0] < 1:
            raise DroneraceError(f"{path}: {sizes[letter][1]}: an episode has at least one of its {what}, got 0")
    for letter, what in (("P", "primitives"), ("G", "waypoints")):
        if sizes[letter][0] > MAX_REPLAY_PRIMS:
            raise DroneraceError(f"{path}: {sizes[letter][0]} {what}, more than the limit {MAX_REPLAY_PRIMS}")


def _check_meta(path: Path, text: str) -> dict:
    try:
        meta = json.loads(text)
    except (ValueError, RecursionError):
        raise DroneraceError(f"{path}: meta: not valid JSON") from None
    if not isinstance(meta, dict):
        raise DroneraceError(f"{path}: meta: expected a JSON object, got {type(meta).__name__}")
    if meta.get("format") != FORMAT:
        raise DroneraceError(f"{path}: not a dronerace replay file (format {show(meta.get('format'), 40)})")
    meta.pop("format")
    keys = set(meta)
    if keys != set(_META):
        extra, missing = sorted(keys - set(_META)), [k for k in _META if k not in keys]
        raise DroneraceError(f"{path}: meta: " + "; ".join(
            ([f"missing {', '.join(missing)}"] if missing else []) + ([f"unknown {', '.join(map(show, extra))}"]
                                                                      if extra else [])))
    for key, kind in _META_TYPES.items():
        value = meta[key]
        if key == "ground_z" and value is None:
            meta[key] = -math.inf
            continue
        ok = (not isinstance(value, bool) and (isinstance(value, (int, float)) if kind is float else
                                               isinstance(value, kind)))
        if ok and kind is int:
            ok = value >= 0
        if ok and kind is float:
            ok = math.isfinite(value) and (value > 0 or key != "step_dt")
        if ok and kind is str:
            ok = _is_text(value)
        if not ok:
            want = {str: "a string of Unicode text", int: "an integer >= 0", float: "a finite number"}[kind]
            raise DroneraceError(f"{path}: meta.{key}: expected {want}{' > 0' if key == 'step_dt' else ''}, "
                                 f"got {show(value, 40)}")
        if kind is float:
            meta[key] = float(value)
    return meta


def _is_text(value: str) -> bool:
    """Whether ``value`` is Unicode text (JSON's ``"\\ud800"`` escape gives a lone surrogate, which no
    file or page can hold)."""
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def _check_values(path: Path, arrays: dict[str, np.ndarray | None]) -> None:
    for key in _FINITE:
        if not np.isfinite(arrays[key]).all():
            raise DroneraceError(f"{path}: {key}: holds NaN or inf")
    if not np.isin(arrays["prim_kind"], [int(k) for k in Kind]).all():
        raise DroneraceError(f"{path}: prim_kind: values must be {', '.join(f'{int(k)} ({k.name.lower()})' for k in Kind)}")
    if not np.isin(arrays["prim_tag"], [int(t) for t in Tag]).all():
        raise DroneraceError(f"{path}: prim_tag: values must be {', '.join(f'{int(t)} ({t.name.lower()})' for t in Tag)}")


def _mib(n: int) -> str:
    return f"{n / 2**20:.1f} MiB" if n < 2**30 else f"{n / 2**30:.1f} GiB"


def _f32(x: Tensor) -> np.ndarray:
    return x.float().numpy()


SLUG_MAX = 80
"""Most characters of a :func:`slug` (a file name has at most 255 bytes, and a slug is only part of one)."""


def slug(name: str) -> str:
    """``name`` made a safe part of a file name: every character but ASCII letters, digits and
    ``-_.`` replaced by ``_``, a leading dot too (no hidden file, no ``..``), ``_`` for an empty
    name, and one longer than :data:`SLUG_MAX` cut, with a hash of the whole name kept unique.

    Names come from files a user gives (a track's ``name``): a slug never holds a path
    separator, a NUL or a non-ASCII byte, so ``folder / f"{slug(name)}.png"`` stays in ``folder``.
    """
    text = "".join(ch if (ch.isascii() and ch.isalnum()) or ch in "-_." else "_" for ch in name)
    if text.startswith("."):
        text = "_" + text[1:]
    if len(text) > SLUG_MAX:
        digest = hashlib.sha256(name.encode("utf-8", "surrogatepass")).hexdigest()[:8]
        text = f"{text[:SLUG_MAX - 9]}-{digest}"
    return text or "_"
