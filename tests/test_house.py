"""The house plan, checked on the sources: the import graph has no cycle, numba
code lives in kernels/, the SSE and the paper's parameters are defined once."""

import ast
import re
from pathlib import Path

import pytest

import sihd

SRC = Path(sihd.__file__).resolve().parent
PKG = "sihd"


def _modules():
    """Module name -> path of every source file of the package."""
    out = {}
    for p in sorted(SRC.rglob("*.py")):
        rel = p.relative_to(SRC).with_suffix("")
        parts = [PKG, *rel.parts]
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _is_package(name):
    return MODULES[name].name == "__init__.py"


def _resolve(module, node):
    """The sihd modules an import statement of ``module`` imports (module or function level)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.split(".")[0] == PKG]
    if node.level:
        base = module.split(".") if _is_package(module) else module.split(".")[:-1]
        base = base[: len(base) - (node.level - 1)]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    if target.split(".")[0] != PKG:
        return []
    out = []
    for a in node.names:
        sub = f"{target}.{a.name}"
        out.append(sub if sub in MODULES else target)  # `from pkg import submodule` imports the submodule
    return out


def import_graph():
    """Edges module -> imported sihd module, from every import statement of the sources.

    A package's ``__init__`` importing its own submodules (re-exporting them) is
    left out: it is not a dependency of the package on something above it.
    """
    graph = {}
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(), str(path))
        deps = set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                deps.update(d for d in _resolve(name, node) if d in MODULES and d != name)
        if _is_package(name):
            deps = {d for d in deps if not d.startswith(name + ".")}
        graph[name] = deps
    return graph


def cycles(graph):
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_has_no_cycle():
    graph = import_graph()
    assert sum(len(d) for d in graph.values()) > 100  # the graph was read
    assert cycles(graph) == []


def test_the_cycle_finder_finds_cycles():
    # the test above can fail: a module importing its importer is a cycle, and so is a chain
    assert cycles({"a": {"b"}, "b": {"a"}, "c": set()}) == [["a", "b"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
    graph = import_graph()
    assert "sihd.methods" in graph["sihd.tuning.registry"]  # function- and module-level imports are read
    assert "sihd.kernels.loops" in graph["sihd.kernels.baselines"]


_NUMBA_DECORATORS = re.compile(r"\b(njit|jit|cfunc|vectorize|guvectorize|stencil|overload|jitclass)\b")


def test_numba_code_lives_in_kernels():
    outside = []
    for name, path in MODULES.items():
        if name == "sihd.kernels" or name.startswith("sihd.kernels."):
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                for dec in node.decorator_list:
                    if _NUMBA_DECORATORS.search(ast.unparse(dec)):
                        outside.append(f"{name}.{node.name}")
            elif isinstance(node, ast.Call) and _NUMBA_DECORATORS.search(ast.unparse(node.func)):
                outside.append(f"{name}: {ast.unparse(node)[:60]}")
    assert outside == []
    assert any("njit" in p.read_text() for p in (SRC / "kernels").glob("*.py"))  # the pattern does match


def test_the_sse_is_defined_once():
    """metrics.sse is the one SSE in Python; the tuner's population loop sums the same in numba."""
    pattern = re.compile(r"np\.mean\(\s*(np\.mean\()?\s*\(?(\w+)\s*\*\s*\2\b")
    where = []
    for name, path in MODULES.items():
        text = path.read_text()
        if pattern.search(text):
            where.append(name)
    assert where == ["sihd.metrics"]
    assert pattern.search("return float(np.mean(np.mean(d * d, axis=0)))")
    names = [n for n, p in MODULES.items() for node in ast.walk(ast.parse(p.read_text()))
             if isinstance(node, ast.FunctionDef) and re.fullmatch(r"_?(mean_)?sse", node.name)]
    assert names == ["sihd.metrics"]


def test_the_paper_table_is_defined_once():
    """The paper's tuned SIHD parameters of Section VI (e.g. mu = 99.9 at h2, 400 for SIHD-1) stand in one module."""
    where = [name for name, path in MODULES.items()
             if re.search(r"\b99\.9\b", path.read_text()) and re.search(r"\b400(\.0)?\b", path.read_text())]
    assert where == ["sihd.paper"]


@pytest.mark.parametrize("word", [r"NOTES\.md", r"\bissue \d", r"the main job", r"the core issue", r"closing note",
                                  r"seen (with|in) (CI|\d)", r"[Tt]his happened in CI"])
def test_user_facing_text_describes_the_software(word):
    hits = [f"{n}: {m.group(0)}" for n, p in MODULES.items() for m in re.finditer(word, p.read_text())]
    assert hits == []
