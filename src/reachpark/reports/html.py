"""The report: one self-contained ``index.html``, ``summary.md`` and ``metrics.csv``.

The HTML page needs no server and makes no external request (no CDN, no web fonts, no
scripts): the stylesheet is inlined and figures are PNG/GIF files in ``figures/`` beside
it, referenced by relative paths, so the directory can be copied or committed as a whole.

Inputs are *report entries* (:class:`~reachpark.reports.entries.ReportEntry`: the
metrics, parameters and figure files of one run), made from live results or run
directories by :func:`~reachpark.reports.entries.make_entry`, or directly by
:mod:`reachpark.reports.reproduce`. The page is a list of
:class:`~reachpark.reports.sections.Section` objects; other parts of the project add
sections through the ``extra`` hook of :func:`build_report`::

    from reachpark.reports.html import Section, Table, build_report

    def sweep_section(report):
        url = report.add_image(fig, "sweep-rmse.png")  # a Figure or an image file
        table = Table(["seed", "RMSE [m]"], [["0", "0.011"], ["1", "0.009"]])
        report.add_section("Sweep", "<p>RMSE over the seeds.</p>", [(url, "RMSE")],
                           tables=[table])

    build_report(entries, "out", extra=[sweep_section, Section("Notes", "<p>...</p>")])

or later, on a written report (``report.json`` keeps what is needed to render it again)::

    add_sections("reports", [sweep_section])

Module layout: :mod:`~reachpark.reports.entries` (data of the runs),
:mod:`~reachpark.reports.results` and :mod:`~reachpark.paper_reference` (the
comparison with the paper), :mod:`~reachpark.reports.table` (the table model),
:mod:`~reachpark.reports.sections` (the content), :mod:`~reachpark.reports.render`
(the Jinja2 templates), :mod:`~reachpark.reports.files` (CSV and state files).
"""

from __future__ import annotations

import datetime as _dt
import logging
import os
import platform
import shutil
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

from reachpark import __version__
from reachpark.errors import ConfigError
from reachpark.metric_table import names as metric_names
from reachpark.paper_reference import PAPER_GEAR_SHIFTS, PAPER_RESULTS
from reachpark.reports import plots
from reachpark.reports._data import run_view
from reachpark.reports.entries import (
    FIGURE_CAPTIONS,
    VARIANT_NO_STANDSTILL,
    ReportEntry,
    cached_reachable_set,
    default_name,
    make_entry,
    slug,
)
from reachpark.reports.files import (
    REPORT_STATE,
    git_commit,
    read_state,
    write_metrics_csv,
    write_state,
    write_text,
)
from reachpark.reports.plots import save_figure
from reachpark.reports.render import prose, render_html, render_markdown
from reachpark.reports.results import TABLE_METRICS, paper_comparison, ratio, results_text
from reachpark.reports.sections import Figure, Section, builtin_sections, report_facts
from reachpark.reports.table import Cell, Table

__all__ = [
    "FIGURE_CAPTIONS",
    "PAPER_GEAR_SHIFTS",
    "PAPER_RESULTS",
    "REPORT_STATE",
    "TABLE_METRICS",
    "BuiltReport",
    "Cell",
    "Figure",
    "Report",
    "ReportEntry",
    "Section",
    "Table",
    "add_sections",
    "build_report",
    "cached_reachable_set",
    "default_name",
    "git_commit",
    "make_entry",
    "paper_comparison",
    "ratio",
    "results_text",
]

logger = logging.getLogger(__name__)

#: Extra sections: Section objects, callables ``f(report)``, ``(title, html[, images])``.
Extra = Section | Callable[["Report"], Any] | tuple[Any, ...]


@dataclass(frozen=True)
class BuiltReport:
    """What :func:`build_report` wrote.

    Attributes
    ----------
    html, summary, metrics : pathlib.Path
        ``index.html``, ``summary.md``, ``metrics.csv``.
    entries : list of ReportEntry
        The runs shown.
    table : list of dict
        The results table beside the paper's (:func:`paper_comparison`).
    """

    html: FsPath
    summary: FsPath
    metrics: FsPath
    entries: list[ReportEntry]
    table: list[dict[str, Any]]

    def table_text(self) -> str:
        """The results table as plain text."""
        return results_text(self.entries)


