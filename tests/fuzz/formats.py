"""Hypothesis strategies of fuzz cases, one per file format (or interface) the project reads.

=============  ==========================================================================
format         input, and the entry points that read it
=============  ==========================================================================
track          track YAML: ``load_track`` + ``to_world``; a sample through ``dronerace track show``
env_config     env preset YAML: ``load_env_cfg``
train_config   train preset YAML: ``load_train_cfg``; a sample through ``dronerace train`` (1 iteration)
override       ``key.sub=value`` overrides: ``load_env_cfg`` / ``load_train_cfg`` of a shipped preset
replay         replay ``.npz``: ``dronerace replay RUN_DIR`` (``--list``, ``--out``, ``--episode``)
checkpoint     ``.pt``: ``checkpoint_env_cfg`` + ``resolve_policy`` (as eval loads it); a sample
               through ``dronerace eval --quick``, ``export``, ``interpolate`` and ``train policy.warm_start=``
run_dir        config.yaml, meta.json, progress.jsonl, checkpoints of a run: ``dronerace train --resume``
cli            argv of every command, hostile values: ``dronerace.cli.main``
gym            ``RacingGymEnv.reset(seed)`` / ``step(action)``, ``RacingVectorEnv(num_envs)``
disk           a command that writes files, under a file-size limit (a full disk)
interrupt      ``dronerace train`` with two or three SIGINTs at random moments (double Ctrl-C)
=============  ==========================================================================

Inputs come from templates that the project under test made or ships (:func:`fuzz.entries.
make_templates`), edited by :mod:`fuzz.yamltext` (YAML) or by the byte and array edits here.
"""

from __future__ import annotations

import copy
import io
import json
import math
import os
import pickle
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
import yaml
from hypothesis import strategies as st

from fuzz import yamltext as yt
from fuzz.entries import TINY_TRAIN
from fuzz.harness import Case

CLI_LIMIT_S = 30.0
"""CPU s: the time bound of a command (the issue's: no case over 30 s)."""
LOADER_LIMIT_S = 10.0
"""CPU s: the time bound of a loader call."""
RESUME_ARGS = ["run.progress_bar=false"]
TRAIN_CLI = [*TINY_TRAIN, "run.iterations=1", "run.torch_threads=1"]
"""What every sampled ``train`` command line adds: one tiny iteration of eager PPO on one thread."""
TRAIN_FORCED = ["ppo.num_steps_per_env=8", "ppo.num_learning_epochs=1", "run.iterations=1", "run.progress_bar=false",
                "env.sim.compile=false", "run.torch_threads=1"]
"""Overrides after a fuzzed train preset: its cost bounded, its other fields left as fuzzed."""
TINY_TRAIN_DOC = {"env_preset": "state", "num_envs": 4, "env": {"sim": {"compile": False}},
                  "ppo": {"num_steps_per_env": 8, "minibatch_size": 16, "num_learning_epochs": 1},
                  "run": {"iterations": 1, "progress_bar": False, "save_interval": 1}}
"""A train preset whose one iteration takes a fraction of a second."""


@dataclass(frozen=True)
class Templates:
    """Valid inputs (see :func:`fuzz.entries.make_templates`) and the sandbox root."""

    root: str
    tiny_track: str
    tracks: dict[str, str]
    env_presets: dict[str, str]
    train_presets: dict[str, str]
    run: dict[str, bytes]
    replay: tuple[str, bytes]

    @property
    def checkpoint(self) -> bytes:
        return self.run["checkpoints/model_000001.pt"]


def weighted(options: dict[str, int]) -> st.SearchStrategy[str]:
    """One of ``options``' keys, each as often as its weight."""
    return st.sampled_from([k for k, w in options.items() for _ in range(w)])


def doc_of(text: str) -> Any:
    return yt.to_model(yaml.safe_load(text))


def _dump(value: Any) -> bytes:
    return yt.emit(yt.to_model(value)).encode()


@st.composite
def hostile_yaml(draw, template: Any, root: str) -> tuple[bytes, tuple[str, ...]]:
    """A mutated, emitted and maybe damaged YAML file of ``template`` (bytes, notes)."""
    mutated = draw(yt.mutations(template, root))
    data, damage = draw(yt.damage(yt.emit(mutated.doc)))
    return data, mutated.notes + ((f"bytes: {damage}",) if damage != "none" else ())


def raw_text() -> st.SearchStrategy[bytes]:
    """Files that are no YAML mapping at all: random text and bytes, empty files, a lone scalar."""
    return st.one_of(st.binary(max_size=200), st.text(max_size=200).map(str.encode),
                     st.sampled_from([b"", b"\n", b"~", b"[]", b"- 1\n- 2\n", b"42", b"{", b"\xff\xfe", b"\x00" * 8,
                                      b"---\na: 1\n---\nb: 2\n", b"%YAML 2.0\n---\na: 1\n"]))


# ------------------------------------------------------------------ track


def track(t: Templates) -> st.SearchStrategy[Case]:
    return _track(t)


@st.composite
def _track(draw, t: Templates) -> Case:
    name = draw(st.sampled_from(sorted(t.tracks)))
    template = doc_of(t.tracks[name])
    variant = draw(weighted({"mutate": 10, "respell": 3, "flood": 2, "name": 3, "raw": 1}))
    files: dict[str, bytes] = {}
    args: dict[str, Any] = {"file": "in/track.yaml"}
    must_accept, notes = False, [f"from {name}", variant]
    if variant == "mutate":
        data, more = draw(hostile_yaml(template, t.root))
        notes += more
    elif variant == "respell":
        data = yt.emit(draw(yt.respelled(template))).encode()
        files["in/orig.yaml"] = t.tracks[name].encode()
        args["same_as"], must_accept = "in/orig.yaml", True
    elif variant == "flood":
        n = draw(st.integers(100, 25_000))
        shape = draw(st.sampled_from([
            {"shape": "box", "position": [15.0, 15.0, 30.0], "size": [0.2, 0.2, 0.2]},
            {"shape": "tree", "position": [15.0, 15.0, 25.0], "seed": 3},
            {"shape": "wireframe", "position": [15.0, 15.0, 30.0], "size": [1.0, 1.0, 1.0], "bar": 0.1}]))
        item = yt.to_model(shape)
        aliased = draw(st.booleans())
        obstacles = [yt.Anchor("o", item)] + [yt.Alias("o")] * (n - 1) if aliased else [item] * n
        doc = yt.Pairs([(k, v) for k, v in template if k != "obstacles"] + [("obstacles", obstacles)])
        data = yt.emit(doc).encode()
        notes.append(f"{n} {shape['shape']} obstacles{' by alias' if aliased else ''}")
    elif variant == "name":
        hostile = draw(yt.hostile_names(t.root))
        doc = yt.Pairs([(k, v) for k, v in template if k != "name"] + [("name", hostile)])
        data = yt.emit(doc).encode()
        notes.append(f"name {hostile[:60]!r}")
    else:
        data = draw(raw_text())
    files["in/track.yaml"] = data
    if draw(st.integers(0, 24)) == 0 or (variant == "name" and draw(st.integers(0, 3)) == 0):
        out = draw(st.sampled_from([[], ["--out", "."], ["--out", "x.png"], ["--out", "sub/x.png"]]))
        return Case("track", "cli", files, {"argv": ["track", "show", "../in/track.yaml", *out]},
                    must_accept=must_accept and "sub/x.png" not in out,  # no folder sub: refused
                    yaml_inputs=("in/track.yaml",), limit_s=CLI_LIMIT_S,
                    notes=(*notes, "track show"))
    return Case("track", "load_track", files, args, must_accept=must_accept, yaml_inputs=("in/track.yaml",),
                limit_s=LOADER_LIMIT_S, notes=tuple(notes))


