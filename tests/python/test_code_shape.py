"""The shape the code is kept in (issue 17): no Python function over 80 lines, no class over
300, and no import cycle among the modules of python/rfppo (imports inside functions count too;
`from rfppo import _core` and `import rfppo` name the compiled core and the public API)."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "python" / "rfppo"


def _modules():
    return {p.stem: ast.parse(p.read_text(encoding="utf-8")) for p in PACKAGE.glob("*.py") if p.stem != "__init__"}


def test_no_function_over_80_lines_and_no_class_over_300():
    too_long = []
    for name, tree in _modules().items():
        for node in ast.walk(tree):
            lines = getattr(node, "end_lineno", 0) - getattr(node, "lineno", 0) + 1
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and lines > 80:
                too_long.append(f"{name}.{node.name}: {lines} lines")
            if isinstance(node, ast.ClassDef) and lines > 300:
                too_long.append(f"class {name}.{node.name}: {lines} lines")
    assert too_long == []


def test_no_import_cycle_among_the_modules():
    modules = _modules()
    graph = {}
    for name, tree in modules.items():
        deps = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("rfppo."):
                deps.add(node.module.split(".")[1])
            elif isinstance(node, ast.ImportFrom) and node.module == "rfppo":
                deps.update(a.name for a in node.names)
            elif isinstance(node, ast.Import):
                deps.update(a.name.split(".")[1] for a in node.names if a.name.startswith("rfppo."))
        graph[name] = {d for d in deps if d in modules and d != name}
    cycles = []

    def visit(node, path):
        for nxt in graph[node]:
            if nxt in path:
                cycles.append(path[path.index(nxt):] + [nxt])
            elif len(path) < len(graph):
                visit(nxt, path + [nxt])

    for m in graph:
        visit(m, [m])
    assert cycles == []
