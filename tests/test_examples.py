"""The examples run as the README says, and print what it states."""

import os
import re
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir)


def test_quickstart_runs_and_its_figure_is_the_readme_one():
    r = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "quickstart.py")], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    m = re.search(r"RMS error of dy/dt on the second half: ([0-9.]+) unit/s \(true derivative RMS ([0-9.]+); "
                  r"np.gradient ([0-9.]+)\)", r.stdout)
    assert m, r.stdout
    err, rms, grad = (float(v) for v in m.groups())
    paper = float(r.stdout.split("not this signal): ")[1].split()[0])
    assert err < 0.1 * paper and err < 0.1 * grad  # tuning on the signal pays
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as fh:
        readme = " ".join(fh.read().split())
    # the figures the README states are the ones the example prints
    assert (f"{err:.2f} unit/s against a true derivative of RMS {rms:.1f} (`np.gradient`: {grad:.1f}; "
            f"the paper's h1 parameters, tuned for its RC circuit and not for this signal: {paper:.1f})") in readme
