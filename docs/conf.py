"""Sphinx configuration of the snnctl documentation site (``make docs``: warnings are errors).

API pages come from the docstrings (autodoc + autosummary, numpydoc format); the gallery is built by
sphinx-gallery from ``examples/`` (each script runs and its figures are shown); the Markdown pages (model,
motion, studio, graph schema, grammar) are read by MyST.
"""

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "examples"))  # the gallery's `from _out import out_dir`

import snnctl  # noqa: E402

project = "snnctl"
author = "snnctl developers"
copyright = "2026, snnctl developers"
release = version = snnctl.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "matplotlib.sphinxext.plot_directive",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "gallery/*.ipynb", "**.ipynb_checkpoints", "gallery/*.py", "gallery/*.md5",
                    "gallery/*.json", "gallery/*.zip", "sg_execution_times.rst"]
templates_path = ["_templates"]

html_theme = "pydata_sphinx_theme"
html_title = f"snnctl {release}"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
html_static_path = []

# API reference from the docstrings
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks = set()
numpydoc_xref_param_type = False

myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

# The gallery: every example runs; the figures it draws are shown under its code.
os.environ.setdefault("SNNCTL_EXAMPLES_OUT", str(ROOT / "docs" / "_build" / "examples-out"))
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "gallery",
    "filename_pattern": r"/\d\d_",
    "ignore_pattern": r"_out\.py",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "within_subsection_order": "FileNameSortKey",
    "default_thumb_file": None,
    "reset_modules": ("matplotlib",),
    "image_scrapers": ("matplotlib",),
    "capture_repr": (),
}
suppress_warnings = ["config.cache"]

# The tutorial's figures: drawn by its snippets at build time.
plot_include_source = True
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 100)]
plot_rcparams = {"figure.dpi": 100}
