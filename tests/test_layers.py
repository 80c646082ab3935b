"""The layer rule of docs/design.md: ``sim → world → sensors → env → learn → evaluate → app``, one way.

Every module under src/dronerace is parsed with :mod:`ast` and each of its imports of ``dronerace``
(absolute and relative, at the top, under ``TYPE_CHECKING`` or inside a function) is mapped to the
layer of the module it names. A module may import its own layer and the layers to its left, never
one to its right. The top-level modules are placed as docs/design.md describes them:

* ``errors.py``, ``cfg.py``, ``atomic.py`` and the package's ``__init__.py`` are the shared building
  blocks, a layer ``base`` left of ``sim``: every layer may import them, they import no layer.
* ``cli.py`` is a leaf over ``app`` (layer ``cli``, right of ``app``): it may import every layer,
  and nothing imports it.
* ``gym.py`` is a leaf over ``env``: it may import ``env`` and the layers to its left, and nothing
  imports it.

A new top-level module fails the test until it is given its place here.
"""

import ast
from pathlib import Path

PACKAGE = "dronerace"
SRC = Path(__file__).resolve().parents[1] / "src" / PACKAGE
LAYERS = ("base", "sim", "world", "sensors", "env", "learn", "evaluate", "app", "cli")
"""Left to right; ``base`` = the shared building blocks, ``cli`` = the command line over app."""
TOP_LEVEL = {"errors": "base", "cfg": "base", "atomic": "base", "cli": "cli", "gym": "env"}
"""The layer of each top-level module ``dronerace.<name>`` outside the layer packages."""
LEAVES = ("cli", "gym")
"""Top-level modules nothing else in the package may import."""


def module_name(path: Path) -> str:
    """``src/dronerace/env/memory.py`` -> ``dronerace.env.memory`` (an ``__init__.py`` -> its package)."""
    parts = (PACKAGE, *path.relative_to(SRC).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(module: str) -> str:
    """The layer of ``dronerace`` or ``dronerace.<...>``; fails for a top-level module not placed here."""
    parts = module.split(".")
    if len(parts) == 1:
        return "base"
    if parts[1] in LAYERS[1:-1]:
        return parts[1]
    assert parts[1] in TOP_LEVEL, f"{module}: a top-level module without a layer; place it in tests/test_layers.py"
    return TOP_LEVEL[parts[1]]


def imports_of(text: str, module: str, is_package: bool) -> list[tuple[int, str]]:
    """(line, module) of every import of ``dronerace`` in the source ``text`` of ``module``, relative
    ones resolved; ``from dronerace import x`` names ``dronerace.x`` where ``x`` is a module (else
    ``dronerace``, as for ``__version__``)."""
    package = module if is_package else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            source = node.module or ""
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            if source == PACKAGE:
                found += [(node.lineno, f"{PACKAGE}.{alias.name}" if alias.name in (*LAYERS, *TOP_LEVEL) else PACKAGE)
                          for alias in node.names]
            else:
                found.append((node.lineno, source))
    return [(line, name) for line, name in found if name == PACKAGE or name.startswith(f"{PACKAGE}.")]


def violations(module: str, imports: list[tuple[int, str]]) -> list[str]:
    """``line: importer (layer) imports target (layer)`` for each import of ``module`` against the rule."""
    own = layer_of(module)
    wrong = []
    for line, target in imports:
        leaf = target.split(".")[1] if "." in target else ""
        if leaf in LEAVES and module.split(".")[1:2] != [leaf]:
            wrong.append(f"{line}: {module} ({own}) imports {target}, a leaf nothing imports")
        elif LAYERS.index(layer_of(target)) > LAYERS.index(own):
            wrong.append(f"{line}: {module} ({own}) imports {target} ({layer_of(target)})")
    return wrong


def test_modules_of_every_layer_are_found() -> None:
    assert {layer_of(module_name(path)) for path in SRC.rglob("*.py")} == set(LAYERS)


def test_imports_are_resolved() -> None:
    text = ("from . import config\nfrom ..learn.config import TrainCfg\nfrom dronerace import cfg, evaluate, __version__\n"
            "import dronerace.app.plots\nimport numpy\n\ndef f():\n    from .. import app\n")
    assert imports_of(text, "dronerace.env.memory", is_package=False) == [
        (1, "dronerace.env"), (2, "dronerace.learn.config"), (3, "dronerace.cfg"), (3, "dronerace.evaluate"), (3, "dronerace"),
        (4, "dronerace.app.plots"), (8, "dronerace.app")]
    assert imports_of("from .memory import gib\n", "dronerace.env", is_package=True) == [(1, "dronerace.env.memory")]
    assert violations("dronerace.env.memory", imports_of(text, "dronerace.env.memory", is_package=False)) == [
        "2: dronerace.env.memory (env) imports dronerace.learn.config (learn)",
        "3: dronerace.env.memory (env) imports dronerace.evaluate (evaluate)",
        "4: dronerace.env.memory (env) imports dronerace.app.plots (app)",
        "8: dronerace.env.memory (env) imports dronerace.app (app)"]
    assert violations("dronerace.app.fly", [(1, "dronerace.gym"), (2, "dronerace.cli")]) == [
        "1: dronerace.app.fly (app) imports dronerace.gym, a leaf nothing imports",
        "2: dronerace.app.fly (app) imports dronerace.cli, a leaf nothing imports"]
    assert violations("dronerace.gym", [(1, "dronerace.learn")]) == [
        "1: dronerace.gym (env) imports dronerace.learn (learn)"]


def test_imports_go_left_only() -> None:
    wrong = []
    for path in sorted(SRC.rglob("*.py")):
        module = module_name(path)
        wrong += [f"src/{PACKAGE}/{path.relative_to(SRC)}:{v}"
                  for v in violations(module, imports_of(path.read_text(), module, path.name == "__init__.py"))]
    assert not wrong, ("imports against the layer order " + " → ".join(LAYERS) + " (docs/design.md):\n"
                       + "\n".join(wrong))
