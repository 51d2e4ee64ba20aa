"""The bad-input catalogue: every command and public entry point against bad input.

Each CLI row runs ``reachpark ARGV`` in-process in a fresh directory holding the row's
input files and asserts: the exit code, exactly one ``error:`` line on stderr matching
the row's pattern, no traceback, no file created and no pre-existing file changed.
Each API row asserts the :class:`reachpark.ReachparkError` subclass and its message.
"""

from __future__ import annotations

import re
import sqlite3
from dataclasses import dataclass, field

import pytest
from reliability_helpers import snapshot

import reachpark
from reachpark.errors import ConfigError, OutputError, ReachparkError, ScenarioError
from reachpark.studies.holdout import HOLDOUT_COLUMNS


@dataclass(frozen=True)
class Row:
    id: str
    argv: tuple[str, ...]
    pattern: str
    code: int = 2
    files: dict[str, str | bytes] = field(default_factory=dict)


# ----------------------------------------------------------- scenario-file contents
#: (id, TOML content, pattern of the message): every one fails while loading.
BAD_SCENARIOS: list[tuple[str, str | bytes, str]] = [
    ("wheelbase-neg", "[vehicle]\nwheelbase = -1\n", r"vehicle\.wheelbase = -1(\.0)?: expected"),
    ("wheelbase-str", '[vehicle]\nwheelbase = "x"\n', r"vehicle\.wheelbase = 'x': expected"),
    ("wheelbase-typo", "[vehicle]\nwheelbse = 2\n", r"wheelbse: unknown parameter; did you mean"),
    ("max-steer-neg", "[vehicle]\nmax_steer = -0.5\n", r"vehicle\.max_steer = -0\.5"),
    ("slot-huge", "[lot]\nslot_length = 1e9\n", r"lot: spans 1e\+09 m"),
    ("corridor-huge", "[lot]\ncorridor_length = 1e6\n", r"lot: spans 1e\+06 m"),
    ("lot-type", '[lot]\ntype = "moon"\n', r"lot\.type = 'moon'"),
    ("lot-not-table", "lot = 5\n", r"lot = 5: expected a table"),
    ("zone-bad", '[[lot.obstacle_zones]]\nx = "a"\n', r"lot\.obstacle_zones\[0\]"),
    ("start-outside", "[start]\nx = 1e3\n", r"start = \(1000\.0.*outside the lot"),
    ("start-nan", "[start]\nx = nan\n", r"start\.x = nan: expected a finite number"),
    ("start-inf", "[start]\npsi_deg = inf\n", r"start\.psi_deg = inf"),
    ("start-list", "[start]\nx = [1, 2]\n", r"start\.x = \[1, 2\]: expected a number"),
    ("seed-neg", "seed = -1\n", r"seed = -1: expected an integer seed from 0 to 92233720"),
    ("seed-huge", "seed = 18446744073709551616\n", r"seed = 18446744073709551616: expected an"),
    ("seed-frac", "seed = 1.5\n", r"seed = 1\.5: expected an integer"),
    ("seed-bool", "seed = true\n", r"seed = True: expected an integer"),
    ("horizon-0", "[controller.mpc]\nhorizon = 0\n", r"controller\.mpc\.horizon = 0: expected"),
    ("horizon-frac", "[controller.mpc]\nhorizon = 1.5\n", r"controller\.mpc\.horizon = 1\.5"),
    ("horizon-typo", "[controller.mpc]\nhorizn = 3\n", r"horizn: unknown parameter"),
    ("res-zero", "[planner.reachable]\nresolution_x = 0\n", r"resolution_x = 0(\.0)?: expected"),
    ("body-bad", '[planner.reachable]\nbody = "blob"\n', r"body = 'blob': expected one of"),
    ("verify-step", "[planner]\nverify_step = 1.0\n", r"planner\.verify_step = 1\.0"),
    ("profile-bad", '[disturbance]\nprofile = "storm"\n', r"disturbance\.profile = 'storm'"),
    ("plant-unknown", "[plant]\nfoo = 1\n", r"plant\.foo: unknown parameter"),
    ("top-unknown", "wheels = 4\n", r"wheels: unknown key"),
    ("name-int", "name = 5\n", r"name = 5: expected a string"),
    ("not-toml", "this is not toml\n", r"invalid TOML"),
    ("not-utf8", b"\xff\xfe[vehicle]\n", r"not a UTF-8 text file"),
]

_LOADERS = {
    "plan": ("plan", "{f}"),
    "simulate": ("simulate", "{f}"),
    "rollout": ("rollout", "{f}", "8,2,40"),
    "reachable-set": ("reachable-set", "{f}"),
}


def _scenario_rows() -> list[Row]:
    rows = []
    for sid, text, pat in BAD_SCENARIOS:
        for cmd, argv in _LOADERS.items():
            rows.append(
                Row(
                    f"scenario-{sid}-{cmd}",
                    tuple(a.format(f="bad.toml") for a in argv),
                    rf"reachpark {cmd}: error: bad\.toml: .*{pat}",
                    files={"bad.toml": text},
                )
            )
    return rows


