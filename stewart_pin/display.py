"""HTML tables for notebooks (the ``_repr_html_`` of the package's objects): escaped text, no styling library."""

from __future__ import annotations

from collections.abc import Sequence
from html import escape

__all__ = ["html_table"]


def html_table(caption: str, header: Sequence[str], rows: Sequence[Sequence[object]], notes: Sequence[str] = ()) -> str:
    """A ``<table>`` with a caption, a header row, the rows (each cell's text escaped) and footnotes."""
    head = "".join(f"<th>{escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    foot = "".join(f"<p><small>{escape(n)}</small></p>" for n in notes)
    return (
        f'<div class="stewart-pin"><table><caption style="text-align:left">{escape(caption)}</caption>'
        f"<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>{foot}</div>"
    )
