"""The PyNumDiff suite (sihd bench --suite pynumdiff): its reduced form end to end, its peer, its arithmetic."""

import csv
import json
import math
import os

import numpy as np
import pytest

pytest.importorskip("pynumdiff")

from pynumdiff.kalman_smooth import rtsdiff  # noqa: E402
from pynumdiff.utils import evaluate  # noqa: E402

from sihd import cli  # noqa: E402
from sihd.experiments import suite  # noqa: E402
from sihd.experiments.suite import peers  # noqa: E402
from sihd.experiments.suite.config import RATIOS, Config  # noqa: E402
from sihd.experiments.suite.experiment import geometric_mean, ratio_rows, summary  # noqa: E402
from sihd.experiments.suite.text import LEADERBOARD_COLUMNS, RATIO_COLUMNS  # noqa: E402


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    """``sihd bench --suite pynumdiff --quick`` once: (output directory, docs page, results.json)."""
    d = tmp_path_factory.mktemp("suite")
    out, docs = d / "out", d / "suite.md"
    rc = cli.main(["bench", "--suite", "pynumdiff", "--quick", "--out", str(out), "--docs", str(docs), "--quiet"])
    assert rc == 0
    with open(out / "results.json", encoding="utf-8") as fh:
        return out, docs, json.load(fh)


def _csv(path):
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


def test_outputs_and_columns(quick_run):
    out, docs, res = quick_run
    assert sorted(os.listdir(out)) == sorted(suite.OUTPUT_FILES)
    head, rows = _csv(out / "leaderboard.csv")
    assert tuple(head) == LEADERBOARD_COLUMNS
    cfg = Config.quick()
    # one row per record and method: 2 problems x 1 dt x 1 sigma x 1 seed, every method of the quick form
    assert len(rows) == len(cfg.problems) * len(cfg.methods) == len(res["rows"])
    assert {r[5] for r in rows} == set(cfg.methods)
    head, rows = _csv(out / "ratios.csv")
    assert tuple(head) == RATIO_COLUMNS and rows
    for key in ("rows", "ratios", "summary", "records", "config", "versions", "date", "command"):
        assert key in res
    assert res["versions"]["pynumdiff"] and res["versions"]["numpy"] == np.__version__
    assert res["command"].startswith("sihd bench --suite pynumdiff --quick")
    page = docs.read_text(encoding="utf-8")
    assert page.startswith("# PyNumDiff suite") and res["command"] in page
    assert page.splitlines()[0] == "# PyNumDiff suite: dt 0.01 s, sigma 0.1, seed 0"  # the grid of the quick form
    assert not any(r.get("error") for r in res["rows"]), [r["error"] for r in res["rows"] if r.get("error")]


def test_ratios_finite_positive(quick_run):
    _out, _docs, res = quick_run
    names = {r["ratio"] for r in res["ratios"]}
    # the quick form runs the causal default, the Kalman peer, the offline default and splinediff
    assert "causal default / Kalman (tvgamma)" in names and "offline default / best smoother (truth)" in names
    for r in res["ratios"] + res["summary"]:
        for k in ("rmse", "rmse_auto"):
            assert math.isfinite(r[k]) and r[k] > 0, r


def test_sihd_default_beats_zero(quick_run):
    _out, _docs, res = quick_run
    by = {}
    for r in res["rows"]:
        by.setdefault(r["problem"], {})[r["method"]] = r
    assert len(by) == 2
    for rs in by.values():
        for k in ("rmse", "rmse_auto"):
            assert rs["sihd_default"][k] < rs["zero"][k]
            # the zero estimator's RMSE is the RMS of the truth
            assert rs["zero"][k] > 0


def test_rmse_is_pynumdiffs(quick_run):
    """The suite's RMSE of a method is pynumdiff.utils.evaluate.rmse of that method's estimate, exactly."""
    _out, _docs, res = quick_run
    row = next(r for r in res["rows"] if r["problem"] == "sine" and r["method"] == "kalman_truth")
    x, _xt, truth = peers.simulate("sine", row["dt"], row["sigma"], row["seed"])
    _xh, est = peers.kalman_forward(x, row["dt"], row["params"]["log_qr_ratio"])
    assert row["rmse"] == float(evaluate.rmse(truth, est, padding=0))
    assert row["rmse_auto"] == float(evaluate.rmse(truth, est, padding="auto"))
    zero = next(r for r in res["rows"] if r["problem"] == "sine" and r["method"] == "zero")
    assert zero["rmse"] == float(evaluate.rmse(truth, np.zeros_like(truth)))