def _config_rows() -> list[Row]:
    """The same contents as ``--config`` overrides of a built-in scenario: the
    message blames the config file, with the full dotted name."""
    skip = {"lot-not-table", "lot-type", "zone-bad", "top-unknown", "name-int"}
    rows = []
    for sid, text, pat in BAD_SCENARIOS:
        if sid in skip:
            continue
        for cmd in ("plan", "simulate"):
            rows.append(
                Row(
                    f"config-{sid}-{cmd}",
                    (cmd, "7m-free", "--config", "cfg.toml"),
                    rf"reachpark {cmd}: error: --config cfg\.toml: .*{pat}",
                    files={"cfg.toml": text},
                )
            )
    return rows


# ------------------------------------------------------------------- study files
_S = 'scenarios = ["7m-free"]\n'
BAD_STUDIES: list[tuple[str, str | bytes, str]] = [
    ("no-scenarios", "scenarios = []\n", r"scenarios = \[\]: expected a list"),
    ("unknown-scenario", 'scenarios = ["8m-free"]\n', r"8m-free: unknown scenario"),
    ("missing-file", 'scenarios = ["missing.toml"]\n', r"cannot read scenario file"),
    ("seeds-0", _S + "seeds = 0\n", r"seeds = 0: expected 1 to"),
    ("seeds-huge", _S + "seeds = 1e12\n", r"seeds = 1000000000000\.0: expected 1 to 100000"),
    ("seeds-dup", _S + "seeds = [1, 1]\n", r"duplicate seeds"),
    ("seeds-str", _S + 'seeds = "a"\n', r"seeds = 'a': expected an integer"),
    ("mode-bad", _S + 'mode = "cross"\n', r"mode = 'cross'"),
    ("top-unknown", _S + "sedes = 3\n", r"sedes: unknown key; did you mean 'seeds'"),
    ("name-empty", _S + 'name = ""\n', r"name = '': expected a non-empty string"),
    ("metric-bad", _S + 'metrics = ["rmse"]\n', r"metrics\[0\] = 'rmse': unknown metric"),
    (
        "param-typo",
        _S + '[parameters]\n"controller.mpc.horizn" = [10, 20]\n',
        r"unknown parameter; did you mean",
    ),
    ("param-empty", _S + '[parameters]\n"controller.mpc.horizon" = []\n', r"no values"),
    (
        "param-no-how",
        _S + '[parameters]\n"controller.mpc.horizon" = {low = 10, high = 20}\n',
        r"give exactly one of",
    ),
    (
        "param-num-huge",
        _S + '[parameters]\n"controller.mpc.horizon" = {low = 10, high = 20, num = 1e9}\n',
        r"horizon\.num = 1000000000\.0: expected 1 to 100000",
    ),
    ("param-seed", _S + '[parameters]\n"seed" = [1, 2]\n', r"parameters\.seed: cannot be set"),
    (
        "override-bad",
        _S + '[overrides]\n"controller.mpc.horizon" = -1\n',
        r"overrides.*controller\.mpc\.horizon = -1",
    ),
    (
        "zip-lengths",
        _S + 'mode = "zip"\n[parameters]\n"controller.mpc.horizon" = [10, 20]\n'
        '"controller.mpc.q_lat" = [1.0]\n',
        r"every parameter needs as many values",
    ),
    ("tune-empty", _S + "[tune]\nsampler = 'tpe'\n", r"tune\.parameters: expected a table"),
    (
        "tune-bounds",
        _S + '[tune.parameters]\n"controller.mpc.q_lat" = {low = 5.0, high = 1.0}\n',
        r"expected low < high",
    ),
    (
        "tune-sampler",
        _S + '[tune]\nsampler = "grid"\n[tune.parameters]\n"controller.mpc.q_lat" = '
        "{low = 1.0, high = 5.0}\n",
        r"tune\.sampler = 'grid'",
    ),
    ("tune-not-table", _S + '[tune.parameters]\n"controller.mpc.q_lat" = 5\n', r"expected a table"),
    (
        "tune-weight",
        _S + '[tune.parameters]\n"controller.mpc.q_lat" = {low = 1.0, high = 5.0}\n'
        "[tune.objective]\nweights = {nope = 1.0}\n",
        r"weights\.nope: unknown metric",
    ),
    (
        "tune-weight-negative",
        _S + '[tune.parameters]\n"controller.mpc.q_lat" = {low = 1.0, high = 5.0}\n'
        "[tune.objective]\nweights = {rmse_lat_m = -1.0}\n",
        r"weights\.rmse_lat_m = -1\.0: expected a weight >= 0",
    ),
    (
        "tune-weight-all-zero",
        _S + '[tune.parameters]\n"controller.mpc.q_lat" = {low = 1.0, high = 5.0}\n'
        "[tune.objective]\nweights = {rmse_lat_m = 0.0, rmse_psi_rad = 0}\n",
        r"expected at least one weight > 0",
    ),
    ("not-toml", "scenarios = [\n", r"invalid TOML"),
    ("not-utf8", b"\xff\xfescenarios = []\n", r"not a UTF-8 text file"),
]


