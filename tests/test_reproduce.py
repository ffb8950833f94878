"""`sihd reproduce` end to end on tiny configurations, and its failure modes."""

import dataclasses
import json
import math
import os

import numpy as np
import pytest

import sihd
from sihd import metrics
from sihd.cli import main
from sihd.experiments import reproduce as rp
from sihd.experiments import theory as th
from sihd.experiments.reproduce.config import FIGURES, SIMULATION_ONLY, restarts_of
from sihd.experiments.reproduce.text import _a_reduction, _survival_text, command_line, report_markdown, table_markdown
from sihd.experiments.theory.config import FIGURES as THEORY_FIGURES
from sihd.io import read_table
from sihd.signals.rc import rc_experiment

#: unit roundoff of float64 (one ulp of 1.0)
EPS = float(np.finfo(np.float64).eps)


def _sse_rtol(n: int, records: int = 1) -> float:
    """Relative tolerance between an SSE (or a mean of ``records`` SSEs) and its rescoring.

    The tables round-trip the doubles exactly (repr), so the estimates are the same bits; the two
    sides sum the ``m = n - n//2`` squared errors of the scored half in their own orders: ``m - 1``
    partial sums, half an ulp of at most the total each, on either side, ``(m - 1)*eps`` in all;
    4 ulps cover the division by m, and the mean over records adds one rounding per record.
    """
    return (n - n // 2 + 4 + records) * EPS

TINY = ["--duration", "0.3", "--maxiter", "4", "--popsize", "4", "--restarts", "1", "--robust", "2",
        "--heldout", "2", "--quiet"]
TINY_DATA = ["--maxiter", "4", "--popsize", "4", "--restarts", "1", "--quiet"]  # --data: no simulation options
ROW_KEYS = {"h", "method", "sse", "normalized_sse", "params", "heldout_normalized_sse", "robust_params"}
#: the keys of the paper's rows of a simulation at the paper's periods, in order (no "beyond_paper")
PAPER_ROW_KEYS = {
    "butterworth": ["h", "method", "sse", "normalized_sse", "params", "heldout_normalized_sse", "robust_params",
                    "heldout_sse", "paper_sse", "paper_normalized_sse", "sse_true"],
    "sihd": ["h", "method", "sse", "normalized_sse", "params", "heldout_normalized_sse", "robust_params",
             "heldout_sse", "heldout_normalized_sse_of_params", "robust_train_normalized_sse", "on_bound",
             "robust_on_bound", "tuner", "paper_sse", "paper_normalized_sse", "paper_params", "regime",
             "paper_params_normalized_sse", "sse_true"],
}
#: the keys of a row beyond the paper (a simulation); SIHD-n rows add "regime"
BEYOND_ROW_KEYS = {"h", "method", "beyond_paper", "sse", "normalized_sse", "params", "heldout_normalized_sse",
                   "robust_params", "heldout_sse", "heldout_normalized_sse_of_params", "robust_train_normalized_sse",
                   "on_bound", "robust_on_bound", "tuner", "paper_sse", "paper_normalized_sse", "paper_params",
                   "paper_params_normalized_sse", "sse_true"}
SIHDN_PARAMS = {"n", "gate", "alpha", "mu", "lambdas", "coefficients"}


def _tiny_data_config(**kw):
    return rp.Config(**{**dict(maxiter=4, popsize=4, restarts=1), **kw})


def _tiny_config(**kw):
    return dataclasses.replace(rp.Config.quick(), **kw)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "out"
    code = main(["reproduce", "--out", str(out), "--seed", "2", *TINY])
    return code, out


def test_end_to_end_writes_every_file(tiny_run):
    code, out = tiny_run
    assert code == 0
    names = set(os.listdir(out))
    want = set(rp.OUTPUT_FILES) | {"theory"} | {
        f"{role}_h{h}.csv" for role in ("data", "train", "heldout") for h in ("0.0002", "0.002")}
    assert names == want
    assert set(os.listdir(out / "theory")) == set(th.OUTPUT_FILES)
    figures = list(FIGURES) + [f"theory/{f}" for f in THEORY_FIGURES]
    for f in figures:
        with open(out / f, "rb") as fh:
            assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text()
    for f in figures:
        assert f"]({f})" in report  # every figure is embedded in the report
    res = json.loads((out / "results.json").read_text())
    assert res["config"]["seed"] == 2 and res["config"]["duration"] == 0.3
    assert res["elapsed_s"] > 0
    rows = res["rows"]
    # the paper's rows first, as they always were, then the rows beyond the paper
    assert [(r["h"], r["method"]) for r in rows] == [
        (h, m) for h in (2e-4, 2e-3) for m in ("butterworth", "sihd1", "sihd2")] + [
        (h, m) for h in (2e-4, 2e-3) for m in ("sihd3", "sihd4", "alpha_beta")]
    assert [r.get("beyond_paper") for r in rows] == [None] * 6 + [True] * 6
    beyond = rows[6:]
    rows = rows[:6]
    for r in rows:
        assert ROW_KEYS <= set(r)
        assert math.isfinite(r["sse"]) and r["sse"] > 0
        if r["method"] == "butterworth":
            assert r["normalized_sse"] == 1.0
        else:
            assert r["params"]["lambda1"] == 1e6 and r["params"]["lambda2"] == 1e6
            assert {"alpha", "mu", "theta1"} <= set(r["params"]) and {"alpha", "mu"} <= set(r["robust_params"])
            assert 0 <= r["params"]["theta1"] < 1 and 0.5 <= r["params"]["alpha"] < 1
            bw = next(b for b in rows if b["h"] == r["h"] and b["method"] == "butterworth")
            # the same division of the same two doubles (JSON keeps them exact), rounded on each side
            assert r["normalized_sse"] == pytest.approx(r["sse"] / bw["sse"], rel=EPS, abs=0)
    table = (out / "table.md").read_text()
    assert "2.31e+03" in table and "SIHD-2" in table and "held-out" in table
    report = (out / "report.md").read_text()
    for f in FIGURES:
        assert f"({f})" in report
    for r in rows:  # the paper's rows keep their form: same keys in the same order, no beyond_paper flag
        assert list(r) == PAPER_ROW_KEYS["butterworth" if r["method"] == "butterworth" else "sihd"], r["method"]
    for r in beyond:
        want = BEYOND_ROW_KEYS | ({"regime"} if r["method"] != "alpha_beta" else set())
        assert set(r) == want, (r["method"], set(r) ^ want)
        assert r["beyond_paper"] is True
        assert all(r[k] is None for k in ("paper_sse", "paper_normalized_sse", "paper_params",
                                          "paper_params_normalized_sse"))
        assert math.isfinite(r["sse"]) and r["sse"] > 0 and math.isfinite(r["heldout_normalized_sse"])
        bw = next(b for b in rows if b["h"] == r["h"] and b["method"] == "butterworth")
        # one division of the same two doubles on each side
        assert r["normalized_sse"] == pytest.approx(r["sse"] / bw["sse"], rel=EPS, abs=0)
        assert r["heldout_normalized_sse"] == pytest.approx(r["heldout_sse"] / bw["heldout_sse"], rel=EPS, abs=0)
        assert isinstance(r["on_bound"], list) and isinstance(r["robust_on_bound"], list)
        if r["method"] == "alpha_beta":  # the three-gain tracker: gamma searched, not fixed at 0
            assert set(r["params"]) == set(r["robust_params"]) == {"alpha", "beta", "gamma"}
            assert r["params"]["gamma"] > 0 and r["robust_params"]["gamma"] > 0
        else:
            n = int(r["method"][-1])
            for key in ("params", "robust_params"):
                p = r[key]
                assert set(p) == SIHDN_PARAMS and p["n"] == n and p["gate"] == "none"
                assert isinstance(p["coefficients"], list) and len(p["coefficients"]) == n
                assert isinstance(p["lambdas"], list) and p["lambdas"] == [1e6] * n
            sat = r["regime"]["rows_saturated"]
            assert len(sat) == n and all(0.0 <= v <= 1.0 for v in sat)
    # the rows beyond the paper are labelled as such in the table, the report and the summary
    assert "## Beyond the paper" in table and "alpha-beta-gamma" in table and "SIHD-4" in table
    assert "beyond the paper" in report.lower() and "SIHD-3" in report
    assert "beyond the paper" in rp.report(res)
    paper_table = table.split("## Beyond the paper")[0]
    assert "SIHD-3" not in paper_table and "alpha-beta-gamma" not in paper_table


def test_sihdn_rows_rebuild_the_object_and_rescore(tiny_run):
    """The SIHD-3 and SIHD-4 rows: sihd.SIHDN(h=h, **params) rebuilds the tuned object, whose estimates on
    data_h<h>.csv give the row's SSE, and robust_params on heldout_h<h>.csv and train_h<h>.csv its held-out
    and training figures; the saturated fractions follow from those estimates and the object's thresholds."""
    from sihd.experiments.reproduce.baseline import butterworth_derivative

    _, out = tiny_run
    res = json.loads((out / "results.json").read_text())
    cfg = res["config"]
    rows = [r for r in res["rows"] if r["method"] in ("sihd3", "sihd4")]
    assert len(rows) == 4
    for r in rows:
        h = r["h"]
        d = sihd.SIHDN(h=h, **r["params"])
        assert d.n == r["params"]["n"] and d.coefficients.tolist() == r["params"]["coefficients"]
        assert d.params["alpha"] == r["params"]["alpha"] and d.params["mu"] == r["params"]["mu"]
        rec = read_table(out / f"data_h{h:g}.csv")
        est = d.process(rec["v_c"])
        assert est.x.shape == (rec["v_c"].size, d.n)
        assert metrics.sse(est.x2, rec["reference"]) == pytest.approx(r["sse"], rel=_sse_rtol(rec["v_c"].size), abs=0)
        # rows_saturated: |e| >= thr_q with e = y[k] minus the first row of Phi(h) xhat_{k-1}
        y = rec["v_c"]
        z1 = np.array([sum(h ** j / math.factorial(j) * est.x[k - 1, j] for j in range(d.n)) for k in range(1, y.size)])
        e = np.abs(y[1:] - z1)[y.size // 2 - 1:]
        want = [float(np.mean(e >= t)) for t in d.consts["thr"]]
        # a count, not a rounding: z1 is recomputed here with other roundings than the kernel's, so a
        # sample whose |e| is within rounding of a threshold may count on the other side; two such
        # samples per row are allowed
        assert r["regime"]["rows_saturated"] == pytest.approx(want, rel=0, abs=2.0 / e.size)
        for role, k, key in (("heldout", cfg["heldout"], "heldout_sse"), ("train", cfg["robust"], None)):
            data = read_table(out / f"{role}_h{h:g}.csv")
            s, s_bw = [], []
            for i in range(k):
                yi, ref = data[f"v_c_{i}"], data[f"reference_{i}"]
                s.append(metrics.sse(sihd.SIHDN(h=h, **r["robust_params"]).process(yi).x2, ref))
                s_bw.append(metrics.sse(butterworth_derivative(yi, h, cfg["cutoff"]), ref))
            rtol = _sse_rtol(yi.size, k)
            if key:
                assert float(np.mean(s)) == pytest.approx(r[key], rel=rtol, abs=0)
            else:  # a ratio of two such means: their tolerances add, and one more rounding
                assert float(np.mean(s)) / float(np.mean(s_bw)) == pytest.approx(r["robust_train_normalized_sse"],
                                                                                 rel=2 * rtol + EPS, abs=0)


def test_data_files_rescore_to_the_reported_sse(tiny_run):
    """Anyone can re-score the parameters from data_h<h>.csv and get results.json's SSE."""
    _, out = tiny_run
    res = json.loads((out / "results.json").read_text())
    for r in res["rows"]:
        d = read_table(out / f"data_h{r['h']:g}.csv")
        if r["method"] == "butterworth":
            from sihd.experiments.reproduce.baseline import butterworth_derivative

            est = butterworth_derivative(d["v_c"], r["h"], r["params"]["cutoff"])
        else:
            est = sihd.make(r["method"], r["h"], **r["params"]).process(d["v_c"]).x2
        assert metrics.sse(est, d["reference"]) == pytest.approx(r["sse"], rel=_sse_rtol(d["v_c"].size), abs=0)


def test_train_and_heldout_files_rescore_the_robust_figures(tiny_run):
    """train_h<h>.csv / heldout_h<h>.csv hold the records robust_params were tuned and scored on."""
    from sihd.experiments.reproduce.baseline import butterworth_derivative

    _, out = tiny_run
    res = json.loads((out / "results.json").read_text())
    cfg = res["config"]
    for r in res["rows"]:
        h = r["h"]
        scores = {}
        for role, k in (("train", cfg["robust"]), ("heldout", cfg["heldout"])):
            d = read_table(out / f"{role}_h{h:g}.csv")
            assert set(d) == {"t"} | {f"{c}_{i}" for c in ("v_c", "reference") for i in range(k)}
            sse, sse_bw = [], []
            for i in range(k):
                y, ref = d[f"v_c_{i}"], d[f"reference_{i}"]
                bw_est = butterworth_derivative(y, h, cfg["cutoff"])
                if r["method"] == "butterworth":
                    est = bw_est
                else:
                    est = sihd.make(r["method"], h, **r["robust_params"]).process(y).x2
                sse.append(metrics.sse(est, ref))
                sse_bw.append(metrics.sse(bw_est, ref))
            scores[role] = float(np.mean(sse)), float(np.mean(sse_bw))
        bw = next(b for b in res["rows"] if b["h"] == h and b["method"] == "butterworth")
        rtol = {role: _sse_rtol(y.size, k) for role, k in (("train", cfg["robust"]), ("heldout", cfg["heldout"]))}
        assert scores["heldout"][0] == pytest.approx(r["heldout_sse"], rel=rtol["heldout"], abs=0)
        assert scores["heldout"][1] == pytest.approx(bw["heldout_sse"], rel=rtol["heldout"], abs=0)
        # ratios of two such means: their tolerances add, and one more rounding
        assert scores["heldout"][0] / scores["heldout"][1] == pytest.approx(r["heldout_normalized_sse"],
                                                                            rel=2 * rtol["heldout"] + EPS, abs=0)
        if r["method"] != "butterworth":
            # the tuner's own score of robust_params, on the training records
            train, train_bw = scores["train"]
            assert train / train_bw == pytest.approx(r["robust_train_normalized_sse"], rel=2 * rtol["train"] + EPS, abs=0)


def test_same_config_same_numbers():
    a = rp.run(_tiny_config(seed=1), keep_series=False)
    b = rp.run(_tiny_config(seed=1), keep_series=False)
    assert a["rows"] == b["rows"] and a["config"] == b["config"]
    c = rp.run(_tiny_config(seed=3), keep_series=False)
    assert c["rows"][0]["sse"] != a["rows"][0]["sse"]


def test_refuses_a_non_empty_directory_without_force(tiny_run, capsys):
    _, out = tiny_run
    before = {f: os.path.getmtime(out / f) for f in os.listdir(out)}
    code = main(["reproduce", "--out", str(out), *TINY])
    assert code == 2
    assert "--force" in capsys.readouterr().err
    assert {f: os.path.getmtime(out / f) for f in os.listdir(out)} == before


def test_force_replaces_an_earlier_run_and_leaves_no_temporary(tmp_path):
    out = tmp_path / "o"
    args = ["reproduce", "--out", str(out), "--h1", "1e-3", "--h2", "2.5e-3", "--no-theory", *TINY]
    assert main(args) == 0
    first = (out / "results.json").read_text()
    assert main([*args, "--seed", "5", "--force"]) == 0
    second = json.loads((out / "results.json").read_text())
    assert second["config"]["seed"] == 5 and (out / "results.json").read_text() != first
    assert sorted(os.listdir(tmp_path)) == ["o"]
    # an empty existing directory is accepted without --force
    empty = tmp_path / "empty"
    empty.mkdir()
    res = rp.run(_tiny_config(h1=1e-3, h2=2.5e-3))
    rp.write_outputs(res, str(empty))
    assert "results.json" in os.listdir(empty)


@pytest.mark.parametrize("foreign", ["notes.txt", "results.json"])
def test_force_never_deletes_a_directory_of_other_files(tmp_path, capsys, foreign):
    """--force replaces an earlier run's output only: other files survive, exit 2, nothing written."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / foreign).write_text('{"program": "something else"}' if foreign.endswith(".json") else "precious")
    before = sorted(os.listdir(tmp_path))
    code = main(["reproduce", "--out", str(out), "--force", "--no-theory", *TINY])
    assert code == 2
    assert "not one" in capsys.readouterr().err
    assert (out / foreign).exists() and os.listdir(out) == [foreign]
    assert sorted(os.listdir(tmp_path)) == before


@pytest.mark.parametrize("where", ["theory/thesis.tex", "data_h_mybackup.csv", "heldout_h.csv", "train_hx.csv"])
def test_force_checks_every_file_of_an_earlier_run(tmp_path, capsys, where):
    """A user's file hidden in an earlier run's theory/ or named like a data file keeps the directory."""
    out = tmp_path / "run"
    assert main(["reproduce", "--out", str(out), "--no-theory", *TINY]) == 0
    (out / where).parent.mkdir(exist_ok=True)
    (out / where).write_text("precious")
    assert main(["reproduce", "--out", str(out), "--force", "--no-theory", *TINY]) == 2
    assert "not one" in capsys.readouterr().err
    assert (out / where).read_text() == "precious"


def test_out_must_be_a_real_directory_path(tmp_path, capsys, monkeypatch):
    target = tmp_path / "target"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    assert main(["reproduce", "--out", str(link), "--no-theory", *TINY]) == 2
    assert "symbolic link" in capsys.readouterr().err
    assert main(["reproduce", "--out", "", "--no-theory", *TINY]) == 2
    assert "empty string" in capsys.readouterr().err
    empty = tmp_path / "empty"
    empty.mkdir()
    monkeypatch.chdir(empty)  # even empty, the current directory is not replaced
    assert main(["reproduce", "--out", ".", "--no-theory", *TINY]) == 2
    assert "current directory" in capsys.readouterr().err
    assert os.path.isdir(empty) and os.listdir(empty) == [] and sorted(os.listdir(tmp_path)) == ["empty", "link",
                                                                                                 "target"]


def test_force_refuses_the_current_directory(tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    assert main(["reproduce", "--out", str(out), "--no-theory", *TINY]) == 0
    monkeypatch.chdir(out)
    assert main(["reproduce", "--out", ".", "--force", "--no-theory", *TINY]) == 2
    assert "current directory" in capsys.readouterr().err
    assert "results.json" in os.listdir(out)


def _good_recording(n=1200, h=5e-4):
    rec = rc_experiment(h, duration=n * h, seed=0)
    return rec


def _write(path, cols):
    with open(path, "w") as fh:
        fh.write("t,v_c,v_r\n")
        for row in zip(*cols):
            fh.write(",".join(repr(float(x)) for x in row) + "\n")


def test_malformed_data_file_gives_documented_error_and_writes_nothing(tmp_path, capsys):
    rec = _good_recording()
    t = rec.t.copy()
    t[700] = t[650]  # time goes backwards at data row 701
    bad = tmp_path / "bad.csv"
    _write(bad, (t, rec.v_c, rec.v_r))
    out = tmp_path / "out"
    code = main(["reproduce", "--data", str(bad), "--out", str(out), *TINY_DATA])
    assert code == 2
    err = capsys.readouterr().err
    # data row 701 is line 702 of the file (line 1 is the header), as the CSV reader counts
    assert "line 702 (sample 700)" in err and "'t'" in err and "increasing" in err
    assert "np.float64" not in err
    assert not out.exists()
    assert sorted(os.listdir(tmp_path)) == ["bad.csv"]
    # a non-numeric cell: the loader names line and column
    lines = [f"{a!r},{b!r},{c!r}" for a, b, c in zip(rec.t.tolist(), rec.v_c.tolist(), rec.v_r.tolist())]
    lines[5] = lines[5].split(",")[0] + ",oops," + lines[5].split(",")[2]
    bad2 = tmp_path / "bad2.csv"
    bad2.write_text("t,v_c,v_r\n" + "\n".join(lines) + "\n")
    assert main(["reproduce", "--data", str(bad2), "--out", str(out), *TINY_DATA]) == 2
    assert "line 7, column 2 ('v_c')" in capsys.readouterr().err
    assert not out.exists()


def test_real_recording_end_to_end(tmp_path):
    rec = _good_recording(n=4000, h=2e-4)
    f = tmp_path / "rec.csv"
    _write(f, (rec.t, rec.v_c, rec.v_r))
    res = rp.run(_tiny_data_config(data=str(f), decimate=5))
    hs = sorted({r["h"] for r in res["rows"]})
    # the median step of the recorded times k*h: each step off by up to one ulp of the last time,
    # relative to h (the decimated period is 5 such steps: the same relative bound); twice that
    rtol = 2 * float(np.spacing(rec.t[-1])) / 2e-4
    assert hs == pytest.approx([2e-4, 1e-3], rel=rtol, abs=0)
    assert res["warnings"] == []
    cfg = res["config"]
    # the config records what determined the result: the file and its periods, not the simulation's fields
    assert cfg["periods"] == pytest.approx([2e-4, 1e-3], rel=rtol, abs=0) and len(cfg["data_sha256"]) == 64
    assert not set(SIMULATION_ONLY) & set(cfg)
    for r in res["rows"]:
        if r["method"] != "butterworth":  # tuned on the whole file: the held-out half is not held out
            assert r["heldout_normalized_sse_of_params"] is None and math.isfinite(r["heldout_normalized_sse"])
    out = tmp_path / "out"
    rp.write_outputs(res, str(out))
    assert "data_h0.0002.csv" in os.listdir(out) and "data_h0.001.csv" in os.listdir(out)
    report = (out / "report.md").read_text()
    table = (out / "table.md").read_text()
    assert "recording" in report and "from rest" not in report and "scope noise" not in report
    assert "first half of the recording" in table and "other realizations" not in table
    assert "--noise-std" not in command_line(cfg) and "--decimate 5" in command_line(cfg)


def test_recording_too_short_to_decimate_warns_and_draws_one_period(tmp_path, capsys):
    rec = _good_recording(n=1000, h=1e-3)
    f = tmp_path / "short.csv"
    _write(f, (rec.t, rec.v_c, rec.v_r))
    out = tmp_path / "out"
    assert main(["reproduce", "--data", str(f), "--out", str(out), "--no-theory", *TINY_DATA]) == 0
    err = capsys.readouterr().err
    assert "warning" in err and "one sampling period" in err
    names = set(os.listdir(out))
    assert {"fig4.png", "fig5.png", "fig7.png"} <= names and not {"fig6.png", "fig8.png"} & names
    report = (out / "report.md").read_text()
    assert "fig6" not in report and "fig8" not in report and "one sampling period" in report


@pytest.mark.parametrize("opt", [["--noise-std", "0.3"], ["--h2", "5e-3"], ["--robust", "7"], ["--bits", "12",
                                                                                              "--full-scale", "10"]])
def test_simulation_options_with_data_are_refused(tmp_path, capsys, opt):
    rec = _good_recording()
    f = tmp_path / "rec.csv"
    _write(f, (rec.t, rec.v_c, rec.v_r))
    out = tmp_path / "out"
    assert main(["reproduce", "--data", str(f), "--out", str(out), *opt, *TINY_DATA]) == 2
    err = capsys.readouterr().err
    assert opt[0] in err and "simulation only" in err
    assert not out.exists()


def test_simulation_options_at_their_default_value_are_refused_with_data(tmp_path, capsys):
    rec = _good_recording()
    f = tmp_path / "rec.csv"
    _write(f, (rec.t, rec.v_c, rec.v_r))
    out = tmp_path / "out"
    assert main(["reproduce", "--data", str(f), "--out", str(out), "--robust", "3", "--noise-std", "0.05",
                 *TINY_DATA]) == 2
    err = capsys.readouterr().err
    assert "--noise-std, --robust apply to the simulation only" in err
    assert main(["reproduce", "--out", str(out), "--decimate", "10", *TINY]) == 2
    assert "--decimate applies with --data only" in capsys.readouterr().err
    assert not out.exists()


def test_cutoff_above_the_decimated_nyquist_is_refused_before_tuning(tmp_path, capsys):
    rec = _good_recording(n=4000, h=2e-3)
    f = tmp_path / "slow.csv"
    _write(f, (rec.t, rec.v_c, rec.v_r))
    out = tmp_path / "out"
    assert main(["reproduce", "--data", str(f), "--out", str(out), *TINY_DATA]) == 2
    err = capsys.readouterr().err
    assert str(f) in err and "--decimate 10" in err and "Nyquist" in err
    assert not out.exists()


def test_recording_from_standard_input_records_no_hash(tmp_path, monkeypatch):
    import io as _io

    rec = _good_recording(n=4000, h=2e-4)
    f = tmp_path / "rec.csv"
    _write(f, (rec.t, rec.v_c, rec.v_r))
    (tmp_path / "-").write_text("a decoy file named '-'")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr("sys.stdin", _io.StringIO(f.read_text()))
    res = rp.run(_tiny_data_config(data="-", decimate=5), keep_series=False)
    assert res["config"]["data_sha256"] is None
    assert res["config"]["periods"] == [2e-4, 1e-3]  # no rounding noise: exactly the values printed


def test_option_errors_come_before_any_work(tmp_path, capsys):
    out = tmp_path / "out"
    for args, words in ((["--h1", "2e-4", "--h2", "2e-4"], "must differ"),
                        (["--h1", "1e-3", "--h2", "1.000001e-3"], "must differ"),
                        (["--full-scale", "3"], "needs bits"),
                        (["--decimate", "4"], "--data")):
        assert main(["reproduce", "--out", str(out), *args, *TINY]) == 2
        assert words in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


def test_a_record_without_signal_or_noise_is_an_error_not_a_crash(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["reproduce", "--out", str(out), "--amplitude", "0", "--noise-std", "0", *TINY]) == 2
    assert "nothing to normalize by" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


def test_report_words_follow_the_config():
    res = rp.run(_tiny_config(noise_std=0.02, noise_std_r=0.01), keep_series=False)
    text = report_markdown(res)
    assert "0.02 V on v_c and 0.01 V on v_r" in text
    # the survival paragraph compares with the paper's figures, in plain words
    surv = _survival_text(res)
    assert "the paper reports" in surv
    assert "of the paper's reduction survives" in surv or "whole of the paper's reduction survives" in surv
    assert "theory/" not in rp.report(res, out="x") and "theory/" in rp.report({**res, "theory": {}}, out="x")
    # a held-out figure above 1 is said in words, not as a negative percentage
    row = {**next(r for r in res["rows"] if r["method"] == "sihd2"), "heldout_normalized_sse": 1.2}
    words = _survival_text({**res, "rows": [row]})
    assert "nothing of the paper's reduction survives" in words and "% of the paper's reduction" not in words
    assert _a_reduction(0.147) == "an 85 % reduction" and _a_reduction(0.21) == "a 79 % reduction"
    assert table_markdown(res).count("2 other noise realizations") == 1


def test_one_realization_is_singular():
    res = rp.run(_tiny_config(robust=1, heldout=1), keep_series=False)
    text = table_markdown(res)
    assert "1 other noise realization," in text and "1 fresh noise realization," in text


def test_interrupted_write_leaves_nothing(tmp_path, monkeypatch):
    res = rp.run(_tiny_config(h1=1e-3, h2=2.5e-3))
    from sihd.plots import reproduce as plots

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "draw_all", boom)
    with pytest.raises(KeyboardInterrupt):
        rp.write_outputs(res, str(tmp_path / "out"))
    assert os.listdir(tmp_path) == []


def test_the_writer_writes_the_theory_the_run_computed(tmp_path, monkeypatch):
    """The theory report is computed by the run (theory=True), never by write_outputs."""
    import sihd.theory

    cfg = _tiny_config(h1=1e-3, h2=2.5e-3)
    with_theory = rp.run(cfg, theory=True)
    without = rp.run(cfg)
    assert "theory" in with_theory and "theory" not in without

    def boom(*a, **k):
        raise AssertionError("the writer ran the theory's numerics")

    monkeypatch.setattr(sihd.theory, "simulate_error_dynamics", boom)
    rp.write_outputs(with_theory, str(tmp_path / "a"))
    assert set(os.listdir(tmp_path / "a" / "theory")) == set(th.OUTPUT_FILES)
    assert "## Theory" in (tmp_path / "a" / "report.md").read_text()
    assert "theory" not in json.loads((tmp_path / "a" / "results.json").read_text())
    rp.write_outputs(without, str(tmp_path / "b"))  # the run computed no theory: there is nothing to write
    assert "theory" not in os.listdir(tmp_path / "b") and "## Theory" not in (tmp_path / "b" / "report.md").read_text()


def test_bad_options_are_named():
    with pytest.raises(ValueError, match="robust"):
        rp.run(_tiny_config(robust=0))
    with pytest.raises(ValueError, match="reference"):
        rp.run(_tiny_config(reference="noisy"))
    assert main(["reproduce", "--noise-std", "-1", "--out", "/nonexistent/x", "--quiet"]) == 2


@pytest.mark.parametrize("methods", [("sihd2",), pytest.param(("sihd1", "sihd2"), marks=pytest.mark.slow)])
def test_default_protocol_meets_the_heldout_bar(methods):
    """The held-out bar with the default model and budget (seed 0): robust SIHD-2 scores at
    most 0.13 of the Butterworth SSE at h1 = 2e-4 s and 0.21 at h2 = 2e-3 s on fresh noise.
    The reduced variant tunes SIHD-2 only."""
    res = rp.run(rp.Config(methods=methods, beyond=()), keep_series=False)
    bar = {2e-4: 0.13, 2e-3: 0.21}
    assert sorted({r["h"] for r in res["rows"]}) == sorted(bar)
    for r in res["rows"]:
        if r["method"] == "sihd2":
            assert r["heldout_normalized_sse"] <= bar[r["h"]], r
        if r["method"] != "butterworth":
            assert r["normalized_sse"] < 1.0 and r["heldout_normalized_sse"] < 1.0


#: held-out bars of the rows beyond the paper: the best of SIHD-3/SIHD-4, robust_params on 16 fresh realizations
BEYOND_BAR = {2e-4: 0.08, 2e-3: 0.17}


def _best_beyond_heldout(res, methods):
    out = {}
    for h in BEYOND_BAR:
        rs = [r for r in res["rows"] if r.get("beyond_paper") and r["method"] in methods and r["h"] == h]
        assert len(rs) == len(methods)
        out[h] = min(r["heldout_normalized_sse"] for r in rs)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_higher_orders_meet_the_heldout_bar_on_four_seeds(seed):
    """The default protocol and budget (one optimizer run for SIHD-n), seeds 0-3: the best of SIHD-3 and
    SIHD-4 held out scores at most 0.08 of the Butterworth SSE at h1 = 2e-4 s and 0.17 at h2 = 2e-3 s."""
    res = rp.run(rp.Config(seed=seed, methods=(), beyond=("sihd3", "sihd4")), keep_series=False)
    best = _best_beyond_heldout(res, ("sihd3", "sihd4"))
    for h, v in best.items():
        assert v <= BEYOND_BAR[h], (seed, h, v)


def test_sihd4_meets_the_heldout_bar_on_a_small_budget():
    """The reduced variant: seed 0, SIHD-4 alone, 20 generations of a population of 6 per searched parameter
    (0.062 at h1 and 0.142 at h2 when measured), against the same bars."""
    res = rp.run(rp.Config(seed=0, methods=(), beyond=("sihd4",), maxiter=20, popsize=6),
                       keep_series=False)
    best = _best_beyond_heldout(res, ("sihd4",))
    for h, v in best.items():
        assert v <= BEYOND_BAR[h], (h, v)
    for r in res["rows"]:
        if r.get("beyond_paper"):
            assert r["normalized_sse"] < 1.0 and r["heldout_normalized_sse"] < 1.0


def test_three_gain_tracker_beats_the_two_gain_optimum_at_h1():
    """With gamma searched, the alpha-beta-gamma row held out at h1 (seed 0, default budget) is below the
    expected optimum of the two-gain tracker, 0.118 (docs/reproduce.md), and at h2 no worse than 0.21."""
    res = rp.run(rp.Config(seed=0, methods=(), beyond=("alpha_beta",)), keep_series=False)
    rows = {r["h"]: r for r in res["rows"] if r.get("beyond_paper")}
    assert rows[2e-4]["heldout_normalized_sse"] < 0.118 and rows[2e-4]["robust_params"]["gamma"] > 1e-6
    assert rows[2e-3]["heldout_normalized_sse"] <= 0.21


def test_rows_beyond_the_paper_are_configurable_and_checked(capsys):
    none = rp.run(_tiny_config(beyond=()), keep_series=False)
    assert [r["method"] for r in none["rows"]] == ["butterworth", "sihd1", "sihd2"] * 2
    assert "Beyond the paper" not in table_markdown(none) and "beyond" not in rp.report(none)
    with pytest.raises(ValueError, match="beyond"):
        rp.Config(beyond=("sihd5",)).validate()
    with pytest.raises(ValueError, match="twice"):
        rp.Config(beyond=("sihd3", "sihd3")).validate()
    with pytest.raises(ValueError, match="restarts_beyond"):
        rp.Config(restarts_beyond=0).validate()
    assert main(["reproduce", "--restarts-beyond", "0", "--out", "/nonexistent/x", "--quiet"]) == 2
    assert "restarts_beyond" in capsys.readouterr().err
    cfg = rp.Config(restarts_beyond=2).validate().as_dict()
    assert command_line(cfg) == "sihd reproduce --restarts-beyond 2"
    assert restarts_of(cfg, "sihd3") == 2 and restarts_of(cfg, "alpha_beta") == cfg["restarts"]
    assert restarts_of(cfg, "sihd2") == cfg["restarts"]
