"""Figures of reachable sets, plans and runs: they render for real objects and files."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from reachpark.errors import ConfigError
from reachpark.io import read_run_dir
from reachpark.reports import plots
from reachpark.reports._data import plan_view, run_view
from reachpark.reports.animation import animate_run


def _texts(fig: Figure) -> str:
    out = []
    for ax in fig.axes:
        out += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel()]
        out += [t.get_text() for t in ax.texts]
        leg = ax.get_legend()
        if leg is not None:
            out += [t.get_text() for t in leg.get_texts()]
    if fig._suptitle is not None:
        out.append(fig._suptitle.get_text())
    return "\n".join(out)


@pytest.mark.parametrize("kind", ["2d", "3d"])
@pytest.mark.parametrize("which", ["both", "reachable", "collision_free"])
def test_reachable_set_figure(coarse_planner, kind, which):
    rs = coarse_planner.reachable_set
    fig = plots.plot_reachable_set(rs, lot=coarse_planner.lot, kind=kind, which=which)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert "x [m]" in ax.get_xlabel()
    if kind == "3d":
        assert "psi [deg]" in ax.get_zlabel()
    else:
        assert ax.get_aspect() == 1.0


def test_reachable_set_method_and_errors(coarse_planner):
    rs = coarse_planner.reachable_set
    assert isinstance(rs.plot(), Figure)
    with pytest.raises(ConfigError, match="kind"):
        plots.plot_reachable_set(rs, kind="4d")
    with pytest.raises(ConfigError, match="which"):
        plots.plot_reachable_set(rs, which="all")
    fig = Figure()
    ax = fig.add_subplot(1, 1, 1)
    with pytest.raises(ConfigError, match="3-D"):
        plots.plot_reachable_set(rs, kind="3d", ax=ax)
    assert plots.plot_reachable_set(rs, ax=ax) is fig


def test_plan_figure(sim_result):
    plan = sim_result.plan
    fig = plan.plot()
    text = _texts(fig)
    assert f"{plan.gear_shifts} gear shift" in text
    assert "obstacle zone\n'bottom'" in text  # zone labelled by Lot.zone_names
    assert "Hybrid A* (forward)" in text and "clothoid (reverse)" in text
    assert "intermediate pose" in text
    ax = fig.axes[0]
    assert ax.get_aspect() == 1.0
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    # footprints: at least one per cusp plus the interval ones
    assert len(ax.collections) >= 2


def test_plan_figure_from_json(sim_result):
    d = json.loads(json.dumps(sim_result.plan.to_dict()))
    pv = plan_view(d)
    assert pv.lot.names == tuple(sim_result.plan.lot.zone_names)
    np.testing.assert_allclose(pv.x, sim_result.plan.path.x)
    fig = plots.plot_plan(d)
    assert f"{sim_result.plan.gear_shifts} gear shift" in _texts(fig)


def test_failed_plan_figure(failed_plan):
    fig = plots.plot_plan(failed_plan)
    text = _texts(fig)
    assert "planning failed" in text
    assert "start_in_collision" in text
    fig = plots.plot_plan(json.loads(json.dumps(failed_plan.to_dict())))
    assert "planning failed" in _texts(fig)


@pytest.mark.parametrize("kind", plots.SIMULATION_KINDS)
def test_simulation_figures(sim_result, run_dir, kind):
    for src in (sim_result, read_run_dir(run_dir)):
        fig = plots.plot_simulation(src, kind=kind)
        assert isinstance(fig, Figure)
        text = _texts(fig)
        if kind == "steering":
            assert "steering-wheel angle [deg]" in text
            assert "rate limit" in text and "reference" in text
            assert "speed [m/s]" in text and "time [s]" in text
            # steering-wheel angle = front-wheel angle * steering ratio, in degrees
            line = next(ln for ln in fig.axes[0].lines if ln.get_label() == "actual")
            ratio = sim_result.scenario.vehicle.steering_ratio
            np.testing.assert_allclose(
                line.get_ydata(),
                np.degrees(run_view(src).traj["steer"]) * ratio,
                rtol=1e-4,
                atol=1e-3,
            )
        if kind == "tracking":
            assert "reference: Hybrid A*" in text and "vehicle (rear-axle centre)" in text
    assert isinstance(sim_result.plot(), Figure)
    with pytest.raises(ConfigError, match="kind"):
        plots.plot_simulation(sim_result, kind="nope")


def test_run_view_from_file_matches_live(sim_result, run_dir):
    live = run_view(sim_result)
    rec = run_view(read_run_dir(run_dir))
    np.testing.assert_array_equal(live.traj["segment"], rec.traj["segment"])
    np.testing.assert_allclose(live.cusp_times, rec.cusp_times)
    a, b = live.steer_reference(), rec.steer_reference()
    assert np.nanmax(np.abs(a - b)) < 0.05
    # the stage comes from the plan for both (the log's own flag is kept aside)
    agree = np.mean(live.traj["stage"] == rec.traj["stage"])
    assert agree > 0.99
    assert "stage_log" in live.traj


def test_save_run_figures(sim_result, tmp_path):
    files = plots.save_run_figures(sim_result, tmp_path)
    names = sorted(p.name for p in files)
    assert names == ["errors.png", "plan.png", "steering.png", "tracking.png"]
    assert all(p.stat().st_size > 1000 for p in files)


def test_comparison_figure(sim_result, run_dir):
    fig = plots.plot_comparison([sim_result, read_run_dir(run_dir)], ["live", "file"])
    text = _texts(fig)
    assert "live" in text and "file" in text


def test_animation(sim_result, tmp_path):
    from PIL import Image

    p = animate_run(sim_result, tmp_path / "a.gif", frames=12, hold=2)
    assert p.stat().st_size < 1.5e6
    with Image.open(p) as im:
        assert im.format == "GIF"
        assert im.n_frames >= 2


def test_animation_needs_a_log(failed_plan, tmp_path):
    from reachpark.simulation.run import simulate

    res = simulate(failed_plan.scenario, plan=failed_plan)
    with pytest.raises(ConfigError, match="no closed-loop log"):
        animate_run(res, tmp_path / "a.gif")
    files = plots.save_run_figures(res, tmp_path)
    assert [p.name for p in files] == ["plan.png"]


def test_save_simulation_writes_the_figures_the_caller_draws(sim_result, tmp_path):
    from reachpark.io import read_run_dir, save_simulation

    out = tmp_path / "run"
    written = save_simulation(sim_result, out, figures=plots.save_run_figures)
    names = {p.name for p in written}
    assert {"plan.png", "tracking.png", "steering.png", "errors.png", "metrics.json"} <= names
    assert "plan.png" in read_run_dir(out).metrics["files"]  # digests checked on read
    save_simulation(sim_result, out)  # the same run without figures: the old ones go
    assert not (out / "plan.png").exists()


def test_save_simulation_refuses_a_flag_for_figures(sim_result, tmp_path):
    from reachpark.errors import ConfigError
    from reachpark.io import save_simulation

    with pytest.raises(ConfigError, match="figures = True: expected None or a callable"):
        save_simulation(sim_result, tmp_path / "run", figures=True)
    assert not (tmp_path / "run").exists()
