"""The layers of ``lqgame/``: data flows one way, and the core imports only NumPy and SciPy.

``LAYERS`` names every module of the package and its layer. A module may import from its own
layer or below, never from above, and the imports between modules have no cycle. The
documentation's architecture page (``docs/architecture.md``) shows the same table; a test checks
that it does. A new module gets a row here (the first test fails until it has one).

The house rules hold for ``replication/`` too: no function of either folder is longer than
:data:`MAX_FUNCTION_LINES` lines of code; every function of ``replication/`` has a numpydoc
docstring; ``replication/`` imports ``lqgame`` only through the modules and names the API
reference documents (``docs/api.md``, each module's ``__all__``), and nothing in ``lqgame/``
imports ``replication``, the tests, the tools or the benchmarks.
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
REPLICATION = ROOT / "replication"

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
    "lqgame.monitor": 0,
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
    "lqgame.cli.exits": 7,
    "lqgame.cli.parser": 7,
    "lqgame.cli.output": 7,
    "lqgame.cli.hinf": 7,
    "lqgame.cli.commands": 7,
    "lqgame.cli.bundled": 7,
    "lqgame.cli.paths": 7,
    "lqgame.cli.progress": 7,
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


def _modules(folder: Path = PACKAGE) -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(folder.rglob("*.py"))}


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


#: no function of lqgame/ or replication/ is longer than this many lines of code (docstring, blank and
#: comment lines not counted): a function that grows past it is a module in disguise (docs/architecture.md)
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


def _functions(path: Path):
    """``(qualified name, function node, enclosing class node or None)`` of every def in a file."""
    found = []

    def visit(node, prefix, cls):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                found.append((f"{prefix}{child.name}", child, cls))
                visit(child, f"{prefix}{child.name}.", None)
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.", child)
            else:
                visit(child, prefix, cls)

    visit(ast.parse(path.read_text(encoding="utf-8")), "", None)
    return found


@pytest.mark.parametrize("folder", [PACKAGE, REPLICATION], ids=["lqgame", "replication"])
def test_no_function_is_longer_than_the_limit(folder):
    long = []
    for name, path in _modules(folder).items():
        lines = path.read_text(encoding="utf-8").splitlines()
        for qualname, node, _ in _functions(path):
            n = _code_lines(lines, node)
            if n > MAX_FUNCTION_LINES:
                long.append(f"{name}.{qualname} ({n} lines of code)")
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines of code: {long}"


def test_the_line_count_leaves_docstrings_comments_and_blank_lines_out():
    source = 'def f(x):\n    """Doc.\n\n    More.\n    """\n    # why\n\n    return x\n'
    node = ast.parse(source).body[0]
    assert _code_lines(source.splitlines(), node) == 2


def _parameters(node: ast.AST) -> list[str]:
    """A def's parameters as numpydoc names them (``*args``, ``**kwargs``), ``self`` and ``cls`` left out."""
    a = node.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    names += [f"*{a.vararg.arg}"] if a.vararg else []
    names += [f"**{a.kwarg.arg}"] if a.kwarg else []
    return [n for n in names if n not in ("self", "cls")]


def _docstring_problems(doc: str, params: list[str]) -> list[str]:
    """What keeps ``doc`` from being a numpydoc docstring of a def with ``params``."""
    import warnings

    from numpydoc.docscrape import NumpyDocString
    from numpydoc.validate import ALLOWED_SECTIONS

    problems = []
    summary = doc.strip().split("\n\n")[0]
    if "\n" in summary:
        problems.append("its summary is more than one line")
    elif not summary.rstrip().endswith("."):
        problems.append("its summary does not end with a period")
    headers = re.findall(r"^(\S.*)\n-{3,}\s*$", doc, flags=re.M)
    unknown = [h for h in headers if h not in ALLOWED_SECTIONS]
    if unknown:
        problems.append(f"unknown sections {unknown}")
    known = [ALLOWED_SECTIONS.index(h) for h in headers if h in ALLOWED_SECTIONS]
    if known != sorted(known):
        problems.append(f"sections out of numpydoc's order: {headers}")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parsed = NumpyDocString(doc)
    problems += [f"numpydoc: {w.message}" for w in caught]
    if "Parameters" in headers:
        documented = [n.strip() for p in parsed["Parameters"] for n in p.name.split(",")]
        if sorted(documented) != sorted(params):
            problems.append(f"its Parameters section names {documented}, the signature {params}")
    return problems


