"""Benchmark of the 1000-run campaign (``examples/campaign.toml``) on local workers.

Target: the whole campaign (2 cases x 4 controllers x 125 seeds, the "harsh" profile
with the pose EKF) in at most 5 minutes on 2 workers, i.e. >= 3.33 runs/s.

What it does:

1. writes the campaign with ``--fraction`` of its seeds (default 0.2: 25 seeds, 200
   runs; ``--fraction 1`` runs all 1000) into a temporary directory;
2. warms a fresh reachable-set cache with a one-seed copy (the sets are computed once
   per lot; not part of the throughput);
3. times ``reachpark sweep STUDY --workers N --out r.csv`` (the command a user runs) and
   prints runs/s, the projected time of 1000 runs, the median CPU time per run by
   controller (from the results file), and whether the target is met;
4. resume: runs the same command on a second output, interrupts it (SIGINT) half-way,
   runs it again and checks that every run is recorded exactly once and the runs
   finished before the interrupt are kept as they were (the kill tests of
   ``tests/reliability/test_kill.py`` cover SIGKILL and random moments; ``--kill-tests``
   runs them too);
5. with ``--profile`` (or when the target is missed): one MPC run under cProfile, the
   time by stage (planning, feedforward OCP, lateral controller, the rest of the loop).

Usage::

    python benchmarks/bench_campaign.py                  # 200 runs, about 1-2 min
    python benchmarks/bench_campaign.py --fraction 1     # the 1000 runs
    python benchmarks/bench_campaign.py --profile --kill-tests
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = ROOT / "examples" / "campaign.toml"
TARGET_RUNS_PER_S = 1000 / 300


def _study(path: Path, seeds: int) -> Path:
    text = CAMPAIGN.read_text(encoding="utf-8")
    text, n = re.subn(r"(?m)^seeds = \d+$", f"seeds = {seeds}", text)
    if n != 1:
        raise SystemExit(f"{CAMPAIGN}: expected one 'seeds = N' line")
    path.write_text(text, encoding="utf-8")
    return path


def _sweep(study: Path, out: Path, cache: Path, workers: int) -> list[str]:
    exe = Path(sys.executable).with_name("reachpark")
    cmd = [str(exe)] if exe.is_file() else [sys.executable, "-m", "reachpark"]
    return [
        *cmd,
        "sweep",
        str(study),
        "--out",
        str(out),
        "--workers",
        str(workers),
        "--cache-dir",
        str(cache),
        "--no-progress",
    ]


def _run(argv: list[str]) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed:\n{proc.stderr}")
    return time.perf_counter() - t0


def _rows(path: Path) -> list[dict]:
    from reachpark.studies import read_results

    return read_results(path)


def throughput(tmp: Path, seeds: int, workers: int) -> float:
    """Time the sweep; returns runs/s."""
    cache = tmp / "cache"
    warm = _run(_sweep(_study(tmp / "warm.toml", 1), tmp / "warm.csv", cache, workers))
    print(f"cache warm-up (reachable sets of the two lots, 8 runs): {warm:.1f} s")
    study = _study(tmp / "campaign.toml", seeds)
    out = tmp / "campaign.csv"
    wall = _run(_sweep(study, out, cache, workers))
    rows = _rows(out)
    n = len(rows)
    rate = n / wall
    print(f"{n} runs on {workers} workers: {wall:.1f} s wall, {rate:.2f} runs/s")
    cpu = sum(float(r["run_cpu_s"]) for r in rows)
    print(
        f"CPU of the runs: {cpu:.1f} s ({cpu / n:.3f} s per run); with {workers} free cores "
        f"1000 runs would take about {1000 * cpu / n / workers:.0f} s plus start-up "
        f"(load average now {os.getloadavg()[0]:.1f})"
    )
    print(
        f"projected 1000 runs: {1000 / rate:.0f} s (target <= 300 s, >= "
        f"{TARGET_RUNS_PER_S:.2f} runs/s): {'met' if rate >= TARGET_RUNS_PER_S else 'MISSED'}"
    )
    by: dict[str, list[float]] = {}
    for r in rows:
        by.setdefault(str(r.get("controller.type")), []).append(float(r["run_cpu_s"]))
    for c, v in by.items():
        ok = sum(r["status"] == "completed" for r in rows if r.get("controller.type") == c)
        print(f"  {c:13s} median CPU per run {statistics.median(v):.3f} s, {ok}/{len(v)} parked")
    return rate


def resume_check(tmp: Path, seeds: int, workers: int, after_s: float) -> None:
    """Interrupt the sweep half-way, run it again: every run exactly once."""
    study = _study(tmp / "resume.toml", seeds)
    out = tmp / "resume.csv"
    argv = _sweep(study, out, tmp / "cache", workers)
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(after_s)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    before = {r["run_key"]: r for r in _rows(out)} if out.exists() else {}
    _run(argv)
    rows = _rows(out)
    keys = [r["run_key"] for r in rows]
    expected = 8 * seeds
    kept = all(
        {r["run_key"]: r for r in rows}[k]["rmse_lat_m"] == r["rmse_lat_m"]
        for k, r in before.items()
    )
    ok = len(keys) == len(set(keys)) == expected and kept and "Traceback" not in err
    print(
        f"resume: interrupted after {after_s:.0f} s with {len(before)} of {expected} runs "
        f"recorded; after the re-run {len(keys)} rows, {len(set(keys))} unique, finished "
        f"runs kept: {kept}: {'ok' if ok else 'FAILED'}"
    )
    if not ok:
        raise SystemExit(1)


def profile_one_run(top: int = 12) -> None:
    """One MPC run of the campaign (harsh, EKF) under cProfile, after a warm-up run in
    the same process (as in a sweep worker: imports, lot structures and the reachable
    set are in place): time by stage."""
    import reachpark

    scen = reachpark.load_scenario("6m-bottom").with_overrides(
        {"disturbance.profile": "harsh", "controller.estimator": "ekf"}
    )
    reachpark.simulate(scen, seed=1)  # warm-up
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    res = reachpark.simulate(scen, seed=2)
    prof.disable()
    wall = time.perf_counter() - t0
    st = pstats.Stats(prof)
    stages = {
        "planning (Planner.plan)": ("planning/pipeline.py", "plan"),
        "feedforward OCP (compute_feedforward)": ("control/feedforward.py", "compute_feedforward"),
        "MPC set-up (MPCController.__init__)": ("control/mpc.py", "__init__"),
        "MPC per call (command)": ("control/mpc.py", "command"),
        "EKF (update)": ("simulation/estimator.py", "update"),
        "plant (Plant.step)": ("simulation/plant.py", "step"),
        "tracking loop (TrackingLoop.step, all of it)": ("simulation/tracking.py", "step"),
    }
    print(f"one run (6m-bottom, mpc, harsh, EKF, warm process): {wall:.2f} s, {res.status}")
    for label, (file, fn) in stages.items():
        cum = max(
            (
                v[3]
                for k, v in st.stats.items()  # type: ignore[attr-defined]
                if k[2] == fn and k[0].replace(os.sep, "/").endswith(file)
            ),
            default=0.0,
        )
        print(f"  {label:46s} {cum:6.3f} s ({100 * cum / wall:4.0f} %)")
    st.sort_stats("cumulative").print_stats(top)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fraction", type=float, default=0.2, help="share of the 125 seeds")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--profile", action="store_true", help="profile one run in any case")
    ap.add_argument("--kill-tests", action="store_true", help="also run the kill tests")
    ap.add_argument("--no-resume", action="store_true", help="skip the resume check")
    args = ap.parse_args()
    seeds = max(1, round(125 * args.fraction))
    print(f"campaign: 2 cases x 4 controllers x {seeds} seeds = {8 * seeds} runs")
    with tempfile.TemporaryDirectory(prefix="bench-campaign-") as d:
        tmp = Path(d)
        rate = throughput(tmp, seeds, args.workers)
        if not args.no_resume:
            rs = max(2, seeds // 3)
            resume_check(tmp, rs, args.workers, after_s=max(3.0, 4 * rs / rate))
    if args.profile or rate < TARGET_RUNS_PER_S:
        profile_one_run()
    if args.kill_tests:
        test = ROOT / "tests" / "reliability" / "test_kill.py"
        cmd = [sys.executable, "-m", "pytest", str(test), "-q", "-k", "sweep_killed"]
        return subprocess.run(cmd, check=False, env={**os.environ}).returncode
    return 0


if __name__ == "__main__":
    sys.exit(main())
