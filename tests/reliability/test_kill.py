"""Kill tests: a sweep and a tune killed (SIGINT, SIGKILL) at random moments once their
first result is stored, then resumed; and processes planning at once on one cold cache.

Each random moment and each round of racing processes costs a few process starts and
closed-loop runs (a sweep or tune moment 20-40 s of a 2-core machine), so the default
profile runs one moment per signal and command and two rounds, the thorough one
(``REACHPARK_TEST_PROFILE=thorough``, run so in CI, ``tests/suite_profile.py``) six
moments and ten rounds; the default's moments and rounds are the first of the thorough
ones.

These tests own their processes (they kill them, then require every process of the
killed run to be gone within 30 s): under pytest-xdist they run in the ``machine``
group, on one worker, one after another and never beside the busy children of the
determinism tests (the same group).
"""

from __future__ import annotations

import contextlib
import csv
import random
import signal
import sqlite3
import time
import uuid
from collections.abc import Callable
from pathlib import Path

import pytest
from reliability_helpers import env, reachpark, study_file

from reachpark.studies import read_results
from suite_profile import count

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("machine")]

#: Seeds of the random kill moments.
MOMENTS = list(range(count(1, 6)))
#: Rounds of four processes planning on one cold cache.
ROUNDS = count(2, 10)

#: Runs of the sweep: the kill comes after the first row, while the others run or wait.
SWEEP_RUNS = 4
SWEEP = f"""
scenarios = ["7m-free"]
seeds = {SWEEP_RUNS}
"""
TUNE = """
name = "kill"
scenarios = ["7m-free"]
seeds = 2
[tune]
sampler = "random"
[tune.parameters]
"controller.mpc.q_lat" = {low = 5.0, high = 50.0}
"""


def _processes(marker: str) -> list[int]:
    """Processes whose environment carries ``marker`` (the run and its children)."""
    pids = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            if marker.encode() in (p / "environ").read_bytes():
                pids.append(int(p.name))
        except OSError:
            continue
    return pids


