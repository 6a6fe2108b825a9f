"""Make a page of the site from a Jupyter notebook, run at build time, without another dependency.

The notebook is stored without outputs (``examples/tutorial.ipynb``); its page is the
stub ``docs/tutorial.md``, whose text this extension replaces, on Sphinx's ``source-read``,
with the notebook as MyST Markdown: the Markdown cells as they are, the code cells as
Python blocks, each followed by its outputs (text as text blocks, HTML and PNG images
inline). The notebook is run with ``nbclient`` (installed with nbmake) in a temporary
folder; a cell that fails fails the build. ``SANDSPIN_DOCS_NO_EXECUTE=1`` shows the
code without running it.

Configuration (``conf.py``): ``notebook_pages = {"tutorial": "../examples/tutorial.ipynb"}``
(docname -> notebook, relative to the configuration directory) and
``notebook_timeout`` (seconds a cell may take).
"""

import os
import tempfile
from pathlib import Path

from sphinx.util import logging

logger = logging.getLogger(__name__)


def _fence(text, info="", minimum=3):
    """``text`` in a backtick fence longer than any backtick run inside it."""
    longest, run = 0, 0
    for ch in text:
        run = run + 1 if ch == "`" else 0
        longest = max(longest, run)
    ticks = "`" * max(minimum, longest + 1)
    return f"{ticks}{info}\n{text.rstrip()}\n{ticks}\n"


def _outputs(outputs):
    parts = []
    for out in outputs:
        kind = out.get("output_type")
        if kind == "stream":
            parts.append(_fence(out["text"], "{code-block} text"))
        elif kind in ("execute_result", "display_data"):
            data = out.get("data", {})
            if "image/png" in data:
                png = data["image/png"].replace("\n", "")
                parts.append(_fence(f'<img alt="output" src="data:image/png;base64,{png}"/>', "{raw} html"))
            elif "text/html" in data:
                parts.append(_fence(f'<div class="notebook-output">{data["text/html"]}</div>', "{raw} html"))
            elif "text/plain" in data:
                parts.append(_fence(data["text/plain"], "{code-block} text"))
        elif kind == "error":
            parts.append(_fence("\n".join(out.get("traceback", [])), "{code-block} text"))
    return parts


def notebook_to_myst(nb):
    """The cells of notebook ``nb`` as one MyST Markdown text."""
    parts = []
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            parts.append(cell.source.rstrip() + "\n")
        elif cell.cell_type == "code" and cell.source.strip():
            parts.append(_fence(cell.source, "{code-block} python"))
            parts.extend(_outputs(cell.get("outputs", [])))
    return "\n".join(parts)


def _execute(nb, timeout):
    from nbclient import NotebookClient

    with tempfile.TemporaryDirectory() as folder:
        env = {"MPLBACKEND": "module://matplotlib_inline.backend_inline"}
        old = {k: os.environ.get(k) for k in env}
        os.environ.update(env)
        try:
            NotebookClient(
                nb,
                timeout=timeout,
                kernel_name="python3",
                resources={"metadata": {"path": folder}},
                extra_arguments=["--log-level=ERROR"],  # not the kernel's notice about TCP on localhost
            ).execute()
        finally:
            for k, v in old.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
    return nb


def _source_read(app, docname, source):
    pages = app.config.notebook_pages
    if docname not in pages:
        return
    import nbformat

    path = (Path(app.confdir) / pages[docname]).resolve()
    app.env.note_dependency(str(path))
    nb = nbformat.read(path, as_version=4)
    if os.environ.get("SANDSPIN_DOCS_NO_EXECUTE") != "1":
        logger.info(f"running {path.name} for page {docname!r}")
        nb = _execute(nb, app.config.notebook_timeout)
    download = os.path.relpath(path, Path(app.srcdir) / os.path.dirname(docname)).replace(os.sep, "/")
    link = f"{{download}}`{path.name} <{download}>`"
    note = f"\n:::{{note}}\nThis page is the notebook {link}, run when the site was built.\n:::\n"
    text = notebook_to_myst(nb)
    first, _, rest = text.partition("\n")  # the note goes under the notebook's title
    source[0] = f"{first}\n{note}{rest}" if first.startswith("# ") else note + text


def setup(app):
    app.add_config_value("notebook_pages", {}, "env")
    app.add_config_value("notebook_timeout", 600, "env")
    app.connect("source-read", _source_read)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
