"""Helpers of the reliability tests: small study files and subprocess runs."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import reachpark as _package

#: Reachable sets on a coarse grid (a fraction of a second).
COARSE = textwrap.dedent(
    """
    [overrides]
    "planner.reachable.resolution_x" = 0.3
    "planner.reachable.resolution_y" = 0.3
    "planner.reachable.resolution_psi_deg" = 3
    """
)

SRC = str(Path(__file__).resolve().parents[2] / "src")


def env(**extra: str) -> dict[str, str]:
    """The environment of a ``reachpark`` subprocess: the same reachpark as this
    process (this source tree first when the tests run on it, the installed package
    when they run against an installed wheel)."""
    e = dict(os.environ)
    if Path(_package.__file__).resolve().is_relative_to(Path(SRC).resolve()):
        e["PYTHONPATH"] = SRC + os.pathsep + e.get("PYTHONPATH", "")
    e.update(extra)
    return e


def reachpark(*argv: str, cwd: Path, **kw) -> subprocess.Popen:
    """Start ``python -m reachpark.cli.main ARGV`` (stdout/stderr piped)."""
    return subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from reachpark.cli.main import main; sys.exit(main())",
            *argv,
        ],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=kw.pop("env", None) or env(),
        **kw,
    )


def study_file(path: Path, body: str) -> Path:
    """Write a study file with the coarse grid."""
    path.write_text(textwrap.dedent(body) + COARSE, encoding="utf-8")
    return path


def snapshot(root: Path) -> dict[str, str]:
    """Relative path -> SHA-256 of every file under ``root`` (directories as "dir")."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        out[rel] = "dir" if p.is_dir() else hashlib.sha256(p.read_bytes()).hexdigest()
    return out