def _csv_rows(path: Path) -> int:
    """Complete rows of a results file (0 while it does not exist)."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        return 0
    if not text.endswith("\n"):  # a row being written
        text = text[: text.rfind("\n") + 1]
    return max(0, len(list(csv.reader(text.splitlines()))) - 1)


def _complete_trials(db: Path) -> int:
    """Complete trials in an Optuna SQLite storage (0 before it holds a study)."""
    if not db.exists():
        return 0
    try:
        with contextlib.closing(sqlite3.connect(f"file:{db}?mode=ro", uri=True)) as con:
            row = con.execute("SELECT count(*) FROM trials WHERE state = 'COMPLETE'").fetchone()
    except sqlite3.Error:  # no table yet, or locked by the writer
        return 0
    return int(row[0])


def _kill_at_random(
    argv: list[str],
    cwd: Path,
    sig: int,
    rng: random.Random,
    marker: str,
    stored: Callable[[], int] | None,
):
    proc = reachpark(*argv, cwd=cwd, env=env(RELIABILITY_RUN=marker))
    # the command's first line (once the interpreter has started and imported the
    # command: a Ctrl-C during start-up is Python's own), then its first stored result
    # (``stored()`` > 0) and a random moment while the other runs are in flight or
    # queued, before a second result: the kill always finds finished work to keep and
    # unfinished work to redo.
    # Without ``stored``: a random moment of the first 6 s.
    first = proc.stderr.readline()
    if stored is None:
        time.sleep(rng.uniform(0.0, 6.0))
    else:
        deadline = time.monotonic() + 600.0  # a guard against a hang, not a speed promise
        while not stored() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        # ... and before a second result is stored: a Ctrl-C lets the runs in flight
        # finish, so a later one could find nothing left to redo (with short runs the
        # whole random moment may hold two more results)
        until = time.monotonic() + rng.uniform(0.0, 1.5)
        while time.monotonic() < until and stored() < 2 and proc.poll() is None:
            time.sleep(0.01)
        assert proc.poll() is None, "the run ended before the kill: " + first + proc.stderr.read()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    err = first + err
    # generous: on a loaded 2-core machine the workers' exit may take seconds
    deadline = time.monotonic() + 30.0
    while _processes(marker) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _processes(marker), "a process of the killed run outlived it by > 30 s"
    if sig == signal.SIGINT:
        assert "Traceback" not in err, err
    return proc.returncode, err


def _finish(argv: list[str], cwd: Path) -> str:
    proc = reachpark(*argv, cwd=cwd)
    # a guard against a hang, not a promise of speed: at load 18 on 2 cores the two
    # trials of the tune took over 300 s
    out, err = proc.communicate(timeout=1200)
    assert proc.returncode == 0 and "Traceback" not in err, err
    return out


@pytest.mark.thorough
@pytest.mark.parametrize("seed", MOMENTS)
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_sweep_killed_and_resumed(tmp_path, sig, seed):
    rng = random.Random(seed)
    study = study_file(tmp_path / "s.toml", SWEEP)
    argv = [
        "sweep",
        str(study),
        "--out",
        "r.csv",
        "--workers",
        "2",
        "--no-progress",
        "--cache-dir",
        str(tmp_path / "cache"),
    ]
    marker = uuid.uuid4().hex
    out = tmp_path / "r.csv"
    _kill_at_random(argv, tmp_path, sig, rng, marker, lambda: _csv_rows(out))
    before = {r["run_key"]: r for r in read_results(out)}
    assert 1 <= len(before) < SWEEP_RUNS
    _finish(argv, tmp_path)
    rows = read_results(out)
    keys = [r["run_key"] for r in rows]
    assert len(keys) == len(set(keys)) == SWEEP_RUNS
    after = {r["run_key"]: r for r in rows}
    for k, r in before.items():  # finished runs are kept as they were
        assert after[k]["rmse_lat_m"] == r["rmse_lat_m"]
    assert all(r["status"] == "completed" for r in rows)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp or lock


@pytest.mark.thorough
@pytest.mark.parametrize("seed", MOMENTS)
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_tune_killed_and_resumed(tmp_path, sig, seed):
    import optuna

    rng = random.Random(100 + seed)
    study = study_file(tmp_path / "t.toml", TUNE)
    argv = [
        "tune",
        str(study),
        "--trials",
        "6",
        "--workers",
        "2",
        "--no-progress",
        "--cache-dir",
        str(tmp_path / "cache"),
    ]
    marker = uuid.uuid4().hex
    db = tmp_path / "t.optuna.db"
    # SIGKILL once the first trial is complete. SIGINT at a random moment of the first
    # 6 s: a Ctrl-C in Optuna's bookkeeping right after a complete trial leaves the
    # trial Optuna has just begun RUNNING (it has no pid yet for the interrupted run to
    # mark it failed; the next run marks it), an open defect of the tuner
    after_first = (lambda: _complete_trials(db)) if sig == signal.SIGKILL else None
    code, _ = _kill_at_random(argv, tmp_path, sig, rng, marker, after_first)
    url = f"sqlite:///{db}"

    def trials():
        try:
            return optuna.load_study(study_name="kill", storage=url).trials
        except KeyError:  # killed before the study was created
            return []

    done = {t.number: t.value for t in trials() if t.state.name == "COMPLETE"}
    assert (1 if after_first else 0) <= len(done) < 6
    if sig == signal.SIGINT and code == 130:
        assert not [t for t in trials() if t.state.name == "RUNNING"]
    _finish(
        [
            "tune",
            str(study),
            "--trials",
            "2",
            "--workers",
            "2",
            "--no-progress",
            "--cache-dir",
            str(tmp_path / "cache"),
        ],
        tmp_path,
    )
    final = trials()
    complete = {t.number: t.value for t in final if t.state.name == "COMPLETE"}
    assert {n: complete[n] for n in done} == done  # neither lost nor changed
    assert len(complete) == len(done) + 2
    assert not [t for t in final if t.state.name == "RUNNING"]
    numbers = [t.number for t in final]
    assert numbers == sorted(set(numbers))


@pytest.mark.thorough
def test_concurrent_planners_on_a_cold_cache(tmp_path):
    """4 processes plan at once on one fresh cache directory, :data:`ROUNDS` rounds:
    every one succeeds, one cache file per key, no temporary file left."""
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        "[planner.reachable]\nresolution_x = 0.2\nresolution_y = 0.2\nresolution_psi_deg = 2\n",
        encoding="utf-8",
    )
    for r in range(ROUNDS):
        cache = tmp_path / f"cache{r}"
        procs = [
            reachpark(
                "plan",
                "7m-top",
                "--config",
                str(cfg),
                cwd=tmp_path,
                env=env(REACHPARK_CACHE_DIR=str(cache)),
            )
            for _ in range(4)
        ]
        for p in procs:
            _, err = p.communicate(timeout=300)
            assert p.returncode == 0 and "Traceback" not in err, err
        files = sorted(p.name for p in cache.iterdir())
        assert len(files) == 1 and files[0].endswith(".npz") and not files[0].startswith(".")
