"""Sphinx extension: the API reference pages, written from the package's ``__all__``.

For each module named in ``sihd_api_modules`` (conf.py) this writes, at the
start of every build, one page into ``api/generated/``: the module's docstring
and tables of its public names. A module's public names are its ``__all__``
or, without one, the functions and classes it defines whose names do not
start with an underscore; a module named in an ``__all__`` is documented too.
An object that several modules export (``sihd.SIHD2`` is
``sihd.schemes.SIHD2``) gets one page, under the first module of the list that
exports it; the tables of the others link to that page. Classes, functions and
exceptions get a page each (autodoc, so numpydoc renders their docstrings);
constants are described on their module's page with their ``#:`` comment.

The pages are rewritten only when their text changes, so an unchanged
reference is not rebuilt, and pages of names no longer exported are removed.
"""

from __future__ import annotations

import importlib
import inspect
import os
import sys
import types

from sphinx.pycode import ModuleAnalyzer
from sphinx.util import logging

logger = logging.getLogger(__name__)

OUT_DIR = os.path.join("api", "generated")
#: the longest value repr shown beside a constant; longer ones are left out
MAX_VALUE_REPR = 60


def _import(modname: str) -> types.ModuleType:
    return importlib.import_module(modname)


def _public_names(mod: types.ModuleType) -> list[str]:
    names = getattr(mod, "__all__", None)
    if names is not None:
        return list(names)
    return [name for name, obj in vars(mod).items()
            if not name.startswith("_") and (inspect.isclass(obj) or inspect.isfunction(obj))
            and getattr(obj, "__module__", None) == mod.__name__]


def _member(mod: types.ModuleType, name: str):
    try:
        return getattr(mod, name)
    except AttributeError:  # a submodule named in __all__ but not imported by the package
        return _import(f"{mod.__name__}.{name}")


def _kind(obj) -> str:
    if isinstance(obj, types.ModuleType):
        return "module"
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    # a numba dispatcher or a functools wrapper documents the function it wraps
    if inspect.isroutine(obj) or (callable(obj) and (hasattr(obj, "py_func") or hasattr(obj, "__wrapped__"))):
        return "function"
    return "data"


def _data_doc(modname: str, name: str, value) -> list[str]:
    """The ``#:`` comment of a module constant, looked up in the module and the modules it came from."""
    candidates = [modname]
    top = modname.split(".")[0]
    candidates += sorted(m for m in list(sys.modules) if m.startswith(top + ".") and m != modname)
    for cand in candidates:
        mod = sys.modules.get(cand)
        if mod is None or getattr(mod, name, _MISSING) is not value:
            continue
        try:
            docs = ModuleAnalyzer.for_module(cand).find_attr_docs()
        except Exception:  # noqa: BLE001 - a module without readable source has no comments to offer
            continue
        lines = docs.get(("", name))
        if lines:
            return list(lines)
    return []


_MISSING = object()
#: values that may be one shared object under unrelated names (small ints, interned strings): not identified by id
_SHARED_VALUES = (int, float, complex, str, bytes, bool, type(None))
#: the canonical names of the last generation, for the references resolved by :func:`resolve_alias`
_CANONICAL: dict[int, str] = {}
_ALIVE: list = []
_SECTIONS = (("module", "Modules"), ("class", "Classes"), ("function", "Functions"),
             ("exception", "Exceptions"), ("data", "Constants"))


def _title(text: str, char: str) -> list[str]:
    return [text, char * len(text), ""]


def collect(modules: list[str]):
    """The documented modules in order, their entries, and the canonical name of every object.

    Returns ``(order, entries, canonical, keep_alive)``: ``entries[modname]``
    is a list of ``(name, kind, obj)``, ``canonical[id(obj)]`` the full name
    under which an object is documented (classes, functions, exceptions and
    modules on a page of their own, constants on their module's page), and
    ``keep_alive`` the objects those ids belong to.
    """
    order: list[str] = []
    queue = list(modules)
    entries: dict[str, list] = {}
    canonical: dict[int, str] = {}
    keep_alive = []  # ids are only unique while the objects live
    while queue:
        modname = queue.pop(0)
        if modname in entries:
            continue
        mod = _import(modname)
        canonical.setdefault(id(mod), modname)
        keep_alive.append(mod)
        order.append(modname)
        rows = []
        for name in _public_names(mod):
            obj = _member(mod, name)
            kind = _kind(obj)
            rows.append((name, kind, obj))
            keep_alive.append(obj)
            if kind == "module":
                if obj.__name__ not in entries and obj.__name__ not in queue:
                    queue.append(obj.__name__)
            elif kind != "data" or not isinstance(obj, _SHARED_VALUES):
                canonical.setdefault(id(obj), f"{modname}.{name}")
        entries[modname] = rows
    return order, entries, canonical, keep_alive


def _object_page(fullname: str, kind: str) -> str:
    modname, name = fullname.rsplit(".", 1)
    lines = _title(fullname, "=") + [f".. currentmodule:: {modname}", ""]
    if kind in ("class", "exception"):
        lines += [f".. autoclass:: {name}", "   :members:", "   :inherited-members: object, tuple, dict, BaseException",
                  ""]
    else:
        lines += [f".. autofunction:: {name}", ""]
    return "\n".join(lines)


