"""Shared helpers of the command-line interface."""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path as FsPath

from reachpark.errors import ConfigError

__all__ = [
    "FIGURE_SUFFIXES",
    "INPUT_ARGUMENTS",
    "OUTPUT_ARGUMENTS",
    "CliError",
    "check_outputs_not_inputs",
    "default_cache_dir",
    "figure_path",
    "handler",
    "out_file",
    "parse_floats",
    "parse_pose_deg",
    "progress_bar",
]

#: Figure formats matplotlib writes (the suffix of ``--plot FILE`` picks one).
FIGURE_SUFFIXES = (
    ".png",
    ".pdf",
    ".svg",
    ".svgz",
    ".jpg",
    ".jpeg",
    ".eps",
    ".ps",
    ".tif",
    ".tiff",
    ".webp",
    ".pgf",
)


class CliError(ConfigError):
    """A command-line usage error (one line, non-zero exit)."""


def parse_floats(text: str, n: int, what: str) -> tuple[float, ...]:
    """Parse ``"a,b,c"`` into ``n`` finite floats or raise :class:`CliError`."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise CliError(f"{what} = {text!r}: expected {n} comma-separated numbers")
    return vals


def parse_pose_deg(text: str, what: str = "pose") -> tuple[float, float, float]:
    """Parse ``"X,Y,PSI_DEG"`` into ``(x, y, psi_rad)``."""
    x, y, psi = parse_floats(text, 3, f"{what} (X,Y,PSI_DEG)")
    return (x, y, math.radians(psi))


#: Arguments (``argparse`` destinations) that name files or directories a command
#: reads, and those it writes; one rule for every command: an output is never an input.
INPUT_ARGUMENTS = (
    "scenario",
    "config",
    "tpcap",
    "study",
    "studies",
    "best",
    "sweep",
    "holdout",
    "run_dirs",
    "storage",
)
OUTPUT_ARGUMENTS = ("out", "plot", "runs", "storage")


def _paths(value: object) -> list[str]:
    items = value if isinstance(value, list | tuple) else [value]
    out = []
    for v in items:
        if isinstance(v, str) and v:
            out.append(v[len("sqlite:///") :] if v.startswith("sqlite:///") else v)
    return out


def _same(a: str, b: str) -> bool:
    pa, pb = FsPath(a), FsPath(b)
    try:
        if pa.exists() and pb.exists():
            return os.path.samefile(pa, pb)
    except OSError:
        return False
    return os.path.abspath(pa) == os.path.abspath(pb)


def check_outputs_not_inputs(args: object) -> None:
    """Refuse a command whose output (``--out``, ``--plot``, ``--runs``, a SQLite
    ``--storage``) is one of its inputs (the scenario, study or ``--config`` file, a
    run directory, ``--best``, ``--sweep``, ``--holdout``): writing it would destroy
    what the command reads. Inputs are the files (and run directories) that exist (a
    built-in scenario name is none); they are compared by file identity, links
    included.

    Raises
    ------
    CliError
        Naming both arguments and the path.
    """
    inputs = [
        (name, p)
        for name in INPUT_ARGUMENTS
        for p in _paths(getattr(args, name, None))
        if name != "storage" and (FsPath(p).is_dir() if name == "run_dirs" else FsPath(p).is_file())
    ]
    storage = _paths(getattr(args, "storage", None))
    for oname in OUTPUT_ARGUMENTS:
        outs = storage if oname == "storage" else _paths(getattr(args, oname, None))
        for out in outs:
            for iname, inp in inputs:
                if _same(out, inp):
                    flag = "--" + oname.replace("_", "-")
                    what = (
                        iname.upper()
                        if iname in ("scenario", "study", "studies")
                        else ("RUN_DIR" if iname == "run_dirs" else "--" + iname)
                    )
                    raise CliError(
                        f"{flag} {out}: is the input {what} {inp}; writing it would destroy "
                        "what the command reads: choose another output"
                    )


def default_cache_dir() -> FsPath:
    """Cache directory of reachable sets: ``$REACHPARK_CACHE_DIR`` or the user cache."""
    env = os.environ.get("REACHPARK_CACHE_DIR")
    if env:
        return FsPath(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return FsPath(base) / "reachpark"


def progress_bar(desc: str, enabled: bool = True) -> Callable[[int, int], None] | None:
    """A tqdm progress callback ``f(done, total)`` on stderr, or None when disabled."""
    if not enabled or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    bar: dict[str, tqdm] = {}

    def update(done: int, total: int) -> None:
        if "b" not in bar:
            bar["b"] = tqdm(total=total, desc=desc, unit="slice", leave=False)
        bar["b"].n = done
        bar["b"].refresh()
        if done >= total:
            bar["b"].close()

    return update


def out_file(text: str | None, what: str, suffixes: tuple[str, ...]) -> str | None:
    """Check an output file argument before any work: not a directory, and a known
    suffix (the first of ``suffixes`` is appended to a name without one)."""
    if not text:
        return text
    p = FsPath(text)
    if p.is_dir():
        raise CliError(f"{what} {text}: is a directory; expected a file name")
    if not p.suffix:
        return f"{text}{suffixes[0]}"
    if p.suffix.lower() not in suffixes:
        raise CliError(f"{what} {text}: unknown file type; expected {', '.join(suffixes)}")
    return text


def figure_path(text: str | None, what: str = "--plot") -> str | None:
    """``--plot FILE``: a figure format matplotlib knows (``.png`` appended when no
    suffix is given), checked before any work."""
    return out_file(text, what, FIGURE_SUFFIXES)


def handler(module: str, name: str) -> Callable[[argparse.Namespace], int]:
    """A subcommand's handler ``module.name``, imported when it is called (describing
    the arguments imports nothing numeric; running the subcommand imports its module).

    Examples
    --------
    >>> h = handler("reachpark.cli.core", "cmd_plan")
    >>> h.__name__
    'cmd_plan'
    """

    def run(args: argparse.Namespace) -> int:
        return getattr(importlib.import_module(module), name)(args)

    run.__name__ = run.__qualname__ = name
    run.__module__ = module
    return run