def _study_rows() -> list[Row]:
    rows = []
    for sid, text, pat in BAD_STUDIES:
        for cmd, extra in (
            ("sweep", ("--workers", "0")),
            ("tune", ("--trials", "1")),
            ("holdout", ("--out", "c.csv")),
        ):
            rows.append(
                Row(
                    f"study-{sid}-{cmd}",
                    (cmd, "study.toml", *extra),
                    rf"reachpark {cmd}: error: study\.toml: .*{pat}",
                    files={"study.toml": text},
                )
            )
    return rows


_GOOD_STUDY = (
    _S
    + "seeds = 1\n"
    + '[tune.parameters]\n"controller.mpc.q_lat" = {low = 1.0, high = 50.0}\n'
    + '[overrides]\n"planner.reachable.resolution_x" = 0.3\n'
)
_HUGE = (
    _S
    + "[parameters]\n"
    + "".join(
        f'"controller.mpc.{k}" = {{low = 1.0, high = 2.0, num = 10000}}\n'
        for k in ("q_lat", "q_psi", "q_steer", "r_rate")
    )
)
_FOREIGN_CSV = "t,x,y,psi\n0,1,2,3\n0.1,1.1,2.1,3.1\n"
_OTHER_RESULTS = (
    "run_key,scenario,point,seed,status,success,message\n"
    "0123456789abcdef,7m-free,0,0,completed,True,ok\n"
)
_RUN = {
    "plan.json": '{"format": "reachpark.plan/1", "success": true}',
    "metrics.json": '{"format": "reachpark.metrics/1", "success": true, "status": "completed"}',
}


def _run_dir(prefix: str, **files: str | bytes) -> dict[str, str | bytes]:
    out: dict[str, str | bytes] = {f"{prefix}/{k}": v for k, v in _RUN.items()}
    out.update({f"{prefix}/{k}": v for k, v in files.items()})
    return out


