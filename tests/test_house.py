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


def folded(graph, depth):
    """The graph with every module folded into its package ``depth`` names deep (``sihd.tuning`` at 2).

    A module fewer names deep stays itself; an edge within a package is left
    out. A cycle here is a cycle between packages (a module of ``sihd.schemes``
    importing a leaf of ``sihd.tuning`` while another module of ``sihd.tuning``
    imports ``sihd.methods``, which imports ``sihd.schemes``), which the
    modules' own graph does not show.
    """
    out = {}
    for name, deps in graph.items():
        node = ".".join(name.split(".")[:depth])
        out.setdefault(node, set()).update(".".join(d.split(".")[:depth]) for d in deps)
    for node, deps in out.items():
        deps.discard(node)
    return out


def test_no_cycle_between_packages():
    """At every depth of packages (``sihd.tuning``, then ``sihd.experiments.bench``...): no cycle."""
    graph = import_graph()
    depth = max(len(name.split(".")) for name in graph)
    assert depth >= 3 and "sihd.experiments.bench" in folded(graph, 3)  # nested packages are folded too
    found = {d: cycles(folded(graph, d)) for d in range(2, depth)}
    assert found == {d: [] for d in range(2, depth)}


def test_folding_shows_cycles_between_packages():
    # no cycle of modules, but one of packages: p.a -> q.b -> p.c
    graph = {"s.p.a": {"s.q.b"}, "s.q.b": {"s.p.c"}, "s.p.c": set(), "s.r": {"s.p.a"}}
    assert cycles(graph) == []
    assert folded(graph, 2) == {"s.p": {"s.q"}, "s.q": {"s.p"}, "s.r": {"s.p"}}
    assert cycles(folded(graph, 2)) == [["s.p", "s.q"]]


