"""Figures of ``sihd differentiate --plot`` and ``sihd tune --plot``: a signal, its estimates and a reference.

Each function draws two panels sharing the time axis, the signal and its
estimate x1 above, the derivative estimate x2 (and the reference
derivative, when there is one) below, and writes the figure to ``target``
(a path or a binary file) in ``fmt`` (``"png"``, ``"pdf"`` or ``"svg"``).
Nothing is computed here but the stride of long records.
"""

from __future__ import annotations

from ._mpl import pyplot, save

__all__ = ["estimate_figure", "tuned_figure", "PLOT_MAX_POINTS"]

#: points per curve drawn by :func:`estimate_figure` at most (longer records are drawn with a stride)
PLOT_MAX_POINTS = 50_000


def estimate_figure(target, columns, y, x, t, method: str, reference=None, *, fmt: str = "png") -> None:
    """The channels of one differentiator: each signal and x1 above, each x2 below.

    Records longer than :data:`PLOT_MAX_POINTS` samples are drawn every
    ``s``-th sample (the smallest stride that keeps at most that many
    points), as the time axis's label says.

    Parameters
    ----------
    target : str or binary file
        Where the figure is written.
    columns : sequence of str
        The input columns' names, one per channel.
    y : ndarray, shape (n, m)
        The samples of the m channels.
    x : ndarray, shape (n, m, k), k >= 2
        The estimates of each channel: ``x[..., 0]`` the signal (x1),
        ``x[..., 1]`` its derivative (x2, unit of the signal per second).
    t : ndarray, shape (n,)
        Time of each sample in seconds.
    method : str
        The method's name, for the legend.
    reference : ndarray, shape (n, m), optional
        A reference derivative of each channel, drawn in grey under x2.
    fmt : {"png", "pdf", "svg"}
        File format (PNG at 110 dpi).

    See Also
    --------
    tuned_figure : the figure of a tuned method on one column.
    """
    plt = pyplot()
    n = y.shape[0]
    s = max(1, -(-n // PLOT_MAX_POINTS))
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    for j, c in enumerate(columns):
        a1.plot(t[::s], y[::s, j], lw=0.8, color="0.55", label=f"{c} (measured)" if j == 0 else None)
        a1.plot(t[::s], x[::s, j, 0], lw=0.9, color=f"C{2 * j % 10}", label=f"{c}_value (x1)")
        if reference is not None:
            a2.plot(t[::s], reference[::s, j], lw=0.8, color="0.55", label="reference" if j == 0 else None)
        a2.plot(t[::s], x[::s, j, 1], lw=0.9, color=f"C{(2 * j + 1) % 10}", label=f"{c}_derivative ({method})")
    a1.set_ylabel(", ".join(columns))
    a1.legend(loc="upper right", fontsize=8)
    a2.set_ylabel("derivative (per s)")
    a2.set_xlabel("t (s)" + (f", every {s}th sample drawn" if s > 1 else ""))
    a2.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    save(fig, target, format=fmt, dpi=110)


def tuned_figure(target, name: str, y, x1, x2, t, method: str, reference=None, *, fmt: str = "png") -> None:
    """One tuned column: the signal and x1 above, x2 below, every sample drawn.

    Parameters
    ----------
    target : str or binary file
        Where the figure is written.
    name : str
        The column's name (axis labels).
    y, x1, x2 : ndarray, shape (n,)
        The samples, the estimate of the signal and of its derivative
        (unit of the signal per second).
    t : ndarray, shape (n,)
        Time of each sample in seconds.
    method : str
        The method's name, for the legend.
    reference : ndarray, shape (n,), optional
        The reference derivative tuned against, drawn in grey under x2.
    fmt : {"png", "pdf", "svg"}
        File format (PNG at 110 dpi).

    See Also
    --------
    estimate_figure : the figure of several channels, long records strided.
    """
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    a1.plot(t, y, lw=0.8, color="0.5", label=f"{name} (measured)")
    a1.plot(t, x1, lw=0.9, color="C0", label="x1 (estimate)")
    a1.set_ylabel(name)
    a1.legend(loc="upper right", fontsize=8)
    if reference is not None:
        a2.plot(t, reference, lw=0.8, color="0.5", label="reference")
    a2.plot(t, x2, lw=0.9, color="C1", label=f"x2 ({method})")
    a2.set_ylabel(f"d{name}/dt (per s)")
    a2.set_xlabel("t (s)")
    a2.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    save(fig, target, format=fmt, dpi=110)