# ------------------------------------------------------------------ env and train presets


def env_config(t: Templates) -> st.SearchStrategy[Case]:
    return _preset("env_config", t.env_presets, t)


def train_config(t: Templates) -> st.SearchStrategy[Case]:
    presets = {**t.train_presets, "tiny": _dump(TINY_TRAIN_DOC).decode()}
    return _preset("train_config", presets, t)


@st.composite
def _preset(draw, fmt: str, presets: dict[str, str], t: Templates) -> Case:
    name = draw(st.sampled_from(sorted(presets)))
    template = doc_of(presets[name]) or yt.Pairs()
    variant = draw(weighted({"mutate": 12, "respell": 3, "raw": 1, "base": 2 if fmt == "train_config" else 0}))
    files: dict[str, bytes] = {}
    args: dict[str, Any] = {"file": "in/preset.yaml"}
    must_accept, notes = False, [f"from {name}", variant]
    if variant == "mutate":
        data, more = draw(hostile_yaml(template, t.root))
        notes += more
    elif variant == "respell":
        data = yt.emit(draw(yt.respelled(template))).encode()
        files["in/orig.yaml"] = presets[name].encode()
        args["same_as"], must_accept = "in/orig.yaml", True
    elif variant == "base":
        base = draw(st.one_of(st.sampled_from(["preset.yaml", "./preset.yaml", "other.yaml", "../in/preset.yaml",
                                               f"{t.root}/canary/victim.yaml", "state", "nope", "", "x" * 300]),
                              yt.hostile_scalars(t.root)))
        doc = yt.Pairs([(k, v) for k, v in template if k != "base"] + [("base", base)])
        data = yt.emit(doc).encode()
        files["in/other.yaml"] = b"base: preset.yaml\n"
        notes.append(f"base {base!r:.80}")
    else:
        data = draw(raw_text())
    files["in/preset.yaml"] = data
    yaml_inputs = ("in/preset.yaml",)
    if fmt == "train_config" and name == "tiny" and variant == "mutate" and draw(st.integers(0, 7)) == 0:
        argv = ["train", "--config", "../in/preset.yaml", "--run-dir", "run", *TRAIN_FORCED]
        return Case(fmt, "cli", files, {"argv": argv, "new_run": "out/run"}, yaml_inputs=yaml_inputs,
                    limit_s=CLI_LIMIT_S, notes=(*notes, "train"))
    return Case(fmt, fmt, files, args, must_accept=must_accept, yaml_inputs=yaml_inputs, limit_s=LOADER_LIMIT_S,
                notes=tuple(notes))


# ------------------------------------------------------------------ overrides

ENV_KEYS = ["camera.width", "camera.height", "camera.hfov_deg", "camera.supersample", "camera.max_depth",
            "episode.max_steps", "episode.mode", "episode.track", "sim.dt", "sim.substeps", "sim.backend",
            "world.generator.num_waypoints", "world.generator.r_range", "world.obstacles.num_trees",
            "world.obstacles.density_scale", "rewards.weights.progress", "init.roll_max", "obs.camera",
            "obs.geometry", "world.bounds_lo", "drone_box.size", "randomize_dynamics"]
TRAIN_KEYS = ["num_envs", "env_preset", "ppo.learning_rate", "ppo.minibatch_size", "ppo.num_steps_per_env",
              "ppo.schedule", "policy.warm_start", "policy.actor_hidden_dims", "encoder.weights", "encoder.kind",
              "run.iterations", "run.seed", "run.save_interval", "curriculum.enabled", "dagger.teacher",
              "analytic.enabled", "analytic.horizon"]
BAD_KEYS = ["", ".", "..", "a..b", "nope", "camera.nope", "camera.width.x", "camera", "num_envs.x", " camera.width",
            "camera.width ", "CAMERA.WIDTH", "__class__", "env.__init__", "x" * 5000, "é.ü", "camera\x00width"]


@st.composite
def override_value(draw, root: str) -> str:
    """The text after ``=``: a hostile scalar or a YAML construct the loader refuses."""
    kind = draw(weighted({"scalar": 6, "alias": 1, "merge": 1, "duplicate": 1, "huge": 1, "deep": 1, "laughs": 1,
                          "text": 1}))
    if kind == "scalar":
        return yt._flow(draw(yt.hostile_scalars(root)))
    if kind == "alias":
        return draw(st.sampled_from(["[&a 1, *a]", "&a 5", "[&a [1, 2], *a, *a]", "{a: &x 1, b: *x}", "*a"]))
    if kind == "merge":
        return draw(st.sampled_from(["{<<: {a: 1}}", "{a: 1, <<: {b: 2}}"]))
    if kind == "duplicate":
        return draw(st.sampled_from(["{a: 1, a: 2}", "{x: 1, y: 2, x: 3}", "[{a: 1, a: 1}]"]))
    if kind == "huge":
        return yt.huge_int(draw(st.integers(4000, 100_000))).text
    if kind == "deep":
        return yt.nested(draw(st.integers(10, 50_000)), draw(st.sampled_from(["list", "map"]))).text
    if kind == "laughs":
        return yt._flow(yt.laughs(draw(st.integers(2, 9)), draw(st.integers(2, 10))))
    return draw(st.text(max_size=60))


