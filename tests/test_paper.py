"""The paper's Section VI table is held once (sihd.published); its two views are derived from it."""

import sihd.published as P


def test_views_are_derived_from_the_one_table():
    assert len(P.SECTION_VI) == 6
    for h, method, params, sse in P.SECTION_VI:
        assert P.PAPER[h][method] == {"sse": sse, "params": params}
    tuned = [(m, h, p) for h, m, p, _ in P.SECTION_VI if m != "butterworth"]
    assert sorted(P.PAPER_PARAMETERS, key=repr) == sorted(((m, h, dict(sorted(p.items()))) for m, h, p in tuned),
                                                         key=repr)
    assert [(m, h) for m, h, _ in P.PAPER_PARAMETERS] == [("sihd2", 2e-4), ("sihd1", 2e-4), ("sihd2", 2e-3),
                                                          ("sihd1", 2e-3)]
    for _, _, p in P.PAPER_PARAMETERS:
        assert list(p) == sorted(p)


def test_the_papers_figures():
    """The printed table: SSE in (V/s)^2, parameters with lambda1 = lambda2 = 1e6."""
    assert {h: {m: r["sse"] for m, r in row.items()} for h, row in P.PAPER.items()} == {
        2e-4: {"butterworth": 2.31e3, "sihd1": 3.4e2, "sihd2": 2.2e2},
        2e-3: {"butterworth": 1.78e3, "sihd1": 3.9e2, "sihd2": 3.7e2}}
    assert P.PAPER[2e-4]["sihd2"]["params"] == {"theta1": 0.98, "theta2": 0.37, "alpha": 0.76, "mu": 0.74}
    assert P.PAPER[2e-3]["sihd1"]["params"] == {"theta1": 0.71, "alpha": 0.77, "mu": 400.0}


def test_reproduce_uses_the_table():
    from sihd.experiments.reproduce import config

    assert config.PAPER is P.PAPER


def test_the_sensitivity_study_reads_the_one_table():
    import pathlib

    study = pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "studies" / "sensitivity_paper.py"
    assert "from sihd.published import PAPER_PARAMETERS" in study.read_text()
