"""Sphinx configuration of the ringvesicle site (issue 28, part 5).

Build (from the repository root; the gallery's examples are executed, about a minute):

    python -m pip install -e ".[docs]"
    python -m sphinx -W -b html docs docs/_build/html

``-D plot_gallery=0`` builds without executing the examples (what the default test
does: ``tests/test_docs.py``; the examples run in ``tests/test_examples.py``).
"""

import os
import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from numerics.support.version import __version__  # noqa: E402

project = "ringvesicle"
author = "the ringvesicle developers"
release = version = __version__

extensions = [
    "myst_parser",  # the Markdown pages (README, the guide, the topic notes)
    "sphinx.ext.autodoc",  # the API reference from the docstrings ...
    "numpydoc",  # ... written in numpydoc style
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",  # examples/ as a gallery, executed when the site builds
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]
# Links the Markdown makes to files of the repository outside the site (they work on a
# repository browser; in the site the README is the front page and the CHANGELOG a
# page of its own): shown as their text, not warned about.  Any other broken link is an
# error under -W.
nitpick_ignore_regex = [("myst", r"(.*/)?(README|CHANGELOG)(\.md)?"), ("myst", r"examples/")]
myst_heading_anchors = 3  # "#what-the-numbers-mean" links in the Markdown resolve
myst_enable_extensions = ["dollarmath"]
numpydoc_show_class_members = False
numpydoc_validation_checks = set()  # the docstrings are reviewed by hand, not linted here
autodoc_typehints = "none"
autodoc_member_order = "bysource"
# the gallery's configuration holds a function (the examples' arguments): Sphinx says it
# cannot cache it, which only means a rebuild re-reads the gallery
suppress_warnings = ["config.cache"]
html_theme = "alabaster"
html_static_path = []
html_title = f"ringvesicle {release}"

# The gallery: each example runs with its output (and the package's cache) in a
# temporary folder, never in the source tree.  branch_diagram.py traces and refines a
# curve (minutes): shown, not executed.
_OUT = pathlib.Path(tempfile.mkdtemp(prefix="ringvesicle-gallery-"))
os.environ.setdefault("RINGVESICLE_CACHE", str(_OUT / "cache"))


def _example_argv(gallery_conf, script_vars):
    return ["--out", str(_OUT / pathlib.Path(script_vars["src_file"]).stem)]


sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/(one_shape|sweep_plot|asymptotic_vs_numeric)\.py$",
    "ignore_pattern": r"__init__\.py",
    "reset_argv": _example_argv,
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
}


# The README's links to repository files that are pages of the site under other names:
# CHANGELOG.md is the page "changelog", examples/ the gallery.  MyST leaves them as
# local anchors ("#CHANGELOG.md"); point them at the pages.
SITE_PAGES = {"CHANGELOG.md": "changelog", "examples/": "auto_examples/index"}


def _site_links(app, doctree, docname):
    from docutils import nodes

    for node in doctree.findall(nodes.reference):
        target = node.get("refuri") or node.get("refid") or ""
        target = target.lstrip("#")
        for name, page in SITE_PAGES.items():
            if target == name or target.endswith("/" + name):
                node.attributes.pop("refid", None)
                node["refuri"] = app.builder.get_relative_uri(docname, page)


def setup(app):
    app.connect("doctree-resolved", _site_links)
