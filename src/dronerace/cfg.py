"""Config trees: dataclasses with bounded fields, YAML presets as diffs, dotted overrides.

Every ``*Cfg`` in the package is a dataclass whose fields have defaults. A field made with
:func:`bounded` carries its allowed range (or choices); :func:`update` merges a nested dict
(from a YAML preset or from ``key.sub=value`` overrides) into a config, coercing each value by
its annotation and rejecting unknown keys and out-of-range values with a :class:`ConfigError`
that names the source, the dotted field and the allowed range.

A config class that derives from :class:`Validated` is checked whenever it is built: in code
(``__post_init__``, so ``dataclasses.replace`` too), its ``bounded`` fields and its cross-field
rules (:meth:`Validated.check`) raise a ``ConfigError`` naming the class; :func:`update` defers
the checks while it merges and runs them once on the result, naming the file.

Field docstrings give the unit (SI unless the name says otherwise) and the meaning, e.g.
``m: gate bar width in the waypoint plane.``; the allowed range is written once, in the
``bounded(...)`` call, and every error message prints it.
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import functools
import math
import re
import sys
import types
import typing
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from contextvars import ContextVar
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

import yaml

from dronerace.errors import ConfigError

T = TypeVar("T")

MAX_SEED = 2**62
"""Largest seed any config, track file or command accepts (torch generators take 64-bit seeds)."""

_RANGE = "dronerace_range"
_EXP_NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)[eE][+-]?[0-9]+$")
"""Exponent forms YAML 1.1 leaves as strings (``3e-4``, ``1.5e0``, ``1e5``, ``.5e3``): every file and
override reads them as numbers (:class:`_StrictLoader`)."""
_CHOICES = "dronerace_choices"
_DEFERRED: ContextVar[bool] = ContextVar("dronerace_cfg_deferred", default=False)


def bounded(default: Any, lo: float | None = None, hi: float | None = None, *,
            choices: tuple | None = None) -> Any:
    """A dataclass field whose value (or every element of a tuple value) must lie in [lo, hi].

    ``default`` may be a tuple (kept immutable). ``choices`` restricts a value to a fixed set.
    """
    meta = {_RANGE: (lo, hi)}
    if choices is not None:
        meta[_CHOICES] = tuple(choices)
    return dataclasses.field(default=default, metadata=meta)


MAX_YAML_BYTES = 2**20
"""Largest config or track YAML file (1 MiB, some 20k waypoints; a 50 MB track exhausted 24 GB)."""
MAX_INT_DIGITS = 4300
"""Most digits of an integer in a YAML file or override (Python's own limit for reading one)."""
MAX_SHOWN = 200
"""Most characters of a value quoted in an error message."""
MAX_YAML_DEPTH = 50
"""Most levels of nesting in a YAML file or override (the project's deepest config nests 5; YAML
nested some 200 deep ended in a RecursionError of the composer)."""


def show(value: Any, limit: int = MAX_SHOWN) -> str:
    """``repr(value)`` for an error message, cut to ``limit`` characters (a huge integer, which has
    no repr, by its size)."""
    try:
        text = repr(value)
    except ValueError:  # an int over sys.get_int_max_str_digits() digits, or a list holding one
        text = (f"<an integer of about {int(value.bit_length() * 0.30103)} digits>" if isinstance(value, int)
                else f"<a {type(value).__name__} holding a huge integer>")
    return clip(text, limit)


def clip(text: str, limit: int = MAX_SHOWN) -> str:
    """``text`` cut to ``limit`` characters (an ellipsis marks the cut)."""
    return text if len(text) <= limit else text[:limit - 3] + "..."


class _RefusedError(Exception):
    """A YAML construct the project does not read; ``line`` is 1-based."""

    def __init__(self, line: int, problem: str) -> None:
        super().__init__(f"line {line}: {problem}")
        self.line, self.problem = line, problem


class _StrictLoader(yaml.SafeLoader):
    """The loader of every YAML the project reads (config presets, track files, levels, overrides).

    ``yaml.SafeLoader`` plus five rules: anchors and aliases are refused (an alias tree of 386
    bytes grew to 6.5 GB), so are merge keys (``<<``) and a key given twice in one mapping (the
    second silently replaced the first), an integer of more than :data:`MAX_INT_DIGITS` digits is
    refused instead of raising a bare ``ValueError``, so is nesting deeper than
    :data:`MAX_YAML_DEPTH` (not a ``RecursionError``), and the exponent forms YAML 1.1 reads as
    strings (``3e-4``, ``1.5e0``) are numbers.
    """

    _depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None) is not None:
            mark = "*" if isinstance(event, yaml.AliasEvent) else "&"
            raise _RefusedError(event.start_mark.line + 1, f"YAML anchors and aliases are not accepted "
                                f"(found {clip(mark + str(event.anchor), 60)}); write the value out")
        if self._depth > MAX_YAML_DEPTH:
            raise _RefusedError(event.start_mark.line + 1, f"YAML nested more than {MAX_YAML_DEPTH} deep")
        self._depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        if isinstance(node, yaml.MappingNode):
            seen: dict[Any, Any] = {}
            for key_node, _ in node.value:
                line = key_node.start_mark.line + 1
                if key_node.tag == "tag:yaml.org,2002:merge":
                    raise _RefusedError(line, "YAML merge keys (<<) are not accepted; write the keys out")
                key = self.construct_object(key_node, deep=True)
                try:
                    first = seen.setdefault(key, key_node)
                except TypeError:  # an unhashable key: the base class refuses it
                    continue
                if first is not key_node:
                    raise _RefusedError(line, f"duplicate key {show(key, 60)} (first given on line "
                                              f"{first.start_mark.line + 1}); give each key once")
        return super().construct_mapping(node, deep)

    def construct_yaml_int(self, node: Any) -> int:
        digits = sum(ch.isdigit() for ch in node.value)
        if digits > MAX_INT_DIGITS:
            raise _RefusedError(node.start_mark.line + 1, f"an integer of {digits} digits is too long "
                                                          f"(at most {MAX_INT_DIGITS})")
        value = super().construct_yaml_int(node)
        if abs(value) >= _INT_LIMIT:  # 0x/0b forms: few digits, a huge value
            raise _RefusedError(node.start_mark.line + 1, f"an integer of more than {MAX_INT_DIGITS} decimal "
                                                          "digits is too long")
        return value


