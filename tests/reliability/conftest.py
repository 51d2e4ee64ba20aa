"""Fixtures of the reliability tests: the command line in-process, directory snapshots."""

from __future__ import annotations

import pytest

from reachpark.cli.main import main


@pytest.fixture(autouse=True)
def _cache(rs_cache, monkeypatch):
    # the run's set cache (shared by its workers): a set is computed once per run
    monkeypatch.setenv("REACHPARK_CACHE_DIR", str(rs_cache))
    # every test starts as a new process would: no reachable set held in memory
    from reachpark.planning.pipeline import clear_lot_cache

    clear_lot_cache()


def run_cli(capsys, argv: list[str]) -> tuple[int, str, str]:
    """``reachpark ARGV`` in this process: (exit code, stdout, stderr)."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code if isinstance(exc.code, int) else 2
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def cli(capsys):
    """Run the command line in-process."""
    return lambda *argv: run_cli(capsys, [str(a) for a in argv])
