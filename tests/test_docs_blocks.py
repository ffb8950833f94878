"""Every code block of the README and of docs/*.md is run, or says why not.

The rules a page follows, checked here:

- every fenced block names its language (```python, ```sh, ```text, ```toml, ```c...);
  a shell command is never an indented block (it would escape these checks);
- the ```python blocks of a page run in order, in one namespace, in a temporary
  working directory; names the reader supplies (a folder of their files, their
  array) are declared by ``<!-- given: NAME, NAME -->`` before the block, and the
  test supplies them (:data:`GIVEN`);
- each ```sh block carries, on the line before it, either ``<!-- run -->`` (its
  commands are run as shown, in a temporary directory), ``<!-- run: COMMAND -->``
  (the quick form COMMAND is run instead) or ``<!-- not run: WHY -->``;
- a block after a run block marked ``<!-- output -->`` is what the commands print
  (standard output and error, in order): it must be that, line for line (``...``
  stands for any text; a duration ``1.62 s)`` for any duration, and with a quick
  form every number is left open); a block marked ``<!-- file NAME -->`` is the
  file NAME the commands wrote, byte for byte;
- every ``key=value`` a run prints, for a key of a parameter file (``*.toml``)
  it wrote, is that file's value to the digits printed.

A block that needs the servo recordings (it names ``$SIHD_SERVO_DIR``) is
skipped when they are absent, with the reason the loader gives.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from sihd.signals import servo

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SHELL = {"sh", "bash", "shell", "console"}
#: languages a block may name; the ones not in SHELL or python are shown, not run
LANGUAGES = SHELL | {"python", "text", "toml", "c", "json", "csv"}

_FENCE = re.compile(r"^( *)```(\S*)(?:\s.*)?$")  # the language, then (for a directive) its argument
_MARKER = re.compile(r"^\s*<!--\s*(not run|run|output|file|given)\s*(?::\s*(.*?)|\s+(\S.*?))?\s*-->\s*$")


@dataclass
class Block:
    page: Path
    line: int  # 1-based line of the opening fence
    lang: str
    text: str
    marker: str | None = None  # "run", "not run", "output", "file", "given"
    arg: str = ""
    shown: list = field(default_factory=list)  # the output/file blocks after a run block

    def where(self):
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def blocks(page: Path) -> list[Block]:
    """The fenced blocks of ``page``, each with the marker on the line before its fence."""
    lines = page.read_text(encoding="utf-8").split("\n")
    out, i = [], 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, lang = len(m.group(1)), m.group(2)
        j = i + 1
        while j < len(lines) and not re.match(r"^ {%d}```\s*$" % indent, lines[j]):
            j += 1
        assert j < len(lines), f"{page.name}:{i + 1}: a code fence is never closed"
        # a block inside a list item is indented with its fence
        body = "\n".join(ln[indent:] if not indent or ln[:indent].isspace() else ln.lstrip() for ln in lines[i + 1:j])
        b = Block(page, i + 1, lang, body + "\n")
        mk = _MARKER.match(lines[i - 1]) if i > 0 else None
        if mk:
            b.marker, b.arg = mk.group(1), (mk.group(2) or mk.group(3) or "").strip()
        out.append(b)
        i = j + 1
    # output and file blocks belong to the run block before them
    last_run = None
    for b in out:
        if b.marker == "run":
            last_run = b
        elif b.marker in ("output", "file"):
            assert last_run is not None, f"{b.where()}: an {b.marker} block with no run block before it"
            last_run.shown.append(b)
    return out


ALL = {p: blocks(p) for p in PAGES}

_INDENTED_COMMAND = re.compile(r"^ {4,}(\$ |sihd |python |pytest |pip |mkdir |for \w+ in )")


def _directive(b: Block) -> bool:
    """A MyST directive of the documentation site (```{toctree}...): not a code block."""
    return b.lang.startswith("{") and b.lang.strip("{}") not in ("code", "code-block", "code-cell", "sourcecode")


def test_every_block_names_its_language_and_no_command_is_indented():
    bad = [f"{b.where()}: ```{b.lang}" for bs in ALL.values() for b in bs
           if b.lang not in LANGUAGES and not _directive(b)]
    assert bad == []
    indented = []
    for page in PAGES:
        lines = page.read_text(encoding="utf-8").split("\n")
        fenced = set()
        for b in ALL[page]:
            fenced.update(range(b.line, b.line + b.text.count("\n") + 1))
        for k, ln in enumerate(lines):
            if k + 1 not in fenced and _INDENTED_COMMAND.match(ln) and k > 0 and not lines[k - 1].strip():
                indented.append(f"{page.relative_to(ROOT)}:{k + 1}: {ln.strip()[:60]}")
    assert indented == []
    assert sum(len(bs) for bs in ALL.values()) > 30  # the pages were read