def _undocumented(path: Path) -> list[str]:
    out = []
    for qualname, node, cls in _functions(path):
        doc = ast.get_docstring(node)
        if doc is None and node.name == "__init__" and cls is not None:
            # numpydoc documents a constructor in its class's docstring
            from numpydoc.docscrape import NumpyDocString

            section = NumpyDocString(ast.get_docstring(cls) or "")["Parameters"]
            named = {n.strip() for p in section for n in p.name.split(",")}
            missing = sorted(set(_parameters(node)) - named)
            if missing:
                out.append(f"{qualname}: no docstring, and {cls.name}'s docstring leaves out {missing}")
            continue
        if doc is None:
            out.append(f"{qualname}: no docstring")
            continue
        out += [f"{qualname}: {p}" for p in _docstring_problems(doc, _parameters(node))]
    return out


@pytest.mark.parametrize("name", sorted(_modules(REPLICATION)))
def test_every_replication_function_has_a_numpydoc_docstring(name):
    problems = _undocumented(_modules(REPLICATION)[name])
    assert not problems, f"{name}: " + "; ".join(problems)


def test_the_docstring_check_finds_what_it_is_for(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text(
        "def none(x):\n    return x\n\n\n"
        'def two_lines(x):\n    """Two\n    lines."""\n\n\n'
        'def stale(x):\n    """Summary.\n\n    Parameters\n    ----------\n    y : int\n    """\n\n\n'
        'def unknown(x):\n    """Summary.\n\n    Returns\n    -------\n    int\n\n'
        '    Parameter\n    ---------\n    """\n\n\n'
        'class C:\n    """No parameters."""\n\n    def __init__(self, a):\n        self.a = a\n\n\n'
        'def good(x, *args, **kw):\n    """Summary.\n\n    Parameters\n    ----------\n    x, *args : int\n'
        '    **kw\n        More.\n    """\n',
        encoding="utf-8",
    )
    found = {p.split(":")[0] for p in _undocumented(bad)}
    assert found == {"none", "two_lines", "stale", "unknown", "C.__init__"}


def _documented_modules() -> set[str]:
    """The modules of the API reference (the autosummary lists of ``docs/api.md``)."""
    page = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    return set(re.findall(r"^\s+(lqgame(?:\.[a-z]\w*)*)\s*$", page, flags=re.M))


def _lqgame_imports(path: Path) -> list[tuple[str, str]]:
    """``(module, name)`` of every import of ``lqgame`` in a file (``name`` empty for ``import lqgame.x``)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(a.name, "") for a in node.names if a.name.split(".")[0] == "lqgame"]
        elif (
            isinstance(node, ast.ImportFrom)
            and not node.level
            and (node.module or "").split(".")[0] == "lqgame"
        ):
            out += [(node.module, a.name) for a in node.names]
    return out


@pytest.mark.parametrize("name", sorted(_modules(REPLICATION)))
def test_replication_imports_lqgame_by_documented_names_only(name):
    import importlib

    documented = _documented_modules()
    wrong = []
    for module, item in _lqgame_imports(_modules(REPLICATION)[name]):
        if module not in documented:
            wrong.append(f"{module} is not in the API reference (docs/api.md)")
            continue
        if not item:
            continue
        if f"{module}.{item}" in documented:  # a documented submodule
            continue
        public = getattr(importlib.import_module(module), "__all__", None)
        if item.startswith("_") or public is None or item not in public:
            wrong.append(f"{module}.{item} is not in {module}.__all__")
    assert not wrong, f"{name}: " + "; ".join(wrong)


def test_the_api_reference_lists_existing_modules():
    import importlib

    for module in sorted(_documented_modules()):
        importlib.import_module(module)


@pytest.mark.parametrize("name", sorted(GRAPH))
def test_lqgame_never_imports_replication_tests_or_tools(name):
    outer = sorted(GRAPH[name][1] & {"replication", "tests", "tools", "benchmarks"})
    assert not outer, f"{name} imports {outer}: the library knows nothing of what uses it"
