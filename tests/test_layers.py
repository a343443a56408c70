"""The package's layers point one way: no import cycle between its subpackages (any import, in a
function too), and none between its modules at import time."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "simplearm_gym"


def _modules():
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _imports(name, path, top_level_only):
    """The modules of this package that ``name`` imports."""
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.startswith("simplearm_gym"):
                yield target
                for alias in node.names:  # "from . import x" imports the module x
                    yield f"{target}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("simplearm_gym"):
                    yield alias.name


def _cycle(graph):
    """One cycle of the directed graph as a list of nodes, or None."""
    state, stack = {}, []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m) :] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        state[n] = 2
        stack.pop()
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def _graph(top_level_only, level):
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        for target in _imports(name, path, top_level_only):
            if target not in modules or target == name:
                continue
            a, b = (".".join(x.split(".")[:level]) for x in (name, target))
            if a != b:
                graph.setdefault(a, set()).add(b)
    return graph


def test_no_import_cycle_between_subpackages():
    assert _cycle(_graph(top_level_only=False, level=2)) is None


def test_no_import_cycle_between_modules_at_import_time():
    assert _cycle(_graph(top_level_only=True, level=99)) is None


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) in (["a", "b", "c", "a"],)
    assert _cycle({"a": {"b"}, "b": {"c"}}) is None