def override(t: Templates) -> st.SearchStrategy[Case]:
    return _override(t)


@st.composite
def _override(draw, t: Templates) -> Case:
    train = draw(st.booleans())
    keys = TRAIN_KEYS + [f"env.{k}" for k in ENV_KEYS] if train else ENV_KEYS
    items, texts = [], []
    for _ in range(draw(st.integers(1, 4))):
        key = draw(st.one_of(st.sampled_from(keys), st.sampled_from(BAD_KEYS)))
        value = draw(override_value(t.root))
        form = draw(weighted({"k=v": 8, "k": 1, "=v": 1, "k==v": 1, "k= v": 1}))
        items.append({"k=v": f"{key}={value}", "k": key, "=v": f"={value}", "k==v": f"{key}=={value}",
                      "k= v": f"{key}= {value}"}[form])
        if form in ("k=v", "k= v"):
            texts.append(value)
    if train:
        preset = draw(st.sampled_from(["state", "cpu", "depth", "teacher"]))
        return Case("override", "train_config", {}, {"preset": preset, "overrides": items}, yaml_texts=tuple(texts),
                    limit_s=LOADER_LIMIT_S, notes=(f"train preset {preset}",))
    preset = draw(st.sampled_from(["default", "state", "cpu", "depth"]))
    return Case("override", "env_config", {}, {"preset": preset, "overrides": items}, yaml_texts=tuple(texts),
                limit_s=LOADER_LIMIT_S, notes=(f"env preset {preset}",))


# ------------------------------------------------------------------ replay files


@cache
def _replay_arrays(data: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(data), allow_pickle=False) as f:
        return {k: f[k] for k in f.files}


def _npz(arrays: dict[str, Any]) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


@cache
def _bomb(mib: int) -> bytes:
    """A replay whose poses, speeds, gates and actions are zeros of about ``mib`` MiB (compressed
    about 1000x): a decompression bomb with consistent shapes."""
    arrays = dict(_replay_arrays(_BOMB_TEMPLATE[0]))
    steps = mib * 2**20 // 340  # 340 B per step of S = 10 substeps
    substeps = arrays["pos_w"].shape[1]
    zeros = {"pos_w": (steps, substeps, 3), "quat_w": (steps, substeps, 4), "speed": (steps, substeps),
             "actions": (steps, 4)}
    arrays |= {k: np.zeros(shape, np.float32) for k, shape in zeros.items()} | {"gates": np.zeros(steps, np.int32)}
    arrays.pop("depth", None)
    return _npz(arrays)


_BOMB_TEMPLATE: list[bytes] = []


def replay(t: Templates) -> st.SearchStrategy[Case]:
    _BOMB_TEMPLATE[:] = [t.replay[1]]
    return _replay(t)


@st.composite
def _replay(draw, t: Templates) -> Case:
    name, template = t.replay
    variant = draw(weighted({"arrays": 8, "meta": 4, "bytes": 4, "bomb": 1, "valid": 1}))
    notes = [variant]
    if variant == "arrays":
        arrays = dict(_replay_arrays(template))
        for _ in range(draw(st.integers(1, 3))):
            notes.append(draw(_array_edit(arrays)))
        data = _npz(arrays)
    elif variant == "meta":
        arrays = dict(_replay_arrays(template))
        meta_text, note = draw(_meta_edit(json.loads(str(arrays["meta"][()])), t.root))
        arrays["meta"] = np.array(meta_text)
        notes.append(note)
        data = _npz(arrays)
    elif variant == "bytes":
        data, note = draw(_byte_damage(template))
        notes.append(note)
    elif variant == "bomb":
        mib = draw(st.sampled_from([65, 128, 256, 512]))
        data = _bomb(mib)
        notes.append(f"{mib} MiB of zeros")
    else:
        data = template
    stem = name.removesuffix(".npz")
    extra = draw(st.sampled_from([[], [], ["--list"], ["--out", "r.html"], ["--episode", stem], ["--episode", "../x"],
                                  ["--episode", ""], ["--episode", "x" * 300], ["--out", "sub/r.html"]]))
    files = {f"in/run/replays/{name}": data}
    valid_args = not {"../x", "", "sub/r.html", "x" * 300} & set(extra)
    args = {"argv": ["replay", "../in/run", *extra], "replay_file": f"in/run/replays/{name}"}
    return Case("replay", "cli", files, args, must_accept=variant == "valid" and valid_args,
                writes=("out", f"in/run/replays/{stem}.html"), limit_s=CLI_LIMIT_S, notes=tuple(notes))


@st.composite
def _array_edit(draw, arrays: dict[str, np.ndarray]) -> str:
    """One edit of a replay's arrays, in place; returns what it did."""
    keys = sorted(k for k in arrays if k != "meta")
    key = draw(st.sampled_from(keys))
    kind = draw(weighted({"drop": 2, "unknown": 1, "dtype": 2, "shape": 2, "empty": 1, "nonfinite": 2, "many": 1,
                          "object": 1, "scalar": 1}))
    a = arrays[key]
    if kind == "drop":
        arrays.pop(key)
    elif kind == "unknown":
        arrays[draw(st.sampled_from(["extra", "pos", "meta2", "x" * 100]))] = np.zeros(3)
    elif kind == "dtype":
        dtype = draw(st.sampled_from(["<f8", "<f2", "<i8", "|b1", "<U4", ">f4", "<c8", "|u1"]))
        try:
            arrays[key] = a.astype(dtype) if dtype != "<U4" else a.astype(str)
        except (TypeError, ValueError):  # an earlier "object" edit left values no dtype casts
            dtype = "kept (object)"
        kind += f" {dtype}"
    elif kind == "shape":
        a = np.atleast_1d(a)  # an earlier "scalar" edit may have left it 0-d
        arrays[key] = draw(st.sampled_from([a.reshape(-1), a[:1], a[:-1] if len(a) else a, a[None],
                                            np.stack([a, a], -1)]))
    elif kind == "empty":
        for k in ("pos_w", "quat_w", "speed", "gates", "actions", "depth"):
            if k in arrays:
                arrays[k] = np.atleast_1d(arrays[k])[:0]  # 0-d after a "scalar" edit
        key = "T"
    elif kind == "nonfinite" and a.dtype.kind == "f" and a.size:
        a = a.copy()
        a.flat[draw(st.integers(0, a.size - 1))] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        arrays[key] = a
    elif kind == "many":
        n = draw(st.sampled_from([100_001, 200_000]))
        for k, (dtype, width) in {"prim_kind": ("i1", ()), "prim_pos_w": ("<f4", (3,)), "prim_quat_w": ("<f4", (4,)),
                                  "prim_size": ("<f4", (3,)), "prim_tag": ("i1", ())}.items():
            arrays[k] = np.zeros((n, *width), dtype)  # the documented shapes, whatever earlier edits did
        key = "P"
    elif kind == "object":
        arrays[key] = np.array([{"a": 1}, None], dtype=object)
    elif kind == "scalar":
        arrays[key] = np.array(draw(st.sampled_from([1.0, np.nan, 7])))
    return f"{kind} {key}"


