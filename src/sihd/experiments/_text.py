"""What the experiments' ``text`` modules share: the documented form of ``report``.

Every experiment's ``report(results, *, out=None) -> str`` returns the
summary its command prints at the end of a run, and takes the same two
parameters; :func:`summary_report` writes their description once.
"""

from __future__ import annotations

import inspect
import textwrap

__all__ = ["summary_report"]

_PARAMETERS = """

Parameters
----------
results : dict
    What :func:`~.experiment.run` returned.
out : str or os.PathLike, optional
{out}"""


def summary_report(out: str):
    """Decorate an experiment's ``report``: append the Parameters section to its docstring.

    Parameters
    ----------
    out : str
        The description of the parameter ``out``: what the output directory,
        when given, adds to the printed text.

    Returns
    -------
    callable
        The decorator; it returns the function itself, its docstring its own
        (what the summary says) followed by the Parameters section.
    """
    def document(report):
        text = textwrap.fill(out, width=76, initial_indent="    ", subsequent_indent="    ")
        report.__doc__ = inspect.cleandoc(report.__doc__ or "") + _PARAMETERS.format(out=text)
        return report

    return document
