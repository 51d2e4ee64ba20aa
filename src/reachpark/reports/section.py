"""The report's building blocks: a :class:`Section` (title, intro, tables, figures,
subsections) and a :class:`Figure`; :mod:`reachpark.reports.sections` builds the
built-in ones, :mod:`reachpark.reports.render` renders them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from markupsafe import Markup

from reachpark.errors import ConfigError
from reachpark.reports.entries import (
    slug,
)
from reachpark.reports.table import Table

__all__ = ["Figure", "Section", "as_figure"]


@dataclass(frozen=True)
class Figure:
    """An image of the report.

    Attributes
    ----------
    src : str
        Path relative to the report directory.
    caption : str
        Plain text (escaped), or :class:`markupsafe.Markup` for emphasis (build it with
        ``Markup("<b>{}</b>").format(name)``, which escapes ``name``).
    """

    src: str
    caption: str = ""

    @property
    def text(self) -> str:
        """The caption as plain text (alt text, Markdown)."""
        if isinstance(self.caption, Markup):
            return " ".join(self.caption.striptags().split())
        return str(self.caption)

    @property
    def alt(self) -> str:
        """Alternative text of the image."""
        return self.text


def as_figure(item: Figure | str | Sequence[str]) -> Figure:
    """A :class:`Figure` from a path or a ``(path, caption)`` pair."""
    if isinstance(item, Figure):
        return item
    if isinstance(item, str):
        return Figure(item)
    src, caption = item
    return Figure(str(src), caption)


@dataclass
class Section:
    """A section of the report.

    Attributes
    ----------
    title : str
        Heading (plain text; escaped).
    intro : str
        An HTML fragment under the heading (trusted: inserted as is; must not reference
        external resources). Built-in sections take it from ``templates/prose.html``.
    figures : sequence
        :class:`Figure` objects, paths relative to the report directory, or
        ``(path, caption)`` pairs; shown after the tables.
    anchor : str, optional
        ``id`` of the section (default: from the title).
    tables : sequence of Table
        Shown after the intro; those with ``in_summary`` also in ``summary.md``.
    columns : {1, 2, 3}
        Figures per row.
    subsections : sequence of Section
        Rendered after the figures, one heading level down.
    notes : str
        An HTML fragment at the end (trusted).
    """

    title: str
    intro: str = ""
    figures: Sequence[Figure | str | Sequence[str]] = ()
    anchor: str | None = None
    tables: Sequence[Table] = ()
    columns: int = 1
    subsections: Sequence[Section] = ()
    notes: str = ""

    def __post_init__(self) -> None:
        self.figures = tuple(as_figure(f) for f in self.figures)
        self.tables = tuple(self.tables)
        self.subsections = tuple(self.subsections)
        self.anchor = self.anchor or slug(self.title.lower())
        if self.columns not in (1, 2, 3):
            raise ConfigError(f"Section.columns = {self.columns!r}: expected 1, 2 or 3")

    @property
    def all_tables(self) -> list[Table]:
        """The section's tables and those of its subsections."""
        return [*self.tables, *(t for s in self.subsections for t in s.all_tables)]

    @property
    def all_figures(self) -> list[Figure]:
        """The section's figures and those of its subsections."""
        return [*self.figures, *(f for s in self.subsections for f in s.all_figures)]

    @property
    def html_only(self) -> bool:
        """Nothing of it goes to ``summary.md`` (no summary table, no figure)."""
        return not self.all_figures and not any(t.in_summary for t in self.all_tables)