def test_kalman_peer_is_causal():
    """Prefix property: the estimate at k from x[:k+1] is the estimate at k from the whole record, bit for bit."""
    x, _xt, _dx = peers.simulate("lorenz_x", 0.01, 0.1, 3)
    _xh, full = peers.kalman_forward(x, 0.01, 4.3)
    for k in (0, 1, 2, 17, 150, x.size - 2):
        _xh, part = peers.kalman_forward(x[:k + 1], 0.01, 4.3)
        assert part[k] == full[k]
        np.testing.assert_array_equal(part, full[:k + 1])


@pytest.mark.parametrize("log_qr", [-3.0, 2.5, 7.0])
def test_kalman_peer_is_rtsdiffs_filter(log_qr):
    """rtsdiff's smoothed estimate equals its filtered one at the last sample: there it is the peer's."""
    x, _xt, _dx = peers.simulate("sine", 0.01, 0.1, 0)
    xh, dxh = peers.kalman_forward(x, 0.01, log_qr)
    rx, rdx = rtsdiff(x, 0.01, order=2, log_qr_ratio=log_qr)
    # same model, same arithmetic up to the order of the operations: a few ulps of the state's scale
    assert dxh[-1] == pytest.approx(rdx[-1], rel=1e-12, abs=16 * np.spacing(np.max(np.abs(dxh))))
    assert xh[-1] == pytest.approx(rx[-1], rel=1e-12, abs=16 * np.spacing(np.max(np.abs(xh))))
    # and nowhere else is the causal estimate the smoothed one (the smoother looks ahead)
    assert np.max(np.abs(dxh[:-1] - rdx[:-1])) > 0


def test_budget_thinning():
    space = peers.search_space(peers.kalman_forward, "bounded")
    assert space == {"log_qr_ratio": [-9.0, -5.0, -1.0, 3.0, 7.0, 12.0, 16.0]}
    assert peers.search_space(peers.kalman_forward, "quick") == {"log_qr_ratio": [-9.0, -1.0, 7.0, 16.0]}
    assert peers.search_space(peers.kalman_forward, "pynumdiff") == {}
    # a categorical choice (a set) is never thinned
    assert "order" not in peers.search_space(peers.smoother("rtsdiff"), "bounded")


def test_tvgamma_is_pynumdiffs_formula():
    for f, dt in ((2.0, 0.01), (0.75, 0.001)):
        assert peers.tvgamma(f, dt) == f ** -1.6 * dt ** -0.71 * np.exp(-5.1)


def test_cutoff_frequency_finds_the_band():
    dt, n = 0.01, 400
    t = np.arange(n) * dt
    rng = np.random.default_rng(5)
    x = np.sin(2 * np.pi * 3.0 * t) + 0.01 * rng.standard_normal(n)
    fc = peers.cutoff_frequency(x, dt)
    # the 3 Hz line and its Hann main lobe (2 bins of 1/(n dt) = 0.25 Hz), the sidelobes within 10 bins
    # (below 30 x the floor beyond, the floor set by the noise): fc lies in [3, 3 + 10 bins]
    assert 3.0 <= fc <= 3.0 + 10 / (n * dt)
    # white noise alone: nothing above the floor but the lowest bin
    assert peers.cutoff_frequency(rng.standard_normal(n), dt) == pytest.approx(1 / (n * dt), rel=1e-12)


def test_ratios_and_geometric_means():
    rows = []
    for seed, (a, b) in enumerate(((1.0, 2.0), (4.0, 2.0))):
        for m, v in (("sihd_default", a), ("kalman_tvgamma", b)):
            rows.append({"problem": "sine", "dt": 0.01, "sigma": 0.1, "seed": seed, "method": m, "rmse": v,
                         "rmse_auto": 2 * v})
    rr = ratio_rows(rows)
    assert [r["rmse"] for r in rr] == [0.5, 2.0] and [r["rmse_auto"] for r in rr] == [0.5, 2.0]
    s = summary(rr)
    overall = next(r for r in s if r["problem"] == "all")
    per = next(r for r in s if r["problem"] == "sine")
    # geometric mean of 0.5 and 2: exactly 1 up to the rounding of exp(log)
    assert overall["rmse"] == pytest.approx(1.0, rel=4e-16) and per["n"] == overall["n"] == 2
    assert overall["wins"] == 1
    assert geometric_mean([2.0, 8.0]) == pytest.approx(4.0, rel=4e-16)
    assert math.isnan(geometric_mean([]))
    assert {name for name, _n, _d in RATIOS} >= {r["ratio"] for r in rr}