OTHER_ROWS: list[Row] = [
    # --- command-line values
    Row("scenario-unknown", ("plan", "8m-free"), r"8m-free: unknown scenario; expected"),
    Row("scenario-missing-file", ("plan", "nope.toml"), r"nope\.toml: cannot read scenario"),
    Row("plan-no-scenario", ("plan",), r"SCENARIO: required"),
    Row("plan-both", ("plan", "7m-free", "--tpcap", "perp-basic"), r"expected one of them"),
    Row("tpcap-unknown", ("plan", "--tpcap", "nope"), r"nope: no such TPCAP case"),
    Row("tpcap-parallel", ("plan", "--tpcap", "parallel"), r"plan it with --direct"),
    Row("tpcap-garbage", ("plan", "--tpcap", "c.csv"), r"c\.csv", files={"c.csv": "1,2,x\n"}),
    Row("tpcap-binary", ("plan", "--tpcap", "c.csv"), r"not a text file", files={"c.csv": b"\xff"}),
    Row("start-2", ("plan", "7m-free", "--start", "1,2"), r"--start .*expected 3 comma"),
    Row("start-words", ("plan", "7m-free", "--start", "a,b,c"), r"expected 3 comma-separated"),
    Row("start-nan", ("plan", "7m-free", "--start", "nan,0,0"), r"expected 3 comma-separated"),
    Row("start-far", ("plan", "7m-free", "--start", "100,0,0"), r"outside the lot"),
    Row("start-wall", ("plan", "7m-free", "--start", "0,0,90"), r"collides with a restricted"),
    Row("psi-pref-word", ("plan", "7m-free", "--psi-pref", "abc"), r"invalid float value"),
    Row("plot-suffix", ("plan", "7m-free", "--plot", "p.xyz"), r"--plot p\.xyz: unknown file"),
    Row(
        "out-dir", ("plan", "7m-free", "--out", "d"), r"--out d: is a directory", files={"d/x": ""}
    ),
    Row("out-suffix", ("plan", "7m-free", "--out", "p.txt"), r"--out p\.txt: unknown file type"),
    Row("method-both", ("plan", "7m-free", "--direct", "--method", "reachable"), r"one method"),
    Row("frame-bad", ("plan", "7m-free", "--frame", "moon"), r"invalid choice"),
    Row("seed-neg", ("simulate", "7m-free", "--seed", "-1"), r"seed = -1: expected an integer"),
    Row("seed-frac", ("simulate", "7m-free", "--seed", "1.5"), r"invalid int value"),
    Row("seed-word", ("simulate", "7m-free", "--seed", "abc"), r"invalid int value"),
    Row("disturbance-bad", ("simulate", "7m-free", "--disturbance", "storm"), r"invalid choice"),
    Row(
        "horizon-huge",
        ("simulate", "7m-free", "--config", "h.toml"),
        r"controller\.mpc\.horizon = 100000: needs about 1\.16 TiB",
        files={"h.toml": "[controller.mpc]\nhorizon = 100000\n"},
    ),
    Row(
        "sim-out-file",
        ("simulate", "7m-free", "--out", "f"),
        r"f: exists and is not a directory",
        files={"f": "keep me"},
    ),
    Row(
        "sim-out-foreign-dir",
        ("simulate", "7m-free", "--out", "d"),
        r"d: a directory that is not a reachpark run directory",
        files={"d/notes.txt": "mine"},
    ),
    Row("rollout-pose", ("rollout", "7m-free", "1,2"), r"POSE .*expected 3 comma"),
    Row(
        "rollout-out-dir",
        ("rollout", "7m-free", "8,2,40", "--out", "d"),
        r"is a directory",
        files={"d/x": ""},
    ),
    Row("rs-res-zero", ("reachable-set", "7m-free", "--resolution", "0,1,1"), r"positive steps"),
    Row("rs-res-words", ("reachable-set", "7m-free", "--resolution", "a,b,c"), r"3 comma"),
    Row("rs-res-two", ("reachable-set", "7m-free", "--resolution", "1,1"), r"3 comma"),
    Row(
        "rs-res-huge",
        ("reachable-set", "7m-free", "--resolution", "0.001,0.001,0.01"),
        r"5\.78e\+11 poses: needs about 1\.05 TiB of memory",
    ),
    Row(
        "rs-res-big",
        ("reachable-set", "7m-free", "--resolution", "0.003,0.003,0.1"),
        r"needs about 12 GiB of memory, more than the limit",
    ),
    Row("rs-body", ("reachable-set", "7m-free", "--body", "blob"), r"invalid choice"),
    Row("rs-out-suffix", ("reachable-set", "7m-free", "--out", "rs.txt"), r"unknown file type"),
    Row("rs-plot-suffix", ("reachable-set", "7m-free", "--plot", "p.xyz"), r"unknown file type"),
    Row("reproduce-jobs", ("reproduce", "--jobs", "0"), r"--jobs = 0: expected an integer >= 1"),
    # --- report
    Row("report-missing", ("report", "nope"), r"nope: not a directory"),
    Row("report-file", ("report", "f"), r"f: not a directory", files={"f": "x"}),
    Row("report-empty-dir", ("report", "d"), r"d: not a run directory", files={"d/x": ""}),
    Row(
        "report-plan-only",
        ("report", "d"),
        r"no metrics\.json",
        files={"d/plan.json": _RUN["plan.json"]},
    ),
    Row(
        "report-bad-json",
        ("report", "d"),
        r"metrics\.json: invalid JSON",
        files={**_run_dir("d"), "d/metrics.json": "{"},
    ),
    Row(
        "report-json-list",
        ("report", "d"),
        r"metrics\.json: expected a JSON object",
        files={**_run_dir("d"), "d/metrics.json": "[1, 2]"},
    ),
    Row(
        "report-json-binary",
        ("report", "d"),
        r"plan\.json: not a UTF-8 text file",
        files={**_run_dir("d"), "d/plan.json": b"\xff\xfe"},
    ),
    Row(
        "report-traj-cut",
        ("report", "d"),
        r"trajectory\.csv: line 3 has 2 fields, the header 4",
        files=_run_dir("d", **{"trajectory.csv": "t,x,y,psi\n0,0,0,0\n1,2"}),
    ),
    Row(
        "report-traj-garbage",
        ("report", "d"),
        r"trajectory\.csv: line 2: expected numbers",
        files=_run_dir("d", **{"trajectory.csv": "t,x,y,psi\na,b,c,d\n"}),
    ),
    Row(
        "report-traj-header",
        ("report", "d"),
        r"trajectory\.csv: not a trajectory file \(no column",
        files=_run_dir("d", **{"trajectory.csv": "hello world\n1\n"}),
    ),
    Row(
        "report-traj-binary",
        ("report", "d"),
        r"trajectory\.csv: not a trajectory file \(not UTF-8",
        files=_run_dir("d", **{"trajectory.csv": b"\x00\xff\xfe"}),
    ),
    Row(
        "report-digest",
        ("report", "d"),
        r"trajectory\.csv was changed or comes from another run",
        files={
            **_run_dir("d", **{"trajectory.csv": "t,x,y,psi\n0,0,0,0\n"}),
            "d/metrics.json": '{"format": "reachpark.metrics/1", "success": true, '
            '"files": {"trajectory.csv": "00"}}',
        },
    ),
    Row(
        "report-listed-missing",
        ("report", "d"),
        r"trajectory\.csv of this run is missing",
        files={
            **_run_dir("d"),
            "d/metrics.json": '{"format": "reachpark.metrics/1", "success": true, '
            '"files": {"trajectory.csv": "00"}}',
        },
    ),
    # --- sweep outputs and limits
    Row(
        "sweep-foreign-csv",
        ("sweep", "s.toml", "--workers", "0", "--out", "trajectory.csv"),
        r"trajectory\.csv: not a results file of 'reachpark sweep'",
        files={"s.toml": _GOOD_STUDY, "trajectory.csv": _FOREIGN_CSV},
    ),
    Row(
        "sweep-binary-csv",
        ("sweep", "s.toml", "--workers", "0", "--out", "r.csv"),
        r"r\.csv: not a results file",
        files={"s.toml": _GOOD_STUDY, "r.csv": b"\xff\xfe\x00garbage\n"},
    ),
    Row(
        "sweep-other-study",
        ("sweep", "s.toml", "--workers", "0", "--out", "r.csv"),
        r"r\.csv: 1 of its 1 rows are no runs of study 's'",
        files={"s.toml": _GOOD_STUDY, "r.csv": _OTHER_RESULTS},
    ),
    Row(
        "sweep-garbage-parquet",
        ("sweep", "s.toml", "--workers", "0", "--out", "r.parquet"),
        r"r\.parquet: not a results file .*not a readable Parquet",
        files={"s.toml": _GOOD_STUDY, "r.parquet": "not parquet"},
    ),
    Row(
        "sweep-out-txt",
        ("sweep", "s.toml", "--workers", "0", "--out", "r.txt"),
        r"expected a \.csv or \.parquet file",
        files={"s.toml": _GOOD_STUDY},
    ),
    Row(
        "sweep-out-dir",
        ("sweep", "s.toml", "--workers", "0", "--out", "d.csv"),
        r"d\.csv: is a directory",
        files={"s.toml": _GOOD_STUDY, "d.csv/x": ""},
    ),
    Row(
        "sweep-workers",
        ("sweep", "s.toml", "--workers", "-1"),
        r"--workers -1: expected a number >= 0",
        files={"s.toml": _GOOD_STUDY},
    ),
    Row(
        "sweep-huge-grid",
        ("sweep", "h.toml", "--workers", "0"),
        r"1e\+16 runs, about 4\.17e\+12 CPU hours",
        files={"h.toml": _HUGE},
    ),
    # --- tune
    Row(  # --trials 0 exports the stored best trial: without a storage, nothing to export
        "tune-trials-0",
        ("tune", "s.toml", "--trials", "0"),
        r"no tuning results \(s\.optuna\.db does not exist\)",
        files={"s.toml": _GOOD_STUDY},
    ),
    Row(
        "tune-trials-negative",
        ("tune", "s.toml", "--trials", "-2"),
        r"--trials",
        files={"s.toml": _GOOD_STUDY},
    ),
    Row(
        "tune-no-section",
        ("tune", "s.toml", "--trials", "1"),
        r"s\.toml: no \[tune\] section",
        files={"s.toml": _S},
    ),
    *(
        Row(
            f"tune-storage-{sid}",
            ("tune", "s.toml", "--trials", "1", "--workers", "0", "--storage", url),
            pat,
            files={"s.toml": _GOOD_STUDY, "f.db": "not a database\n"},
        )
        for sid, url, pat in (
            ("scheme", "notaurl://x", r"storage = 'notaurl://x': cannot open the Optuna storage"),
            ("no-scheme", "x.db", r"storage = 'x\.db': expected an SQLAlchemy URL"),
            ("no-dir", "sqlite:////nonexistent/x.db", r"no directory /nonexistent"),
            ("not-db", "sqlite:///f.db", r"f\.db is not an SQLite database"),
            ("is-dir", "sqlite:///.", r"is a directory"),
            ("postgres", "postgresql://u@127.0.0.1:1/db", r"cannot open the Optuna storage"),
            ("mysql", "mysql://u@127.0.0.1:1/db", r"cannot open the Optuna storage"),
        )
    ),
]

