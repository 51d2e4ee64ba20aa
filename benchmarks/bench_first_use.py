"""What a first run costs: a command with an empty numba cache (compiling every kernel
it uses) against the same command with a warm one, each in a fresh process with an
empty reachable-set cache.

    python benchmarks/bench_first_use.py [--runs 1] [--command "plan 7m-bottom"]

The figure behind the notice before the first compile (``reachpark.notices``).
"""

from __future__ import annotations

import argparse
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time


def _run(command: list[str], numba_cache: str, set_cache: str) -> float:
    env = dict(os.environ, NUMBA_CACHE_DIR=numba_cache, REACHPARK_CACHE_DIR=set_cache)
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "reachpark.cli.main", "--quiet", *command],
        env=env,
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1, help="repetitions (median)")
    ap.add_argument("--command", default="plan 7m-bottom", help="reachpark command")
    args = ap.parse_args(argv)
    command = shlex.split(args.command)
    cold, warm = [], []
    for _ in range(args.runs):
        with tempfile.TemporaryDirectory() as nc:
            with tempfile.TemporaryDirectory() as sc:
                cold.append(_run(command, nc, sc))
            with tempfile.TemporaryDirectory() as sc:
                warm.append(_run(command, nc, sc))
    print(
        f"reachpark {args.command}: empty numba cache {statistics.median(cold):.1f} s, "
        f"warm numba cache {statistics.median(warm):.1f} s (both with an empty set "
        f"cache; median of {args.runs}; load {os.getloadavg()[0]:.1f})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
