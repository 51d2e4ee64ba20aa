"""Closed-loop regression values: two promises, tested separately.

1. **Same machine, same inputs: the same bits.** A seeded closed loop run in this
   process and again in a second process gives the same hash of every float of its
   log and metrics (:func:`tracking_reference.log_digest`). This is the determinism
   promise; it is exact because nothing differs between the runs.
2. **Across machines: the committed reference values to stated tolerances**
   (``tests/data/tracking_reference.json``, :data:`tracking_reference.TOLERANCES`:
   positions 1e-9 m, angles 1e-9 rad, RMSEs 1e-9 relative, status and sample count
   exact). CPUs differ in the last bits of floating-point results (about 1e-12
   relative here), so exact bits are no promise across machines; the tolerances are a
   thousand times that, and still six orders of magnitude below what a change of
   controller, plant or plan moves these values by, so the references stay a
   behaviour guard: an intended change of the numerics fails here, and the
   references are then regenerated (say why in the commit)::

       python tests/simulation/tracking_reference.py --regen

   :func:`test_references_hold_against_last_bit_differences` perturbs the references
   in their last bits (as another CPU would) and by more than the tolerances (as a
   change of behaviour would) and checks that the first passes and the second fails.

Defaults only (estimator "none", plant vehicle = nominal, no delays).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import tracking_reference as tr

import reachpark


@pytest.fixture(scope="module")
def references():
    return tr.load_references()


@pytest.fixture(scope="module")
def synthetic_runs():
    """Each synthetic case run once for the module (several tests compare it)."""
    return {key: tr.run_case(key) for key in tr.SYNTHETIC}


#: The tests of :func:`synthetic_runs` on one pytest-xdist worker: the four runs are
#: made once, not once on every worker that gets one of these tests.
on_synthetic_runs = pytest.mark.xdist_group("synthetic_runs")


def _agree(key, result, references):
    got = tr.record(result)
    assert got["status"] == "parked"
    errors = tr.compare(got, references[key])
    assert not errors, f"{key}: {errors}"


@on_synthetic_runs
@pytest.mark.parametrize("key", tr.SYNTHETIC)
def test_synthetic_paths_match_references(key, synthetic_runs, references):
    _agree(key, synthetic_runs[key], references)


@pytest.mark.slow
@pytest.mark.parametrize("key", tr.PLANNED)
def test_7m_bottom_seed0_matches_references(key, planners, references):
    _agree(key, tr.run_case(key, planners["7m-bottom"].plan), references)


@on_synthetic_runs
def test_same_inputs_same_bits_in_this_process_and_another(synthetic_runs):
    """One case run here and again in a fresh process: every bit of the log equal
    (``tests/reliability/test_determinism.py`` repeats runs within one process)."""
    key = "synthetic-1/paper"
    first = tr.log_digest(synthetic_runs[key])
    src = str(Path(reachpark.__file__).resolve().parent.parent)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([src, env.get("PYTHONPATH", "")])
    out = subprocess.run(
        [sys.executable, str(Path(tr.__file__)), "--digest", key],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    assert out.stdout.split() == [key, first]


def _nudged(ref: dict, ulps: int) -> dict:
    """``ref`` with every float moved by ``ulps`` units in the last place (alternating
    signs), as the same run on another CPU may give."""
    out = dict(ref)
    sign = 1
    for k in tr.TOLERANCES:
        vals = np.atleast_1d(np.asarray(ref[k], dtype=float)).copy()
        for i, v in enumerate(vals):
            for _ in range(ulps):
                v = np.nextafter(v, sign * math.inf)
            vals[i] = v
            sign = -sign
        out[k] = vals.tolist() if isinstance(ref[k], list) else float(vals[0])
    return out


@on_synthetic_runs
def test_references_hold_against_last_bit_differences(synthetic_runs, references):
    for key, res in synthetic_runs.items():
        got, ref = tr.record(res), references[key]
        # another CPU: the last bits differ (4096 ulps is about the 1e-12 relative
        # seen across CPUs): still agreed
        for ulps in (1, 64, 4096):
            assert not tr.compare(got, _nudged(ref, ulps)), (key, ulps)
        # a change of behaviour: a sample moved by a micrometre, an RMSE by 1e-6
        # relative, the loop stopping one step later: each is caught
        errors = tr.compare(got, dict(ref, y=[ref["y"][0] + 1e-6, *ref["y"][1:]]))
        assert len(errors) == 1 and errors[0].startswith("y[0]"), errors
        assert tr.compare(got, dict(ref, rmse_psi=ref["rmse_psi"] * (1 + 1e-6)))
        assert tr.compare(got, dict(ref, n=ref["n"] + 1))


def test_reference_file_covers_every_case(references):
    assert sorted(references) == sorted(tr.CASES)
    for ref in references.values():
        assert ref["status"] == "parked" and len(ref["idx"]) == 6
