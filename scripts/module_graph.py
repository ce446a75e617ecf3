"""The import graph of the project's modules reachable from entry points, read with ``ast`` (nothing is imported).

    python scripts/module_graph.py [ENTRY ...]    # files or dotted names (default: evaluate.py)

Prints one line a module, ``module: the project modules it imports`` (at its top or inside a function; ``from pkg
import sub`` counts as importing ``pkg.sub`` when that is a module), and the envs it registers with Gymnasium
(``register(entry_point="pkg.mod:Class")``: ``gym.make`` imports them), then the cycles among them. Exit status 1
when two modules import each other (A -> B -> A), naming each pair; a longer cycle is printed too.
``tests/test_layers.py`` reads every module's imports with :func:`project_modules` and :func:`imports_of`.
"""

from __future__ import annotations

import ast
import sys
from collections import deque
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

__all__ = ["ROOT", "Import", "cycles", "graph", "imports_of", "main", "module_name", "project_modules", "registered"]


@dataclass(frozen=True)
class Import:
    """One import of a project module: its line, the module imported and whether it stands inside a function."""

    line: int
    target: str
    in_function: bool


def module_name(path: Path, root: Path = ROOT) -> str:
    """``nico_shake_env/envs/__init__.py`` -> ``nico_shake_env.envs``; ``evaluate.py`` -> ``evaluate``."""
    parts = list(path.resolve().relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def project_modules(root: Path = ROOT) -> dict[str, Path]:
    """Every Python file under ``root`` by module name, hidden folders (``.venv``, ``.git``, ...) left out."""
    files = (p for p in root.rglob("*.py")
             if not any(part.startswith(".") or part == "__pycache__" for part in p.relative_to(root).parts[:-1]))
    return {module_name(p, root): p for p in sorted(files)}


def _resolved(name: str, modules: dict[str, Path]) -> str | None:
    """The longest prefix of the dotted ``name`` that is a project module, or None (not the project's)."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        if ".".join(parts[:n]) in modules:
            return ".".join(parts[:n])
    return None


def imports_of(module: str, modules: dict[str, Path]) -> list[Import]:
    """The project modules ``module`` imports, one :class:`Import` per name imported, in the file's order.

    Relative imports are resolved against its package; a file in a folder that is not a package (``tests/``,
    ``benchmarks/``) finds its siblings first, as Python does for a script's folder on ``sys.path``."""
    path = modules[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    sibling = "" if (path.parent / "__init__.py").is_file() or not package else package + "."

    def located(name: str) -> str:  # the name as Python finds it: a sibling in a script's folder first
        return sibling + name if sibling and sibling + name.split(".")[0] in modules else name

    out: list[Import] = []

    def visit(node: ast.AST, in_function: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import):
                targets = [_resolved(located(a.name), modules) for a in child.names]
            elif isinstance(child, ast.ImportFrom):
                base = package.split(".")[: len(package.split(".")) - child.level + 1] if child.level else []
                source = ".".join(base + ([child.module] if child.module else []))
                source = source if child.level else located(source)
                targets = [f"{source}.{a.name}" if f"{source}.{a.name}" in modules else _resolved(source, modules)
                           for a in child.names]
            else:
                visit(child, in_function or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef))
                continue
            out.extend(Import(child.lineno, t, in_function) for t in dict.fromkeys(targets) if t and t != module)

    visit(ast.parse(path.read_text(), filename=str(path)), False)
    return out


def registered(module: str, modules: dict[str, Path]) -> list[str]:
    """The project modules of the ``entry_point="pkg.mod:Class"`` arguments ``module`` passes (Gymnasium's
    ``register``), which ``gym.make`` imports."""
    calls = (n for n in ast.walk(ast.parse(modules[module].read_text())) if isinstance(n, ast.Call))
    points = (k.value.value for c in calls for k in c.keywords
              if k.arg == "entry_point" and isinstance(k.value, ast.Constant) and isinstance(k.value.value, str))
    return [found for p in points if (found := _resolved(p.partition(":")[0], modules))]


def graph(entries: list[str], modules: dict[str, Path]) -> dict[str, list[str]]:
    """{module: the project modules it imports or registers, sorted} for every module reachable from ``entries``."""
    edges: dict[str, list[str]] = {}
    todo = deque(entries)
    while todo:
        module = todo.popleft()
        if module in edges:
            continue
        edges[module] = sorted({i.target for i in imports_of(module, modules)} | set(registered(module, modules)))
        todo.extend(edges[module])
    return edges


def cycles(edges: dict[str, list[str]]) -> tuple[list[tuple[str, str]], list[list[str]]]:
    """(the pairs of modules that import each other, one shortest cycle through each strongly connected set of three
    or more modules, as ``[a, b, ..., a]``)."""
    pairs = sorted((a, b) for a in edges for b in edges[a] if a < b and a in edges.get(b, ()))
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    components: list[list[str]] = []

    def connect(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in edges.get(v, ()):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while not component or component[-1] != v:
                component.append(stack.pop())
            components.append(sorted(component))

    for v in edges:
        if v not in index:
            connect(v)
    longer = []
    for component in (c for c in components if len(c) >= 3):
        start, within = component[0], set(component)
        came_from = {start: None}
        todo = deque([start])
        while todo:  # breadth first, so the cycle found back to start is a shortest one
            v = todo.popleft()
            if start in edges[v]:
                path = [v]
                while came_from[path[-1]] is not None:
                    path.append(came_from[path[-1]])
                longer.append([*reversed(path), start])
                break
            for w in edges[v]:
                if w in within and w not in came_from:
                    came_from[w] = v
                    todo.append(w)
    return pairs, longer


def main(argv: list[str] | None = None) -> int:
    modules = project_modules()
    args = sys.argv[1:] if argv is None else argv
    entries = [module_name(Path(a)) if a.endswith(".py") else a for a in args or ["evaluate.py"]]
    if unknown := [e for e in entries if e not in modules]:
        print(f"not modules of the project: {unknown}", file=sys.stderr)
        return 2
    edges = graph(entries, modules)
    for module, targets in edges.items():
        print(f"{module}: {', '.join(targets) or '-'}")
    pairs, longer = cycles(edges)
    print(f"\n{len(edges)} modules reachable from {', '.join(entries)}")
    for a, b in pairs:
        print(f"import each other: {a} -> {b} -> {a}")
    for cycle in longer:
        print(f"longer cycle: {' -> '.join(cycle)}")
    if not pairs and not longer:
        print("no cycle: no two modules import each other, and no longer cycle")
    return 1 if pairs else 0


if __name__ == "__main__":
    sys.exit(main())
