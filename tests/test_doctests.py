"""The examples of the docstrings, run as doctests: every ``>>>`` line of the package.

Each module of ``sihd`` is one case. Its examples are found by
:class:`doctest.DocTestFinder` and run with numpy's print options set to
numpy's defaults, so that what an example prints does not depend on options
another test or the user's start-up file left behind. The printed output is
compared exactly (no option flags): an example shows its output as Python and
numpy print it.

A second comparison keeps the finder honest: the docstrings that hold ``>>>``
in a module's source, read with :mod:`ast` (module, classes, functions and
methods, at any depth of classes), must be exactly those the finder ran, so an
example the finder cannot reach (a function defined inside another, a name
bound under another module) fails instead of being skipped without a word.
"""

from __future__ import annotations

import ast
import doctest
import importlib
import os

import numpy as np
import pytest

import sihd

PACKAGE_DIR = os.path.dirname(sihd.__file__)

#: numpy's default print options, stated rather than read, so that a changed default shows up as a failing example
NUMPY_PRINT_DEFAULTS = dict(precision=8, threshold=1000, edgeitems=3, linewidth=75, suppress=False, nanstr="nan",
                            infstr="inf", sign="-", floatmode="maxprec", legacy=False)


def _modules() -> list[tuple[str, str]]:
    """``(module name, source path)`` of every module of the package, found on disk (nothing imported)."""
    found = []
    for root, dirs, files in os.walk(PACKAGE_DIR):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for fname in sorted(files):
            if not fname.endswith(".py"):
                continue
            rel = os.path.relpath(os.path.join(root, fname), os.path.dirname(PACKAGE_DIR))
            parts = rel[:-3].split(os.sep)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found.append((".".join(parts), os.path.join(root, fname)))
    return found


MODULES = _modules()


def _source_examples(modname: str, path: str) -> set[str]:
    """Full names of the docstrings holding ``>>>`` in the module's source (module, classes, their functions)."""
    with open(path, encoding="utf-8") as f:
        tree = ast.parse(f.read(), filename=path)
    names = set()

    def visit(node, prefix, inside_function):
        doc = ast.get_docstring(node, clean=False)
        if doc and ">>>" in doc:
            names.add(prefix if not inside_function else f"{prefix} (inside a function)")
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                nested = inside_function or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                visit(child, f"{prefix}.{child.name}", nested)

    visit(tree, modname, False)
    return names


def _found_tests(modname: str) -> list[doctest.DocTest]:
    module = importlib.import_module(modname)
    tests = doctest.DocTestFinder(exclude_empty=True).find(module, modname)
    return sorted((t for t in tests if t.examples), key=lambda t: t.name)


@pytest.mark.parametrize("modname,path", MODULES, ids=[m for m, _ in MODULES])
def test_docstring_examples(modname, path):
    tests = _found_tests(modname)
    assert {t.name for t in tests} == _source_examples(modname, path), \
        f"{modname}: the docstrings with examples in the source differ from those the doctest finder runs"
    report = []
    runner = doctest.DocTestRunner(optionflags=0)
    with np.printoptions(**NUMPY_PRINT_DEFAULTS):
        for test in tests:
            runner.run(test, out=report.append)
    results = runner.summarize(verbose=False)
    assert results.attempted == sum(len(t.examples) for t in tests)
    assert results.failed == 0, "".join(report)


def test_examples_counted():
    """The package has examples, and every module was scanned: the counts, printed and asserted."""
    n_docstrings = n_examples = 0
    with_examples = []
    for modname, path in MODULES:
        tests = _found_tests(modname)
        if tests:
            with_examples.append(modname)
        n_docstrings += len(tests)
        n_examples += sum(len(t.examples) for t in tests)
    print(f"{len(MODULES)} modules scanned, {len(with_examples)} with examples: "
          f"{n_docstrings} docstrings, {n_examples} examples")
    # the top-level package documents its quick start in its docstring, and the package has more than one module
    assert "sihd" in with_examples and len(MODULES) > 1
    assert n_docstrings >= len(with_examples) > 0 and n_examples >= n_docstrings
