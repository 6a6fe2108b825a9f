"""Sphinx configuration of the sandspin documentation site.

Build from the repository root (docs/build.sh does, and runs the tutorial notebook too)::

    sphinx-build -W -b html docs docs/_build/html

Nothing is fetched at build time: intersphinx is off, the theme's assets are bundled.
"""

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))  # the package from this checkout, even where it is not installed
sys.path.insert(0, str(HERE / "_ext"))  # notebook_page (the tutorial as a page), reexports (links)

os.environ.setdefault("MPLBACKEND", "Agg")  # the gallery draws without a display

import sandspin  # noqa: E402

project = "sandspin"
author = "sandspin developers"
copyright = "sandspin developers"  # noqa: A001
version = release = sandspin.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "notebook_page",
    "reexports",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
templates_path = ["_templates"]
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**.ipynb_checkpoints", "build.sh"]

# No network at build time: no intersphinx mapping at all (sphinx.ext.intersphinx is not loaded).

# -- MyST: the Markdown pages under docs/ are used as they are --------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3  # "[text](page.md#a-heading)" links resolve to headings down to ###

# -- API reference: autosummary pages from the numpydoc docstrings -----------------------------------
autosummary_generate = True
autosummary_imported_members = False  # each object once, on the page of the module that defines it
autosummary_ignore_module_all = True
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc "Parameters" sections say the types
numpydoc_show_class_members = False  # the class template lists members itself (no duplicate tables)
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# -- sphinx-gallery: examples/gallery/plot_*.py, run at build time -----------------------------------
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples" / "gallery"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "show_memory": False,
    "min_reported_time": 1,
}

# -- The tutorial: examples/tutorial.ipynb, run at build time, is the page "tutorial" ----------------
notebook_pages = {"tutorial": "../examples/tutorial.ipynb"}
notebook_timeout = 300

# -- HTML -----------------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"sandspin {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 4,
    "navbar_align": "left",
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version", "theme-version"],
}
html_sidebars = {"index": [], "tutorial": [], "guide": []}  # pages without a section to navigate
html_static_path = []
html_show_sourcelink = False
