"""The package is one straight ladder of layers (docs/architecture.md): each folder imports only the
folders below it, no module imports itself back through a circle, and a module's imports of magrid sit
at its top (only the command line imports lazily, so that ``magrid --help`` stays fast).

Read from the source with :mod:`ast`, so a lazy import cannot hide a dependency.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "magrid"

# bottom to top; a module may import its own layer and those before it
LAYERS = [
    ("version", "errors"),
    ("config",),
    ("io", "provenance"),
    ("grid",),
    ("agents",),
    ("nn",),
    ("algos",),
    ("marl",),
    ("llm",),
    ("runs",),
    ("evaluation",),
    ("inspect",),
    ("experiments",),
    ("cli",),
]
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer(module: str) -> str:
    return module.split(".")[1]


def magrid_imports(tree: ast.Module) -> list[tuple[str, ast.AST, bool]]:
    """(imported module, node, at top level) for every import of a magrid module."""
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "magrid" or node.module.startswith("magrid."):
                # "from magrid.cli import train" names the module magrid.cli.train, "from magrid.io
                # import atomic_path" the module magrid.io: resolved against the modules (below)
                names = [f"{node.module}.{alias.name}" for alias in node.names]
        elif isinstance(node, ast.Import):
            names = [alias.name for alias in node.names if alias.name.startswith("magrid.")]
        found += [(name, node, id(node) in top) for name in names]
    return found


def graph() -> dict[str, list[tuple[str, ast.AST, bool]]]:
    modules = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        name = module_name(path)
        if name == "magrid":  # the lazy public API re-exports every layer by design
            continue
        modules[name] = magrid_imports(ast.parse(path.read_text(), str(path)))
    return modules


def test_every_layer_is_known() -> None:
    unknown = {layer(name) for name in graph()} - set(RANK)
    assert not unknown, f"folders or modules missing from LAYERS: {sorted(unknown)}"


def test_imports_only_run_down() -> None:
    upward = [
        f"{name} imports {target} (line {node.lineno})"
        for name, imports in graph().items()
        for target, node, _ in imports
        if target.split(".")[1] in RANK and RANK[layer(target)] > RANK[layer(name)]
    ]
    assert not upward, "\n".join(upward)


def test_no_lazy_import_of_magrid_outside_the_cli() -> None:
    lazy = [
        f"{name} imports {target} inside a function (line {node.lineno})"
        for name, imports in graph().items()
        if layer(name) != "cli"
        for target, node, top in imports
        if not top
    ]
    assert not lazy, "\n".join(lazy)


def test_no_import_circle() -> None:
    modules = graph()

    def resolve(target: str) -> str | None:
        while target and target not in modules:
            target = target.rpartition(".")[0]
        return target or None

    edges = {
        name: sorted({t for target, _, _ in imports if (t := resolve(target)) and t != name})
        for name, imports in modules.items()
    }
    state: dict[str, int] = {}
    circles: list[str] = []

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in edges.get(node, []):
            if state.get(nxt) == 1:
                circles.append(" -> ".join([*path[path.index(nxt) :], nxt]))
            elif nxt not in state:
                visit(nxt, [*path, nxt])
        state[node] = 2

    for name in edges:
        if name not in state:
            visit(name, [name])
    assert not circles, "\n".join(circles)