_INT_LIMIT = 10**MAX_INT_DIGITS
_StrictLoader.add_constructor("tag:yaml.org,2002:int", _StrictLoader.construct_yaml_int)
_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _EXP_NUMBER, list("+-.0123456789"))


class _Dumper(yaml.SafeDumper):
    """``yaml.SafeDumper`` that quotes every string :class:`_StrictLoader` would read as another type.

    The dumper quotes a string when its own resolver would read the plain scalar as something else;
    it is given the loader's extra resolver (the exponent forms, ``1e5``), so a string ``"1e5"`` is
    written ``'1e5'`` and reads back as the same string.
    """


_Dumper.add_implicit_resolver("tag:yaml.org,2002:float", _EXP_NUMBER, list("+-.0123456789"))


def dump_yaml(data: Any) -> str:
    """``data`` (plain containers and scalars) as YAML that :func:`load_yaml` reads back equal.

    Raises:
        ValueError: it would not read back equal (a bug, never a user error).
    """
    text = yaml.dump(data, Dumper=_Dumper, sort_keys=False, allow_unicode=True)
    if _parse_yaml(text) != data:
        raise ValueError("dump_yaml: the YAML does not read back as the data it was written from")
    return text


def _parse_yaml(text: str) -> Any:
    """``text`` read by :class:`_StrictLoader`; raises ``_RefusedError`` or ``yaml.YAMLError``."""
    return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 (a SafeLoader subclass)


def load_yaml(path: str | Path) -> dict:
    """Read a YAML mapping (safe types only; no anchors, aliases or duplicate keys, see
    :class:`_StrictLoader`); an empty file is ``{}``."""
    path = Path(path)
    where = clip(str(path))  # a path on a command line can be any length
    try:
        if not path.is_file():
            raise ConfigError(f"{where}: file not found")
        size = path.stat().st_size
    except OSError as exc:  # a name no file system holds (ENAMETOOLONG), a folder it cannot search, ...
        raise ConfigError(f"{where}: cannot read it ({exc.strerror or exc})") from None
    if size > MAX_YAML_BYTES:
        raise ConfigError(f"{where}: {size / 2**20:.1f} MiB is too large for a config or track file "
                          f"(at most {MAX_YAML_BYTES // 2**20} MiB)")
    try:
        data = _parse_yaml(path.read_text(encoding="utf-8"))
    except _RefusedError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{where}: not valid YAML ({clip(str(exc), 2 * MAX_SHOWN)})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{where}: not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset {exc.start})") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: top level must be a mapping, got {type(data).__name__}")
    return data


