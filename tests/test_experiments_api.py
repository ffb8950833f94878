"""The experiments behind ``sihd reproduce``, ``sihd theory`` and ``sihd bench`` share one API.

Each package exposes exactly ``Config`` (with the classmethod ``quick``),
``run(config) -> dict``, ``report(results) -> str``, ``check_out(out, force)``,
``write_outputs(results, out, *, force=False)`` and ``OUTPUT_FILES``; every
further parameter is keyword-only with a default, so the six names are used
the same way for the three experiments. The pipeline run -> report ->
write_outputs is run on the small configurations.
"""

import dataclasses
import importlib
import inspect
import os

import pytest

from sihd.errors import OutputExistsError

PACKAGES = ("sihd.experiments.reproduce", "sihd.experiments.theory", "sihd.experiments.bench")
NAMES = ("Config", "run", "report", "check_out", "write_outputs", "OUTPUT_FILES")
P = inspect.Parameter
#: the parameters every experiment's functions take first: (name, kind, default or P.empty)
LEADING = {
    "run": [("config", P.POSITIONAL_OR_KEYWORD)],
    "report": [("results", P.POSITIONAL_OR_KEYWORD)],
    "check_out": [("out", P.POSITIONAL_OR_KEYWORD), ("force", P.POSITIONAL_OR_KEYWORD)],
    "write_outputs": [("results", P.POSITIONAL_OR_KEYWORD), ("out", P.POSITIONAL_OR_KEYWORD),
                      ("force", P.KEYWORD_ONLY)],
}


@pytest.mark.parametrize("name", PACKAGES)
def test_each_experiment_exposes_exactly_the_six_names(name):
    pkg = importlib.import_module(name)
    assert list(pkg.__all__) == list(NAMES)
    # the package's other attributes are its submodules (config, experiment, ...) only
    public = {n for n, v in vars(pkg).items() if not n.startswith("_") and not inspect.ismodule(v)}
    assert public == set(NAMES)
    for gone in ("reproduce", "compute", "run_benchmark", "theory_report", "summary_text", "summary_lines",
                 "check_output_dir"):
        assert not hasattr(pkg, gone), gone


@pytest.mark.parametrize("name", PACKAGES)
def test_each_experiment_has_the_same_signatures(name):
    pkg = importlib.import_module(name)
    assert inspect.isclass(pkg.Config) and pkg.Config.__name__ == "Config"
    assert isinstance(inspect.getattr_static(pkg.Config, "quick"), classmethod)
    assert not inspect.signature(pkg.Config.quick).parameters
    assert isinstance(pkg.Config.quick(), pkg.Config)
    compared = 0
    for fn_name, leading in LEADING.items():
        params = list(inspect.signature(getattr(pkg, fn_name)).parameters.values())
        assert [(p.name, p.kind) for p in params[:len(leading)]] == leading, fn_name
        for p in params[len(leading):]:  # anything more is an option: keyword-only, with a default
            assert p.kind is P.KEYWORD_ONLY and p.default is not P.empty, (fn_name, p.name)
        for p in params:
            if p.name == "force":
                assert p.default is False, fn_name
        compared += 1
    assert compared == 4
    files = pkg.OUTPUT_FILES
    assert isinstance(files, tuple) and files and len(set(files)) == len(files)
    assert all(isinstance(f, str) and f and "/" not in f and os.sep not in f for f in files)


def _written_names(out) -> set[str]:
    """Every file under ``out``, as a path relative to it with '/' separators."""
    names = set()
    for root, _dirs, files in os.walk(out):
        for f in files:
            names.add(os.path.relpath(os.path.join(root, f), out).replace(os.sep, "/"))
    return names


def _pipeline(pkg, config, tmp_path):
    """run -> report -> write_outputs; the refusal to clobber and --force; returns (results, out, names)."""
    out = tmp_path / "out"
    pkg.check_out(out, False)  # absent: accepted
    results = pkg.run(config)
    assert isinstance(results, dict)
    text = pkg.report(results)
    assert isinstance(text, str) and text.strip()
    assert str(out) not in text and str(out) in pkg.report(results, out=out)
    written = pkg.write_outputs(results, out)
    names = _written_names(out)
    assert sorted(written) == sorted(os.path.join(str(out), *n.split("/")) for n in names)
    # an earlier run's output: refused without force (before and by the writer), replaced with it
    before = {n: (out / n).read_bytes() for n in names}
    with pytest.raises(OutputExistsError):
        pkg.check_out(out, False)
    with pytest.raises(OutputExistsError):
        pkg.write_outputs(results, out)
    assert _written_names(out) == names and all((out / n).read_bytes() == b for n, b in before.items())
    pkg.check_out(out, True)
    assert sorted(pkg.write_outputs(results, out, force=True)) == sorted(written)
    assert sorted(os.listdir(tmp_path)) == ["out"]  # nothing left beside the output directory
    return results, out, names


def test_theory_pipeline_writes_exactly_its_output_files(tmp_path):
    from sihd.experiments import theory

    _, _, names = _pipeline(theory, theory.Config.quick(), tmp_path)
    assert names == set(theory.OUTPUT_FILES)


def test_reproduce_pipeline_writes_its_output_files_and_the_data_of_each_period(tmp_path):
    from sihd.experiments import reproduce

    cfg = reproduce.Config.quick()
    results, _, names = _pipeline(reproduce, cfg, tmp_path)
    periods = sorted({r["h"] for r in results["rows"]})
    assert periods == [cfg.h1, cfg.h2]
    # beside OUTPUT_FILES, one data, one training and one held-out file per period (no theory: run's default)
    data = {f"{role}_h{h:g}.csv" for role in ("data", "train", "heldout") for h in periods}
    assert names == set(reproduce.OUTPUT_FILES) | data and len(data) == 6


def test_bench_pipeline_writes_exactly_its_output_files(tmp_path):
    from sihd.experiments import bench
    from sihd.experiments.bench.config import SignalSpec

    # Config.quick() tunes every method on several signals (a minute or more): one signal, two methods here
    rc = SignalSpec("rc", dict(h=2e-3, noise_std=0.05, duration=0.4))
    cfg = dataclasses.replace(bench.Config.quick(), signals=[rc], methods=("sihd2", "backward_difference"),
                              maxiter=2, popsize=3, heldout_seeds=(1,), throughput_samples=500, label="custom")
    _, _, names = _pipeline(bench, cfg, tmp_path)
    assert names == set(bench.OUTPUT_FILES)
