"""Objects, stops and replans marked in a run's figures."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from reachpark.reports._data import RunView
from reachpark.reports.safety_marks import (
    draw_objects,
    draw_safety_marks,
    mark_safety_times,
    safety_times,
)
from reachpark.simulation.result import safety_log


def _run(lot_type="corridor", safety=None):
    t = np.linspace(0.0, 10.0, 101)
    traj = {"t": t, "x": t * 1.0, "y": np.zeros_like(t), "psi": np.zeros_like(t)}
    params = {
        "lot": {"type": lot_type},
        "events": [
            {"name": "box", "t": 1.0, "polygon": [[3, 1], [4, 1], [4, 2], [3, 2]], "dx": 0.5},
            {
                "name": "walker",
                "t": 3.0,
                "until": 9.0,
                "polygon": [[6, -1], [7, -1], [7, 0]],
                "velocity": [0.0, 0.5],
            },
        ],
    }
    if safety is None:
        safety = {"stops": [{"t": 4.02, "x": 4.0, "y": 0.0}], "replans": [{"t": 6.0}]}
    return RunView("r", None, traj, {}, True, "parked", "", params, safety=safety)


@pytest.fixture
def ax():
    fig, ax = plt.subplots()
    yield ax
    plt.close(fig)


def test_safety_log_of_tracking_statistics():
    assert safety_log({"stops_for_objects": [{"t": 1.0}], "replans": []}) == {
        "stops": [{"t": 1.0}],
        "replans": [],
    }
    assert safety_log({"wall_s": 1.0}) == {}


def test_marks_sit_at_the_car_pose_of_their_time(ax):
    rv = _run()
    assert safety_times(rv) == {"stops": [4.02], "replans": [6.0]}
    stop, replan = draw_safety_marks(ax, rv)
    # the log's sample at or after the time: x = t on this trajectory
    assert stop.get_xdata()[0] == pytest.approx(4.1) and replan.get_xdata()[0] == 6.0
    assert stop.get_label() == "stop for an object (1)"
    assert replan.get_label() == "replanned (1)"


def test_objects_drawn_shifted_and_labelled_with_their_time(ax):
    box, walker = draw_objects(ax, _run())
    assert np.allclose(box.get_xy()[:4, 0], [3.5, 4.5, 4.5, 3.5])
    assert box.get_label() == "box (from 1 s)"
    assert walker.get_label().startswith("walker (3-9 s), moving")
    assert draw_objects(ax, _run("world")) == []  # world-frame objects: not in this frame


def test_time_plot_lines_and_nothing_without_a_log(ax):
    mark_safety_times(ax, _run(), label=True)
    xs = sorted(float(line.get_xdata()[0]) for line in ax.get_lines())
    assert xs == [4.02, 6.0]
    labels = {line.get_label() for line in ax.get_lines()}
    assert {"stop for an object", "replanned"} <= labels
    fig, ax2 = plt.subplots()
    empty = _run(safety={})
    mark_safety_times(ax2, empty)
    assert draw_safety_marks(ax2, empty) == [] and ax2.get_lines() == []
    plt.close(fig)
