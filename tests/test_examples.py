"""The examples run as the README says, and print the figures it quotes.

The README's quickstart block is the marked region of examples/quickstart.py,
byte for byte; its figure is the one examples/readme_figure.py makes, and the
errors its caption quotes are the ones that script prints.
"""

import os
import re
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir)
QUICKSTART = os.path.join(ROOT, "examples", "quickstart.py")
FIGURE_SCRIPT = os.path.join(ROOT, "examples", "readme_figure.py")
BEGIN, END = "# README quickstart begins\n", "# README quickstart ends\n"


def _readme():
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as fh:
        return fh.read()


def _readme_words():
    """The README with every run of white space made one space (a figure may sit across a line break)."""
    return " ".join(_readme().split())


def _python_blocks(text):
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


def _run(*cmd):
    r = subprocess.run([sys.executable, *cmd], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_the_readme_quickstart_is_the_example_file():
    with open(QUICKSTART, encoding="utf-8") as fh:
        source = fh.read()
    assert source.count(BEGIN) == 1 and source.count(END) == 1
    region = source.split(BEGIN)[1].split(END)[0]
    assert region.count("\n") > 10  # the region holds the example, not a stray line
    blocks = _python_blocks(_readme())
    assert len(blocks) == 1  # the quickstart is the README's one Python block
    assert blocks[0] == region


def test_the_block_finder_reads_fenced_python_only():
    # the comparison above can fail: a block is found with its text exact, a shell block is not taken
    text = "a\n```python\nx = 1\n\ny = 2\n```\n```sh\nls\n```\n"
    assert _python_blocks(text) == ["x = 1\n\ny = 2\n"]


def test_quickstart_runs_and_prints_the_readme_figures():
    out = _run(QUICKSTART)
    m = re.search(r"RMS error of dy/dt on the second half: ([0-9.]+) unit/s \(true derivative RMS ([0-9.]+); "
                  r"np.gradient ([0-9.]+)\)", out)
    assert m, out
    err, rms, grad = m.groups()
    paper = float(out.split("not this signal): ")[1].split()[0])
    assert float(err) < 0.1 * paper and float(err) < 0.1 * float(grad)  # tuning on the signal pays
    # the README quotes the figures as printed, to the printed digits
    assert (f"{err} unit/s against a true derivative of RMS {rms} (`np.gradient`: {grad})") in _readme_words()


def test_readme_figure_script_makes_the_figure_whose_errors_the_readme_quotes(tmp_path):
    png = tmp_path / "readme.png"
    out = _run(FIGURE_SCRIPT, "--out", str(png))
    true = re.search(r"true derivative RMS ([0-9.]+) unit/s", out)
    errs = dict(re.findall(r"^  (\w+): ([0-9.]+) unit/s$", out, flags=re.M))
    assert true and sorted(errs) == ["butterworth_lowpass_difference", "sihd2"], out
    with open(png, "rb") as fh:
        head = fh.read(8)
    assert head == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000  # a drawn figure, not an empty canvas
    words = _readme_words()
    assert (f"RMS errors of {errs['sihd2']} and {errs['butterworth_lowpass_difference']} unit/s "
            f"(the true derivative's RMS: {true.group(1)} unit/s)") in words
    assert "`python examples/readme_figure.py`" in words
    # the README shows the committed figure, at the path the script writes by default
    assert "](docs/img/readme.png)" in words
    assert os.path.getsize(os.path.join(ROOT, "docs", "img", "readme.png")) > 20_000
