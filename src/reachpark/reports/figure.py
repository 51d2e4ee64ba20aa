"""Figures without pyplot: a new figure or the caller's axes, the shared rc context of
:mod:`reachpark.reports.style` around every plotting function, and saving a figure
(parent directories created, its memory released).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from pathlib import Path as FsPath
from typing import Any, TypeVar

from reachpark.reports import style

__all__ = [
    "new_axes",
    "save_figure",
    "styled",
]


F = TypeVar("F", bound=Callable[..., Any])


def styled(fn: F) -> F:
    """Run a plotting function inside the shared rc context."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with style.use():
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def new_axes(ax: Any, figsize: tuple[float, float], projection: str | None = None):
    if ax is not None:
        return ax.figure, ax
    fig = style.new_figure(figsize)
    return fig, fig.add_subplot(1, 1, 1, projection=projection)


def save_figure(fig: Any, path: str | os.PathLike[str], *, dpi: float | None = None) -> FsPath:
    """Save a figure (parent directories created) and release its memory.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : path
        Output file; the format follows the suffix (``.png``, ``.svg``, ``.pdf``).
    dpi : float, optional
        Default :data:`reachpark.reports.style.DPI`.

    Returns
    -------
    pathlib.Path
    """
    p = FsPath(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with style.use():
        fig.savefig(p, dpi=dpi or style.DPI)
    fig.clear()
    return p
