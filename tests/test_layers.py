"""The package's layers (docs/architecture.md, "Layers"): every module imports only from its own
part of the package or from parts below it, and the module import graph has no cycle.

The imports are read from the source (ast), every ``import`` and ``from ... import`` anywhere
in a module, including those inside functions and under ``TYPE_CHECKING``: a late import that
dodges a cycle is still a cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "tracker"

#: Parts of the package from the bottom up; a part may import its own modules and any part of a
#: lower rank. The package root (the public API) re-exports from the library below the CLI.
LAYERS: list[set[str]] = [
    {"errors", "version"},
    {"linalg", "arrays", "io", "yamlio", "lazy", "components", "pose", "geodetic"},
    {"nodes", "filters", "metrics", "formats"},
    {"types"},
    {"trackset"},
    {"scan"},
    {"association"},
    {"mht"},
    {"lifecycle"},
    {"strategies"},
    {"core"},
    {"config"},
    {"simulation"},
    {"runner"},
    {"experiments", "interop"},
    {""},  # tracker/__init__.py
    {"commands"},
    {"cli"},
    {"__main__"},
]
RANK = {part: r for r, parts in enumerate(LAYERS) for part in parts}


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path, root: Path) -> set[str]:
    """The ``tracker`` modules that ``path`` imports (absolute names)."""
    name = module_name(path, root)
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.add(mod)
            # ``from tracker.pkg import module`` imports a module, not only a name
            for a in node.names:
                sub = root.parent / Path(*f"{mod}.{a.name}".split("."))
                if sub.with_suffix(".py").exists() or (sub / "__init__.py").exists():
                    found.add(f"{mod}.{a.name}")
    return {m for m in found if m == "tracker" or m.startswith("tracker.")}


def import_graph(root: Path) -> dict[str, set[str]]:
    modules = {module_name(p, root): p for p in sorted(root.rglob("*.py"))}
    return {m: imports_of(p, root) - {m} for m, p in modules.items()}


def part(module: str) -> str:
    """The layer part of a module: ``tracker.association.pairs`` -> ``association``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def upward_imports(graph: dict[str, set[str]], module: str) -> list[str]:
    mine = part(module)
    return sorted(
        dep
        for dep in graph[module]
        if part(dep) != mine and (part(dep) not in RANK or RANK[part(dep)] >= RANK[mine])
    )


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of the module graph (depth-first search), or None."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for dep in sorted(graph[m] & graph.keys()):
            if state.get(dep) == 1:
                return stack[stack.index(dep) :] + [dep]
            if dep not in state and (found := visit(dep)):
                return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (found := visit(m)):
            return found
    return None


GRAPH = import_graph(PACKAGE)


def test_every_part_has_a_layer():
    parts = {part(m) for m in GRAPH}
    assert parts <= set(RANK), parts - set(RANK)


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_imports_point_down(module):
    upward = upward_imports(GRAPH, module)
    assert not upward, f"{module} imports from its own layer or above: {upward}"


def test_no_import_cycle():
    cycle = find_cycle(GRAPH)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_the_checker_finds_a_late_upward_import_and_a_cycle(tmp_path):
    """The checks themselves, on a small package: an upward import inside a function, and two
    modules of one part that import each other (one relatively)."""
    root = tmp_path / "tracker"
    (root / "association").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "association" / "__init__.py").write_text("")
    (root / "association" / "a.py").write_text("def f():\n    from tracker.core import X\n")
    (root / "association" / "b.py").write_text("from . import c\n")
    (root / "association" / "c.py").write_text("from tracker.association import b\n")
    (root / "association" / "d.py").write_text("from tracker.linalg import cholesky_lower\n")
    graph = import_graph(root)
    assert upward_imports(graph, "tracker.association.a") == ["tracker.core"]
    assert upward_imports(graph, "tracker.association.d") == []
    assert find_cycle(graph) == [
        "tracker.association.b",
        "tracker.association.c",
        "tracker.association.b",
    ]
    (root / "association" / "c.py").write_text("")
    assert find_cycle(import_graph(root)) is None
