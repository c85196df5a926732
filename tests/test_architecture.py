"""The layers of docs/architecture.md hold: no module imports a higher layer, and no imports form a cycle.

Every import counts: at module level, inside functions, and under ``if TYPE_CHECKING:``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "synth"

#: The layers, lowest first (docs/architecture.md): a module may import its own layer and the ones below.
LAYERS: list[tuple[str, ...]] = [
    ("synth._types", "synth._version", "synth.errors", "synth.checks"),
    ("synth.model",),
    ("synth.geometry",),
    ("synth.io",),
    ("synth.forward",),
    ("synth.certify",),
    ("synth.commands",),
    ("synth.analysis",),
    ("synth.report", "synth.engines"),
    ("synth.cli", "synth.cli_args", "synth.cli_documents", "synth", "synth.__main__"),
]


def module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def layer(mod: str) -> int:
    best = None
    for i, prefixes in enumerate(LAYERS):
        for pre in prefixes:
            if mod == pre or (pre != "synth" and mod.startswith(pre + ".")):
                if best is None or len(pre) > best[1]:
                    best = (i, len(pre))
    assert best is not None, f"{mod} is in no layer of docs/architecture.md"
    return best[0]


def imports_of(path: Path, known: set[str]) -> set[str]:
    """The synth modules ``path`` imports (absolute or relative, at any depth of the file)."""
    me = module_name(path)
    pkg = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # `from synth.x import y` imports synth.x.y when that is a module, else synth.x
            names = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in known else mod for a in node.names]
        else:
            continue
        for n in names:
            if n == "synth" or n.startswith("synth."):
                while n not in known and "." in n:
                    n = n.rpartition(".")[0]
                if n in known and n != me:
                    out.add(n)
    return out


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {m: imports_of(p, known) for m, p in mods.items()}


def test_every_module_is_in_a_layer():
    """Each synth module belongs to exactly one layer of docs/architecture.md."""
    for m in modules():
        layer(m)


def test_no_module_imports_a_higher_layer():
    """Lower layers never import higher ones (counting imports inside functions and under TYPE_CHECKING)."""
    bad = [f"{m} (layer {layer(m)}) imports {d} (layer {layer(d)})" for m, deps in graph().items() for d in sorted(deps)
           if layer(d) > layer(m)]
    assert not bad, "\n".join(bad)


def test_imports_form_no_cycle():
    """No chain of imports leads from a module back to itself (a package importing its own modules is not a
    cycle unless a module imports the package's __init__ back)."""
    g = graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in g[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in g:
        if v not in index:
            visit(v)
    assert not found, found


@pytest.mark.parametrize("path", sorted(p for p in PACKAGE.rglob("__init__.py")), ids=lambda p: module_name(p))
def test_every_subpackage_says_what_lives_there(path):
    """Every package's __init__ has a docstring of at least two sentences' worth (what lives there)."""
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    assert len(doc) > 80, module_name(path)


def test_no_module_is_over_600_lines():
    """Modules stay readable: none is over 600 lines."""
    big = {m: n for m, p in modules().items() if (n := len(p.read_text().splitlines())) > 600}
    assert not big, big


def test_contact_kinds_are_compared_only_in_the_kind_registry():
    """The strings "A" / "B" are compared as contact kinds only inside synth/model/kinds/."""
    hits = []
    for m, p in modules().items():
        if m.startswith("synth.model.kinds"):
            continue
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Compare) and any(isinstance(c, ast.Constant) and c.value in ("A", "B")
                                                     for c in [node.left, *node.comparators]):
                hits.append(f"{m}:{node.lineno}")
    assert not hits, hits


def test_solvers_are_chosen_only_in_the_backend_registry():
    """No module outside synth/commands/qp/backends/ compares a solver's name."""
    hits = []
    for m, p in modules().items():
        if m.startswith("synth.commands.qp.backends"):
            continue
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Compare):
                names = [c.id for c in [node.left, *node.comparators] if isinstance(c, ast.Name)]
                consts = [c.value for c in [node.left, *node.comparators] if isinstance(c, ast.Constant)]
                if any(n in ("solver", "name") for n in names) and any(v in ("daqp", "osqp", "qpsolvers", "highs",
                                                                             "clarabel", "proxqp") for v in consts):
                    hits.append(f"{m}:{node.lineno}")
    assert not hits, hits