def test_best_smoother_ratio():
    base = {"problem": "sine", "dt": 0.01, "sigma": 0.1, "seed": 0}
    rows = [{**base, "method": m, "rmse": v, "rmse_auto": v} for m, v in
            (("sihd_offline", 3.0), ("splinediff_tvgamma", 6.0), ("butterdiff_tvgamma", 2.0),
             ("splinediff_truth", 1.5))]
    rr = {r["ratio"]: r["rmse"] for r in ratio_rows(rows)}
    assert rr["offline default / best smoother (tvgamma)"] == 1.5
    assert rr["offline default / best smoother (truth)"] == 2.0
    assert rr["offline default / splinediff (tvgamma)"] == 0.5


def test_tvrdiff_skipped_without_cvxpy(monkeypatch):
    monkeypatch.setattr(peers, "cvxpy_available", lambda: False)
    res = suite.run(Config(problems=("sine",), sigmas=(0.1,), seeds=(0,), methods=("zero", "tvrdiff_truth")))
    assert [r["method"] for r in res["rows"]] == ["zero"]
    assert res["skipped"][0]["method"] == "tvrdiff_truth" and "cvxpy" in res["skipped"][0]["reason"]


def test_config_and_cli_errors(tmp_path, capsys):
    with pytest.raises(ValueError, match="problem 'nope'"):
        Config(problems=("nope",)).validate()
    with pytest.raises(ValueError, match="budget"):
        Config(budget="huge").validate()
    assert cli.main(["bench", "--seeds", "0-1", "--out", str(tmp_path / "o")]) == 2
    assert "--suite pynumdiff only" in capsys.readouterr().err
    assert cli.main(["bench", "--suite", "pynumdiff", "--dts", "0,1", "--out", str(tmp_path / "o")]) == 2
    assert "--dts" in capsys.readouterr().err
    assert cli.main(["bench", "--suite", "pynumdiff", "--methods", "zero,nope", "--out", str(tmp_path / "o")]) == 2
    assert "nope" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_out_refused_and_force(quick_run, tmp_path):
    out, _docs, res = quick_run
    other = tmp_path / "other"
    other.mkdir()
    (other / "keep.txt").write_text("x")
    from sihd.errors import OutputExistsError

    with pytest.raises(OutputExistsError):
        suite.check_out(other, force=True)
    suite.check_out(out, force=True)  # an earlier suite run's output may be replaced with force
    with pytest.raises(OutputExistsError):
        suite.check_out(out, force=False)


def test_docs_page_names_the_smoothers_that_ran(quick_run):
    from sihd.experiments.suite.config import METHODS, SMOOTHERS
    from sihd.experiments.suite.text import _peers_sentence

    _out, docs, res = quick_run
    ran = [s for s in SMOOTHERS if any(m.startswith(s + "_") for m in res["config"]["methods"])]
    assert ran  # the quick form runs some smoother: its page's sentence is compared here
    assert _peers_sentence(res["config"]["methods"]) in docs.read_text(encoding="utf-8")
    # every method: every smoother, both ways, nothing said not run
    full = _peers_sentence(METHODS)
    assert all(f"`{s}`" in full for s in SMOOTHERS) and "(`*_tvgamma`) and with it (`*_truth`)" in full
    assert "not run" not in full and "best smoother" in full
    # a subset optimized one way: those run named with that way, the others said not run
    assert _peers_sentence(("zero", "savgoldiff_tvgamma", "splinediff_tvgamma")) == (
        "The peers: PyNumDiff's smoothers named by `--methods`, each optimized by `pynumdiff.optimize.optimize` "
        "over its own search space: `savgoldiff` and `splinediff` without the truth (`*_tvgamma`). `rtsdiff`, "
        "`butterdiff` and `tvrdiff` were not run. The best smoother of a record is the one of least RMSE among "
        "those optimized the same way.")
    # one smoother, with the truth only
    one = _peers_sentence(("savgoldiff_truth",))
    assert one.startswith("The peers: PyNumDiff's smoother named by `--methods`, optimized by ")
    assert "`savgoldiff` with the truth (`*_truth`)." in one and "without" not in one
    # each smoother with the ways it was run, tvrdiff with its condition
    mixed = _peers_sentence(("savgoldiff_tvgamma", "butterdiff_truth", "tvrdiff_tvgamma", "tvrdiff_truth"))
    assert ("`savgoldiff` without the truth (`*_tvgamma`); `butterdiff` with the truth (`*_truth`); `tvrdiff` "
            "(when cvxpy is installed) without the truth (`*_tvgamma`) and with the truth (`*_truth`).") in mixed
    assert "`rtsdiff` and `splinediff` were not run." in mixed
    # none: no sentence about a best smoother
    assert _peers_sentence(("zero", "sihd_default")) == "No PyNumDiff smoother was run (`--methods`)."