class Report:
    """The report being built: the hook object passed to ``extra`` callables.

    Parameters
    ----------
    out_dir : path
        Report directory.
    title : str
    """

    def __init__(self, out_dir: str | os.PathLike[str], title: str) -> None:
        self.out_dir = FsPath(out_dir)
        self.title = title
        self.sections: list[Section] = []
        self.fig_dir = self.out_dir / "figures"

    def add_section(
        self,
        title: str,
        html_fragment: str = "",
        images: Sequence[Any] | Mapping[str, bytes] = (),
        *,
        anchor: str | None = None,
        tables: Sequence[Table] = (),
        columns: int = 1,
        notes: str = "",
    ) -> Section:
        """Append a section (after the built-in ones).

        Parameters
        ----------
        title : str
            Heading (plain text).
        html_fragment : str
            Intro: HTML inserted as is (no external resources, no scripts).
        images : sequence or mapping
            Figures shown after the tables: :class:`Figure` objects, relative image
            paths (see :meth:`add_image`) or ``(path, caption)`` pairs; or a mapping
            ``name -> PNG bytes`` of images the fragment references as ``src="name"``
            (written to ``figures/``, references rewritten).
        anchor : str, optional
        tables : sequence of Table
            Tables (escaped; also in ``summary.md`` unless ``in_summary=False``).
        columns : {1, 2, 3}
            Figures per row.
        notes : str
            HTML at the end of the section.

        Returns
        -------
        Section

        Examples
        --------
        With :func:`reachpark.studies.plots.sweep_report_section`::

            build_report(entries, out, extra=[lambda r: r.add_section(*section)])
        """
        if isinstance(images, Mapping):
            for name, data in images.items():
                url = self.add_image(data, name)
                for q in ('"', "'"):
                    html_fragment = html_fragment.replace(f"src={q}{name}{q}", f"src={q}{url}{q}")
            images = ()
        sec = Section(title, html_fragment, images, anchor, tables, columns, notes=notes)
        self.sections.append(sec)
        return sec

    def add_image(self, image: Any, name: str | None = None) -> str:
        """Put an image into ``figures/`` and return its relative path.

        Parameters
        ----------
        image : matplotlib Figure, bytes or path
            A figure is saved as PNG (and cleared); bytes are written as they are; a
            file is copied unless it already lies inside the report directory.
        name : str, optional
            File name (default: the file's own name; required for figures and bytes).

        Returns
        -------
        str
            Path relative to the report directory, for ``<img src=...>``.
        """
        self.fig_dir.mkdir(parents=True, exist_ok=True)
        if hasattr(image, "savefig"):
            if not name:
                raise ConfigError("name: required to add a matplotlib figure")

            target = self.fig_dir / (name if FsPath(name).suffix else f"{name}.png")
            save_figure(image, target)
            return target.relative_to(self.out_dir).as_posix()
        if isinstance(image, bytes | bytearray):
            if not name:
                raise ConfigError("name: required to add an image given as bytes")
            target = self.fig_dir / FsPath(name).name
            target.write_bytes(bytes(image))
            return target.relative_to(self.out_dir).as_posix()
        src = FsPath(image)
        if not src.is_file():
            raise ConfigError(f"image = {str(image)!r}: not a file")
        try:
            return src.resolve().relative_to(self.out_dir.resolve()).as_posix()
        except ValueError:
            target = self.fig_dir / (name or src.name)
            shutil.copyfile(src, target)
            return target.relative_to(self.out_dir).as_posix()


def _apply_extras(report: Report, extras: Sequence[Any]) -> None:
    """Add ``extra`` items: Sections, callables ``f(report)``, or ``(title, html[,
    images])`` tuples."""
    for x in extras:
        if isinstance(x, Section):
            report.sections.append(x)
        elif callable(x):
            x(report)
        elif isinstance(x, tuple) and len(x) in (2, 3) and all(isinstance(v, str) for v in x[:2]):
            report.add_section(*x)
        else:
            raise ConfigError(
                f"extra: {x!r}: expected a Section, a callable or a (title, html, images) tuple"
            )


def _add_comparisons(raw: Mapping[str, list[Any]], out: FsPath) -> None:
    """The standstill-steering comparison figure of each scenario run both ways."""

    for scen, pairs in raw.items():
        main = [(e, r) for e, r in pairs if not e.variant]
        off = [(e, r) for e, r in pairs if e.variant == VARIANT_NO_STANDSTILL]
        if not main or not off:
            continue
        (e0, r0), (_, r1) = main[0], off[0]
        if "comparison" in e0.figures:
            continue
        fig = plots.plot_comparison(
            [r0, r1], ["standstill steering at cusps", "no standstill steering (paper)"]
        )
        p = plots.save_figure(fig, out / "figures" / f"{slug(scen)}-comparison.png")
        e0.figures["comparison"] = p.relative_to(out).as_posix()


def _collect_entries(
    records: Sequence[Any], out: FsPath, cache_dir: str | os.PathLike[str] | None
) -> list[ReportEntry]:
    """Report entries of ``records`` (entries as they are; runs get unique names and
    their figures rendered)."""

    entries: list[ReportEntry] = []
    raw: dict[str, list[Any]] = {}
    used = {r.name for r in records if isinstance(r, ReportEntry)}
    for r in records:
        if isinstance(r, ReportEntry):
            entries.append(r)
            continue
        rv = run_view(r)
        base = default_name(rv)
        nm, i = base, 1
        while nm in used:
            i += 1
            nm = f"{base}-{i}"
        used.add(nm)
        e = make_entry(rv, out, name=nm, run_dir=getattr(r, "path", None), cache_dir=cache_dir)
        entries.append(e)
        raw.setdefault(e.scenario, []).append((e, rv))
    _add_comparisons(raw, out)
    if not entries:
        raise ConfigError("records: expected at least one run")
    names = [e.name for e in entries]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ConfigError(f"records: run names {sorted(dup)} appear more than once")
    return entries


