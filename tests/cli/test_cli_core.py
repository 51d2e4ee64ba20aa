import json
import logging

import numpy as np
import pytest

from reachpark.cli.main import _not_interrupted, main


@pytest.fixture(autouse=True)
def _cache(rs_cache, monkeypatch):
    # the run's set cache (shared by its workers): a set is computed once per run
    monkeypatch.setenv("REACHPARK_CACHE_DIR", str(rs_cache))


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_scenarios_list_and_json(capsys):
    code, out, _ = run(capsys, "scenarios")
    assert code == 0 and "7m-bottom" in out
    code, out, _ = run(capsys, "scenarios", "--json")
    data = json.loads(out)
    assert [d["name"] for d in data][:3] == ["7m-free", "7m-top", "7m-bottom"]
    assert data[0]["restricted_areas"] and data[0]["slot"] and data[0]["vehicle"]["length"]


def test_reachable_set_json_and_npz(capsys, tmp_path):
    out_npz = tmp_path / "rs.npz"
    code, out, _ = run(
        capsys,
        "reachable-set",
        "7m-bottom",
        "--resolution",
        "0.3,0.3,3",
        "--json",
        "--out",
        str(out_npz),
    )
    assert code == 0
    s = json.loads(out)
    assert {"grid_points", "reachable", "collision_free", "seconds"} <= set(s)
    assert 0 < s["collision_free"] < s["reachable"]
    with np.load(out_npz) as z:
        assert z["collision_free"].shape == (len(z["x"]), len(z["y"]), len(z["psi"]))


def test_rollout_writes_path(capsys, tmp_path):
    f = tmp_path / "path.json"
    code, _, _ = run(capsys, "rollout", "7m-free", "8,2,40", "--out", str(f))
    doc = json.loads(f.read_text())
    assert code == 0 and doc["success"]
    assert set(doc["path"]) == {"s", "x", "y", "psi", "kappa", "direction"}
    assert set(doc["path"]["direction"]) == {-1}


def test_plan_writes_json(capsys, tmp_path):
    f = tmp_path / "plan.json"
    code, out, _ = run(capsys, "plan", "7m-free", "--out", str(f))
    assert code == 0, out
    doc = json.loads(f.read_text())
    assert doc["format"] == "reachpark.plan/1" and doc["success"]
    assert doc["gear_shifts"] >= 1 and len(doc["path"]["x"]) == len(doc["path"]["stage"])
    assert out.splitlines()[0].startswith("7m-free [planned by reachable]: ")
    assert doc["body_models"] == {
        "reachable_set": "exact",
        "global": "exact",
        "local": "exact",
        "verification": "exact",
    }


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["plan", "nosuch"], "unknown scenario"),
        (["plan", "7m-free", "--start", "1,2"], "--start"),
        (["plan", "7m-free", "--start", "a,b,c"], "--start"),
        (["plan", "7m-free", "--start", "2,2.9,0"], "collides"),
        (["reachable-set", "7m-free", "--resolution", "0,0.1,1"], "--resolution"),
        (["rollout", "7m-free", "8,2"], "POSE"),
        (["simulate", "7m-free", "--config", "missing.toml"], "--config"),
        (["reachable-set", "nosuch.toml"], "cannot read"),
    ],
)
def test_user_errors_are_one_line(capsys, argv, match):
    code, _out, err = run(capsys, *argv)
    assert code == 2
    assert match in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_config_overrides(capsys, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[planner.selection]\npsi_pref_deg = 50.0\n[lot]\ncorridor_widht = 3\n")
    code, _, err = run(capsys, "plan", "7m-free", "--config", str(cfg))
    assert code == 2 and "corridor_width" in err


def _choices(command: str, option: str) -> tuple[str, ...]:
    from reachpark.cli.main import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    action = next(a for a in sub.choices[command]._actions if option in a.option_strings)
    return tuple(action.choices)


def test_option_choices_are_the_registries():
    from reachpark.control.registry import CONTROLLERS, ESTIMATORS
    from reachpark.planning.config import BODY_MODELS
    from reachpark.planning.registry import METHODS
    from reachpark.simulation.config import DISTURBANCE_PROFILES, DisturbanceConfig

    assert set(DisturbanceConfig.PROFILES) <= set(_choices("simulate", "--disturbance"))
    assert _choices("simulate", "--disturbance")[: len(DISTURBANCE_PROFILES)] == (
        DISTURBANCE_PROFILES.names()
    )
    assert _choices("simulate", "--controller") == CONTROLLERS.names()
    assert _choices("simulate", "--estimator") == ESTIMATORS.names()
    assert set(_choices("simulate", "--method")) == set(METHODS.names())
    assert _choices("reachable-set", "--body") == BODY_MODELS.names()
    assert "circles8" in _choices("reachable-set", "--body")


def test_simulate_controller_and_estimator_options(tmp_path):
    from reachpark.cli.main import main

    out = tmp_path / "run"
    code = main(
        [
            "simulate", "7m-free", "--controller", "stanley", "--estimator", "ekf",
            "--disturbance", "harsh", "--out", str(out), "--no-figures",
        ]
    )  # fmt: skip
    assert code in (0, 1)
    meta = json.loads((out / "metrics.json").read_text())
    params = json.dumps(meta)
    assert '"stanley"' in params and '"ekf"' in params and '"harsh"' in params


def _record(exc: BaseException | None) -> logging.LogRecord:
    info = (type(exc), exc, None) if exc is not None else None
    return logging.LogRecord("sqlalchemy.pool", logging.ERROR, __file__, 1, "msg", (), info)


def test_a_library_error_caused_by_ctrl_c_is_not_logged():
    # a Ctrl-C in an Optuna storage query: SQLAlchemy logs the cursor it cannot close,
    # with the KeyboardInterrupt as the exception's context; the command says
    # "interrupted" on one line instead
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise RuntimeError("Cannot operate on a closed database.") from None
    except RuntimeError as exc:
        closed = exc
    assert closed.__context__ is not None
    assert not _not_interrupted(_record(closed))
    assert not _not_interrupted(_record(KeyboardInterrupt()))
    assert _not_interrupted(_record(ValueError("a real error")))
    assert _not_interrupted(_record(None))


def test_the_cli_filters_its_log_handlers(capsys):
    root = logging.getLogger()
    handler = logging.StreamHandler()
    root.addHandler(handler)
    try:
        assert run(capsys, "scenarios")[0] == 0
        assert _not_interrupted in handler.filters
    finally:
        root.removeHandler(handler)
