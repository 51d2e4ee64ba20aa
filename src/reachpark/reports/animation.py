"""A GIF of a closed-loop maneuver: the lot, the reference, the vehicle footprint.

The static part (lot, reference path) is drawn once; each frame redraws only the
moving artists on a copy of it (Agg blitting), so a frame costs a few milliseconds
instead of a full redraw (what :class:`matplotlib.animation.PillowWriter` does). The
frames are quantised to a 64-colour palette and written with Pillow; the defaults
(80 frames at 80 dpi) keep a full maneuver well below 1.5 MB.
"""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path as FsPath
from typing import Any

import numpy as np

from reachpark.errors import ConfigError
from reachpark.reports import style
from reachpark.reports._data import run_view
from reachpark.reports.lot_map import draw_lot, draw_path_by_stage, map_limits
from reachpark.reports.style import COLORS
from reachpark.vehicle import footprint

__all__ = ["animate_run"]

logger = logging.getLogger(__name__)


def animate_run(
    run: Any,
    path: str | os.PathLike[str],
    *,
    frames: int = 80,
    fps: int = 12,
    dpi: int = 80,
    hold: int = 8,
    title: str | None = None,
) -> FsPath:
    """Write a GIF of a run's full maneuver.

    Parameters
    ----------
    run : SimulationResult or RunRecord
        A run with a closed-loop log.
    path : path
        Output ``.gif`` file.
    frames : int
        Number of frames over the maneuver (evenly spaced in time), plus ``hold``
        copies of the last one.
    fps : int
        Frames per second of the GIF.
    dpi : int
        Resolution (the figure is 4.8 x 4.4 in).
    hold : int
        Extra frames showing the final pose.
    title : str, optional

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    ConfigError
        If the run has no closed-loop log or ``frames < 2``.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    rv = run_view(run)
    if not rv.has_trajectory:
        raise ConfigError(f"{rv.name}: no closed-loop log to animate ({rv.status})")
    if frames < 2:
        raise ConfigError(f"frames = {frames!r}: expected at least 2")
    tr = rv.traj
    t = tr["t"]
    idx = np.unique(np.searchsorted(t, np.linspace(t[0], t[-1], frames)).clip(0, len(t) - 1))
    idx = np.concatenate([idx, np.full(max(hold, 0), idx[-1])])
    out = FsPath(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with style.use():
        fig = style.new_figure((4.8, 4.4))
        ax = fig.add_subplot(1, 1, 1)
        draw_lot(ax, rv.plan.lot, labels=True, legend=False)
        draw_path_by_stage(ax, rv.plan, lw=2.0, alpha=0.5, zorder=3)
        map_limits(ax, rv.plan.lot)
        artists = _moving_artists(ax)
        ax.set_title(title or f"{rv.name}: closed-loop maneuver")
        fig.tight_layout()
        canvas = FigureCanvasAgg(fig)
        fig.set_dpi(dpi)
        canvas.draw()
        background = canvas.copy_from_bbox(fig.bbox)
        size = canvas.get_width_height()
        images = []
        for i in idx:
            _update_frame(rv, int(i), artists)
            canvas.restore_region(background)
            for artist in artists:
                ax.draw_artist(artist)
            frame = Image.frombuffer("RGBA", size, canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
            images.append(frame.convert("RGB").quantize(colors=64, method=Image.Quantize.MEDIANCUT))
        images[0].save(
            out,
            save_all=True,
            append_images=images[1:],
            duration=round(1000 / fps),
            loop=0,
            optimize=True,
        )
        fig.clear()
    logger.info("wrote %s (%d frames, %.0f kB)", out, len(idx), out.stat().st_size / 1e3)
    return out


def _moving_artists(ax: Any) -> tuple[Any, Any, Any, Any]:
    """The artists redrawn per frame: trail, vehicle body, nose marker, text label."""
    from matplotlib.patches import Polygon

    (trail,) = ax.plot([], [], color=COLORS["actual"], lw=1.0, zorder=5)
    body = Polygon(
        np.zeros((4, 2)),
        closed=True,
        facecolor=COLORS["global"],
        edgecolor="k",
        alpha=0.6,
        zorder=6,
    )
    ax.add_patch(body)
    (nose,) = ax.plot([], [], "o", color="k", ms=3, zorder=7)
    label = ax.text(
        0.02,
        0.98,
        "",
        transform=ax.transAxes,
        va="top",
        fontsize=8,
        zorder=9,
        bbox={"fc": "white", "alpha": 0.85, "ec": "none"},
    )
    return trail, body, nose, label


def _update_frame(rv: Any, i: int, artists: tuple[Any, Any, Any, Any]) -> None:
    """Move the artists of :func:`_moving_artists` to log sample ``i``."""
    trail, body, nose, label = artists
    tr = rv.traj
    pose = np.array([tr["x"][i], tr["y"][i], tr["psi"][i]])
    corners = footprint(rv.vehicle, pose[None])[0]
    body.set_xy(corners)
    reverse = tr["direction"][i] < 0
    body.set_facecolor(COLORS["local"] if reverse else COLORS["global"])
    nose.set_data([0.5 * (corners[1, 0] + corners[2, 0])], [0.5 * (corners[1, 1] + corners[2, 1])])
    trail.set_data(tr["x"][: i + 1], tr["y"][: i + 1])
    label.set_text(
        f"t = {tr['t'][i]:5.1f} s   gear {'R' if reverse else 'D'}   "
        f"v = {tr['v'][i]:+.2f} m/s\n"
        f"steering wheel {math.degrees(tr['steer'][i]) * rv.vehicle.steering_ratio:+5.0f} deg"
    )
