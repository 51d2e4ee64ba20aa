"""The report's table model: built once, rendered to HTML (a template) and Markdown.

A :class:`Table` holds text only: every cell is a :class:`Cell` (text plus optional
link, emphasis and CSS class), never markup, so the HTML template escapes all of it and
:func:`to_markdown` escapes what Markdown would interpret. Numbers are formatted here,
once, with :func:`format_value`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "Cell",
    "Table",
    "format_parameter",
    "format_ratio",
    "format_value",
    "markdown_text",
    "to_markdown",
]

#: Shown for a value that is missing or not finite.
MISSING = "–"


@dataclass(frozen=True)
class Cell:
    """One table cell (or column header).

    Attributes
    ----------
    text : str
        Plain text (escaped on output).
    href : str, optional
        Link target, relative to the report directory.
    cls : str
        CSS class of the cell's text (``"ok"``, ``"fail"``).
    strong, code : bool
        Bold text; monospaced text (parameter names).
    """

    text: str
    href: str | None = None
    cls: str = ""
    strong: bool = False
    code: bool = False


def _cell(value: Cell | str) -> Cell:
    return value if isinstance(value, Cell) else Cell(str(value))


@dataclass(frozen=True)
class Table:
    """A table of the report.

    Attributes
    ----------
    columns : sequence of Cell or str
        Column headers.
    rows : sequence of sequences of Cell or str
        Rows, each as long as ``columns``.
    left : int
        Leading columns aligned left (names, status); the others (numbers) right.
    notes : sequence of str
        Plain-text lines under the table (in HTML and Markdown).
    row_classes : sequence of str
        CSS class per row (``""`` for none), in the HTML only.
    title : str
        Heading above the table (plain text).
    collapsed : bool or None
        None: always shown; otherwise inside a ``<details>`` element titled ``title``,
        closed when True.
    in_summary : bool
        Also in ``summary.md`` (parameter tables are left to the HTML).
    css_class : str
        CSS class of the ``<table>`` element.

    Examples
    --------
    >>> t = Table(["run", "RMSE [m]"], [["a|b", format_value(0.012345)]])
    >>> print(to_markdown(t))
    | run | RMSE [m] |
    |:---|---:|
    | a\\|b | 0.0123 |
    """

    columns: Sequence[Cell | str]
    rows: Sequence[Sequence[Cell | str]]
    left: int = 1
    notes: Sequence[str] = ()
    row_classes: Sequence[str] = ()
    title: str = ""
    collapsed: bool | None = None
    in_summary: bool = True
    css_class: str = ""
    header: tuple[Cell, ...] = field(init=False, repr=False)
    body: tuple[tuple[Cell, ...], ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n = len(self.columns)
        for i, row in enumerate(self.rows):
            if len(row) != n:
                raise ValueError(f"rows[{i}]: {len(row)} cells, expected {n} (the columns)")
        object.__setattr__(self, "header", tuple(_cell(c) for c in self.columns))
        object.__setattr__(self, "body", tuple(tuple(_cell(c) for c in r) for r in self.rows))

    def row_class(self, i: int) -> str:
        """CSS class of row ``i`` (``""`` for none)."""
        return self.row_classes[i] if i < len(self.row_classes) else ""


def markdown_text(text: str, *, in_table: bool = False) -> str:
    """``text`` safe as inline Markdown: no raw HTML, no line break, and in a table no
    cell separator.

    Examples
    --------
    >>> markdown_text("<b>a|b</b>", in_table=True)
    '&lt;b&gt;a\\\\|b&lt;/b&gt;'
    """
    out = str(text).replace("\\", "\\\\").replace("<", "&lt;").replace(">", "&gt;")
    out = " ".join(out.splitlines())
    return out.replace("|", "\\|") if in_table else out


def _md_cell(c: Cell) -> str:
    text = markdown_text(c.text, in_table=True)
    if c.code and text:
        text = f"`{text.replace('`', '')}`"
    if c.strong and text:
        text = f"**{text}**"
    if c.href:
        text = f"[{text}]({c.href.replace(' ', '%20').replace(')', '%29')})"
    return text


def to_markdown(table: Table) -> str:
    """The table as GitHub-flavoured Markdown (title and notes included)."""
    lines = [f"**{markdown_text(table.title)}**", ""] if table.title else []
    lines.append("| " + " | ".join(_md_cell(c) for c in table.header) + " |")
    align = [":---" if i < table.left else "---:" for i in range(len(table.header))]
    lines.append("|" + "|".join(align) + "|")
    lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in table.body]
    if table.notes:
        lines.append("")
        lines += [markdown_text(n) for n in table.notes]
    return "\n".join(lines)


def format_value(v: Any, digits: int = 3) -> str:
    """A number for a table: ``digits`` significant digits, no exponent above 1.

    Examples
    --------
    >>> format_value(0.0123456), format_value(123.456), format_value(None), format_value(True)
    ('0.0123', '123', '–', 'yes')
    """
    if v is None:
        return MISSING
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return MISSING
        a = abs(v)
        if a == 0:
            return "0"
        if a < 1:
            return f"{v:.{digits}g}"
        decimals = max(digits - 1 - int(math.floor(math.log10(a))), 0)
        return f"{v:.{decimals}f}"
    return str(v)


def format_parameter(v: Any) -> str:
    """A parameter value as written in a scenario file (no rounding to table digits).

    Examples
    --------
    >>> format_parameter([0.1, True, None])
    '[0.1, true, –]'
    """
    if v is None:
        return MISSING
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list | tuple):
        return "[" + ", ".join(format_parameter(x) for x in v) + "]"
    return str(v)


def format_ratio(r: float | None) -> str:
    """``ours / paper`` as ``0.35×`` (``–`` when there is no ratio)."""
    return MISSING if r is None else f"{r:.2f}×"
