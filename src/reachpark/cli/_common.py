"""Shared helpers of the command-line interface."""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable
from pathlib import Path as FsPath

from reachpark.errors import ConfigError

__all__ = [
    "FIGURE_SUFFIXES",
    "CliError",
    "default_cache_dir",
    "figure_path",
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
