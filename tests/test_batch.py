"""sihd.differentiate_many: records of different lengths, in one process or several."""

import subprocess
import sys

import numpy as np
import pytest

import sihd
from sihd.batch import process_pool

H = 1e-3
PARAMS = {"alpha": 0.8, "mu": 0.5, "theta1": 0.9, "theta2": 0.4}


def _records():
    rng = np.random.default_rng(0)
    out = []
    for n in (50, 700, 1, 333, 1200):
        t = np.arange(n) * H
        out.append(np.sin(7 * t) + 1e-3 * rng.standard_normal(n))
    out.append(np.column_stack([np.cos(3 * np.arange(400) * H), np.arange(400) * H]))  # one record, 2 channels
    return out


def test_each_record_as_differentiate_alone():
    recs = _records()
    got = sihd.differentiate_many(recs, H, "sihd2", **PARAMS)
    assert isinstance(got, list) and len(got) == len(recs)
    for y, x in zip(recs, got):
        assert x.shape == y.shape and x.dtype == np.float64
        np.testing.assert_array_equal(x, sihd.differentiate(y, H, "sihd2", **PARAMS))


def test_jobs_2_is_bit_identical_to_jobs_1():
    recs = _records()
    one = sihd.differentiate_many(recs, H, "sihd2", jobs=1, **PARAMS)
    two = sihd.differentiate_many(recs, H, "sihd2", jobs=2, **PARAMS)
    assert len(one) == len(two) == len(recs)  # zip below compares every record
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)


def test_period_and_timestamps_per_record():
    recs = _records()[:3]
    hs = [1e-3, 2e-3, 5e-4]
    t = [None, np.cumsum(np.full(700, 2e-3)) + np.linspace(0, 1e-4, 700), None]
    got = sihd.differentiate_many(recs, hs, "sihd1", t=t, theta1=0.5)
    assert len(got) == len(recs) == 3  # zip below compares every record
    for y, h, tt, x in zip(recs, hs, t, got):
        np.testing.assert_array_equal(x, sihd.differentiate(y, h, "sihd1", t=tt, theta1=0.5))


def test_empty_list_and_bad_arguments():
    assert sihd.differentiate_many([], H) == []
    with pytest.raises(TypeError, match="a 2-D array is one record of several channels"):
        sihd.differentiate_many(np.zeros((10, 3)), H)
    with pytest.raises(ValueError, match="h has 2 values for 3 records"):
        sihd.differentiate_many(_records()[:3], [H, H])
    with pytest.raises(ValueError, match="h\\[1\\]=-1"):
        sihd.differentiate_many(_records()[:2], [H, -1.0])
    with pytest.raises(ValueError, match="alpha=3"):  # checked once, before any record
        sihd.differentiate_many(_records()[:2], H, alpha=3)
    with pytest.raises(TypeError, match="jobs"):
        sihd.differentiate_many(_records()[:2], H, jobs=1.5)
    with pytest.raises(ValueError, match="jobs=0"):
        sihd.differentiate_many(_records()[:2], H, jobs=0)
    with pytest.raises(ValueError, match="t has 1 entries for 2 records"):
        sihd.differentiate_many(_records()[:2], H, t=[None])


def test_a_bad_record_is_named():
    recs = [np.zeros(5), np.array([1.0, np.nan, 2.0])]
    with pytest.raises(ValueError, match="^record 1: "):
        sihd.differentiate_many(recs, H)


def test_workers_run_one_numba_thread():
    import os

    before = os.environ.get("NUMBA_NUM_THREADS")
    with process_pool(2) as pool:
        got = list(pool.map(_numba_threads, range(2)))
    assert got == [(1, "1"), (1, "1")]
    assert os.environ.get("NUMBA_NUM_THREADS") == before  # this process's environment is restored


def _numba_threads(_):
    import os

    import numba

    return numba.get_num_threads(), os.environ.get("NUMBA_NUM_THREADS")


def test_import_sihd_stays_light():
    code = ("import sys, sihd\n"
            "assert 'sihd.batch' not in sys.modules and 'concurrent.futures.process' not in sys.modules\n"
            "f = sihd.differentiate_many\n"
            "assert 'differentiate_many' in sihd.__all__ and f.__module__ == 'sihd.batch'\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