def test_every_shell_block_is_run_or_says_why_not():
    unmarked, vague = [], []
    for bs in ALL.values():
        for b in bs:
            if b.lang in SHELL and b.marker not in ("run", "not run"):
                unmarked.append(b.where())
            if b.marker == "not run" and len(b.arg.split()) < 3:
                vague.append(f"{b.where()}: {b.arg!r}")  # a reason is a phrase, not a word
    assert unmarked == []
    assert vague == []


def test_the_counts_of_blocks_run_and_not_run():
    """The counts, so that a block that silently stops being run (or a page that loses its blocks) shows."""
    count = {}
    for bs in ALL.values():
        for b in bs:
            if _directive(b):
                continue
            kind = "python" if b.lang == "python" else "shell" if b.lang in SHELL else "shown"
            if kind == "shown":
                key = (kind, "-")
            elif b.marker == "not run":
                key = (kind, "not run")
            else:  # a python block runs unless marked; a shell block runs only when marked so
                key = (kind, "run" if kind == "python" or b.marker == "run" else "unmarked")
            count[key] = count.get(key, 0) + 1
    assert count == EXPECTED_COUNTS


#: (kind, run or not) -> blocks, over README.md and docs/*.md
EXPECTED_COUNTS = {("python", "run"): 7, ("python", "not run"): 3, ("shell", "run"): 7,
                   ("shell", "not run"): 12, ("shown", "-"): 16}


# --------------------------------------------------------------------------- python blocks
def _servo_needed():
    if not servo.servo_available():
        pytest.skip(servo.absent_reason())


def _given_logs(tmp):
    """A folder of four CSV logs (columns t, y) of different lengths."""
    from sihd.io import write_table

    logs = tmp / "logs"
    logs.mkdir()
    rng = np.random.default_rng(0)
    for i, n in enumerate((300, 1000, 50, 777)):
        t = np.arange(n) * 1e-3
        write_table(str(logs / f"run{i}.csv"), {"t": t, "y": np.sin(5 * t + i) + 1e-3 * rng.standard_normal(n)})
    return str(logs)


def _given_y_all(tmp):
    """An array (time, channels): 60 000 samples of 37 noisy sines, three chunks along each axis on the page."""
    n, m = 60_000, 37
    t = np.arange(n) * 1e-3
    return np.sin(np.outer(t, 1 + np.arange(m) / 5)) + 1e-2 * np.random.default_rng(1).standard_normal((n, m))


#: the names a page may declare as given by the reader, and how the test makes them
GIVEN = {"LOGS": _given_logs, "y_all": _given_y_all}

PY_PAGES = [p for p in PAGES if any(b.lang == "python" and b.marker != "not run" for b in ALL[p])]


@pytest.mark.parametrize("page", PY_PAGES, ids=[p.name for p in PY_PAGES])
def test_python_blocks_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ns = {"__name__": "__docs__"}
    ran = 0
    for b in ALL[page]:
        if b.lang != "python" or b.marker == "not run":
            continue
        if b.marker == "given":
            names = [n.strip() for n in b.arg.split(",") if n.strip()]
            assert names and all(n in GIVEN for n in names), f"{b.where()}: given names {names}, known {sorted(GIVEN)}"
            for n in names:
                ns[n] = GIVEN[n](tmp_path)
        else:
            assert b.marker is None, f"{b.where()}: marker {b.marker!r} on a python block"
        if "load_servo_experiments" in b.text or "SIHD_SERVO_DIR" in b.text:
            _servo_needed()  # a block on the servo recordings, which the reader may not have
        if "dask" in b.text:
            pytest.importorskip("dask")
            import dask

            # the recipe is the same on any scheduler; threads keep the test short
            with dask.config.set(scheduler="threads"):
                exec(compile(b.text, b.where(), "exec"), ns)
        else:
            exec(compile(b.text, b.where(), "exec"), ns)
        ran += 1
    assert ran == sum(1 for b in ALL[page] if b.lang == "python" and b.marker != "not run") > 0