def shipped_presets(kind: str) -> list[str]:
    """Names of the presets shipped in ``dronerace/data/configs/<kind>/`` (e.g. ``env``, ``train``)."""
    return sorted(p.stem for p in _preset_dir(kind).glob("*.yaml"))


def find_preset(kind: str, preset: str, what: str, also: tuple[str, ...] = ()) -> Path:
    """``preset`` itself when it is a YAML path, else the shipped ``<kind>/<preset>.yaml``.

    ``what`` names the preset family in the error; ``also`` lists extra valid names (e.g. ``default``).
    """
    path = Path(preset)
    if path.suffix in (".yaml", ".yml"):
        return path
    path = _preset_dir(kind) / f"{preset}.yaml"
    try:
        found = path.is_file()
    except OSError:  # a name no file system holds (ENAMETOOLONG): no preset either
        found = False
    if not found:
        raise ConfigError(f"unknown {what} {show(preset)}; shipped: {', '.join([*also, *shipped_presets(kind)])}")
    return path


def _preset_dir(kind: str) -> Path:
    return data_path("configs", kind)


def data_path(*parts: str) -> Path:
    """A path inside the package's shipped data (``src/dronerace/data/<parts...>``)."""
    return Path(str(resources.files("dronerace").joinpath("data", *parts)))


def parse_overrides(items: list[str], source: str = "command line") -> dict:
    """Turn ``["a.b=1", "c=[1, 2]"]`` into a nested dict; values are parsed as YAML scalars/lists."""
    out: dict = {}
    for item in items:
        if "=" not in item:
            raise ConfigError(f"{source}: override {show(item)} must look like key.sub=value")
        key, raw = item.split("=", 1)
        try:
            value = _parse_yaml(raw) if raw.strip() else ""
        except _RefusedError as exc:
            raise ConfigError(f"{source}: override {clip(key.strip())}: {exc.problem}") from None
        except yaml.YAMLError:
            value = raw
        set_dotted(out, key.strip(), value, source, last_wins=True)
    return out


def set_dotted(into: dict, key: str, value: Any, source: str, last_wins: bool = False) -> None:
    """Set ``into[a][b][c] = value`` for ``key = "a.b.c"``. A field that is already a section below
    ``key``'s path is a ConfigError naming ``source``; one given twice is too, unless ``last_wins``
    (command lines: a later ``key=value`` replaces an earlier one)."""
    node = into
    parts = key.split(".")
    for i, part in enumerate(parts[:-1]):
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(f"{source}: {clip('.'.join(parts[:i + 1]))} is given both as a value and as a section")
    if parts[-1] in node and not last_wins:
        raise ConfigError(f"{source}: {clip(key)} is given twice")
    node[parts[-1]] = value


RETIRED_AT_COMMIT = "d7b7d38b6219"
"""The last commit whose code runs every option in a :class:`Retired` entry: check it out to re-run
a lost experiment (experiments/configs/ holds their presets)."""


@dataclasses.dataclass(frozen=True)
class Retired:
    """A field removed with the lost experiment that used it (``Validated.RETIRED_FIELDS``).

    Configs and checkpoints saved before its removal hold it, almost always at ``default``, where it
    changed nothing: :func:`update` drops it. Any other value asks for the experiment, which this code
    no longer runs: a ConfigError names the field, ``record`` and :data:`RETIRED_AT_COMMIT`.
    """

    default: Any
    """The field's default, the only value accepted (a mapping for a retired section: each key given
    must hold its default)."""
    record: str
    """Where the experiment is recorded, e.g. ``experiments/README.md, row `depth_union_sym```."""


class Validated:
    """Base of the config dataclasses: every construction validates the whole tree.

    Subclasses state their cross-field rules in :meth:`check`. The class attributes
    ``REMOVED_FIELDS`` (name -> why it is gone), ``MERGED_FIELDS`` (retired dotted field -> the
    dotted field that replaced it) and ``RETIRED_FIELDS`` (name -> :class:`Retired`: an option
    removed with the lost experiment it served) let :func:`update` read older config files.
    """

    def __post_init__(self) -> None:
        if not _DEFERRED.get():
            validate(self)

    def check(self, source: str, prefix: str) -> None:
        """Cross-field rules that ``bounded`` cannot express: raise a ConfigError whose message
        starts with ``f"{source}: {prefix}<field>: "``. Nested configs check their own."""


