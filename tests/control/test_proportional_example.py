"""The custom-controller example (examples/proportional_controller): signs, stability
forward and reverse, its entry point, and the six scenarios parked with it."""

from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from reachpark.control.lateral import LateralCommand, LateralRequest, Preview
from reachpark.control.registry import CONTROLLERS, make_controller
from reachpark.plugins import load_plugins
from reachpark.scenario import builtin_scenarios, load_scenario
from reachpark.vehicle import VehicleParams
from suite_profile import variants

EXAMPLE = Path(__file__).parents[2] / "examples" / "proportional_controller"
MODULE = EXAMPLE / "reachpark_proportional.py"


@pytest.fixture(scope="module")
def proportional():
    load_plugins([str(MODULE)])
    return CONTROLLERS["proportional"]


def _request(y: float, psi: float, direction: int) -> LateralRequest:
    z = np.zeros(3)
    preview = Preview(z, z[:2], z, z, z, z)
    return LateralRequest(
        0.0, (0.0, y, psi), 0.5 * direction, 0.0, direction, 0.0, y, psi, None, preview
    )


def _straight_line(law, direction: int, metres: float = 25.0) -> np.ndarray:
    """Kinematic rear-axle model along the x axis (plan heading 0, ``e_lat = y``,
    ``e_psi = psi``) from a 0.2 m, 0.05 rad error; |e_lat| per step."""
    veh = VehicleParams()
    x, y, psi = 0.0, 0.2, 0.05
    v, dt = 0.5 * direction, 0.05
    out = []
    for _ in range(int(metres / abs(v) / dt)):
        steer = law(_request(y, psi, direction)).steer
        x += v * math.cos(psi) * dt
        y += v * math.sin(psi) * dt
        psi += v * math.tan(steer) / veh.wheelbase * dt
        out.append(abs(y))
    return np.array(out)


@pytest.mark.parametrize("direction", [1, -1])
def test_the_example_converges_forward_and_reverse(proportional, direction):
    ctl = proportional(VehicleParams(), None)
    err = _straight_line(ctl.command, direction)
    assert err[-1] < 1e-3 and err.max() < 0.25


def test_the_old_readme_law_diverges_in_reverse(proportional):
    """``-direction * (k1 e_lat + k2 e_psi)``: stable forward, unstable in reverse
    (per metre ``e'' + (k2 / l) e' - (k1 / l) e = 0`` has a positive root)."""

    def old(req: LateralRequest) -> LateralCommand:
        return LateralCommand(
            steer=-req.direction * (1.0 * req.e_lat + 2.0 * req.e_psi), source="p"
        )

    assert _straight_line(old, 1)[-1] < 1e-3
    assert _straight_line(old, -1, metres=10.0)[-1] > 1.0


def test_signs_match_the_documented_conventions(proportional):
    ctl = proportional(VehicleParams(), None)
    # left of the plan (e_lat > 0): steer right in both directions
    assert ctl.command(_request(0.1, 0.0, 1)).steer < 0
    assert ctl.command(_request(0.1, 0.0, -1)).steer < 0
    # turned counter-clockwise (e_psi > 0): steer right forward, left in reverse
    assert ctl.command(_request(0.0, 0.1, 1)).steer < 0
    assert ctl.command(_request(0.0, 0.1, -1)).steer > 0


def test_the_gains_are_controller_params(proportional):
    scen = load_scenario("7m-free").with_overrides(
        {"controller.type": "proportional", "controller.params.k_lat": 0.8}
    )
    ctl = make_controller("proportional", scen.vehicle, scen.controller)
    assert (ctl.k_lat, ctl.k_psi) == (0.8, 1.5)
    with pytest.raises(ValueError, match=r"controller.params.k_psi = -1.0: expected > 0"):
        make_controller(
            "proportional",
            scen.vehicle,
            scen.with_overrides({"controller.params.k_psi": -1.0}).controller,
        )


def test_the_package_entry_point_finds_the_controller(tmp_path, monkeypatch):
    """The example's pyproject entry point, as an installed distribution declares it."""
    meta = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())
    eps = meta["project"]["entry-points"]["reachpark.controllers"]
    assert eps == {"proportional": "reachpark_proportional:Proportional"}
    info = tmp_path / "reachpark_proportional-0.1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: reachpark-proportional\nVersion: 0.1.0\n"
    )
    (info / "entry_points.txt").write_text(
        "[reachpark.controllers]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items())
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.syspath_prepend(str(EXAMPLE))
    from reachpark.registry import Registry

    fresh = Registry("controller", "controller.type", group="reachpark.controllers")
    assert "proportional" in fresh.names()
    cls = fresh["proportional"]
    assert cls.__name__ == "Proportional" and "reachpark_proportional" in sys.modules


# A closed loop each: a scenario of either corridor width in the
# default run, all six in the thorough profile (tests/suite_profile.py).
@pytest.mark.slow
@pytest.mark.thorough
@pytest.mark.parametrize("name", variants(builtin_scenarios(), ("7m-bottom", "6m-top")))
def test_the_example_parks_the_six_scenarios(proportional, name, rs_cache):
    import reachpark

    scen = load_scenario(name)
    # the run's set cache: the paper sets are the warm-up's (tests/warm_up.py)
    run = reachpark.simulate(scen, controller="proportional", seed=0, cache_dir=rs_cache)
    m = run.metrics
    assert run.success, run.message
    assert m["collision_free"] and m["controller"] == "proportional"
    assert abs(m["final_lat_m"]) < 0.03 and abs(m["final_psi_rad"]) < 0.02
    assert abs(m["final_long_m"]) < 0.05 and m["rmse_lat_m"] < 0.03