# --- holdout (a stored tuning study, or --best FILE) and the report's --holdout
_HOLD_STUDY = _GOOD_STUDY.replace(
    "[tune.parameters]", '[tune]\nholdout_seeds = "0:3"\n[tune.parameters]'
)
_BEST = "[controller.mpc]\nq_lat = 3.0\n"
_HOLDOUT_CSV = (
    ",".join(HOLDOUT_COLUMNS)
    + "\n"
    + ",".join(
        '"{}"' if c == "params" else "x" if c in ("study", "variant") else ""
        for c in HOLDOUT_COLUMNS
    )
    + "\n"
)
_HOLD = ("holdout", "s.toml", "--out", "c.csv", "--workers", "0")
HOLDOUT_ROWS = [
    Row(
        "holdout-no-db",
        _HOLD,
        r"s\.toml: no tuning results \(s\.optuna\.db does not exist\); run 'reachpark tune "
        r"s\.toml --trials N' first",
        files={"s.toml": _GOOD_STUDY},
    ),
    Row("holdout-no-section", _HOLD, r"s\.toml: no \[tune\] section", files={"s.toml": _S}),
    Row(
        "holdout-study-seeds-overlap",
        _HOLD,
        r"s\.toml: tune\.holdout_seeds = '0:3': overlaps the tuning seeds \(0 to 0 of 0:1\)",
        files={"s.toml": _HOLD_STUDY},
    ),
    Row(
        "holdout-seeds-overlap",
        (*_HOLD, "--seeds", "0:5"),
        r"--seeds \(study s\.toml\) = '0:5': overlaps the tuning seeds",
        files={"s.toml": _GOOD_STUDY},
    ),
    Row(
        "holdout-seeds-bad",
        (*_HOLD, "--seeds", "12"),
        r"--seeds \(study s\.toml\) = '12': expected \"START:STOP\"",
        files={"s.toml": _GOOD_STUDY},
    ),
    Row(
        "holdout-best-count",
        (*_HOLD, "--best", "b.toml", "--best", "b.toml"),
        r"--best given 2 time\(s\) for 1 studies",
        files={"s.toml": _GOOD_STUDY, "b.toml": _BEST},
    ),
    Row(
        "holdout-best-missing",
        (*_HOLD, "--best", "nope.toml"),
        r"nope\.toml: cannot read",
        files={"s.toml": _GOOD_STUDY},
    ),
    Row(
        "holdout-best-key",
        (*_HOLD, "--best", "b.toml"),
        r"b\.toml: controller\.mpc\.horizon: not a tuned parameter of s\.toml",
        files={"s.toml": _GOOD_STUDY, "b.toml": "[controller.mpc]\nhorizon = 3\n"},
    ),
    Row(
        "holdout-twice",
        ("holdout", "s.toml", "s.toml", "--out", "c.csv", "--best", "b.toml", "--best", "b.toml"),
        r"study 's' given twice",
        files={"s.toml": _GOOD_STUDY, "b.toml": _BEST},
    ),
    Row(
        "holdout-out-suffix",
        ("holdout", "s.toml", "--out", "c.txt"),
        r"--out c\.txt: unknown file type; expected \.csv",
        files={"s.toml": _GOOD_STUDY},
    ),
    Row(
        "holdout-out-foreign",
        (*_HOLD, "--best", "b.toml"),
        r"c\.csv: not a comparison file of 'reachpark holdout'.*refusing to overwrite it",
        files={"s.toml": _GOOD_STUDY, "b.toml": _BEST, "c.csv": _FOREIGN_CSV},
    ),
    Row(
        "holdout-out-no-dir",
        ("holdout", "s.toml", "--out", "nodir/c.csv"),
        r"--out nodir/c\.csv: no directory nodir",
        files={"s.toml": _GOOD_STUDY},
    ),
    Row(
        "holdout-runs-file",
        (*_HOLD, "--runs", "f"),
        r"--runs f: is a file; expected a directory",
        files={"s.toml": _GOOD_STUDY, "f": "x"},
    ),
    Row(
        "holdout-runs-foreign",
        (*_HOLD, "--best", "b.toml", "--runs", "r"),
        r"r/s\.csv: 1 of its 1 rows are no runs of study 's-holdout'",
        files={"s.toml": _GOOD_STUDY, "b.toml": _BEST, "r/s.csv": _OTHER_RESULTS},
    ),
    Row(
        "report-holdout-missing",
        ("report", "--holdout", "nope.csv", "--out", "rep"),
        r"--holdout nope\.csv: no such file",
    ),
    Row(
        "report-holdout-foreign",
        ("report", "--holdout", "c.csv", "--out", "rep"),
        r"--holdout c\.csv: not a comparison file of 'reachpark holdout'",
        files={"c.csv": _FOREIGN_CSV},
    ),
    Row(
        "report-holdout-no-report",
        ("report", "--holdout", "c.csv", "--out", "rep"),
        r"--out rep: no report there",
        files={"c.csv": _HOLDOUT_CSV},
    ),
    Row(
        "reproduce-holdout-missing",
        ("reproduce", "--holdout", "nope.csv", "--out", "rep"),
        r"--holdout nope\.csv: no such file",
    ),
]


