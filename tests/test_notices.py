"""Notices of what takes time: silent in the API, shown by the command unless --quiet."""

from __future__ import annotations

import io

import numba
import pytest

from reachpark import notices
from reachpark.cli.main import main
from reachpark.planning import pipeline


@pytest.fixture
def shown():
    out = io.StringIO()
    handler = notices.enable(out, compile_notice=False)
    yield out
    notices.disable(handler)


def test_silent_unless_enabled(capsys):
    notices.notice("nobody asked")
    cap = capsys.readouterr()
    assert "nobody asked" not in cap.err + cap.out


def test_enabled_notice_is_one_line(shown):
    notices.notice("computing %s", "x")
    assert shown.getvalue() == "reachpark: computing x\n"


def test_first_compile_of_a_reachpark_kernel_is_announced_once(shown, monkeypatch):
    monkeypatch.setattr(notices, "_compile_said", False)
    notices.install_compile_notice()
    notices.install_compile_notice()  # idempotent: one listener
    code = "def twice(x):\n    return 2.0 * x\n"
    ours: dict = {"__name__": "reachpark._notice_probe"}
    theirs: dict = {"__name__": "someone_else"}
    exec(code, theirs)
    assert numba.njit(theirs["twice"])(1.5) == 3.0
    assert shown.getvalue() == ""  # another package's compile: nothing said
    exec(code, ours)
    assert numba.njit(ours["twice"])(2.0) == 4.0
    assert numba.njit(ours["twice"])(2) == 4.0  # a second signature compiles again
    text = shown.getvalue()
    assert text.count("\n") == 1 and "compiling the numerical kernels" in text
    assert notices.COMPILE_ESTIMATE in text


def test_estimate_grows_with_the_grid():
    small = notices.reachable_set_estimate(100_000, collision_only=False)
    big = notices.reachable_set_estimate(10_000_000, collision_only=False)
    assert 0 < small < 1.0 < big
    assert notices.reachable_set_estimate(10_000_000, collision_only=True) < big


def _plan(tmp_path, monkeypatch, capsys, before=(), after=()):
    # a reachable set the cache has not seen, said to take long: the notice before it
    monkeypatch.setattr(notices, "reachable_set_estimate", lambda n, collision_only: 5.0)
    monkeypatch.setenv("REACHPARK_CACHE_DIR", str(tmp_path / "cache"))
    pipeline.clear_lot_cache()
    code = main([*before, "plan", "7m-free", "--out", str(tmp_path / "p.json"), *after])
    return code, capsys.readouterr().err


def test_cli_says_before_a_long_reachable_set(tmp_path, monkeypatch, capsys):
    code, err = _plan(tmp_path, monkeypatch, capsys)
    assert code == 0
    lines = [x for x in err.splitlines() if x.startswith("reachpark: computing the reach")]
    assert len(lines) >= 1 and "7m-free" in err and "about 5 s" in lines[-1]


@pytest.mark.parametrize("where", ["before", "after"])
def test_cli_quiet_says_nothing(tmp_path, monkeypatch, capsys, where):
    flag = ["--quiet"]
    code, err = _plan(
        tmp_path, monkeypatch, capsys, *((flag, ()) if where == "before" else ((), flag))
    )
    assert code == 0
    assert "reachpark: " not in err