def _module_page(modname: str, rows, canonical, documented: list[str]) -> tuple[str, list[tuple[str, str]]]:
    lines = _title(modname, "=") + [f".. automodule:: {modname}", "   :no-members:", "", f".. currentmodule:: {modname}", ""]
    pages = []
    submodules = [m for m in documented if m.startswith(modname + ".") and "." not in m[len(modname) + 1:]]
    for kind, heading in _SECTIONS:
        here = [(name, obj) for name, k, obj in rows if k == kind]
        if kind == "module":
            names = [obj.__name__ for _, obj in here]
            names += [m for m in submodules if m not in names]
            here = [(m, None) for m in names]
        if not here:
            continue
        lines += _title(heading, "-")
        if kind == "data":
            for name, obj in here:
                lines += [f".. py:data:: {name}"]
                text = repr(obj)
                if len(text) <= MAX_VALUE_REPR and "\n" not in text:
                    lines += [f"   :value: {text}"]
                lines += [""]
                lines += ["   " + line if line.strip() else "" for line in _data_doc(modname, name, obj)] + [""]
            continue
        lines += [".. autosummary::", "   :nosignatures:", ""]
        toc = []
        for name, obj in here:
            full = name if kind == "module" else canonical[id(obj)]
            # autosummary wants the names of this module's own objects relative to it
            shown = full[len(modname) + 1:] if full.startswith(modname + ".") else full
            lines += [f"   ~{shown}"]
            if kind == "module":
                continue
            if full == f"{modname}.{name}":
                toc.append(full)
                pages.append((full, kind))
        lines += [""]
        if toc:
            lines += [".. toctree::", "   :hidden:", ""] + [f"   {full}" for full in toc] + [""]
    return "\n".join(lines), pages


def _write(path: str, text: str, written: set[str]) -> None:
    written.add(os.path.abspath(path))
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            if f.read() == text:
                return
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def generate(app) -> None:
    modules = list(app.config.sihd_api_modules)
    out = os.path.join(app.srcdir, OUT_DIR)
    os.makedirs(out, exist_ok=True)
    order, entries, canonical, alive = collect(modules)
    _CANONICAL.clear()
    _CANONICAL.update(canonical)
    _ALIVE[:] = alive
    written: set[str] = set()
    n_objects = 0
    for modname in order:
        text, pages = _module_page(modname, entries[modname], canonical, order)
        _write(os.path.join(out, f"{modname}.rst"), text, written)
        for full, kind in pages:
            _write(os.path.join(out, f"{full}.rst"), _object_page(full, kind), written)
            n_objects += 1
    # the index: every module with its summary line, and the toctree of the module pages
    index = [".. autosummary::", "   :nosignatures:", ""] + [f"   {m}" for m in order] + [""]
    index += [".. toctree::", "   :hidden:", ""] + [f"   generated/{m}" for m in order] + [""]
    _write(os.path.join(out, "modules.rst.inc"), "\n".join(index), written)
    for entry in os.listdir(out):
        path = os.path.abspath(os.path.join(out, entry))
        if path not in written:
            os.remove(path)
    logger.info(f"sihd API reference: {len(order)} modules, {n_objects} object pages")


def _chain(name: str) -> list[tuple[int, object]]:
    """The objects along a dotted name: ``[(number of parts, object), ...]``, empty if it does not import."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        chain = [(i, obj)]
        for j in range(i, len(parts)):
            obj = getattr(obj, parts[j], _MISSING)
            if obj is _MISSING:
                return []
            chain.append((j + 1, obj))
        return chain
    return []


def canonical_name(name: str) -> str | None:
    """The documented name of what ``name`` imports to (``sihd.tuning.tune`` -> ``sihd.tune``), if documented."""
    parts = name.split(".")
    for n, obj in reversed(_chain(name)):
        full = _CANONICAL.get(id(obj))
        if full is not None:
            return ".".join([full] + parts[n:])
    return None


def resolve_alias(app, env, node, contnode):
    """Resolve a Python reference left unresolved through the name its object is documented under.

    A docstring may name an object by the module that defines it
    (``sihd.base.Differentiator.step``, ``sihd.tuning.objectives.edge_weights``)
    or relative to its own module; the reference then points to the page of
    that object, wherever the reference documents it.
    """
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip(".~")
    if not target or any(c.isspace() for c in target):
        return None
    candidates = [target]
    modname, clsname = node.get("py:module"), node.get("py:class")
    # relative names are relative to the module that defines the documented object, often not the page's module
    contexts = [modname] if modname else []
    page = node["refdoc"].rsplit("/", 1)[-1]
    if node["refdoc"].startswith(OUT_DIR.replace(os.sep, "/") + "/") and _chain(page):
        documented = _chain(page)[-1][1]
        defined_in = documented.__name__ if isinstance(documented, types.ModuleType) else getattr(documented, "__module__", None)
        if isinstance(defined_in, str):
            contexts.append(defined_in)
    for context in contexts:
        if clsname:
            candidates.append(f"{context}.{clsname}.{target}")
        parts = context.split(".")
        candidates += [".".join(parts[:i] + [target]) for i in range(len(parts), 0, -1)]
    domain = env.get_domain("py")
    for cand in candidates:
        full = canonical_name(cand)
        if full is None or full == target:
            continue
        found = domain.resolve_xref(env, node["refdoc"], app.builder, "obj", full, node, contnode)
        if found is not None:
            return found
    return None


def setup(app):
    app.add_config_value("sihd_api_modules", [], "env")
    app.connect("builder-inited", generate)
    app.connect("missing-reference", resolve_alias)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