def _foreign_sqlite() -> bytes:
    """The bytes of an SQLite database of another application (one table)."""
    con = sqlite3.connect(":memory:")
    con.execute("CREATE TABLE accounts (id INTEGER PRIMARY KEY, name TEXT)")
    con.execute("INSERT INTO accounts (name) VALUES ('mine')")
    con.commit()
    data = con.serialize()
    con.close()
    return bytes(data)


#: Issue 23: an output that is an input, tuned values no tuner chose, a foreign database.
ROUND_TWO_ROWS = [
    *(
        Row(
            f"out-is-input-{cmd}",
            argv,
            pat,
            files={"s.toml": _GOOD_STUDY, "b.toml": _BEST, "c.toml": "[plant]\n"},
        )
        for cmd, argv, pat in (
            (
                "tune",
                ("tune", "s.toml", "--trials", "1", "--out", "s.toml"),
                r"--out s\.toml: is the input STUDY",
            ),
            (
                "tune-storage",
                ("tune", "s.toml", "--trials", "1", "--storage", "sqlite:///s.toml"),
                r"--storage s\.toml: is the input STUDY",
            ),
            ("sweep", ("sweep", "s.toml", "--out", "s.toml"), r"--out s\.toml: is the input STUDY"),
            (
                "holdout-best",
                ("holdout", "s.toml", "--best", "b.toml", "--out", "b.toml"),
                r"--out b\.toml: is the input --best",
            ),
            (
                "plan-config",
                ("plan", "7m-free", "--config", "c.toml", "--out", "c.toml"),
                r"--out c\.toml: is the input --config",
            ),
            (
                "plan-scenario",
                ("plan", "c.toml", "--plot", "./c.toml"),
                r"--plot \./c\.toml: is the input SCENARIO",
            ),
            (
                "rollout",
                ("rollout", "7m-free", "8,2,40", "--config", "c.toml", "--out", "c.toml"),
                r"is the input --config",
            ),
        )
    ),
    Row(
        "report-out-is-run",
        ("report", "r", "--out", "r"),
        r"--out r: is the input RUN_DIR r",
        files=_run_dir("r"),
    ),
    *(
        Row(
            f"holdout-best-{bid}",
            (*_HOLD, "--best", "b.toml"),
            rf"b\.toml: controller\.mpc\.q_lat = {pat}",
            files={"s.toml": _GOOD_STUDY, "b.toml": f"[controller.mpc]\nq_lat = {value}\n"},
        )
        for bid, value, pat in (
            ("nan", "nan", r"nan: expected a finite number"),
            ("inf", "inf", r"inf: expected a finite number"),
            ("above", "51.0", r"51\.0: expected a value of the tuning range \[1\.0, 50\.0\]"),
            ("below", "-3", r"-3: expected a value of the tuning range"),
            ("string", '"3"', r"'3': expected a finite number"),
            ("bool", "true", r"True: expected a finite number"),
        )
    ),
    Row(
        "report-out-not-a-report",
        ("report", "r", "--out", "mine"),
        r"mine: a non-empty directory that holds no report \(no report\.json\)",
        files={**_run_dir("r"), "mine/index.html": "<p>mine</p>"},
    ),
    Row(
        "report-out-dot-not-a-report",
        ("report", "r", "--out", "."),
        r"a non-empty directory that holds no report",
        files={**_run_dir("r"), "index.html": "<p>mine</p>", "summary.md": "mine"},
    ),
    Row(
        "reproduce-out-not-a-report",
        ("reproduce", "--out", "mine"),
        r"mine: a non-empty directory that holds no report",
        files={"mine/figures/x.png": b"\x89PNG", "mine/runs/a/plan.json": "{}"},
    ),
    *(
        Row(f"special-file-{cmd}", argv, r"/dev/zero: not a regular file \(a character device\)")
        for cmd, argv in (
            ("config", ("plan", "7m-free", "--config", "/dev/zero")),
            ("scenario", ("rollout", "/dev/zero", "8,2,40")),
            ("tpcap", ("plan", "--tpcap", "/dev/zero")),
            ("study", ("sweep", "/dev/zero")),
        )
    ),
    Row(
        "special-file-directory",
        ("plan", "7m-free", "--config", "d.toml"),
        r"d\.toml: not a regular file \(a directory\)",
        files={"d.toml/x": "x"},
    ),
    Row(
        "tune-storage-foreign-db",
        ("tune", "s.toml", "--trials", "1", "--workers", "0", "--storage", "sqlite:///other.db"),
        r"other\.db is a database of another application \(tables accounts\)",
        files={"s.toml": _GOOD_STUDY, "other.db": _foreign_sqlite()},
    ),
    Row(
        "report-metrics-success-string",
        ("report", "r", "--out", "rep"),
        r"r/metrics\.json: success = 'no': expected true or false",
        files=_run_dir(
            "r", **{"metrics.json": '{"format": "reachpark.metrics/1", "success": "no"}'}
        ),
    ),
    Row(
        "report-metrics-status-number",
        ("report", "r", "--out", "rep"),
        r"status = 5: expected a JSON str",
        files=_run_dir(
            "r",
            **{"metrics.json": '{"format": "reachpark.metrics/1", "success": true, "status": 5}'},
        ),
    ),
    Row(
        "report-metrics-nan",
        ("report", "r", "--out", "rep"),
        r"rmse_lat_m = nan: expected a finite number or null",
        files=_run_dir(
            "r",
            **{
                "metrics.json": '{"format": "reachpark.metrics/1", "success": true, '
                '"rmse_lat_m": NaN}'
            },
        ),
    ),
]