def check_ordered(name: str, rng: tuple[float, float], source: str) -> None:
    """Reject a (lo, hi) config range with lo > hi (for :meth:`Validated.check`)."""
    if rng[0] > rng[1]:
        raise ConfigError(f"{source}: {name}: lower bound {rng[0]:g} exceeds upper bound {rng[1]:g}")


def validate(cfg: Any, source: str | None = None, prefix: str = "") -> None:
    """Check every ``bounded`` field of a config tree (values are coerced in place, lists to
    tuples) and every :meth:`Validated.check`, innermost first; errors name ``source`` (default:
    the class name) and the dotted field under ``prefix``."""
    source = source or type(cfg).__name__
    hints = _hints(type(cfg))
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if dataclasses.is_dataclass(value):
            validate(value, source, f"{prefix}{f.name}.")
        elif _RANGE in f.metadata:
            object.__setattr__(cfg, f.name, _coerce(value, hints[f.name], f, source, f"{prefix}{f.name}"))
    if isinstance(cfg, Validated):
        cfg.check(source, prefix)


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


@contextmanager
def _deferred() -> Iterator[None]:
    token = _DEFERRED.set(True)
    try:
        yield
    finally:
        _DEFERRED.reset(token)


def update(cfg: T, data: dict, source: str, prefix: str = "") -> T:
    """Return a copy of dataclass ``cfg`` with ``data`` (nested dict) merged in, validated."""
    return update_layers(cfg, [(data, source)], prefix)


def update_layers(cfg: T, layers: Sequence[tuple[dict, str]], prefix: str = "") -> T:
    """:func:`update` with each ``(data, source)`` in turn (e.g. a preset, then overrides), validated
    once at the end, so that a later layer may repair what an earlier one leaves inconsistent.

    A value error names its own source; a failed cross-field check names every source merged.
    """
    with _deferred():
        for data, source in layers:
            cfg = _merge(cfg, data, source, prefix)
    if not _DEFERRED.get():  # the outermost call checks the whole result once
        sources = dict.fromkeys(source for data, source in layers if data)  # ordered, once each
        validate(cfg, " + ".join(sources) or layers[-1][1], prefix)
    return cfg


