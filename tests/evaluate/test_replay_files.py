"""Hostile replay files: hand-edited, truncated or decompression-bomb ``.npz`` files are clear errors
(issue "Hostile inputs and faults, second round"), checked before anything is decompressed."""

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from dronerace.cli import main
from dronerace.errors import DroneraceError
from dronerace.evaluate.replays import FORMAT, MAX_REPLAY_BYTES, REPLAY_DIR, Replay, load_replay, save_replay

T, S, P, G = 3, 2, 2, 2


def _replay(**changes) -> Replay:
    f32 = np.float32
    quat = np.zeros((T, S, 4), f32)
    quat[..., 0] = 1
    fields = dict(
        suite="custom", case="tiny", env=0, index=0, policy="scripted", termination="finished", crash_with="none",
        gates_passed=2, step_dt=0.04, pos_w=np.zeros((T, S, 3), f32), quat_w=quat, speed=np.ones((T, S), f32),
        gates=np.arange(T, dtype=np.int32), actions=np.zeros((T, 4), f32), depth=np.zeros((T, 4, 5), np.uint8),
        crash_point_w=np.full(3, np.nan, f32), prim_kind=np.zeros(P, np.int8), prim_pos_w=np.zeros((P, 3), f32),
        prim_quat_w=np.tile(np.array([1, 0, 0, 0], f32), (P, 1)), prim_size=np.ones((P, 3), f32),
        prim_tag=np.zeros(P, np.int8), wp_pos_w=np.zeros((G, 3), f32),
        wp_quat_w=np.tile(np.array([1, 0, 0, 0], f32), (G, 1)), wp_size=np.ones((G, 2), f32),
        wp_gate=np.ones(G, bool), ground_z=0.0, bounds_w=np.array([[-20, -20, -40], [20, 20, 40]], f32))
    return Replay(**(fields | changes))


def _entries(replay: Replay) -> dict[str, np.ndarray]:
    """What save_replay writes, as a dict to edit."""
    out = {}
    meta = {k: getattr(replay, k) for k in ("suite", "case", "env", "index", "policy", "termination", "crash_with",
                                            "gates_passed", "step_dt", "ground_z")}
    out["meta"] = np.array(json.dumps(meta | {"format": FORMAT}))
    for k, v in vars(replay).items():
        if isinstance(v, np.ndarray):
            out[k] = v
    return out


def _run_dir(tmp_path: Path, entries: dict[str, np.ndarray] | None = None, raw: bytes | None = None) -> Path:
    folder = tmp_path / "run" / REPLAY_DIR
    folder.mkdir(parents=True)
    path = folder / "custom-tiny-env0-ep0.npz"
    if raw is not None:
        path.write_bytes(raw)
    else:
        np.savez_compressed(path, **entries)
    return tmp_path / "run"


