"""The Dask recipes of docs/dask.md, run as written: each result bit for bit one process() call."""

import os
import re

import numpy as np
import pytest

# dask is a test dependency: absent, this module fails rather than skips
import dask  # noqa: E402, F401
import dask.array  # noqa: E402, F401
import dask.bag  # noqa: E402, F401

import sihd  # noqa: E402
from sihd.io import read_table, write_table  # noqa: E402

DOC = os.path.join(os.path.dirname(__file__), os.pardir, "docs", "dask.md")


def _blocks():
    with open(DOC, encoding="utf-8") as fh:
        text = fh.read()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


@pytest.fixture(scope="module")
def recipe(tmp_path_factory):
    """The page's code run in one namespace, on files and an array made here."""
    logs = tmp_path_factory.mktemp("logs")
    rng = np.random.default_rng(0)
    lengths = [300, 1000, 50, 777]
    for i, n in enumerate(lengths):
        t = np.arange(n) * 1e-3
        write_table(str(logs / f"run{i}.csv"), {"t": t, "y": np.sin(5 * t + i) + 1e-3 * rng.standard_normal(n)})
    n, m = 60_000, 37  # 3 time chunks (the last one short) x 3 channel groups (the last one short)
    t = np.arange(n) * 1e-3
    y_all = np.sin(np.outer(t, 1 + np.arange(m) / 5)) + 1e-2 * rng.standard_normal((n, m))
    import dask

    ns = {"LOGS": str(logs), "y_all": y_all}
    blocks = _blocks()
    assert len(blocks) == 3
    with dask.config.set(scheduler="threads"):  # the recipe is the same on any scheduler; threads keep the test short
        for code in blocks:
            exec(compile(code, DOC, "exec"), ns)
    return ns, logs, lengths


def test_bag_over_files(recipe):
    ns, logs, lengths = recipe
    written = ns["written"]
    assert len(written) == len(lengths)
    for i, n in enumerate(lengths):
        src = os.path.join(str(logs), f"run{i}.csv")
        out = os.path.join(str(logs), f"run{i}_derivative.npz")
        assert out in written
        y = read_table(src, ["y"])["y"]
        got = read_table(out)
        assert got["y_derivative"].shape == (n,)
        np.testing.assert_array_equal(got["y_derivative"], sihd.make("sihd2", ns["H"], **ns["PARAMS"]).process(y).x2)


def test_array_chunked_along_channels(recipe):
    ns, _, _ = recipe
    whole = sihd.make("sihd2", ns["H"], **ns["PARAMS"]).process(ns["y_all"]).x2
    np.testing.assert_array_equal(ns["x2_by_channels"], whole)


def test_time_chunks_with_the_state_carried(recipe):
    ns, _, _ = recipe
    Y = ns["Y"]
    assert len(Y.chunks[0]) == 3 and len(Y.chunks[1]) == 3  # chunked along both axes
    whole = sihd.make("sihd2", ns["H"], **ns["PARAMS"]).process(ns["y_all"]).x2
    np.testing.assert_array_equal(ns["x2_chunked"], whole)


def test_time_chunks_under_the_process_scheduler(recipe, tmp_path):
    """The state crosses process boundaries (pickled) and still gives the same numbers."""
    import dask
    import dask.array as da

    ns, _, _ = recipe
    y = ns["y_all"][:9000, :5]
    Y = da.from_array(y, chunks=(2000, 3))
    with dask.config.set(scheduler="processes", num_workers=2):
        got = ns["differentiate_chunked"](Y, "sihd1", 1e-3, theta1=0.7).compute()
    np.testing.assert_array_equal(got, sihd.make("sihd1", 1e-3, theta1=0.7).process(y).x2)
