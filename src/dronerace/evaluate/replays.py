"""Recorded episodes for the replay viewer: which episodes are kept, the ``.npz`` file format, listing.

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
import zipfile
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

from dronerace.errors import DroneraceError
from dronerace.env.terminations import Termination
from dronerace.evaluate.metrics import CRASH_WITH_NAMES, OUTCOME_NAMES
from dronerace.evaluate.recording import EpisodeTable, Recording, episode_index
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
    """Write ``replay`` as a compressed ``.npz`` (see the module docstring)."""
    meta = {k: getattr(replay, k) for k in _META}
    meta["ground_z"] = None if not math.isfinite(replay.ground_z) else replay.ground_z
    meta["format"] = FORMAT
    arrays = {k: getattr(replay, k) for k in _ARRAYS if getattr(replay, k) is not None}
    np.savez_compressed(path, meta=np.array(json.dumps(meta)), **arrays)
    return path


def load_replay(path: Path) -> Replay:
    """Read a replay file written by :func:`save_replay`.

    Raises:
        DroneraceError: not a readable replay file.
    """
    try:
        with np.load(path, allow_pickle=False) as f:
            meta = json.loads(str(f["meta"]))
            if meta.get("format") != FORMAT:
                raise DroneraceError(f"{path}: not a dronerace replay file (format {meta.get('format')!r})")
            arrays = {k: f[k] if k in f.files else None for k in _ARRAYS}
    except DroneraceError:
        raise
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as exc:
        raise DroneraceError(f"{path}: cannot read the replay file ({exc})") from None
    meta.pop("format")
    meta["ground_z"] = -math.inf if meta["ground_z"] is None else meta["ground_z"]
    return Replay(**meta, **arrays)


def replay_files(run_dir: Path) -> list[Path]:
    """The replay files of a run directory, sorted by name.

    Raises:
        DroneraceError: ``run_dir`` is not a directory, or it holds no recorded episode.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise DroneraceError(f"replay: {run_dir} is not a directory (give an eval run directory)")
    files = sorted((run_dir / REPLAY_DIR).glob("*.npz"))
    if not files:
        raise DroneraceError(f"replay: {run_dir} holds no recorded episodes (run `dronerace eval ... "
                             f"--record N --out {run_dir}` first)")
    return files


def replay_path(run_dir: Path, episode: str | None) -> Path:
    """The file of episode id ``episode`` in a run directory; None = the first one (sorted by id).

    Raises:
        DroneraceError: no recordings, or an unknown episode id (the message lists the known ones).
    """
    files = replay_files(run_dir)
    if episode is None:
        return files[0]
    by_id = {f.stem: f for f in files}
    if episode not in by_id:
        shown = ", ".join(list(by_id)[:10]) + (", ..." if len(by_id) > 10 else "")
        raise DroneraceError(f"replay: no episode {episode!r} in {run_dir} (known: {shown}; "
                             "see `dronerace replay RUN_DIR --list`)")
    return by_id[episode]


def format_listing(run_dir: Path) -> str:
    """One line per recorded episode: id, case, outcome (``dronerace replay RUN_DIR --list``)."""
    lines = []
    for path in replay_files(run_dir):
        r = load_replay(path)
        outcome = r.termination + (f" ({r.crash_with})" if r.termination == "crashed" else "")
        lines.append(f"{path.stem}\t{r.suite}/{r.case}\tepisode {r.index} on env {r.env}\t{outcome}, "
                     f"{r.gates_passed} gates, {r.actions.shape[0] * r.step_dt:.2f} s")
    return "\n".join(lines)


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