@st.composite
def _meta_edit(draw, meta: dict, root: str) -> tuple[str, str]:
    """A replay's meta JSON, edited: a field dropped, added, or given a hostile value; or no object."""
    kind = draw(weighted({"value": 6, "drop": 2, "add": 1, "text": 2, "deep": 1}))
    if kind == "text":
        text = draw(st.one_of(st.text(max_size=50), st.sampled_from(["[]", "null", "1", '"x"', "{", "NaN", "{}"])))
        return text, f"meta {text!r:.40}"
    if kind == "deep":
        depth = draw(st.integers(100, 100_000))
        return "[" * depth + "]" * depth, f"meta nested {depth} deep"
    meta = dict(meta)
    key = draw(st.sampled_from(sorted(meta)))
    if kind == "drop":
        meta.pop(key)
    elif kind == "add":
        meta[draw(st.sampled_from(["extra", "Format", "x" * 200]))] = 1
    else:
        meta[key] = draw(st.one_of(
            st.sampled_from([None, True, -1, 0, 1.5, "", [], {}, 10**30, "x" * 5000, "\x00", float("nan"),
                             float("inf"), -1e-9, "../../escaped", f"{root}/canary/x"]),
            yt.hostile_names(root)))
    return json.dumps(meta), f"meta {kind} {key}"


@st.composite
def _byte_damage(draw, data: bytes) -> tuple[bytes, str]:
    """``data`` cut short, with bytes flipped or inserted, or replaced by something else."""
    kind = draw(weighted({"cut": 4, "flip": 4, "insert": 1, "other": 2}))
    if kind == "cut":
        at = draw(st.integers(0, len(data) - 1))
        return data[:at], f"cut at {at} of {len(data)}"
    if kind == "flip":
        out = bytearray(data)
        for _ in range(draw(st.integers(1, 8))):
            at = draw(st.integers(0, len(out) - 1))
            out[at] ^= draw(st.integers(1, 255))
        return bytes(out), "bytes flipped"
    if kind == "insert":
        at = draw(st.integers(0, len(data)))
        return data[:at] + draw(st.binary(min_size=1, max_size=64)) + data[at:], f"bytes inserted at {at}"
    other = draw(st.one_of(st.binary(max_size=300), st.sampled_from([
        b"", b"PK\x05\x06" + b"\x00" * 18, b"not a file\n", b"\x80\x02}q\x00.", b"PK\x03\x04" + b"\x00" * 26])))
    return other, f"replaced by {len(other)} bytes"


# ------------------------------------------------------------------ checkpoints


class Payload:
    """Pickles as a call of ``os.mkdir(ROOT/pwned)``: what a hostile checkpoint would run."""

    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple:
        return os.mkdir, (self.marker,)


@cache
def _state(data: bytes) -> dict:
    import torch

    return torch.load(io.BytesIO(data), weights_only=True)


def _save(state: Any) -> bytes:
    import torch

    buf = io.BytesIO()
    torch.save(state, buf)
    return buf.getvalue()


PLAIN_HOSTILE = [None, True, -1, 0, 1, 10**9, 2**64, 1.5, float("nan"), float("inf"), -1e308, "", "x", "../x",
                 [], {}, [1, 2], {"a": 1}, "\x00", "x" * 1000]
"""Plain Python values a checkpoint's fields may be replaced with (what ``torch.save`` keeps safely)."""


def checkpoint(t: Templates) -> st.SearchStrategy[Case]:
    return _checkpoint(t)


@st.composite
def _checkpoint(draw, t: Templates) -> Case:
    variant = draw(weighted({"state": 8, "nan": 3, "bytes": 3, "pickle": 3, "unsafe": 1, "valid": 2}))
    notes, must_refuse, unsafe = [variant], (), False
    if variant in ("state", "nan"):
        state = copy.deepcopy(_state(t.checkpoint))
        if variant == "nan":
            notes.append(draw(_nan_edit(state)))
            must_refuse = ("a policy with NaN or inf weights is refused",)
        else:
            for _ in range(draw(st.integers(1, 3))):
                notes.append(draw(_state_edit(state)))
        data = _save(state)
    elif variant == "bytes":
        data, note = draw(_byte_damage(t.checkpoint))
        notes.append(note)
    elif variant == "pickle":
        protocol = draw(st.integers(0, pickle.HIGHEST_PROTOCOL))
        kind = draw(st.sampled_from(["safe", "keys", "unsafe", "nested"]))
        marker = f"{t.root}/pwned"
        value = {"safe": {"a": 1}, "keys": {"actor_state_dict": {}, "config": {}, "obs_dims": {}, "iter": 1},
                 "unsafe": Payload(marker), "nested": {"actor_state_dict": [Payload(marker)], "iter": 1}}[kind]
        data = pickle.dumps(value, protocol=protocol)
        unsafe = kind in ("unsafe", "nested")
        notes.append(f"raw pickle protocol {protocol} ({kind})")
    elif variant == "unsafe":
        state = dict(_state(t.checkpoint))
        state[draw(st.sampled_from(["actor_state_dict", "config", "extra"]))] = Payload(f"{t.root}/pwned")
        data, unsafe = _save(state), True
    else:
        data = t.checkpoint
    where = draw(st.sampled_from(["alone", "run", "run without tb", "run without config"]))
    files = {"in/tiny.yaml": t.tiny_track.encode()}
    if where == "alone":
        path = "in/policy.pt"
    else:
        path = "in/run/checkpoints/model_000001.pt"
        files |= {f"in/run/{k}": v for k, v in t.run.items() if not k.startswith("checkpoints/")
                  and not (where == "run without tb" and k.startswith("tb/"))
                  and not (where == "run without config" and k == "config.yaml")}
    files[path] = data
    notes.append(where)
    says = ("unsafe", "not a readable checkpoint") if unsafe else ()
    odds = 3 if variant in ("valid", "nan") else 25  # the commands judge these where the loaders cannot
    if draw(st.integers(0, odds - 1)) == 0:
        verb = draw(st.sampled_from(["eval", "export", "warm_start", "interpolate"]))
        argv = {"eval": ["eval", "--policy", f"../{path}", "--quick", "--episodes", "1", "--track", "../in/tiny.yaml",
                         "--out", "ev"],
                "export": ["export", f"../{path}", "--onnx", "x.onnx"],
                "interpolate": ["interpolate", f"../{path}", f"../{path}", "--alpha", "0.5", "--out", "x.pt"],
                "warm_start": ["train", "--config", "state", *TRAIN_CLI, f"policy.warm_start=../{path}",
                               "--run-dir", "run"]}[verb]
        args: dict[str, Any] = {"argv": argv} | ({"new_run": "out/run"} if verb == "warm_start" else {})
        return Case("checkpoint", "cli", files, args, must_refuse=must_refuse, must_accept=variant == "valid",
                    refusal_says=says, limit_s=CLI_LIMIT_S, notes=(*notes, verb))
    return Case("checkpoint", "policy", files, {"file": path}, must_refuse=must_refuse, must_accept=variant == "valid",
                refusal_says=says, limit_s=LOADER_LIMIT_S, notes=tuple(notes))


