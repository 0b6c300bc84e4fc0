"""The shape the code is kept in (issues 17 and 32), for every module of python/rfppo, those in its
subpackages included: no file over 450 lines, no function over 60, no class over 250, and no
import cycle (imports inside functions count too; `from rfppo import _core` and `import rfppo`
name the compiled core and the public API, a package's own __init__ is the package)."""

import ast
import re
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


# C++: no function over 100 lines in cpp/src, cpp/apps and cpp/bindings (setting tables excepted:
# a function returning a SettingTable is one entry per setting). A simple brace matcher: comments
# and literals blanked, a top-level `{` after `)` (and qualifiers) opens a function; lambdas and
# blocks inside it count toward it.
CPP_FOLDERS, MAX_CPP_FUNCTION_LINES = ("cpp/src", "cpp/apps", "cpp/bindings"), 100
_CONTROL = {"if", "for", "while", "switch", "catch", "do", "else", "return"}


def _blank_cpp(text: str) -> str:
    """`text` with comments and string and character literals blanked (line breaks kept)."""
    out, i, n = [], 0, len(text)
    blank = lambda s: "".join(c if c == "\n" else " " for c in s)  # noqa: E731
    while i < n:
        if text.startswith("//", i) or text.startswith("/*", i):
            end = text.find("\n" if text[i + 1] == "/" else "*/", i + 2)
            j = n if end < 0 else (end if text[i + 1] == "/" else end + 2)
        elif text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            delimiter = text[i + 2:text.index("(", i)]
            j = text.index(")" + delimiter + '"', i) + len(delimiter) + 2
        elif text[i] == '"' or (text[i] == "'" and not (i > 0 and text[i - 1].isalnum())):  # 1'000: a separator
            j = i + 1
            while j < n and text[j] != text[i]:
                j += 2 if text[j] == "\\" else 1
            j += 1
        else:
            out.append(text[i])
            i += 1
            continue
        out.append(blank(text[i:j]))
        i = j
    return "".join(out)


def _cpp_functions(text: str) -> list[tuple[str, int, int]]:
    """(head, first line, lines) of every function defined outside another function in C++ `text`."""
    code = _blank_cpp(text)
    found, stack = [], []  # stack: (is a function, first line, head)
    for m in re.finditer(r"[{}]", code):
        k = m.start()
        line = code.count("\n", 0, k) + 1
        if code[k] == "}":
            if stack:
                is_function, first, head = stack.pop()
                if is_function:
                    found.append((head, first, line - first + 1))
            continue
        head = " ".join(code[max(code.rfind(c, 0, k) for c in ";{}") + 1:k].split())
        words = head.split("(")[0].split()
        is_function = (not any(f for f, _, _ in stack) and bool(re.search(r"\)[\w\s:&*<>,\->]*$", head))
                       and bool(words) and words[-1] not in _CONTROL)
        stack.append((is_function, line, head))
    return found


def _long_cpp_functions(text: str) -> list[str]:
    return [f"{head[:80]} ({lines} lines)" for head, _, lines in _cpp_functions(text)
            if lines > MAX_CPP_FUNCTION_LINES and "SettingTable<" not in head]


def test_no_cpp_function_over_100_lines_setting_tables_excepted():
    too_long = [f"{path.relative_to(REPO)}:{line}" for folder in CPP_FOLDERS
                for path in sorted((REPO / folder).rglob("*")) if path.suffix in (".cpp", ".hpp")
                for line in _long_cpp_functions(path.read_text(encoding="utf-8"))]
    assert too_long == []


def test_the_cpp_function_counter_sees_functions_and_nothing_else():
    body = "\n".join(f"  x += {k};" for k in range(101))
    text = (f"namespace a {{\nstruct S {{ int f() const {{ return 1; }} }};\n"
            f"int g(int x) {{\n  auto h = [](int y) {{ return y; }};\n  if (x) {{ x = 1'000; }}\n"
            f"  const char* s = \"}}\"; // }}\n{body}\n  return x;\n}}\n"
            f"const SettingTable<S>& table() {{\n{body}\n  return t;\n}}\n}}  // namespace a\n")
    functions = _cpp_functions(text)
    assert [(head.split("(")[0].split()[-1], lines) for head, _, lines in functions] == \
        [("f", 1), ("g", 107), ("table", 104)]
    assert _long_cpp_functions(text) == ["int g(int x) (107 lines)"]
