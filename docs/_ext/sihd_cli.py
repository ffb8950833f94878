"""Sphinx extension: the ``sihd-cli`` directive, every ``--help`` of the ``sihd`` command.

The text is what ``sihd --help`` and ``sihd COMMAND --help`` print, formatted
at build time from the parser the command itself uses
(:func:`sihd.cli.build_parser`), so the page cannot drift from the command.
Each sub-command gets a section (with an anchor ``sihd-COMMAND``), in the
order ``sihd --help`` lists them.
"""

from __future__ import annotations

import argparse
import os
from contextlib import contextmanager

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

#: the terminal width the help is formatted for (argparse reads it from COLUMNS)
COLUMNS = 88


@contextmanager
def _columns(width: int):
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(width)
    try:
        yield
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old


def command_helps() -> list[tuple[str, str]]:
    """``[("sihd", text), ("sihd reproduce", text), ...]``: the help of the command and of each sub-command."""
    from sihd.cli import build_parser

    with _columns(COLUMNS):
        parser = build_parser()
        helps = [("sihd", parser.format_help())]
        for action in parser._actions:  # argparse keeps its sub-parsers in this action only
            if isinstance(action, argparse._SubParsersAction):
                helps += [(sub.prog, sub.format_help()) for sub in action.choices.values()]
    return helps


class SihdCliDirective(SphinxDirective):
    has_content = False

    def run(self):
        sections = []
        for prog, text in command_helps():
            section = nodes.section(ids=[nodes.make_id(prog)], names=[nodes.fully_normalize_name(prog)])
            section += nodes.title(text=prog)
            block = nodes.literal_block(text.rstrip(), text.rstrip())
            block["language"] = "none"
            section += block
            self.state.document.note_implicit_target(section, section)
            sections.append(section)
        return sections


def setup(app):
    app.add_directive("sihd-cli", SihdCliDirective)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