@st.composite
def _nan_edit(draw, state: dict) -> str:
    """A NaN or inf in one of the policy's weights (the actor's layers, not the value head)."""
    keys = sorted(k for k in state["actor_state_dict"] if k.startswith(("mlp.", "distribution.")))
    key = draw(st.sampled_from(keys))
    tensor = state["actor_state_dict"][key].clone()
    tensor.view(-1)[draw(st.integers(0, tensor.numel() - 1))] = draw(st.sampled_from([math.nan, math.inf, -math.inf]))
    state["actor_state_dict"][key] = tensor
    return f"non-finite {key}"


@st.composite
def _state_edit(draw, state: dict) -> str:
    """One edit of a checkpoint's contents, in place."""
    import torch

    kind = draw(weighted({"drop": 2, "value": 3, "config": 4, "obs_dims": 2, "tensor": 2, "extra": 1}))
    if kind == "drop":
        key = draw(st.sampled_from(sorted(state)))
        state.pop(key)
        return f"drop {key}"
    if kind == "value":
        key = draw(st.sampled_from(sorted(state)))
        state[key] = draw(st.sampled_from(PLAIN_HOSTILE))
        return f"{key} = {state[key]!r:.40}"
    if kind == "config":
        paths = _plain_slots(state["config"]) if isinstance(state.get("config"), dict) else []
        if not paths:
            return "config (none)"
        path = draw(st.sampled_from(paths))
        value = draw(st.sampled_from(PLAIN_HOSTILE))
        _plain_put(state["config"], path, value)
        return f"config.{'.'.join(map(str, path))} = {value!r:.40}"
    if kind == "obs_dims":
        group = draw(st.sampled_from(["policy", "state", "waypoints", "latent", "nope"]))
        value = draw(st.sampled_from([-1, 0, 1, 10**7, 10**12, 56.5, "56", None, 2**64]))
        if isinstance(state.get("obs_dims"), dict):
            state["obs_dims"][group] = value
        return f"obs_dims.{group} = {value!r}"
    if kind == "tensor" and isinstance(state.get("actor_state_dict"), dict) and state["actor_state_dict"]:
        key = draw(st.sampled_from(sorted(state["actor_state_dict"])))
        state["actor_state_dict"][key] = draw(st.sampled_from([
            torch.zeros(3), torch.zeros(()), torch.zeros(2, 2, dtype=torch.int64), torch.zeros(0)]))
        return f"tensor {key} replaced"
    state[draw(st.sampled_from(["extra", "infos", "rank_states", "encoder_state_dict", "depth_features"]))] = \
        draw(st.sampled_from(PLAIN_HOSTILE))
    return "extra key"


def _plain_slots(tree: Any, prefix: tuple = ()) -> list[tuple]:
    out = []
    if isinstance(tree, dict):
        for k, v in tree.items():
            out.append((*prefix, k))
            out += _plain_slots(v, (*prefix, k))
    elif isinstance(tree, list):
        for i in range(len(tree)):
            out.append((*prefix, i))
    return out


def _plain_put(tree: Any, path: tuple, value: Any) -> None:
    for p in path[:-1]:
        tree = tree[p]
    tree[path[-1]] = value


# ------------------------------------------------------------------ run directories


def run_dir(t: Templates) -> st.SearchStrategy[Case]:
    return _run_dir(t)