def _merge(cfg: T, data: dict, source: str, prefix: str) -> T:
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: {prefix.rstrip('.') or 'config'}: expected a mapping, got {show(data)}")
    fields = {f.name: f for f in dataclasses.fields(cfg)}
    hints = _hints(type(cfg))
    data = _retire_merged(cfg, data, source, prefix)
    changes = {}
    removed = getattr(type(cfg), "REMOVED_FIELDS", {})
    retired = getattr(type(cfg), "RETIRED_FIELDS", {})
    for key, value in data.items():
        name = f"{prefix}{clip(str(key))}"
        if key in removed and key not in fields:
            _note_removed(f"{source}: {name}", removed[key])
            continue
        if key in retired and key not in fields:
            _check_retired(value, retired[key], source, name)
            continue
        if key not in fields:
            close = difflib.get_close_matches(str(key), list(fields), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else f"; allowed: {', '.join(fields)}"
            raise ConfigError(f"{source}: {name}: unknown field{hint}")
        current = getattr(cfg, key)
        if dataclasses.is_dataclass(current):
            changes[key] = _merge(current, value, source, f"{name}.")
        else:
            changes[key] = _coerce(value, hints[key], fields[key], source, name)
    return dataclasses.replace(cfg, **changes)


def _retire_merged(cfg: Any, data: dict, source: str, prefix: str) -> dict:
    """``data`` without the retired fields of ``cfg``'s ``MERGED_FIELDS``: one that repeats the value
    of the field that replaced it is ignored with a note; one that differs would change meaning
    silently, so it is an error."""
    merged = getattr(type(cfg), "MERGED_FIELDS", {})
    if not merged:
        return data
    data = _copy_mappings(data)
    for old, new in merged.items():
        *parents, leaf = old.split(".")
        node = data
        for part in parents:
            node = node.get(part) if isinstance(node, dict) else None
        if not isinstance(node, dict) or leaf not in node:
            continue
        value = node.pop(leaf)
        kept = _lookup(data, new.split("."), _lookup_attr(cfg, new.split(".")))
        if value != kept:
            raise ConfigError(f"{source}: {prefix}{old}: {show(value)} differs from {prefix}{new} ({show(kept)}); "
                              f"the two are one field now ({prefix}{new}): set only that one")
        _note_removed(f"{source}: {prefix}{old}", f"it is {prefix}{new} now, which has the same value")
    return data


def _check_retired(value: Any, retired: Retired, source: str, name: str) -> None:
    """Accept a retired field at its default (dropped); raise a ConfigError at any other value."""
    if not _same_value(value, retired.default):
        raise ConfigError(f"{source}: {name}: {show(value)}: this option was retired with the lost experiment "
                          f"that used it ({retired.record}); only its default {show(retired.default)} is accepted. "
                          f"Its code is at commit {RETIRED_AT_COMMIT}")


def _same_value(value: Any, default: Any) -> bool:
    """Whether a config value read from a file (lists for tuples, ints for floats) is ``default``;
    a mapping is when every key it gives holds ``default``'s value."""
    if isinstance(default, dict):
        return isinstance(value, dict) and all(k in default and _same_value(v, default[k]) for k, v in value.items())
    if isinstance(default, tuple):
        return (isinstance(value, (list, tuple)) and len(value) == len(default)
                and all(map(_same_value, value, default)))
    if isinstance(default, bool) or isinstance(value, bool):
        return value is default
    return type(value) in (int, float, str) and value == default


def _copy_mappings(data: Any) -> Any:
    return {k: _copy_mappings(v) for k, v in data.items()} if isinstance(data, dict) else data


def _lookup(data: Any, path: list[str], default: Any) -> Any:
    for part in path:
        if not isinstance(data, dict) or part not in data:
            return default
        data = data[part]
    return data


def _lookup_attr(cfg: Any, path: list[str]) -> Any:
    for part in path:
        cfg = getattr(cfg, part)
    return cfg


_NOTED: set[str] = set()


def _note_removed(name: str, why: str) -> None:
    """Say once per field and source that a field of an older config is ignored (and why)."""
    if name not in _NOTED:
        _NOTED.add(name)
        print(f"dronerace: note: {name} is ignored ({why})", file=sys.stderr)


def to_dict(cfg: Any) -> dict:
    """Plain nested dict of a config (tuples as lists, enums as values), ready for YAML."""
    def plain(v: Any) -> Any:
        if dataclasses.is_dataclass(v):
            return {f.name: plain(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, (tuple, list)):
            return [plain(x) for x in v]
        if isinstance(v, enum.Enum):
            return v.value
        return v
    return plain(cfg)


def _coerce(value: Any, hint: Any, field: dataclasses.Field, source: str, name: str) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        hint = next(a for a in args if a is not type(None))
        origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{source}: {name}: expected a list, got {show(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            elem_hints = [args[0]] * len(value)
        else:
            if len(value) != len(args):
                raise ConfigError(f"{source}: {name}: expected {len(args)} values, got {len(value)}")
            elem_hints = list(args)
        return tuple(_check_scalar(v, h, field, source, f"{name}[{i}]")
                     for i, (v, h) in enumerate(zip(value, elem_hints)))
    return _check_scalar(value, hint, field, source, name)


def _check_scalar(value: Any, hint: Any, field: dataclasses.Field, source: str, name: str) -> Any:
    lo, hi = field.metadata.get(_RANGE, (None, None))
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        try:
            return hint(value)
        except ValueError:
            allowed = ", ".join(str(m.value) for m in hint)
            raise ConfigError(f"{source}: {name}: {show(value)} is not one of {allowed}") from None
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{source}: {name}: expected true or false, got {show(value)}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                value = int(value)
            else:
                raise ConfigError(f"{source}: {name}: expected an integer, got {show(value)}")
    elif hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{source}: {name}: expected a number, got {show(value)}")
        try:
            value = float(value)
        except OverflowError:  # an integer beyond 1.8e308
            raise ConfigError(f"{source}: {name}: {show(value)} is out of range [{_fmt(lo)}, {_fmt(hi)}]") from None
        if not math.isfinite(value):
            raise ConfigError(f"{source}: {name}: expected a finite number, got {show(value)}")
    elif hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{source}: {name}: expected a string, got {show(value)}")
    choices = field.metadata.get(_CHOICES)
    if choices is not None and value not in choices:
        raise ConfigError(f"{source}: {name}: {show(value)} is not one of {', '.join(map(str, choices))}")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise ConfigError(f"{source}: {name}: {show(value)} is out of range [{_fmt(lo)}, {_fmt(hi)}]")
    return value


def _fmt(x: float | None) -> str:
    return "unbounded" if x is None else f"{x:g}"
