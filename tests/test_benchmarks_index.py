"""benchmarks/README.md indexes every benchmark script; docs/performance.md is what bench_speed.py writes.

The index is checked against the files (every script has a row in the table of
its folder, with its command; every row names a script that exists). The
performance page is checked against a quick run of its generator: the same
sections and rows, the header line naming the machine, the versions and the
date, and the README's one sentence on performance quoting the page's figures.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT / "benchmarks"
PAGE = ROOT / "docs" / "performance.md"
SPEED = BENCH / "speed" / "bench_speed.py"

_ROW = re.compile(r"^\| `([\w.]+\.py)` \|(.*)$")


def index_rows():
    """folder -> {script: the rest of its row}, from the tables under the ``## `folder/` `` headings."""
    rows, folder = {}, None
    for line in (BENCH / "README.md").read_text(encoding="utf-8").splitlines():
        h = re.match(r"^## `(\w+)/`", line)
        if h:
            folder = h.group(1)
            rows[folder] = {}
        elif line.startswith("## "):
            folder = None
        m = _ROW.match(line)
        if m and folder is not None:
            assert m.group(1) not in rows[folder], f"{folder}/{m.group(1)} is indexed twice"
            rows[folder][m.group(1)] = m.group(2)
    return rows


def test_every_benchmark_script_is_indexed_with_its_command():
    scripts = sorted(p.relative_to(BENCH).as_posix() for p in BENCH.rglob("*.py"))
    rows = index_rows()
    indexed = sorted(f"{folder}/{name}" for folder, names in rows.items() for name in names)
    assert indexed == scripts
    compared = 0
    for folder, names in rows.items():
        for name, rest in names.items():
            assert f"python benchmarks/{folder}/{name}" in rest, f"{folder}/{name}: no command in its row"
            assert rest.count("|") >= 3, f"{folder}/{name}: a cell is missing"  # measures | command | quoted in |
            compared += 1
    assert compared == len(scripts) >= 23


def test_the_index_reader_finds_rows_and_folders(tmp_path, monkeypatch):
    # the test above can fail: a script missing from the index, or indexed under the wrong folder, shows
    (tmp_path / "README.md").write_text("# B\n\n## `speed/`: x\n\n| script | a | b | c |\n|---|---|---|---|\n"
                                        "| `a.py` | m | `python benchmarks/speed/a.py` | d |\n\n## Elsewhere\n\n"
                                        "| `b.py` | not a benchmark row |\n", encoding="utf-8")
    monkeypatch.setattr(sys.modules[__name__], "BENCH", tmp_path)
    assert index_rows() == {"speed": {"a.py": " m | `python benchmarks/speed/a.py` | d |"}}


# ---------------------------------------------------------------------------- docs/performance.md
_HEADER = re.compile(r"^Measured on (\d+) cores, (.+), (\w+); Python [\d.]+\w*, numpy \S+, scipy \S+, "
                     r"numba \S+, sihd \S+; \d{4}-\d\d-\d\d\.$", re.M)


def _sections(text):
    """heading -> the first cells of the table rows below it (the table's header and rule left out)."""
    out, head = {}, None
    for line in text.splitlines():
        if line.startswith("#"):
            head = line
            out[head] = []
        elif line.startswith("| ") and head is not None and not line.startswith("|---"):
            out[head].append(line.split(" | ")[0][2:])
    return {h: rows[1:] for h, rows in out.items()}  # rows[0] is each table's header row


def test_the_performance_page_is_what_bench_speed_writes(tmp_path):
    quick = tmp_path / "performance.md"
    r = subprocess.run([sys.executable, str(SPEED), "--steps", "300", "--n", "3000", "--passes", "1", "--no-cold",
                        "--markdown", str(quick)], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    fresh = quick.read_text(encoding="utf-8")
    page = PAGE.read_text(encoding="utf-8")
    for text in (fresh, page):
        m = _HEADER.search(text)
        assert m, text[:400]
        assert int(m.group(1)) >= 1
        assert "load average" not in text.lower()
    # the committed page was written by the default command, with every part (the quick run skips the first use)
    assert "`python benchmarks/speed/bench_speed.py --markdown docs/performance.md`" in page
    got, want = _sections(page), _sections(fresh)
    assert [h for h in got if "First use" not in h] == list(want)
    for head, rows in want.items():
        assert got[head] == rows, head
    n_step = len(want["## `step()`: one sample per call"])
    n_process = len(want["## `process()`: a block of samples"])
    assert n_step == 13 and n_process == n_step + 2  # every scheme; and the yardstick and the floor
    assert len(got["## First use"]) == 5  # the yardstick, step(), process(), differentiate with and without parameters


def _step_and_lfilter_ratios(text):
    """The step() ratios of every scheme, and the process() ratio of each SIHD-2 row, from the page."""
    step, sihd2 = [], []
    head = None
    for line in text.splitlines():
        if line.startswith("## "):
            head = line
        cells = [c.strip() for c in line.strip("|").split("|")]
        if not line.startswith("| ") or not re.fullmatch(r"[\d.]+", cells[-1]):
            continue
        if head.startswith("## `step()`"):
            step.append(cells[-1])
        elif head.startswith("## `process()`") and cells[0].startswith("SIHD-2,"):
            sihd2.append(cells[-1])
    return step, sihd2


def test_the_readme_performance_sentence_quotes_the_page():
    page = PAGE.read_text(encoding="utf-8")
    step, sihd2 = _step_and_lfilter_ratios(page)
    assert len(step) == 13 and len(sihd2) == 2
    lo_s, hi_s = min(step, key=float), max(step, key=float)
    lo_p, hi_p = min(sihd2, key=float), max(sihd2, key=float)
    readme = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    sentences = [s for s in re.split(r"(?<=\.) ", readme) if "docs/performance.md" in s and "lfilter" in s]
    assert len(sentences) == 1, sentences
    s = sentences[0]
    assert f"{lo_p}-{hi_p} times" in s and f"{lo_s}-{hi_s} times" in s, (s, lo_p, hi_p, lo_s, hi_s)