ROWS = (
    _scenario_rows() + _config_rows() + _study_rows() + OTHER_ROWS + HOLDOUT_ROWS + ROUND_TWO_ROWS
)


def test_catalogue_size():
    assert len(ROWS) >= 150
    assert len({r.id for r in ROWS}) == len(ROWS)


@pytest.mark.parametrize("row", ROWS, ids=lambda r: r.id)
def test_cli_bad_input(row: Row, cli, tmp_path, monkeypatch):
    for name, content in row.files.items():
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            p.write_bytes(content)
        else:
            p.write_text(content, encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    before = snapshot(tmp_path)
    code, _, err = cli(*row.argv)
    assert "Traceback" not in err, err
    assert code == row.code, err
    errors = [line for line in err.splitlines() if ": error: " in line or "error:" in line]
    assert len(errors) == 1, err
    assert re.search(row.pattern, errors[0]), errors[0]
    assert snapshot(tmp_path) == before, "the command changed or left files"


# ------------------------------------------------------------------- public API
def _scen():
    return reachpark.load_scenario("7m-free")


API_ROWS = [
    ("plan-name", lambda: reachpark.plan("7m-free"), ConfigError, r"scenario = '7m-free'.*load_"),
    ("plan-none", lambda: reachpark.plan(None), ConfigError, r"scenario = None"),
    ("plan-start-str", lambda: reachpark.plan(_scen(), start="8,2,0"), ConfigError, r"start ="),
    ("plan-start-2", lambda: reachpark.plan(_scen(), start=(1, 2)), ConfigError, r"three finite"),
    (
        "plan-start-nan",
        lambda: reachpark.plan(_scen(), start=(1, 2, float("nan"))),
        ConfigError,
        r"three finite",
    ),
    ("plan-rs", lambda: reachpark.plan(_scen(), reachable_set="x"), ConfigError, r"reachable_set"),
    ("plan-cache", lambda: reachpark.plan(_scen(), cache_dir=5), ConfigError, r"cache_dir = 5"),
    ("plan-psi", lambda: reachpark.plan(_scen(), psi_pref_deg="a"), ConfigError, r"psi_pref_deg"),
    ("planner-name", lambda: reachpark.Planner("7m-free"), ConfigError, r"scenario = '7m-free'"),
    ("planner-progress", lambda: reachpark.Planner(_scen(), progress=5), ConfigError, r"progress"),
    ("sim-name", lambda: reachpark.simulate("7m-free"), ConfigError, r"scenario = '7m-free'"),
    ("sim-seed-str", lambda: reachpark.simulate(_scen(), seed="5"), ConfigError, r"seed = '5'"),
    ("sim-seed-abc", lambda: reachpark.simulate(_scen(), seed="abc"), ConfigError, r"seed = 'abc'"),
    ("sim-seed-frac", lambda: reachpark.simulate(_scen(), seed=5.9), ConfigError, r"seed = 5\.9"),
    ("sim-seed-bool", lambda: reachpark.simulate(_scen(), seed=True), ConfigError, r"seed = True"),
    ("sim-seed-neg", lambda: reachpark.simulate(_scen(), seed=-1), ConfigError, r"seed = -1"),
    (
        "sim-standstill",
        lambda: reachpark.simulate(_scen(), standstill_steering="no"),
        ConfigError,
        r"standstill_steering = 'no': expected True or False",
    ),
    (
        "sim-standstill-int",
        lambda: reachpark.simulate(_scen(), standstill_steering=1),
        ConfigError,
        r"standstill_steering = 1",
    ),
    (
        "sim-disturbance",
        lambda: reachpark.simulate(_scen(), disturbance=5),
        ConfigError,
        r"disturbance = 5: expected a profile name",
    ),
    (
        "sim-disturbance-name",
        lambda: reachpark.simulate(_scen(), disturbance="storm"),
        ConfigError,
        r"storm",
    ),
    ("sim-plan", lambda: reachpark.simulate(_scen(), plan="x"), ConfigError, r"plan = 'x'"),
    ("sim-planner", lambda: reachpark.simulate(_scen(), planner="x"), ConfigError, r"planner"),
    (
        "sim-horizon",
        lambda: reachpark.simulate(_scen().with_overrides({"controller.mpc.horizon": 100000})),
        ConfigError,
        r"needs about 1\.16 TiB",
    ),
    ("load-unknown", lambda: reachpark.load_scenario("8m-free"), ScenarioError, r"unknown"),
    (
        "override-typo",
        lambda: _scen().with_overrides({"vehicle.wheelbse": 2}),
        ConfigError,
        r"did you mean",
    ),
    (
        "override-nested",
        lambda: _scen().with_overrides({"vehicle.wheelbase": -1}),
        ConfigError,
        r"^vehicle\.wheelbase = -1",
    ),
    (
        "override-mpc",
        lambda: _scen().with_overrides({"controller.mpc.horizon": -3}),
        ConfigError,
        r"^controller\.mpc\.horizon = -3",
    ),
    (
        "override-start",
        lambda: _scen().with_overrides({"start.x": "a"}),
        ConfigError,
        r"^start\.x = 'a'",
    ),
    (
        "override-res",
        lambda: _scen().with_overrides({"planner.reachable.resolution_x": -1}),
        ConfigError,
        r"^planner\.reachable\.resolution_x = -1",
    ),
    ("tpcap-unknown", lambda: reachpark.load_tpcap("nope"), ScenarioError, r"nope"),
]


@pytest.mark.parametrize(("name", "call", "exc", "pattern"), API_ROWS, ids=[r[0] for r in API_ROWS])
def test_api_bad_input(name, call, exc, pattern):
    with pytest.raises(exc) as info:
        call()
    assert isinstance(info.value, ReachparkError)
    assert re.search(pattern, str(info.value)), str(info.value)
    assert "\n" not in str(info.value)


def test_output_error_is_oserror_and_reachpark_error():
    assert issubclass(OutputError, OSError) and issubclass(OutputError, ReachparkError)


def test_a_few_rows_as_real_processes(tmp_path):
    """The same behaviour through the console entry point in a fresh interpreter."""
    from reliability_helpers import reachpark as proc

    picks = [
        r
        for r in ROWS
        if r.id
        in ("scenario-not-utf8-plan", "plot-suffix", "report-traj-cut", "tune-storage-scheme")
    ]
    for row in picks:
        d = tmp_path / row.id
        d.mkdir()
        for name, content in row.files.items():
            p = d / name
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_bytes(content if isinstance(content, bytes) else content.encode())
        p = proc(*row.argv, cwd=d)
        _, err = p.communicate(timeout=120)
        assert p.returncode == row.code and "Traceback" not in err, err
        assert re.search(row.pattern, err.strip().splitlines()[-1]), err