#: Anchors of the built-in appendix sections: added sections go before them.
_APPENDIX = ("animation", "runs", "parameters")


def _ordered(builtin: Sequence[Section], added: Sequence[Section]) -> list[Section]:
    """The built-in sections with the added ones before the appendix (animation, all
    runs, parameters)."""
    head = [s for s in builtin if s.anchor not in _APPENDIX]
    tail = [s for s in builtin if s.anchor in _APPENDIX]
    return [*head, *added, *tail]


def _meta(meta: Mapping[str, Any] | None) -> dict[str, Any]:

    info: dict[str, Any] = {
        "reachpark version": __version__,
        "git commit": git_commit(),
        "python": platform.python_version(),
        "generated (UTC)": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M"),
    }
    info.update(meta or {})
    return info


def build_report(
    records: Sequence[Any],
    out_dir: str | os.PathLike[str],
    *,
    title: str = "reachpark: reachable set-based planning for vertical parking",
    extra: Sequence[Extra] | Callable[[Report], Any] | None = None,
    meta: Mapping[str, Any] | None = None,
    intro: str | None = None,
    cache_dir: str | os.PathLike[str] | None = None,
) -> BuiltReport:
    """Write ``index.html``, ``summary.md``, ``metrics.csv`` and ``report.json`` into
    ``out_dir``.

    Parameters
    ----------
    records : sequence
        :class:`ReportEntry` objects, or runs (:class:`~reachpark.SimulationResult`,
        ``reachpark.io.RunRecord``) whose figures are rendered here (with a
        standstill-steering comparison where a scenario has both variants).
    out_dir : path
        Report directory (created); figures go to ``out_dir/figures``.
    title : str
    extra : optional
        Extra sections after the built-in ones: :class:`Section` objects, callables
        ``f(report: Report)`` that call :meth:`Report.add_section` /
        :meth:`Report.add_image`, or ``(title, html, images)`` tuples (what
        :func:`reachpark.studies.plots.sweep_report_section` returns).
    meta : mapping, optional
        Items of the parameter section's head table (package version, git commit, seed,
        wall time, ...); version, commit, Python and date are added when missing.
    intro : str, optional
        HTML paragraph under the title (default: ``intro`` of ``templates/prose.html``).
    cache_dir : path, optional
        Reachable-set cache for the plan figures of runs read from files (see
        :func:`make_entry`).

    Returns
    -------
    BuiltReport
    """

    out = FsPath(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    entries = _collect_entries(records, out, cache_dir)
    report = Report(out, title)
    _apply_extras(report, [] if extra is None else [extra] if callable(extra) else list(extra))
    info = _meta(meta)
    rows = paper_comparison(entries)
    sections = _ordered(builtin_sections(entries, rows, info, metric_names("run")), report.sections)
    html_path = write_text(
        out / "index.html",
        render_html(title, intro or prose("intro", report_facts(entries)), sections, info),
    )
    md_path = write_text(out / "summary.md", render_markdown(title, sections, info))
    csv_path = write_metrics_csv(entries, out / "metrics.csv")
    write_state(out, title, intro, info, entries, report.sections)
    logger.info("wrote %s", html_path)
    return BuiltReport(html_path, md_path, csv_path, entries, rows)


def add_sections(
    out_dir: str | os.PathLike[str],
    extra: Sequence[Extra] | Callable[[Report], Any],
) -> BuiltReport:
    """Add sections to an existing report (e.g. the committed reference report) without
    re-running anything.

    The report is rendered again from its ``report.json``; a new section replaces an
    earlier one with the same title, the others are kept.

    Parameters
    ----------
    out_dir : path
        A directory written by :func:`build_report` (or ``reachpark reproduce``).
    extra
        As for :func:`build_report`.

    Returns
    -------
    BuiltReport

    Raises
    ------
    ConfigError
        If ``out_dir`` holds no ``report.json``.
    """
    out = FsPath(out_dir)
    state, entries, old = read_state(out)
    probe = Report(out, state.get("title", ""))
    _apply_extras(probe, [extra] if callable(extra) else list(extra))
    new_titles = {s.title for s in probe.sections}
    sections = [s for s in old if s.title not in new_titles] + probe.sections
    return build_report(
        entries,
        out,
        title=state.get("title") or "reachpark report",
        extra=sections,
        meta=state.get("meta") or {},
        intro=state.get("intro"),
    )
