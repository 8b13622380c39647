"""Sphinx configuration of the documentation site (``sphinx-build -W -b html docs docs/_build/html``).

The pages under ``docs/generated/`` (env ids, tasks, the studies' results, the API reference) are written at every
build by :func:`ropesway_gym.experiments.catalog.write_pages` from the registry, the docstrings and
``baselines/results``; the other pages are written by hand.
"""

from pathlib import Path

import ropesway_gym
from ropesway_gym.experiments.catalog import write_pages

HERE = Path(__file__).resolve().parent
write_pages(HERE / "generated")

project = "ropesway_gym"
author = "the ropesway_gym developers"
copyright = "2026, the ropesway_gym developers"
release = version = ropesway_gym.__version__

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax"]
source_suffix = {".md": "markdown"}
myst_enable_extensions = ["colon_fence", "dollarmath"]
myst_heading_anchors = 3
exclude_patterns = ["_build", "README.md"]
root_doc = "index"

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"undoc-members": False}
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True  # a dataclass's "Attributes:" as fields of its class, not a second description of each
autodoc_inherit_docstrings = False  # Gymnasium's and SB3's docstrings are theirs, in their own markup
# The reports of baselines/results are generated Markdown that start their sections at any level; MyST's note that a
# heading skips a level is about the reports' style, not about a broken page.
suppress_warnings = ["myst.header"]

html_theme = "furo"
html_title = f"ropesway_gym {release}"
html_static_path = ["_static"]


def _markdown_docstring(app, what, name, obj, options, lines):  # type: ignore[no-untyped-def]
    """``RopeSwayEnv``'s docstring is Markdown, as Gymnasium's env docstrings are: the API page gives its first line
    and links to the page that renders the whole of it (``generated/envs/RopeSwayEnv.md``)."""
    if any(line.startswith("## ") for line in lines):
        lines[:] = [lines[0], "", "The full docstring, written in Markdown: :doc:`/generated/envs/docstring`."]


def setup(app):  # type: ignore[no-untyped-def]
    app.connect("autodoc-process-docstring", _markdown_docstring)
