"""Sphinx extension: the ``sihd-methods`` directive, the table of every registered method.

The rows are the registry (:data:`sihd.methods.REGISTRY`, in registration
order) and every cell is read from the method's class at build time, so the
table cannot drift from the package: a method added to the package is in it
without an edit of the page. Columns: the method's name, its class, its label,
whether a kernel of :mod:`sihd.kernels` runs it, whether ``sihd export-c``
writes its C step (``c_export``), whether ``process(y, t)`` takes irregular
timestamps (``supports_irregular``), and whether the benchmark ranks it
(``benchmarked``).
"""

from __future__ import annotations

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

#: (header, cell of a class): the columns of the table
COLUMNS = (
    ("method", lambda cls: nodes.literal(text=cls.method)),
    ("class", lambda cls: nodes.literal(text=cls.__name__)),
    ("label", lambda cls: nodes.Text(cls.label)),
    ("kernel", lambda cls: nodes.Text("yes" if cls.kernel is not None else "no")),
    ("C export", lambda cls: nodes.Text("yes" if cls.c_export else "no")),
    ("irregular sampling", lambda cls: nodes.Text("yes" if cls.supports_irregular else "no")),
    ("benchmarked", lambda cls: nodes.Text("yes" if cls.benchmarked else "no")),
)


def method_rows() -> list[list]:
    """One row of cells (docutils nodes) per registered method, in registration order."""
    from sihd.methods import REGISTRY

    return [[cell(cls) for _, cell in COLUMNS] for cls in REGISTRY.values()]


def _row(cells, header: bool = False) -> nodes.row:
    row = nodes.row()
    for cell in cells:
        entry = nodes.entry()
        entry += nodes.paragraph("", "", nodes.Text(cell) if header else cell)
        row += entry
    return row


class SihdMethodsDirective(SphinxDirective):
    has_content = False

    def run(self):
        table = nodes.table(classes=["sihd-methods"])
        group = nodes.tgroup(cols=len(COLUMNS))
        table += group
        for _ in COLUMNS:
            group += nodes.colspec(colwidth=1)
        head = nodes.thead()
        head += _row([name for name, _ in COLUMNS], header=True)
        group += head
        body = nodes.tbody()
        for cells in method_rows():
            body += _row(cells)
        group += body
        return [table]


def setup(app):
    app.add_directive("sihd-methods", SihdMethodsDirective)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