# --------------------------------------------------------------------------- shell blocks
RUN = [b for bs in ALL.values() for b in bs if b.lang in SHELL and b.marker == "run"]


def _commands(b: Block) -> str:
    """The block's script: ``$ `` prompts dropped, continuation lines kept, comments kept."""
    return "\n".join(ln[2:] if ln.startswith("$ ") else ln for ln in b.text.split("\n"))


def _pattern(shown: str, quick: bool) -> re.Pattern:
    """A shown output line as a pattern: ``...`` any text; a duration before ``)`` any; with a quick form any number."""
    parts = re.split(r"(\.\.\.|\d+(?:\.\d+)? s\)|[-+]?\d[\d.]*(?:e[-+]?\d+)?)", shown)
    rx = []
    for k, part in enumerate(parts):
        if k % 2 == 0:
            rx.append(re.escape(part))
        elif part == "...":
            rx.append(".*?")
        elif part.endswith(" s)"):
            rx.append(r"\d+(?:\.\d+)? s\)")
        else:
            rx.append(r"[-+]?\d[\d.]*(?:e[-+]?\d+)?" if quick else re.escape(part))
    return re.compile("".join(rx) + r"\Z")


#: the line the command line prints while a kernel loop compiles (sihd.cli, logger sihd.kernels)
_COMPILE_NOTICE = re.compile(r"^sihd: compiling the .+ \(first use after installation; numba caches it\)$")


def _printed_pairs(text: str):
    for m in re.finditer(r"\b([a-z_][a-z0-9_]*)\s?=\s?([-+]?\d[\d.]*(?:e[-+]?\d+)?)\b", text):
        yield m.group(1), m.group(2)


@pytest.mark.parametrize("b", RUN, ids=[b.where() for b in RUN])
def test_shell_blocks_run(b, tmp_path):
    script = b.arg or _commands(b)
    env = dict(os.environ)
    if "SIHD_SERVO_DIR" in script:
        _servo_needed()
        env["SIHD_SERVO_DIR"] = str(Path(env["SIHD_SERVO_DIR"]).resolve())
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    env.setdefault("NUMBA_NUM_THREADS", "2")
    before = set(tmp_path.iterdir())
    r = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", script], cwd=tmp_path, env=env,
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    out = r.stdout
    assert r.returncode == 0, f"{b.where()}: exit {r.returncode}\n{out}"
    # what the page shows stands for any folder: the servo's and the working directory
    if env.get("SIHD_SERVO_DIR"):
        out = out.replace(env["SIHD_SERVO_DIR"], "$SIHD_SERVO_DIR")
    out = out.replace(str(tmp_path) + os.sep, "")
    got = out.rstrip("\n").split("\n") if out.strip() else []
    # the notice a command prints while numba compiles a loop for the first time depends on what ran
    # before on this machine (the cache), not on the command: the pages show a run with a warm cache
    got = [g for g in got if not _COMPILE_NOTICE.match(g)]
    compared = 0
    for s in b.shown:
        if s.marker == "output":
            want = s.text.rstrip("\n").split("\n")
            assert len(got) == len(want), f"{s.where()}: the page shows {len(want)} lines, the run printed\n{out}"
            for w, g in zip(want, got):
                assert _pattern(w, quick=bool(b.arg)).match(g), f"{s.where()}: shown {w!r}\nprinted {g!r}"
            compared += 1
        else:
            written = (tmp_path / s.arg).read_text(encoding="utf-8")
            assert written == s.text, f"{s.where()}: {s.arg} as written:\n{written}"
            compared += 1
    # the figures printed are those written: key=value pairs against the parameter files of the run
    checked = 0
    for f in set(tmp_path.rglob("*.toml")) - before:
        params = tomllib.loads(f.read_text(encoding="utf-8")).get("params", {})
        for key, text in _printed_pairs(r.stdout):
            if key in params and not isinstance(params[key], bool):
                digits = len(re.sub(r"e.*|[-+.]", "", text).lstrip("0")) or 1
                # printed to `digits` significant figures: off by at most half a unit of the last one
                tol = 0.5 * 10.0 ** (math.floor(math.log10(abs(params[key]))) - digits + 1) if params[key] else 0.0
                assert abs(float(text) - params[key]) <= tol * (1 + 1e-9), f"{b.where()}: {key}={text} vs {params[key]}"
                checked += 1
    assert compared == len(b.shown)
    assert compared + checked > 0 or not b.shown  # a block with shown output compared something
