"""The layers of ``lqgame/``: data flows one way, and the core imports only NumPy and SciPy.

``LAYERS`` names every module of the package and its layer. A module may import from its own
layer or below, never from above, and the imports between modules have no cycle. The
documentation's architecture page (``docs/architecture.md``) shows the same table; the last
test checks that it does. A new module gets a row here (the first test fails until it has one).
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "lqgame"

#: layer names, bottom to top
LAYER_NAMES = {
    0: "errors and option checks",
    1: "linear algebra and the game",
    2: "value, Riccati and Assumption 1 kernels",
    3: "followers and leaders",
    4: "results and the loop",
    5: "starts and solve",
    6: "model-free, H-infinity, generators, benchmark systems",
    7: "edges: strategies, recording, bridges, command line, examples",
}

#: every module of lqgame/ and its layer
LAYERS = {
    "lqgame.errors": 0,
    "lqgame.validation": 0,
    "lqgame.threads": 0,
    "lqgame.linalg": 1,
    "lqgame.progress": 1,
    "lqgame.game": 1,
    "lqgame.frame": 1,
    "lqgame.policy": 2,
    "lqgame.riccati": 2,
    "lqgame.assumption": 2,
    "lqgame.followers": 3,
    "lqgame.leaders": 3,
    "lqgame.results": 4,
    "lqgame.loop": 4,
    "lqgame.oracles": 4,
    "lqgame.starts": 5,
    "lqgame.solve": 5,
    "lqgame.generate": 6,
    "lqgame.modelfree": 6,
    "lqgame.modelfree.simulator": 6,
    "lqgame.modelfree.oracles": 6,
    "lqgame.modelfree.solve": 6,
    "lqgame.hinf": 6,
    "lqgame.hinf.standing": 6,
    "lqgame.hinf.norm": 6,
    "lqgame.hinf.plant": 6,
    "lqgame.hinf.level": 6,
    "lqgame.hinf.output": 6,
    "lqgame.hinf.optimal": 6,
    "lqgame.hinf.synthesis": 6,
    "lqgame.systems": 6,
    "lqgame.strategies": 7,
    "lqgame.recording": 7,
    "lqgame.recording.sdk": 7,
    "lqgame.recording.runs": 7,
    "lqgame.recording.observers": 7,
    "lqgame.recording.writer": 7,
    "lqgame.recording.layout": 7,
    "lqgame.recording.reader": 7,
    "lqgame.sweep": 7,
    "lqgame.palette": 7,
    "lqgame.interop": 7,
    "lqgame.interop.control": 7,
    "lqgame.interop.control.errors": 7,
    "lqgame.interop.control.games": 7,
    "lqgame.interop.control.riccati": 7,
    "lqgame.interop.control.feedback": 7,
    "lqgame.interop.hinfsyn": 7,
    "lqgame.interop.quantecon": 7,
    "lqgame.interop.quantecon.game": 7,
    "lqgame.interop.quantecon.rules": 7,
    "lqgame.interop.quantecon.breakdown": 7,
    "lqgame.cli": 7,
    "lqgame.__main__": 7,
    "lqgame.examples": 7,
    "lqgame": 7,
}

#: what the modules below the edges may import besides lqgame itself and the standard library
CORE_THIRD_PARTY = {"numpy", "scipy"}
EDGE = 7


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(name: str, path: Path) -> tuple[set[str], set[str]]:
    """(lqgame modules imported, top-level third-party/stdlib packages imported) by one module."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    internal, external = set(), set()
    known = set(_modules())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                (internal if alias.name.split(".")[0] == "lqgame" else external).add(
                    alias.name if alias.name.startswith("lqgame") else alias.name.split(".")[0]
                )
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "lqgame":
                external.add(target.split(".")[0])
                continue
            for alias in node.names:  # `from . import riccati` imports the module lqgame.riccati
                sub = f"{target}.{alias.name}"
                internal.add(sub if sub in known else target)
    internal = {m if m in known else m.rpartition(".")[0] for m in internal}
    internal.discard(name)
    return internal, external


GRAPH = {name: _imports(name, path) for name, path in _modules().items()}


def test_every_module_has_a_layer():
    missing = sorted(set(GRAPH) - set(LAYERS))
    stale = sorted(set(LAYERS) - set(GRAPH))
    assert not missing, f"modules without a row in LAYERS: {missing}"
    assert not stale, f"rows of LAYERS without a module: {stale}"


@pytest.mark.parametrize("name", sorted(GRAPH))
def test_no_import_from_a_higher_layer(name):
    higher = {m: LAYERS[m] for m in GRAPH[name][0] if LAYERS[m] > LAYERS[name]}
    assert not higher, f"{name} (layer {LAYERS[name]}) imports from higher layers: {higher}"


def test_no_import_cycle():
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        path.append(m)
        for dep in sorted(GRAPH[m][0]):
            if state.get(dep) == 1:
                raise AssertionError("import cycle: " + " -> ".join(path[path.index(dep) :] + [dep]))
            if dep not in state:
                visit(dep)
        path.pop()
        state[m] = 2

    for m in sorted(GRAPH):
        if m not in state:
            visit(m)


@pytest.mark.parametrize("name", sorted(n for n in GRAPH if LAYERS.get(n, EDGE) < EDGE))
def test_core_imports_only_numpy_and_scipy(name):
    stdlib = set(sys.stdlib_module_names) | {"__future__"}
    foreign = sorted(m for m in GRAPH[name][1] if m not in stdlib and m not in CORE_THIRD_PARTY)
    assert not foreign, f"{name} imports {foreign}; below the edges only numpy and scipy are allowed"


def test_the_architecture_page_shows_this_table():
    page = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    rows = dict(re.findall(r"^\|\s*`(lqgame[\w.]*)`\s*\|\s*(\d+)\s*\|", page, flags=re.M))
    assert {m: int(v) for m, v in rows.items()} == LAYERS


def test_import_lqgame_leaves_the_bridges_packages_out():
    """Neither ``import lqgame`` nor importing the bridges imports python-control or QuantEcon."""
    code = (
        "import sys, lqgame, lqgame.interop.control, lqgame.interop.quantecon; "
        "print(sorted(m for m in ('control', 'quantecon', 'slycot', 'numba') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True, timeout=120
    )
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


#: no function of the package is longer than this many lines of code (docstring, blank and comment
#: lines not counted): a function that grows past it is a module in disguise (docs/architecture.md)
MAX_FUNCTION_LINES = 80


def _code_lines(lines: list[str], node: ast.AST) -> int:
    body = node.body
    doc = None
    if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant):
        doc = (body[0].lineno, body[0].end_lineno)
    count = 0
    for number in range(node.lineno, node.end_lineno + 1):
        if doc and doc[0] <= number <= doc[1]:
            continue
        text = lines[number - 1].strip()
        if text and not text.startswith("#"):
            count += 1
    return count


def test_no_function_is_longer_than_the_limit():
    long = []
    for name, path in _modules().items():
        source = path.read_text(encoding="utf-8")
        lines = source.splitlines()
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = _code_lines(lines, node)
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{name}.{node.name} ({n} lines of code)")
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines of code: {long}"