@st.composite
def _run_dir(draw, t: Templates) -> Case:
    files = {f"in/run/{k}": v for k, v in t.run.items()}
    variant = draw(weighted({"progress": 5, "meta": 2, "config": 5, "checkpoint": 2, "flags": 3, "clean": 1}))
    notes, must_refuse = [variant], []
    iterations = draw(st.sampled_from(["run.iterations=1", "run.iterations=2"]))
    extra: list[str] = []
    if variant == "progress":
        lines = files["in/run/progress.jsonl"].split(b"\n")  # ends with b"" after the last newline
        bad = draw(st.one_of(st.sampled_from([
            b"{", b"[]", b"null", b"1", b'"x"', b'{"iteration": "x", "wall_s": 1}', b'{"wall_s": 1}',
            b'{"iteration": 1}', b'{"iteration": 1e999, "wall_s": 1}', b'{"iteration": true, "wall_s": 1}',
            b'{"iteration": NaN, "wall_s": 1}', b"\xff\xfe", b"\x00", b"[" * 100_000 + b"]" * 100_000,
            b'{"iteration": 1, "wall_s": 1, "x": ' + b"[" * 50_000 + b"]" * 50_000 + b"}"]),
            st.binary(max_size=40)))
        at = draw(st.integers(0, len(lines) - 1))
        last = draw(st.booleans())
        if last:  # a last line without its newline: a kill cut it short, skipped
            data = b"\n".join(lines).rstrip(b"\n") + b"\n" + bad
        else:
            lines.insert(at, bad)
            data = b"\n".join(lines)
            if bad.strip() and not _progress_line_ok(bad):
                must_refuse.append("a damaged progress line (not the last) is refused")
        files["in/run/progress.jsonl"] = data
        notes.append(f"{'last' if last else 'line'} {bad[:40]!r}")
    elif variant == "meta":
        files["in/run/meta.json"] = draw(st.one_of(st.sampled_from([
            b"", b"{", b"[]", b"null", b'{"starts": 1}', b"\xff", b"[" * 100_000 + b"]" * 100_000]),
            st.binary(max_size=60)))
    elif variant == "config":
        template = doc_of(t.run["config.yaml"].decode())
        kind = draw(weighted({"mutate": 6, "empty": 2, "raw": 1}))
        if kind == "mutate":
            data, more = draw(hostile_yaml(template, t.root))
            notes += more
        elif kind == "empty":
            data = draw(st.sampled_from([b"", b"\n", b"{}", b"~", b"null", b"# nothing\n"]))
            must_refuse.append("an empty config.yaml is refused on resume")
        else:
            data = draw(raw_text())
        files["in/run/config.yaml"] = data
    elif variant == "checkpoint":
        kind = draw(st.sampled_from(["drop", "bytes", "normalizer", "state"]))
        key = "in/run/checkpoints/model_000001.pt"
        if kind == "drop":
            files.pop(key)
        elif kind == "bytes":
            files[key], note = draw(_byte_damage(t.checkpoint))
            notes.append(note)
        else:
            state = copy.deepcopy(_state(t.checkpoint))
            if kind == "normalizer":
                import torch

                field = draw(st.sampled_from(["_mean", "_var", "_std"]))
                bad = draw(st.sampled_from([math.inf, math.nan]))
                state["value_normalizer_state_dict"][field] = torch.full((1, 1), bad)
                must_refuse.append("--resume refuses a checkpoint that is not finite")
            else:
                notes.append(draw(_state_edit(state)))
            files[key] = _save(state)
        notes.append(kind)
    elif variant == "flags":
        kind = draw(st.sampled_from(["config", "run_dir", "seed", "recipe", "iterations", "tb"]))
        if kind == "config":
            extra = ["--config", draw(st.sampled_from(["state", "../in/run/config.yaml", "x.yaml"]))]
            must_refuse.append("--config is refused with --resume")
        elif kind == "run_dir":
            extra = ["--run-dir", draw(st.sampled_from(["other", "../in/run", "."]))]
            must_refuse.append("--run-dir is refused with --resume")
        elif kind == "seed":
            extra = ["--seed", "3"]
            must_refuse.append("--seed is refused with --resume")
        elif kind == "recipe":
            extra = [draw(st.sampled_from(["ppo.learning_rate=0.1", "num_envs=8", "env.sim.dt=0.01"]))]
            must_refuse.append("only run.* overrides apply on a resume")
        elif kind == "iterations":  # never a large valid count: that run would be legitimately long
            iterations = f"run.iterations={draw(st.sampled_from(ITERATIONS))}"
        else:
            files = {k: v for k, v in files.items() if "/tb/" not in k}
        notes.append(kind)
    argv = ["train", "--resume", "../in/run", iterations, *RESUME_ARGS, *extra]
    return Case("run_dir", "cli", files, {"argv": argv, "run": "in/run"}, must_refuse=tuple(must_refuse),
                must_accept=variant == "clean", writes=("out", "in/run"), yaml_inputs=("in/run/config.yaml",),
                limit_s=CLI_LIMIT_S, notes=tuple(notes))


ITERATIONS = ["0", "-1", "1", "2", "1.5", "2.0", ".nan", ".inf", "x", "", "9" * 5000, "1e999", "true", "[1]",
              "{a: 1}", "10000001", "0x2", "2e0", "&a 2", "~"]
"""``run.iterations`` values of a resume: invalid ones and small valid ones."""


def _progress_line_ok(raw: bytes) -> bool:
    """docs/learning.md: a progress line is a JSON object with an integer ``iteration`` and a number ``wall_s``."""
    try:
        line = json.loads(raw)
    except (ValueError, RecursionError):
        return False
    if not isinstance(line, dict):
        return False
    it, wall = line.get("iteration"), line.get("wall_s")
    return (isinstance(it, int) and not isinstance(it, bool)
            and isinstance(wall, (int, float)) and not isinstance(wall, bool))


# ------------------------------------------------------------------ command lines

NUMBERS = ["-1", "0", "1", "2", "1e999", "nan", "inf", "-inf", "4611686018427387904", "4611686018427387905",
           "18446744073709551616", "0x10", "", " ", "1_000", "9" * 5000, "３", "1.5", "1000000000", "-0"]
"""Numbers on a command line: tiny valid ones and absurd ones (never a large valid count, which
would be a legitimately long run)."""


def _paths(root: str) -> list[str]:
    return ["../in/tiny.yaml", "../in/policy.pt", "../in/run", "nope.yaml", "nope.pt", ".", "..", "x" * 300,
            "../../../escaped", "a\nb", "-", "--out", f"{root}/canary/victim.png", f"{root}/canary", "sub/x",
            "tiny", "kebab", "shipped", "scripted", "é.yaml", "../in"]


def cli(t: Templates) -> st.SearchStrategy[Case]:
    return _cli(t)


