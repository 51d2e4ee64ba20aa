"""Objects, stops and replans of a run with events, marked in its figures.

The safety monitor's log (``metrics.json``'s ``safety_log``: the stops for objects and
the replans, each with its time) is drawn on the tracking map at the car's pose at that
time, with the objects of the scenario's ``[[events]]`` and when they exist, and as
vertical lines in the time plots.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reachpark.reports._data import RunView

__all__ = ["draw_objects", "draw_safety_marks", "mark_safety_times", "safety_times"]

#: Colours and markers of the marks.
_STOP = {"color": "#b2182b", "marker": "8", "label": "stop for an object"}
_REPLAN = {"color": "#5e3c99", "marker": "D", "label": "replanned"}
_OBJECT = "#8c510a"


def safety_times(rv: RunView) -> dict[str, list[float]]:
    """``{"stops": [t, ...], "replans": [t, ...]}`` of a run (empty lists without a
    safety log)."""
    log = rv.safety or {}
    return {
        k: [float(e["t"]) for e in log.get(k, ()) if isinstance(e, dict) and "t" in e]
        for k in ("stops", "replans")
    }


def _pose_at(rv: RunView, t: float) -> tuple[float, float] | None:
    tr = rv.traj
    if not rv.has_trajectory:
        return None
    i = int(np.clip(np.searchsorted(tr["t"], t), 0, len(tr["t"]) - 1))
    return float(tr["x"][i]), float(tr["y"][i])


def draw_objects(ax: Any, rv: RunView) -> list[Any]:
    """The objects of the run's events (scenario frame; drawn where that is the figure's
    frame: lots given in the parking frame), labelled with when they exist."""
    from matplotlib.patches import Polygon

    lot = (rv.parameters or {}).get("lot") or {}
    if isinstance(lot, dict) and lot.get("type") == "world":
        return []
    handles = []
    for e in (rv.parameters or {}).get("events") or ():
        pts = np.asarray(e.get("polygon") or (), dtype=float)
        if pts.ndim != 2 or len(pts) < 3:
            continue
        pts = pts + [float(e.get("dx", 0.0)), float(e.get("dy", 0.0))]
        until = e.get("until")
        when = (
            f"{float(e.get('t', 0.0)):g}-{float(until):g} s"
            if until is not None
            else (f"from {float(e.get('t', 0.0)):g} s")
        )
        h = ax.add_patch(
            Polygon(
                pts,
                closed=True,
                facecolor=_OBJECT,
                alpha=0.35,
                edgecolor=_OBJECT,
                hatch="//",
                zorder=6,
                label=f"{e.get('name', 'object')} ({when})",
            )
        )
        moving = any(float(v) != 0.0 for v in e.get("velocity") or ())
        if moving:
            h.set_label(h.get_label() + ", moving: drawn where it appears")
        handles.append(h)
    return handles


def draw_safety_marks(ax: Any, rv: RunView) -> list[Any]:
    """Markers at the car's pose where it stopped for an object and where it replanned
    (one legend entry each)."""
    handles = []
    for key, st in (("stops", _STOP), ("replans", _REPLAN)):
        pts = [p for p in (_pose_at(rv, t) for t in safety_times(rv)[key]) if p is not None]
        if not pts:
            continue
        xy = np.asarray(pts)
        (h,) = ax.plot(
            xy[:, 0],
            xy[:, 1],
            st["marker"],
            color=st["color"],
            ms=8,
            mfc="none",
            mew=1.6,
            zorder=9,
            ls="none",
            label=f"{st['label']} ({len(pts)})",
        )
        handles.append(h)
    return handles


def mark_safety_times(ax: Any, rv: RunView, label: bool = False) -> None:
    """Vertical lines at the stops and replans of a run in a time plot."""
    for key, st, ls in (("stops", _STOP, "--"), ("replans", _REPLAN, "-.")):
        for i, t in enumerate(safety_times(rv)[key]):
            ax.axvline(
                t,
                color=st["color"],
                lw=1.0,
                ls=ls,
                zorder=2,
                label=st["label"] if label and i == 0 else None,
            )
