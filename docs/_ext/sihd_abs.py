"""Sphinx extension: ``|x|`` in a docstring is an absolute value, not a substitution.

The docstrings are written to be read as plain text (``help()``), where
``|e2|`` is the absolute value of e2 and ``|z+| <= |z|`` an inequality of
absolute values. reStructuredText reads ``|name|`` as a substitution
reference, and the documentation defines no substitutions of its own, so
every such reference left undefined is put back as the text it was written as,
before docutils would report it.
"""

from __future__ import annotations

from docutils import nodes
from docutils.transforms import Transform
from docutils.transforms.references import Substitutions


class AbsoluteValues(Transform):
    """Undefined substitution references become their literal text ``|...|``."""

    default_priority = Substitutions.default_priority - 1  # just before docutils resolves (and reports) them

    def apply(self):
        defined = set(self.document.substitution_defs) | set(self.document.substitution_names)
        for ref in list(self.document.findall(nodes.substitution_reference)):
            if ref["refname"] in defined or nodes.fully_normalize_name(ref["refname"]) in defined:
                continue
            ref.replace_self(nodes.Text(f"|{ref.astext()}|"))


def setup(app):
    app.add_transform(AbsoluteValues)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