@st.composite
def _cli(draw, t: Templates) -> Case:
    paths = _paths(t.root)
    num = st.sampled_from(NUMBERS)
    path = st.one_of(st.sampled_from(paths), yt.hostile_names(t.root).filter(lambda s: "\x00" not in s))
    verb = draw(weighted({"eval": 3, "train": 3, "track": 3, "replay": 2, "export": 2, "interpolate": 2, "fly": 2,
                          "pretrain": 2, "misc": 2}))
    opts: list[list[str]] = []

    def maybe(*choices: list[str]) -> None:
        for choice in choices:
            if draw(st.integers(0, 3)) == 0:
                opts.append(choice)

    if verb == "eval":
        maybe(["--suite", draw(st.sampled_from(["levels", "tracks", "hard", "all", "nope", "", "structured"]))],
              ["--policy", draw(path)], ["--out", draw(path)],
              ["--preset", draw(st.sampled_from(["state", "nope", "../in/tiny.yaml"]))], ["--level", draw(num)],
              ["--episodes", draw(num)], ["--tracks-per-level", draw(num)], ["--seed", draw(num)],
              ["--record", draw(num)], ["--ablate"], ["--mirror"], ["--without-obstacles"],
              ["--device", draw(st.sampled_from(["cpu", "cuda", "nope", "cuda:99", "meta", ""]))],
              [draw(st.sampled_from(["camera.width=1", "episode.max_steps=1", "nope=1", "x"]))])
        flat = [a for o in opts for a in o]
        base = ["eval", "--quick"]
        base += [] if "--policy" in flat else ["--policy", "scripted"]
        base += [] if "--episodes" in flat else ["--episodes", "1"]
        base += [] if {"--level", "--track"} & set(flat) else ["--track", "../in/tiny.yaml"]  # not a whole suite
        if "--level" in flat and "--tracks-per-level" not in flat:
            base += ["--tracks-per-level", "1"]
        argv = base + flat
    elif verb == "train":
        maybe(["--config", draw(st.sampled_from(["state", "nope", "../in/tiny.yaml", "x.yaml", ""]))],
              ["--seed", draw(num)], ["--run-dir", draw(path)], ["--resume", draw(path)],
              ["--device", draw(st.sampled_from(["cpu", "cuda", "nope", ""]))],
              [draw(st.sampled_from(["num_envs=0", "num_envs=1048576", "nope=1", "run.iterations=0", "ppo.schedule=x",
                                     "x", "=", "num_envs=" + "9" * 5000]))])
        flat = [a for o in opts for a in o]
        base = ["train"] + ([] if "--config" in flat or "--resume" in flat else ["--config", "state"])
        base += [] if "--run-dir" in flat or "--resume" in flat else ["--run-dir", "run"]
        argv = base + flat + ([] if "--resume" in flat else TRAIN_CLI)
        if "--resume" in flat and ("--config" in flat or "--run-dir" in flat):
            must = ("--config and --run-dir are refused with --resume",)
            return Case("cli", "cli", _cli_files(t), {"argv": argv}, must_refuse=must, writes=_named(argv),
                        limit_s=CLI_LIMIT_S, notes=(verb,))
    elif verb == "track":
        target = draw(st.sampled_from([["../in/tiny.yaml"], ["--level", draw(num)], ["kebab"], [],
                                       ["../in/tiny.yaml", "--level", "1"], [draw(path)]]))
        maybe(["--seed", draw(num)], ["--out", draw(path)])
        argv = ["track", "show", *target, *[a for o in opts for a in o]]
        if draw(st.integers(0, 9)) == 0:
            argv = ["track", *draw(st.sampled_from([[], ["nope"], ["show", "--help"]]))]
    elif verb == "replay":
        maybe(["--episode", draw(path)], ["--out", draw(path)], ["--list"],
              ["--video", draw(st.sampled_from(["v.gif", "v.mp4", "v.txt", "sub/v.gif"]))])
        run = draw(st.sampled_from(["../in/run", "../in", "nope", ".", "../in/tiny.yaml"]))
        argv = ["replay", run] + [a for o in opts for a in o]
    elif verb == "export":
        argv = ["export", draw(st.one_of(st.just("../in/policy.pt"), path)),
                *draw(st.sampled_from([["--onnx", "x.onnx"], ["--onnx", draw(path)], []]))]
    elif verb == "interpolate":
        policy = st.one_of(st.just("../in/policy.pt"), path)
        start, tuned = draw(policy), draw(policy)
        alpha = draw(st.sampled_from([*VALID_ALPHAS, *BAD_ALPHAS, *NUMBERS]))
        given = draw(st.sampled_from([["--alpha", alpha], []]))
        out = draw(st.sampled_from([["--out", "x.pt"], ["--out", draw(path)], ["--out", "../in/policy.pt"],
                                    ["--out", "x.onnx"], ["--out", "sub/x.pt"], []]))
        argv = ["interpolate", start, tuned, *given, *out]
        inputs = "../in/policy.pt" in (start, tuned) and not any(p.startswith("-") for p in (start, tuned))
        if inputs and out[1:] == ["../in/policy.pt"]:
            return Case("cli", "cli", _cli_files(t), {"argv": argv}, must_refuse=("--out naming an input is refused",),
                        writes=_named(argv), limit_s=CLI_LIMIT_S, notes=(verb,))
        valid = start == tuned == "../in/policy.pt" and given[1:] in [[a] for a in VALID_ALPHAS] and out[1:] == ["x.pt"]
        return Case("cli", "cli", _cli_files(t), {"argv": argv}, must_accept=valid, writes=_named(argv),
                    limit_s=CLI_LIMIT_S, notes=(verb,))
    elif verb == "fly":
        maybe(["--duration", draw(st.sampled_from(["-1", "0", "0.5", "1", "601", "1e9", "nan", "inf", "x"]))],
              ["--seed", draw(num)], ["--track", draw(st.sampled_from(["../in/tiny.yaml", "kebab", "nope", ""]))],
              ["--policy", draw(st.sampled_from(["scripted", "../in/policy.pt", "nope", "shipped"]))],
              ["--plot", draw(path)],
              ["--without-obstacles"], ["--device", draw(st.sampled_from(["cpu", "nope"]))])
        flat = [a for o in opts for a in o]
        argv = ["fly"] + ([] if "--duration" in flat else ["--duration", "1"]) + flat
    elif verb == "pretrain":
        maybe(["--profile", draw(st.sampled_from(["cpu", "paper", "nope", "../in/tiny.yaml", ""]))],
              ["--beta", draw(st.sampled_from(["-1", "0", "nan", "inf", "1e999", "x"]))], ["--seed", draw(num)],
              ["--out", draw(path)], [draw(st.sampled_from(["robot_radius=0.25", "nope=1", "batch_size=0", "x"]))])
        flat = [a for o in opts for a in o]
        images = draw(st.sampled_from(["8", "0", "-1", "1", "100000000", "x"]))
        epochs = draw(st.sampled_from(["1", "0", "-1", "1000000", "x"]))
        argv = ["pretrain-encoder", "--num-images", images, "--epochs", epochs, *flat]
        argv += [] if "--out" in flat else ["--out", "enc"]
    else:
        argv = draw(st.sampled_from([[], ["--version"], ["--help"], ["nope"], ["eval", "--help"], ["-x"], ["--"],
                                     ["fly", "--duration"], ["train", "--resume"], ["export"]]))
    return Case("cli", "cli", _cli_files(t), {"argv": argv}, writes=_named(argv), limit_s=CLI_LIMIT_S, notes=(verb,))


