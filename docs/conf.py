"""Sphinx configuration of the sihd documentation.

Build: ``python -m sphinx -W --keep-going -b html docs build/docs``
(requires ``pip install ".[docs]"``). The guide is the Markdown of docs/*.md
(MyST); the API reference is generated at build time from the numpydoc
docstrings of the modules below (docs/_ext/sihd_api.py) and the command-line
reference from the command's own parser (docs/_ext/sihd_cli.py), and the table of methods
from the registry (docs/_ext/sihd_methods.py).
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "_ext"))

import sihd  # noqa: E402  (the installed package; its version is the documentation's)

project = "sihd"
author = "sihd developers"
copyright = "sihd developers"
release = sihd.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sihd_api",
    "sihd_cli",
    "sihd_abs",
    "sihd_methods",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
# data and generated files beside the pages are not pages; the include file of the API index is not one either
exclude_patterns = ["_ext", "api/generated/*.inc", "img", "bench/*.csv", "bench/*.json"]

# the modules of the API reference, in the order of its index; names each module exports
# (its __all__) are documented automatically, and so are the modules named in an __all__
sihd_api_modules = [
    "sihd",
    "sihd.space",
    "sihd.tuning",
    "sihd.tuning.criteria",
    "sihd.tuning.sensitivity",
    "sihd.offline",
    "sihd.metrics",
    "sihd.theory",
    "sihd.signals",
    "sihd.signals.rc",
    "sihd.signals.recording",
    "sihd.signals.servo",
    "sihd.signals.testsignals",
    "sihd.signals.events",
    "sihd.baselines",
    "sihd.baselines.finite_difference",
    "sihd.baselines.smooth_finite_difference",
    "sihd.baselines.polynomial_fit",
    "sihd.baselines.kalman_smooth",
    "sihd.baselines.design",
    "sihd.schemes",
    "sihd.schemes.design",
    "sihd.compat",
    "sihd.compat.pynumdiff",
    "sihd.compat.derivative",
    "sihd.batch",
    "sihd.io",
    "sihd.params_io",
    "sihd.export_c",
    "sihd.published",
    "sihd.errors",
    "sihd.kernels",
    "sihd.experiments",
    "sihd.experiments.reproduce",
    "sihd.experiments.reproduce.baseline",
    "sihd.experiments.theory",
    "sihd.experiments.bench",
    "sihd.cli",
]

# MyST: anchors for the guide's links to its own headings (e.g. tools.md#input-files)
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

# the API pages are written by sihd_api; autosummary only draws their tables
autosummary_generate = False
autodoc_member_order = "bysource"
autodoc_default_options = {"exclude-members": "__init__, __new__"}
autodoc_typehints = "none"  # the numpydoc Parameters sections state types, shapes and units
numpydoc_show_class_members = False  # autodoc's :members: lists them
numpydoc_attributes_as_param_list = True

html_theme = "alabaster"
html_title = f"sihd {release}"
html_static_path = []
html_theme_options = {"description": "Online, causal differentiators of noisy sampled signals", "page_width": "1100px"}
