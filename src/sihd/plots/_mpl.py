"""Matplotlib for the figure modules: pyplot on the Agg backend, and saving a figure.

Matplotlib is imported by the first call of :func:`pyplot`, not by importing
this module: it is slow to import, and the backend must be chosen before
pyplot is imported.
"""

from __future__ import annotations


def pyplot():
    """``matplotlib.pyplot``, with the Agg backend selected (files only, no window)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, target, **options) -> None:
    """Write ``fig`` to ``target`` (a path or binary file) and close it.

    ``options`` are passed to :meth:`matplotlib.figure.Figure.savefig`
    (``dpi``, ``format``, ``bbox_inches``...).
    """
    fig.savefig(target, **options)
    pyplot().close(fig)
