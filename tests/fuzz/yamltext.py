"""Raw YAML text that ``yaml.safe_dump`` never writes, from hypothesis strategies.

A document is a tree of plain values and the node types below (:class:`Pairs` keeps a mapping's
keys in order and may hold one twice). :func:`emit` writes it as text, a top-level mapping in
block style and everything inside it in flow style, and spells scalars as it is told
(:class:`Raw`). :func:`mutations` draws edits of a template document that break it the ways a
hand-edited or hostile file does: a hostile value, a key dropped, an unknown key, a key given twice,
anchors and aliases (also billion laughs), merge keys, integers of thousands of digits, deep
nesting, a list repeated thousands of times; :func:`damage` then damages the bytes.

:func:`respelled` draws edits that keep the meaning (another spelling of the same number, quoted
strings, comments): a loader must read such a file exactly as the original.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hypothesis import strategies as st


@dataclass(frozen=True)
class Raw:
    """A scalar written exactly as ``text`` (``1.5e0``, ``.nan``, a 5000-digit integer, ``[[[[]]]]``)."""

    text: str


@dataclass(frozen=True)
class Anchor:
    """``&name value``."""

    name: str
    value: Any


@dataclass(frozen=True)
class Alias:
    """``*name``."""

    name: str


class Pairs(list):
    """A mapping as its ``(key, value)`` pairs in order; a key may appear twice (a duplicate key)."""


def to_model(value: Any) -> Any:
    """A value read by ``yaml.safe_load`` as a document of this module (dicts become :class:`Pairs`)."""
    if isinstance(value, dict):
        return Pairs((k, to_model(v)) for k, v in value.items())
    if isinstance(value, list):
        return [to_model(v) for v in value]
    return value


_PLAIN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_YAML11_WORDS = {"y", "n", "yes", "no", "on", "off", "true", "false", "null", "nan", "inf"}


def scalar(value: Any) -> str:
    """One scalar as YAML text that a YAML 1.1 safe loader reads back as ``value``."""
    if isinstance(value, Raw):
        return value.text
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return _int_text(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        text = repr(value)
        if "e" in text:  # YAML 1.1 floats need a dot and a signed exponent: 1e-05 -> 1.0e-05
            mantissa, exponent = text.split("e")
            mantissa += "" if "." in mantissa else ".0"
            exponent = exponent if exponent[0] in "+-" else "+" + exponent
            text = f"{mantissa}e{exponent}"
        return text
    if isinstance(value, str):
        if _PLAIN.match(value) and value.lower() not in _YAML11_WORDS:
            return value
        return quoted(value)
    raise TypeError(f"not a YAML scalar: {type(value).__name__}")


def _int_text(value: int) -> str:
    """``str(value)`` also beyond Python's 4300-digit limit for int -> str."""
    if abs(value) < 10**4000:
        return str(value)
    sign, value = ("-", -value) if value < 0 else ("", value)
    digits = []
    while value:
        value, low = divmod(value, 10**1000)
        digits.append(str(low).zfill(1000) if value else str(low))
    return sign + "".join(reversed(digits))


