"""HTML tables for a notebook's rich display (the ``_repr_html_`` of parameters and schedules).

Every cell is escaped: a schedule's name or a material's is the user's text.

Examples
--------
>>> table("a <b> caption", ["name", "value"], [["alpha", 45.0]])[:45]
'<table><caption>a &lt;b&gt; caption</caption>'
"""

import html


def _cell(value):
    return html.escape("—" if value is None else str(value))


def table(caption, header, rows):
    """An HTML table with ``caption``, the column names ``header`` and the ``rows`` (sequences of values)."""
    head = "".join(f"<th>{_cell(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{_cell(v)}</td>" for v in row) + "</tr>" for row in rows)
    return f"<table><caption>{_cell(caption)}</caption><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
