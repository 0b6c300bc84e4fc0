"""The shape the code is kept in (issues 17 and 32), for every module of python/rfppo, those in its
subpackages included: no file over 450 lines, no function over 60, no class over 250, and no
import cycle (imports inside functions count too; `from rfppo import _core` and `import rfppo`
name the compiled core and the public API, a package's own __init__ is the package)."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "python" / "rfppo"
MAX_FILE_LINES, MAX_FUNCTION_LINES, MAX_CLASS_LINES = 450, 60, 250


def _modules() -> dict[str, tuple[Path, ast.Module]]:
    """{dotted name below rfppo ("train.config"; a package's __init__: "train"): (path, tree)}."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if parts:  # rfppo/__init__.py re-exports the API: not a module of the graph
            out[".".join(parts)] = (path, ast.parse(path.read_text(encoding="utf-8")))
    return out


def test_the_modules_include_the_subpackages():
    names = set(_modules())
    assert {"train", "train.trainer", "evaluation", "evaluation.cli"} <= names


def test_no_file_over_450_lines_no_function_over_60_and_no_class_over_250():
    too_long = []
    for name, (path, tree) in _modules().items():
        lines = len(path.read_text(encoding="utf-8").splitlines())
        if lines > MAX_FILE_LINES:
            too_long.append(f"{name}: {lines} lines")
        for node in ast.walk(tree):
            span = getattr(node, "end_lineno", 0) - getattr(node, "lineno", 0) + 1
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and span > MAX_FUNCTION_LINES:
                too_long.append(f"{name}.{node.name}: {span} lines")
            if isinstance(node, ast.ClassDef) and span > MAX_CLASS_LINES:
                too_long.append(f"class {name}.{node.name}: {span} lines")
    assert too_long == []


def _imports(tree: ast.Module, modules) -> set[str]:
    """The modules of the package `tree` imports (`from rfppo.x import y`: the submodule x.y where
    there is one, else x)."""
    deps = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "rfppo":
            base = node.module.split(".")[1:]
            for alias in node.names:
                sub = ".".join(base + [alias.name])
                deps.add(sub if sub in modules else ".".join(base))
        elif isinstance(node, ast.Import):
            deps.update(".".join(a.name.split(".")[1:]) for a in node.names if a.name.startswith("rfppo."))
    return {d for d in deps if d in modules}


def test_no_import_cycle_among_the_modules():
    modules = _modules()
    graph = {name: _imports(tree, modules) - {name} for name, (_, tree) in modules.items()}
    cycles, state = [], {}  # state: 1 on the current path, 2 done

    def visit(node, path):
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(path[path.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert cycles == []


def test_the_import_graph_follows_the_subpackages():
    """The check itself: imports between a subpackage's modules, inside functions too, are edges."""
    a = ast.parse("from rfppo.train.b import x")
    b = ast.parse("def f():\n    from rfppo.train import a")
    modules = {"train.a": a, "train.b": b, "train": ast.parse("")}
    assert _imports(a, modules) == {"train.b"} and _imports(b, modules) == {"train.a"}


REPO = PACKAGE.parents[1]


def test_the_env_id_is_written_once():
    """Every Python file of the repository names the env by rfppo.envs.ENV_ID, not by its literal."""
    literal = "rfppo/" + "TFTA-v0"  # (split, so that this file does not hold it)
    holders = [str(p.relative_to(REPO)) for folder in ("python", "tools", "tests", "examples")
               for p in sorted((REPO / folder).rglob("*.py")) if literal in p.read_text(encoding="utf-8")]
    assert holders == ["python/rfppo/envs.py"]