def quoted(text: str) -> str:
    """``text`` as a double-quoted YAML scalar: control characters, surrogates and the
    non-printable escaped (``\\0``, ``\\x1b``, ``\\ud800``)."""
    out = []
    for ch in text:
        code = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif code == 0:
            out.append("\\0")
        elif code < 0x20 or code == 0x7F or 0x80 <= code < 0xA0:
            out.append(f"\\x{code:02x}")
        elif 0xD800 <= code <= 0xDFFF or code in (0xFEFF, 0xFFFE, 0xFFFF):
            out.append(f"\\u{code:04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def emit(doc: Any) -> str:
    """YAML text of a document: a top-level mapping in block style, one entry per line (a list
    value one item per line), the rest in flow style."""
    if isinstance(doc, Pairs):
        lines = []
        for key, value in doc:
            head = f"{_key(key)}:"
            if isinstance(value, list) and value and not isinstance(value, Pairs):
                lines.append(head)
                lines += [f"  - {_flow(v)}" for v in value]
            else:
                lines.append(f"{head} {_flow(value)}")
        return "\n".join(lines) + "\n"
    return _flow(doc) + "\n"


def _key(key: Any) -> str:
    return _flow(key)


def _flow(value: Any) -> str:
    if isinstance(value, Anchor):
        return f"&{value.name} {_flow(value.value)}"
    if isinstance(value, Alias):
        return f"*{value.name}"
    if isinstance(value, Pairs):
        return "{" + ", ".join(f"{_key(k)}: {_flow(v)}" for k, v in value) + "}"
    if isinstance(value, dict):
        return _flow(to_model(value))
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    return scalar(value)


# ------------------------------------------------------------------ hostile values


def hostile_names(root: str) -> st.SearchStrategy[str]:
    """Strings a loader may turn into a path: absolute paths (into ``root``'s canary folder),
    ``../`` escapes, NUL and control characters, surrogates, very long names, dots, odd unicode."""
    fixed = [f"{root}/canary/abs", f"{root}/canary/victim", f"{root}/canary", "../escaped", "../../escaped",
             "../../../escaped", "a/../../escaped", "sub/dir/name", "..", ".", "", " ", ".hidden", "~/x",
             "x\x00y", "\x00", "line\nbreak", "tab\tx", "esc\x1b[31m", "\u202egnp.exe", "\ud800", "CON", "nul",
             "a\\b", "名前", "🚁", "-rf", "--help", "%s%n", "${HOME}", "$(touch pwned)", "*", "?"]
    return st.one_of(
        st.sampled_from(fixed),
        st.builds(lambda n, ch: ch * n, st.integers(90, 5000), st.sampled_from(["x", "é", "/", "../", "\x00"])),
        st.text(max_size=40),
    )


def hostile_scalars(root: str) -> st.SearchStrategy[Any]:
    """Scalars of every type and extreme: wrong types, huge and non-finite numbers, YAML 1.1's
    odd forms (``1:30`` is 90, ``yes`` is true, a date is a datetime), tags."""
    raw = st.sampled_from([
        ".nan", ".NaN", ".inf", "-.inf", "+.inf", "1e999", "-1e999", "1.0e+400", "nan", "inf", "-0.0",
        "0x7fffffffffffffff", "0xffffffffffffffffffff", "0o777", "0b101", "017", "1_000", "1:30", "~", "yes",
        "no", "on", "off", "y", "n", "2001-12-14", "2001-12-14t21:59:43.10-05:00", "!!binary aGVsbG8=",
        "!!python/object/apply:os.system ['true']", "!!set {a, b}", "!!omap [a: 1]", "!!float 1", "!!str 1",
        "!!int '12'", "!!bool 'yes'", "!!null ''", "''", '""', "-", "?", "[", "]", "{", "}", "&", "*", "!",
        "%YAML 1.1", "---", "...", "#comment", "'unterminated", '"\\u12"', "3e-4", "1.5e0", ".5e3", "1e5",
        "5e-324", "2.2250738585072014e-308", "1.7976931348623157e308", "-9223372036854775809",
    ]).map(Raw)
    numbers = st.one_of(
        st.integers(-(2**70), 2**70),
        st.sampled_from([0, 1, -1, 2**31, 2**62, 2**62 + 1, 2**63, 2**64, -(2**63) - 1, 1 << 20, (1 << 20) + 1,
                         10**308, 10**309]),
        st.floats(allow_nan=True, allow_infinity=True),
    )
    containers = st.sampled_from([[], {}, [1, 2], [1, 2, 3, 4], [[1]], {"a": 1}, [None], ["x"], [1e308] * 3,
                                  [float("nan")] * 3])
    return st.one_of(raw, numbers, st.booleans(), st.none(), hostile_names(root), containers)


def huge_int(digits: int) -> Raw:
    """A decimal integer of ``digits`` digits (Python refuses to read one of more than 4300)."""
    return Raw("9" * digits)


def nested(depth: int, kind: str) -> Raw:
    """A flow list or mapping nested ``depth`` deep."""
    if kind == "list":
        return Raw("[" * depth + "]" * depth)
    return Raw("{a: " * depth + "1" + "}" * depth)


def laughs(levels: int, fanout: int, name: str = "l") -> Anchor:
    """A billion-laughs value that fits in one field: a list whose entry k is ``fanout`` aliases of
    entry k - 1, so its last entry stands for ``fanout ** levels`` strings."""
    items: list[Any] = [Anchor(f"{name}0", ["lol"] * fanout)]
    for k in range(1, levels):
        items.append(Anchor(f"{name}{k}", [Alias(f"{name}{k - 1}")] * fanout))
    return Anchor(f"{name}x", items)


# ------------------------------------------------------------------ paths into a document


def slots(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path into ``doc`` (keys of :class:`Pairs` by position, list indices), parents first."""
    out = [prefix]
    if isinstance(doc, Pairs):
        for i, (_, value) in enumerate(doc):
            out += slots(value, (*prefix, i))
    elif isinstance(doc, list):
        for i, value in enumerate(doc):
            out += slots(value, (*prefix, i))
    return out


def get(doc: Any, path: tuple) -> Any:
    for i in path:
        doc = doc[i][1] if isinstance(doc, Pairs) else doc[i]
    return doc


def put(doc: Any, path: tuple, value: Any) -> Any:
    """``doc`` with the value at ``path`` replaced (copies along the path, shares the rest)."""
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(doc, Pairs):
        out = Pairs(doc)
        out[head] = (doc[head][0], put(doc[head][1], rest, value))
        return out
    out = list(doc)
    out[head] = put(doc[head], rest, value)
    return out


def edit_container(doc: Any, path: tuple, fn: Callable[[list], object]) -> Any:
    """``doc`` with the container at ``path`` replaced by a copy that ``fn`` edited in place."""
    target = get(doc, path)
    copy = Pairs(target) if isinstance(target, Pairs) else list(target)
    fn(copy)
    return put(doc, path, copy)


# ------------------------------------------------------------------ mutations


@dataclass(frozen=True)
class Mutated:
    """A mutated document and what was done to it."""

    doc: Any
    notes: tuple[str, ...]
    """the edits, for the report of a defect."""


@st.composite
def mutations(draw, template: Any, root: str, max_edits: int = 3) -> Mutated:
    """1 to ``max_edits`` hostile edits of ``template`` (see the module docstring)."""
    doc, notes = template, []
    for _ in range(draw(st.integers(1, max_edits))):
        paths = slots(doc)
        path = draw(st.sampled_from(paths))
        target = get(doc, path)
        where = _path_text(doc, path)
        kind = draw(st.sampled_from(["value", "value", "value", "drop", "unknown", "duplicate", "alias",
                                     "merge", "laughs", "huge_int", "deep", "repeat"]))
        if kind == "value" and path:
            doc = put(doc, path, draw(hostile_scalars(root)))
        elif kind == "drop" and path:
            parent, index = path[:-1], path[-1]
            doc = edit_container(doc, parent, lambda c, i=index: c.pop(i))
        elif kind == "unknown" and isinstance(target, Pairs):
            key = draw(st.one_of(st.sampled_from(["extra", "nmae", "Name", "", "<<x", "1", "null"]),
                                 hostile_names(root)))
            doc = edit_container(doc, path, lambda c, k=key: c.append((k, 1)))
        elif kind == "duplicate" and isinstance(target, Pairs) and target:
            i = draw(st.integers(0, len(target) - 1))
            value = draw(st.one_of(st.just(target[i][1]), hostile_scalars(root)))
            j = draw(st.integers(i + 1, len(target)))
            doc = edit_container(doc, path, lambda c, i=i, j=j, v=value: c.insert(j, (c[i][0], v)))
        elif kind == "alias" and path:
            doc = put(doc, path, Anchor("a", target))
            later = [p for p in slots(doc) if p > path and p[:len(path)] != path]
            if later:
                doc = put(doc, draw(st.sampled_from(later)), Alias("a"))
        elif kind == "merge" and isinstance(target, Pairs):
            doc = edit_container(doc, path, lambda c: c.insert(0, (Raw("<<"), Pairs([("extra", 1)]))))
        elif kind == "laughs" and path:
            doc = put(doc, path, laughs(draw(st.integers(2, 9)), draw(st.integers(2, 10))))
        elif kind == "huge_int" and path:
            doc = put(doc, path, huge_int(draw(st.integers(4000, 200_000))))
        elif kind == "deep" and path:
            doc = put(doc, path, nested(draw(st.integers(10, 100_000)), draw(st.sampled_from(["list", "map"]))))
        elif kind == "repeat" and isinstance(target, list) and not isinstance(target, Pairs) and target:
            n = draw(st.integers(2, 25_000))
            item = target[draw(st.integers(0, len(target) - 1))]
            doc = put(doc, path, target + [item] * n)
            kind = f"repeat x{n}"
        else:
            continue
        notes.append(f"{kind} at {where}")
    return Mutated(doc, tuple(notes))


def _path_text(doc: Any, path: tuple) -> str:
    parts = []
    node = doc
    for i in path:
        if isinstance(node, Pairs) and i < len(node):
            key, node = node[i]
            parts.append(str(key)[:40])
        elif isinstance(node, list) and i < len(node):
            parts.append(f"[{i}]")
            node = node[i]
        else:
            parts.append(f"<{i}>")
    return ".".join(parts) or "<document>"


@st.composite
def respelled(draw, template: Any) -> Any:
    """``template`` with the same meaning in other spellings: numbers with exponents, signs and
    trailing zeros (``1.5`` as ``1.5e0``, ``15e-1``, ``+1.50``), strings quoted."""
    def respell(value: Any) -> Any:
        if isinstance(value, Pairs):
            return Pairs((k, respell(v)) for k, v in value)
        if isinstance(value, list):
            return [respell(v) for v in value]
        if isinstance(value, float) and math.isfinite(value) and draw(st.booleans()):
            return Raw(draw(st.sampled_from(_float_spellings(value))))
        if isinstance(value, int) and not isinstance(value, bool) and draw(st.booleans()):
            return Raw(draw(st.sampled_from([str(value), f"+{value}" if value >= 0 else str(value)])))
        if isinstance(value, str) and draw(st.booleans()):
            return Raw(quoted(value) if draw(st.booleans()) else "'" + value.replace("'", "''") + "'")
        return value
    return respell(template)


def _float_spellings(x: float) -> list[str]:
    """Spellings of ``x`` that every YAML reader of the project must read as ``x`` exactly."""
    base = repr(x)
    out = [base]
    if "e" not in base and "inf" not in base:
        out += [f"{base}e0", f"{base}E+0", f"{base}0", f"+{base}" if x >= 0 else base]
        if x != 0:
            mantissa = float(f"{base}e1")
            if repr(float(f"{mantissa!r}e-1")) == base:
                out.append(f"{mantissa!r}e-1")
    return out


# ------------------------------------------------------------------ damage to the bytes


@st.composite
def damage(draw, text: str) -> tuple[bytes, str]:
    """The UTF-8 bytes of ``text``, often left whole, else cut short, with a byte that is not UTF-8,
    a BOM, CRLF line ends, a tab in the indentation, a raw NUL or control byte."""
    data = text.encode("utf-8", "surrogatepass")
    kind = draw(st.sampled_from(["none"] * 6 + ["cut", "not_utf8", "bom", "crlf", "tab", "nul", "ctrl"]))
    if kind == "cut":
        data = data[:draw(st.integers(0, len(data)))]
    elif kind == "not_utf8":
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.sampled_from([b"\xff", b"\xc3", b"\xed\xa0\x80", b"\xfe\xff"])) + data[at:]
    elif kind == "bom":
        data = b"\xef\xbb\xbf" + data
    elif kind == "crlf":
        data = data.replace(b"\n", b"\r\n")
    elif kind == "tab":
        data = data.replace(b"\n  ", b"\n\t", 1)
    elif kind in ("nul", "ctrl"):
        at = draw(st.integers(0, len(data)))
        data = data[:at] + (b"\x00" if kind == "nul" else b"\x1b") + data[at:]
    return data, kind
