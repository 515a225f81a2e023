"""The reference manual's Sphinx configuration (``make docs``: HTML in build/docs, warnings as errors).

The pages are the guides in this folder (Markdown, read by myst-parser) and the reference pages under
``reference/``, whose entries autodoc takes from the docstrings of every name bprog and koala export.
"""

from importlib.metadata import version as _installed

project = "bprog"
release = version = _installed("bprog")
extensions = ["sphinx.ext.autodoc", "myst_parser"]  # the docstrings use field lists (:param x:), no napoleon
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "notebooks"]
# The guides link to each other's sections by heading (security.md#limits): anchors for levels 1 to 3.
myst_heading_anchors = 3
autodoc_member_order = "bysource"
autodoc_typehints = "description"
html_theme = "alabaster"
html_static_path: list[str] = []
# Every cross-reference is checked (nitpicky), but for those it cannot resolve by design: other libraries' names
# (no inventory is fetched: the build reads no network) and bprog's or koala's internal modules and names, which
# the docstrings name for a reader of the source and the reference does not list.
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|pathlib|os|collections\.abc|typing|argparse|io|abc)\..*"),
    # internal names the signatures show unqualified (type aliases, the classes of parameters)
    (r"py:class", r"(DataLike|SourceLayout|TermLearning|Value|Path|Simulator|TextFiles|TextSink)"),
    (r"py:.*", r"(bprog|koala)\..*"),
]
autoclass_content = "both"  # a class's docstring, then its __init__'s (the parameters, where the class has them)
