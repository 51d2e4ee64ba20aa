"""Benchmark: start-up and warm run time of the command line, as whole processes.

Each command runs ``--runs`` times (default 5) as a fresh process; the table gives the
median wall time, the budget and the ratio to the baseline ``python -c "import
reachpark"`` measured in the same run. ``plan 7m-bottom`` runs once before it is timed,
so its reachable set is in the cache and numba's compiled kernels are on disk (the
"warm" case a user sees from the second call on). Prints a Markdown table.
Run: ``python benchmarks/bench_cli.py [--runs N]``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time

#: (label, arguments of ``reachpark``, budget [s]); None: the baseline.
COMMANDS: tuple[tuple[str, list[str] | None, float | None], ...] = (
    ('python -c "import reachpark"', None, None),
    ("reachpark --help", ["--help"], 0.5),
    ("reachpark --version", ["--version"], 0.5),
    ("reachpark scenarios", ["scenarios"], 0.5),
    ("reachpark plan 7m-bottom (warm caches)", ["plan", "7m-bottom"], 1.5),
)


def _argv(args: list[str] | None) -> list[str]:
    if args is None:
        return [sys.executable, "-c", "import reachpark"]
    script = shutil.which("reachpark", path=os.path.dirname(sys.executable))
    if script:
        return [script, *args]
    return [sys.executable, "-m", "reachpark.cli.main", *args]


def time_process(argv: list[str], runs: int) -> float:
    """Median wall time of ``runs`` runs of ``argv`` [s] (each must exit 0)."""
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="runs per command (default 5)")
    args = ap.parse_args()
    subprocess.run(_argv(["plan", "7m-bottom"]), check=True, stdout=subprocess.DEVNULL)
    print("| command | median [s] | budget [s] | vs import |")
    print("|---|---|---|---|")
    base = None
    over = 0
    for label, cmd, budget in COMMANDS:
        t = time_process(_argv(cmd), args.runs)
        base = base or t
        verdict = "–" if budget is None else f"{budget:.1f}" + ("" if t <= budget else " (over)")
        over += budget is not None and t > budget
        print(f"| `{label}` | {t:.2f} | {verdict} | {t / base:.1f}x |")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
