"""``reachpark report`` and ``reachpark reproduce`` on the command line."""

from __future__ import annotations

import pytest

from reachpark.cli.main import main


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    return lines[0]


def test_report_not_a_run_dir(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("hello")
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "rep")]) == 2
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("reachpark report: error:")
    assert "not a run directory" in line and str(tmp_path) in line
    assert not (tmp_path / "rep").exists()


def test_report_missing_dir(tmp_path, capsys):
    assert main(["report", str(tmp_path / "nope")]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "not a directory" in line


def test_report_bad_json(tmp_path, capsys):
    (tmp_path / "plan.json").write_text("{")
    (tmp_path / "metrics.json").write_text("{}")
    assert main(["report", str(tmp_path)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "invalid JSON" in line


def test_report_ok(run_dir, tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["report", str(run_dir), "--out", str(out), "--title", "t"]) == 0
    cap = capsys.readouterr()
    assert "report:" in cap.out and "7m-bottom" in cap.out
    assert (out / "index.html").is_file() and (out / "metrics.csv").is_file()


def test_reproduce_bad_jobs(capsys):
    assert main(["reproduce", "--jobs", "0"]) == 2
    assert "--jobs" in _one_line(capsys.readouterr().err)


def test_help_lists_commands(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    assert "reproduce" in out and "report" in out


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["scenarios"]])
def test_light_commands_import_nothing_numeric(argv):
    """``--help``, ``--version`` and ``scenarios`` start without numba, shapely, CasADi,
    OSQP, python-control or matplotlib (start-up time: ``benchmarks/bench_cli.py``)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from reachpark.cli.main import main\n"
        "try:\n"
        f"    main({argv!r})\n"
        "except SystemExit:\n"
        "    pass\n"
        "heavy = ('numba', 'shapely', 'casadi', 'osqp', 'control', 'matplotlib', 'scipy')\n"
        "print(sorted(m for m in heavy if m in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip().splitlines()[-1] == "[]", out


def test_scenarios_listing_matches_the_loaded_scenarios(capsys):
    from reachpark.scenario import builtin_scenarios, load_scenario

    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"{n:10s} {load_scenario(n).description}" for n in builtin_scenarios()]


def test_lazy_package_names():
    import reachpark

    assert set(reachpark.__all__) <= set(dir(reachpark))
    for name in reachpark.__all__:
        assert getattr(reachpark, name) is not None, name
    assert reachpark.load_scenario("7m-free").name == "7m-free"
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = reachpark.nope