VALID_ALPHAS = ["0", "0.5", "1", "0.25", "1e-300", " 0.5 "]
"""``interpolate --alpha`` values in [0, 1]: with the template as START and TUNED, ``must_accept``."""
BAD_ALPHAS = ["nan", "-nan", "-1", "1e400", "-1e-9", "1.0000001", "x" * 5000, "0.5" * 2000, "0,5", "1/2"]
"""``interpolate --alpha`` values out of [0, 1], not finite or no number (``NUMBERS`` add more)."""


def _cli_files(t: Templates) -> dict[str, bytes]:
    name, data = t.replay
    return {"in/tiny.yaml": t.tiny_track.encode(), "in/policy.pt": t.checkpoint, f"in/run/replays/{name}": data}


def _named(argv: list[str]) -> tuple[str, ...]:
    """Where a command may write: ``out`` (its working directory) and every path its argv names, relative
    to the case's folder (``../escaped`` from ``out/../../escaped``: the user named it, so it is the
    place to write, even outside the case)."""
    named = ["out"]
    for a in argv:
        if a and not a.startswith("-") and "\n" not in a and len(a) < 256:
            value = a.split("=", 1)[1] if "=" in a else a
            if value:
                named.append(os.path.normpath(os.path.join("out", value)) if not os.path.isabs(value) else value)
    return tuple(named)


# ------------------------------------------------------------------ gym

SEEDS = [None, 0, 1, -1, 2**62, 2**62 + 1, 2**63, 2**64, -(2**64), 10**100, 1.0, 0.5, float("nan"), "3", b"3", True,
         False, [1], (1,), {}, ("make", "npint", 5), ("make", "npint", 2**63), ("make", "npbool", True),
         ("make", "object", None)]
ACTIONS = [[0.0, 0.0, 0.0, 0.0], [1, 1, 1, 1], [0.0] * 3, [0.0] * 5, [[0.0] * 4], [], None, "0000",
           ["1", "0", "0", "0"], ["a", "b", "c", "d"], [True, False, True, False], [1j, 0, 0, 0], [float("nan")] * 4,
           [float("inf")] * 4, [1e308] * 4, {"a": 1}, [None] * 4, [[1], [2], [3], [4]],
           ("make", "ndarray", ([0.0] * 4, "float64")),
           ("make", "ndarray", ([0] * 4, "int8")), ("make", "ndarray", (["1"] * 4, "U1")),
           ("make", "ndarray", ([0.0] * 4, "complex64")), ("make", "ndarray", ([True] * 4, "bool")),
           ("make", "tensor", [0.0] * 4), ("make", "sparse", [0.0, 1.0, 0.0, 0.0]), ("make", "object", None),
           ("make", "ndarray", ([[0.0] * 4], "float32")), ("make", "ndarray", ([0] * 4, "uint64"))]
NUM_ENVS = [1, 2, 0, -1, 1 << 20, 2**40, 1.5, "2", True, None, ("make", "npint", 2)]


def gym(t: Templates) -> st.SearchStrategy[Case]:
    return _gym(t)


@st.composite
def _gym(draw, t: Templates) -> Case:
    op = draw(weighted({"reset": 4, "step": 5, "vector": 1}))
    pool = {"reset": SEEDS, "step": ACTIONS, "vector": NUM_ENVS}[op]
    value = draw(st.one_of(st.sampled_from(pool), st.integers(-(2**70), 2**70) if op == "reset" else
                           st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=4, max_size=4)
                           if op == "step" else st.integers(-3, 8)))
    return Case("gym", "gym", {}, {"op": op, "value": value}, limit_s=LOADER_LIMIT_S, notes=(op,))


# ------------------------------------------------------------------ faults


def disk(t: Templates) -> st.SearchStrategy[Case]:
    return _disk(t)


@st.composite
def _disk(draw, t: Templates) -> Case:
    name, _ = t.replay
    verb = draw(weighted({"track": 3, "replay": 3, "export": 2, "interpolate": 2, "train": 3, "eval": 1}))
    argv = {"track": ["track", "show", "../in/tiny.yaml", "--out", "t.png"],
            "replay": ["replay", "../in/run", "--out", "r.html"],
            "export": ["export", "../in/policy.pt", "--onnx", "x.onnx"],
            "interpolate": ["interpolate", "../in/policy.pt", "../in/policy.pt", "--alpha", "0.5", "--out", "p.pt"],
            "train": ["train", "--config", "state", *TRAIN_CLI, "--run-dir", "run"],
            "eval": ["eval", "--policy", "scripted", "--quick", "--episodes", "1", "--track", "../in/tiny.yaml",
                     "--out", "ev", "--record", "1"]}[verb]
    limit = draw(st.one_of(st.integers(0, 4096), st.integers(4096, 3_000_000)))
    args: dict[str, Any] = {"argv": argv} | ({"new_run": "out/run"} if verb == "train" else {})
    return Case("disk", "cli", _cli_files(t), args, file_limit=limit, limit_s=CLI_LIMIT_S,
                notes=(verb, f"files of at most {limit} bytes"))


def interrupt(t: Templates) -> st.SearchStrategy[Case]:
    return _interrupt(t)


@st.composite
def _interrupt(draw, t: Templates) -> Case:
    iterations = draw(st.sampled_from([3, 10, 40]))
    first = draw(st.floats(0.005, 0.4 * iterations ** 0.5 + 0.5))  # from 5 ms: once main runs (not its import)
    gaps = draw(st.lists(st.sampled_from([1e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3]), max_size=2))
    times = [first]
    for gap in gaps:
        times.append(times[-1] + gap)
    argv = ["train", "--config", "state", *TINY_TRAIN, f"run.iterations={iterations}", "run.save_interval=1000",
            "run.torch_threads=1", "--run-dir", "run"]
    at = ", ".join(f"{x:.4f}" for x in times)
    return Case("interrupt", "cli", {}, {"argv": argv, "new_run": "out/run", "interrupt": times},
                limit_s=2 * CLI_LIMIT_S, notes=(f"{iterations} iterations, SIGINT at {at} s",))


FORMATS = {"track": track, "env_config": env_config, "train_config": train_config, "override": override,
           "replay": replay, "checkpoint": checkpoint, "run_dir": run_dir, "cli": cli, "gym": gym, "disk": disk,
           "interrupt": interrupt}
"""Each format's strategy, built from the templates."""

