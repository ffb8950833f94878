"""TOML parameter files."""

import math

import pytest
from hypothesis import given, settings, strategies as st

import sihd
from sihd.errors import InputError, OutputExistsError
from sihd.params_io import dump_params, dumps_params, load_params, loads_params


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False), st.floats(min_value=1e-300, max_value=1e300))
def test_floats_roundtrip_bit_for_bit(a, h):
    method, params = loads_params(dumps_params(None, {"h": h, "x": a}))
    assert method is None
    assert params["h"] == h and params["x"] == a
    assert math.copysign(1.0, params["x"]) == math.copysign(1.0, a)


def test_file_roundtrip_and_builds(tmp_path):
    p = tmp_path / "p.toml"
    params = {"h": 2e-4, "alpha": 0.76, "mu": 0.74, "lambda1": 1e6, "lambda2": 1e6, "theta1": 0.98, "theta2": 0.37}
    dump_params(p, "sihd2", params, comment="test\nsecond line")
    text = p.read_text()
    assert text.startswith("# test\n# second line\n") and 'method = "sihd2"' in text
    method, back = load_params(p)
    assert method == "sihd2" and back == params
    d = sihd.make(method, back.pop("h"), **back)
    assert d.params["theta1"] == 0.98
    with pytest.raises(OutputExistsError):
        dump_params(p, "sihd2", params)


@pytest.mark.parametrize("text,match", [
    ('method = "sihd2"\n[params]\nbogus = 1.0\n', r"unknown parameter\(s\) \['bogus'\] for method 'sihd2'"),
    ('method = "nope"\n', "method='nope' is unknown"),
    ("[params]\nalpha = 'x'\n", "is not a number"),
    ("[params]\nalpha = nan\n", "not finite"),
    ("[params]\nalpha = true\n", "not a number"),
    ("method = 3\n", "method must be a string"),
    ("other = 1\n", "unknown top-level"),
    ("[params\n", "not valid TOML"),
])
def test_bad_files(tmp_path, text, match):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(InputError, match=match) as ei:
        load_params(p)
    assert "bad.toml" in str(ei.value)


def test_without_method_and_missing():
    assert loads_params("[params]\nalpha = 0.5\nmu = 2\n") == (None, {"alpha": 0.5, "mu": 2})
    with pytest.raises(InputError, match="no such file"):
        load_params("/nonexistent/p.toml")
    with pytest.raises(ValueError, match="bare key"):
        dumps_params(None, {"a b": 1.0})


def test_the_start_round_trips_and_is_checked():
    sigma = 0.1 / 3.0  # a float that only repr writes exactly
    text = dumps_params("sihd2", {"h": 0.01, "alpha": 0.8, "init": "fit", "init_samples": 6, "init_noise": sigma})
    method, params = loads_params(text)
    assert params == {"h": 0.01, "alpha": 0.8, "init": "fit", "init_samples": 6, "init_noise": sigma}
    d = sihd.make(method, params.pop("h"), **params)
    assert (d.init, d.init_samples, d.init_noise) == ("fit", 6, sigma)
    for bad, match in [('init = "last"', r"init = 'last' must be one of \['first', 'fit'\]"),
                       ("init = 1", r"init = 1 must be one of"),
                       ("init_samples = 0", r"init_samples = 0 must be an integer >= 1"),
                       ("init_samples = 2.5", r"init_samples = 2.5 must be an integer >= 1"),
                       ("init_samples = true", r"init_samples = True must be an integer >= 1"),
                       ("init_noise = -0.5", r"init_noise = -0.5 must be >= 0"),
                       ('init_noise = "low"', r"init_noise = 'low' is not a number"),
                       ("init_noise = inf", r"init_noise = inf is not finite")]:
        with pytest.raises(InputError, match=match):
            loads_params(f'method = "sihd2"\n[params]\n{bad}\n')