def test_the_cycle_finder_finds_cycles():
    # the test above can fail: a module importing its importer is a cycle, and so is a chain
    assert cycles({"a": {"b"}, "b": {"a"}, "c": set()}) == [["a", "b"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
    graph = import_graph()
    assert "sihd.methods" in graph["sihd.tuning.registry"]  # function- and module-level imports are read
    assert "sihd.kernels.registry" in graph["sihd.kernels.trackers"]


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
    assert where == ["sihd.published"]


@pytest.mark.parametrize("word", [r"NOTES\.md", r"\bissue \d", r"the main job", r"the core issue", r"closing note",
                                  r"seen (with|in) (CI|\d)", r"[Tt]his happened in CI"])
def test_user_facing_text_describes_the_software(word):
    hits = [f"{n}: {m.group(0)}" for n, p in MODULES.items() for m in re.finditer(word, p.read_text())]
    assert hits == []


# --------------------------------------------------------------------------- user-facing text
ROOT = Path(__file__).resolve().parents[1]  # the checkout (sihd may be installed elsewhere)
#: what user-facing text never says: workspace paths, the CI's own scripts, the load of the machine a figure
#: was measured on, and the acceptance words of a checklist ("met" / "not met") or of the work tracker
FORBIDDEN = {
    "a workspace path": re.compile(r"\.\./shared|/work/"),
    "the CI script": re.compile(r"\.ci/run"),
    "the machine's load": re.compile(r"load average", re.I),
    "an install-check tool": re.compile(r"fresh-install-check"),
    "a pass/fail word": re.compile(r"\b(not )?met\b", re.I),
    "the work tracker": re.compile(r"\bthe issue\b", re.I),
}


def _forbidden(name, text):
    """``"name:line: what (the match)"`` for every forbidden pattern in ``text``."""
    out = []
    for what, rx in FORBIDDEN.items():
        for m in rx.finditer(text):
            out.append(f"{name}:{text.count(chr(10), 0, m.start()) + 1}: {what} ({m.group(0)!r})")
    return out


def test_the_forbidden_patterns_find_what_they_forbid():
    # each pattern matches its example and leaves an ordinary sentence alone
    examples = ["see ../shared/data", "in /work/main", "run .ci/run", "Load average 1.2",
                "by fresh-install-check", "the bar: **met**", "as the issue says"]
    assert [bool(_forbidden("x", e)) for e in examples] == [True] * len(FORBIDDEN) + [True]
    assert _forbidden("x", "the method meets metadata; the shared folder; an issue of the journal") == []
    assert _forbidden("x", "a\nnot met") == ["x:2: a pass/fail word ('not met')"]


def _pages():
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_the_readme_and_the_docs_serve_the_reader():
    pages = _pages()
    assert len(pages) >= 8  # the README and the guide were found
    hits = [h for p in pages for h in _forbidden(p.relative_to(ROOT), p.read_text(encoding="utf-8"))]
    assert hits == []


def _helps():
    """The --help text of ``sihd`` and of every sub-command, from the parsers the CLI builds."""
    import argparse

    from sihd.cli import COMMANDS, build_parser

    parser = build_parser()
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = {"sihd": parser.format_help()}
    out.update({f"sihd {name}": p.format_help() for name, p in subs.choices.items()})
    assert set(out) == {"sihd", *(f"sihd {c}" for c in COMMANDS)}
    return out


def test_every_cli_help_serves_the_reader():
    helps = _helps()
    assert len(helps) >= 7 and all("usage: sihd" in h for h in helps.values())
    assert [h for name, text in helps.items() for h in _forbidden(name, text)] == []


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """Every file ``sihd reproduce`` and ``sihd bench`` write, and what they print, from small runs.

    ``sihd reproduce`` runs through the CLI with the options of
    ``Config.quick()``; ``sihd bench`` through its Python API (the CLI's
    ``--quick`` grid takes minutes) on two short signals and the servo
    signal, which leaves its text for absent recordings when they are.
    """
    import contextlib
    import io

    from sihd import cli
    from sihd.experiments import bench as B

    base = tmp_path_factory.mktemp("written")
    texts = {}
    out = base / "reproduce"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = cli.main(["reproduce", "--out", str(out), "--duration", "0.3", "--maxiter", "4", "--popsize", "4",
                         "--restarts", "1", "--robust", "2", "--heldout", "2"])
    assert code == 0
    texts["sihd reproduce (printed)"] = buf.getvalue()
    from sihd.experiments.bench.config import SignalSpec

    cfg = B.Config(signals=[SignalSpec("rc", dict(h=2e-3, noise_std=0.05, duration=0.4)),
                            SignalSpec("pynumdiff", dict(problem="sine", dt=0.01, noise_std=0.1)),
                            SignalSpec("servo", {})],
                   methods=("sihd2", "butterworth_highpass", "alpha_beta", "zero"), maxiter=2, popsize=3,
                   heldout_seeds=(1,), throughput_samples=500, offline=False, label="custom")
    res = B.run(cfg)
    bench_out, docs = base / "bench", base / "benchmarks.md"
    B.write_outputs(res, str(bench_out), docs=str(docs))
    texts["sihd bench (printed)"] = B.report(res, out=str(bench_out))
    for folder in (out, bench_out):
        for p in sorted(folder.rglob("*")):
            if p.suffix in (".md", ".json", ".csv", ".txt", ".toml") and p.stat().st_size < 2_000_000:
                texts[str(p.relative_to(base))] = p.read_text(encoding="utf-8")
    texts["benchmarks.md"] = docs.read_text(encoding="utf-8")
    return texts


def test_what_the_experiments_write_serves_the_reader(written):
    names = set(written)
    # the reports, the tables and the docs page were read, not only the data
    assert {"reproduce/report.md", "reproduce/table.md", "bench/leaderboard.md", "benchmarks.md"} <= names
    assert any(n.startswith("reproduce/theory/") for n in names)
    assert all(written[n].strip() for n in ("sihd reproduce (printed)", "sihd bench (printed)"))
    assert [h for name, text in written.items() for h in _forbidden(name, text)] == []
