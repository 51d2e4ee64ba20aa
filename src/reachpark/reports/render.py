"""Rendering: the report's sections to ``index.html`` and ``summary.md`` with Jinja2.

The templates and the stylesheet are package data (``reachpark/templates``):
``report.html`` (the page; the stylesheet ``report.css`` is inlined, so the report is
one offline HTML file plus its figures), ``macros.html`` (cell, table, figure and the
one section macro), ``prose.html`` (the report's text) and ``summary.md``. HTML
templates autoescape every value; a section's ``intro`` and ``notes`` are HTML
fragments and the only markup inserted as is.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import jinja2
from markupsafe import Markup

from reachpark.reports.table import markdown_text, to_markdown

if TYPE_CHECKING:
    from reachpark.reports.section import Section

__all__ = ["environment", "prose", "prose_text", "render_html", "render_markdown"]


@functools.cache
def environment() -> jinja2.Environment:
    """The Jinja2 environment of the report templates (autoescaping ``*.html``)."""
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("reachpark", "templates"),
        autoescape=jinja2.select_autoescape(("html",), default_for_string=True),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.filters["markdown"] = to_markdown
    env.filters["md"] = markdown_text
    return env


def prose(name: str, *args: Any, **kwargs: Any) -> Markup:
    """A paragraph of the report's text: macro ``name`` of ``prose.html`` (its
    arguments escaped).

    Examples
    --------
    >>> str(prose("results_runs", 3, 4)).startswith('<p class="small">3 of 4 runs')
    True
    """
    module = environment().get_template("prose.html").module
    return Markup(str(getattr(module, name)(*args, **kwargs)).strip())


def prose_text(name: str, *args: Any, **kwargs: Any) -> str:
    """A note of ``prose.html`` as plain text on one line (tables' notes, headings)."""
    return " ".join(prose(name, *args, **kwargs).striptags().split())


def render_html(
    title: str, intro: str, sections: Sequence[Section], info: Mapping[str, Any]
) -> str:
    """``index.html``: title, intro (an HTML fragment), navigation and the sections."""
    tmpl = environment().get_template("report.html")
    return tmpl.render(title=title, intro=intro, sections=sections, info=info)


def render_markdown(title: str, sections: Sequence[Section], info: Mapping[str, Any]) -> str:
    """``summary.md``: the meta items, each section's tables and figure links."""
    text = (
        environment().get_template("summary.md").render(title=title, sections=sections, info=info)
    )
    return text.rstrip() + "\n"