def _replay_fails(run: Path, capsys, message: str) -> str:
    assert main(["replay", str(run)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: ") and err.count("\n") == 1, err
    assert message in err, err
    assert "custom-tiny-env0-ep0.npz" in err
    assert not list((run / REPLAY_DIR).glob("*.html"))
    return err


def test_a_valid_synthetic_replay_renders(tmp_path: Path, capsys) -> None:
    run = _run_dir(tmp_path, _entries(_replay()))
    assert main(["replay", str(run)]) == 0
    assert (run / REPLAY_DIR / "custom-tiny-env0-ep0.html").is_file()
    path = save_replay(tmp_path / "again.npz", load_replay(run / REPLAY_DIR / "custom-tiny-env0-ep0.npz"))
    assert load_replay(path).gates_passed == 2
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary file left


def _bomb(path: Path, key: str, shape: tuple[int, ...], dtype: str, others: dict[str, np.ndarray]) -> None:
    """An .npz whose ``key`` entry is a compressed run of zeros: a few hundred kB expanding to ``shape``."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for k, v in others.items():
            if k != key:
                with z.open(f"{k}.npy", "w") as f:
                    np.lib.format.write_array(f, v, allow_pickle=False)
        with z.open(f"{key}.npy", "w", force_zip64=True) as f:
            np.lib.format.write_array_header_1_0(f, {"descr": np.dtype(dtype).str, "fortran_order": False,
                                                     "shape": shape})
            chunk = bytes(2**20)
            total = int(np.prod(shape)) * np.dtype(dtype).itemsize
            for _ in range(total // len(chunk)):
                f.write(chunk)
            f.write(bytes(total % len(chunk)))


def test_a_decompression_bomb_is_refused_before_decompressing(tmp_path: Path, capsys) -> None:
    """Issue: a 1.17 MB .npz produced a 1.6 GB page using 6.2 GB of memory."""
    entries = _entries(_replay())
    folder = tmp_path / "run" / REPLAY_DIR
    folder.mkdir(parents=True)
    frames = MAX_REPLAY_BYTES // (4 * 5) + 1000  # depth frames of 4x5 px: just over the limit
    _bomb(folder / "custom-tiny-env0-ep0.npz", "depth", (frames, 4, 5), "u1", entries)
    assert (folder / "custom-tiny-env0-ep0.npz").stat().st_size < 2**20
    _replay_fails(tmp_path / "run", capsys, "more than the limit of 64.0 MiB")


def test_declared_sizes_count_before_the_zip_sizes(tmp_path: Path) -> None:
    """An entry whose .npy header declares far more data than the entry holds is refused by its header
    (numpy would allocate the declared array before reading it)."""
    entries = _entries(_replay())
    path = tmp_path / "r.npz"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for k, v in entries.items():
            with z.open(f"{k}.npy", "w") as f:
                if k == "speed":
                    np.lib.format.write_array_header_1_0(f, {"descr": "<f4", "fortran_order": False,
                                                             "shape": (10**9, S)})
                    f.write(bytes(100))
                else:
                    np.lib.format.write_array(f, v, allow_pickle=False)
    with pytest.raises(DroneraceError, match="limit of a replay file"):
        load_replay(path)


def _edit(**changes) -> dict[str, np.ndarray]:
    entries = _entries(_replay())
    for k, v in changes.items():
        if v is None:
            del entries[k]
        else:
            entries[k] = v
    return entries


def _meta(**changes) -> np.ndarray:
    meta = json.loads(str(_entries(_replay())["meta"]))
    for k, v in changes.items():
        if v is ...:
            del meta[k]
        else:
            meta[k] = v
    return np.array(json.dumps(meta))


@pytest.mark.parametrize(("entries", "message"), [
    (_edit(pos_w=None), "no pos_w"),  # issue: rendered a blank viewer with exit 0
    (_edit(pos_w=np.zeros((0, S, 3), np.float32), quat_w=np.zeros((0, S, 4), np.float32),
           speed=np.zeros((0, S), np.float32), gates=np.zeros(0, np.int32), actions=np.zeros((0, 4), np.float32),
           depth=np.zeros((0, 4, 5), np.uint8)), "at least one of its steps"),
    (_edit(meta=None), "no meta"),
    (_edit(pos_w=np.zeros((T, S, 3))), "pos_w: expected dtype float32, got float64"),
    (_edit(quat_w=np.zeros((T + 1, S, 4), np.float32)), "quat_w: axis 0 has 4 entries, pos_w has 3"),
    (_edit(actions=np.zeros((T, 5), np.float32)), "actions: expected shape (T, 4), got (3, 5)"),
    (_edit(prim_kind=np.zeros((P, 1), np.int8)), "prim_kind: expected shape (P), got (2, 1)"),
    (_edit(wp_gate=np.ones(G + 1, bool)), "wp_gate: axis 0 has 3 entries, wp_pos_w has 2"),
    (_edit(extra=np.zeros(1)), "unknown entries 'extra.npy'"),
    (_edit(meta=np.array(1.0)), "meta: expected a JSON string"),
    (_edit(meta=np.array("[1, 2]")), "meta: expected a JSON object"),  # issue: AttributeError
    (_edit(meta=np.array("{not json")), "meta: not valid JSON"),
    (_edit(meta=_meta(ground_z=...)), "meta: missing ground_z"),  # issue: KeyError
    (_edit(meta=_meta(colour="red")), "meta: unknown 'colour'"),  # issue: TypeError
    (_edit(meta=_meta(step_dt="fast")), "meta.step_dt: expected a finite number > 0"),
    (_edit(meta=_meta(env=-1)), "meta.env: expected an integer >= 0"),
    (_edit(meta=_meta(format="other")), "not a dronerace replay file (format 'other')"),
    (_edit(prim_pos_w=np.full((P, 3), np.nan, np.float32)), "prim_pos_w: holds NaN or inf"),
    (_edit(prim_kind=np.full(P, 9, np.int8)), "prim_kind: values must be"),
], ids=lambda x: x if isinstance(x, str) else "")
def test_hand_edited_replay_files_are_clear_errors(entries, message: str, tmp_path: Path, capsys) -> None:
    _replay_fails(_run_dir(tmp_path, entries), capsys, message)


def test_truncated_replay_files_are_clear_errors(tmp_path: Path, capsys) -> None:
    good = tmp_path / "good.npz"
    save_replay(good, _replay())
    data = good.read_bytes()
    for i, cut in enumerate((len(data) // 2, len(data) - 30, 40)):
        run = _run_dir(tmp_path / str(i), raw=data[:cut])
        _replay_fails(run, capsys, "cannot read the replay file")
    # a member cut short inside a well-formed archive (issue: EOFError)
    with zipfile.ZipFile(good) as z:
        raw = {name: z.read(name) for name in z.namelist()}
    raw["speed.npy"] = raw["speed.npy"][:-8]
    path = tmp_path / "short.npz"
    with zipfile.ZipFile(path, "w") as z:
        for name, blob in raw.items():
            z.writestr(name, blob)
    with pytest.raises(DroneraceError, match=r"speed: truncated \(declares 24 bytes of data, the entry holds 16\)"):
        load_replay(path)
