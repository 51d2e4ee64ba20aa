"""Reference values of seeded closed-loop runs, their tolerances, and how to regenerate them.

Each case is a seeded closed loop with the default controller and plant (estimator
"none", plant vehicle = nominal, no delays): the synthetic parking paths of
:mod:`synthetic_paths` (1 and 3 cusps, "paper" and "noisy" disturbance profiles,
seed 3) and the 7m-bottom plan (seed 0, profiles "paper", "noisy" and "none"). A
record keeps the status, the number of log samples, six log samples of the pose and
steering columns, two column sums and the two RMSEs.

Two promises are tested with them (``test_bit_identity.py``):

* same machine, same inputs: the same bits, in one process and in another
  (:func:`log_digest` hashes every float of the whole log);
* across machines: the values of ``tests/data/tracking_reference.json`` to the
  tolerances of :data:`TOLERANCES` (:func:`compare`). Floating-point results differ
  in their last bits from one CPU to another (SIMD width, FMA contraction, the BLAS
  kernels chosen at run time, numba's target): about 1e-12 relative on these runs.

After an intended change of the closed-loop numerics, regenerate the references (and
say why in the commit)::

    python tests/simulation/tracking_reference.py --regen            # every case
    python tests/simulation/tracking_reference.py --regen synthetic-1/paper

``--check`` prints each case's largest deviation from the references instead.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:  # run as a script
    sys.path.insert(0, str(HERE))

from synthetic_paths import parking_path  # noqa: E402

from reachpark.planning.pipeline import Planner  # noqa: E402
from reachpark.scenario import load_scenario  # noqa: E402
from reachpark.simulation import DisturbanceConfig, track  # noqa: E402
from reachpark.vehicle import VehicleParams  # noqa: E402

__all__ = [
    "CASES",
    "DATA",
    "TOLERANCES",
    "compare",
    "load_references",
    "log_digest",
    "record",
    "run_case",
]

DATA = HERE.parent / "data" / "tracking_reference.json"
SAMPLED = ("x", "y", "psi", "steer", "steer_cmd")
SYNTHETIC = tuple(f"synthetic-{n}/{p}" for n in (1, 3) for p in ("paper", "noisy"))
PLANNED = tuple(f"7m-bottom/{p}" for p in ("paper", "noisy", "none"))
CASES = SYNTHETIC + PLANNED

#: Tolerances of the cross-machine comparison: ``(absolute, relative)`` per entry.
#: Positions to 1e-9 m and angles to 1e-9 rad: a thousand times the ~1e-12 by which
#: CPUs differ on these runs, and six orders of magnitude below the millimetres and
#: milliradians a change of controller, plant or plan moves them by (the behaviour
#: guard). A column sum of ``n`` samples may move by ``n`` times a sample's tolerance;
#: the RMSEs (millimetres, milliradians) to 1e-9 relative. The status and the number
#: of samples (where the loop stopped) are discrete and compared exactly.
TOLERANCES: dict[str, tuple[float, float]] = {
    "x": (1e-9, 0.0),
    "y": (1e-9, 0.0),
    "psi": (1e-9, 0.0),
    "steer": (1e-9, 0.0),
    "steer_cmd": (1e-9, 0.0),
    "sum_x": (1e-9, 0.0),  # times n
    "sum_steer": (1e-9, 0.0),  # times n
    "rmse_lat": (0.0, 1e-9),
    "rmse_psi": (0.0, 1e-9),
}


def run_case(key: str, plan: Callable[[], Any] | None = None) -> Any:
    """The closed-loop result of case ``key``; ``plan()`` gives the 7m-bottom plan
    (default: planned here)."""
    path_key, profile = key.split("/")
    dist = DisturbanceConfig.profile(profile)
    if path_key.startswith("synthetic-"):
        veh = VehicleParams()
        path, ls = parking_path(int(path_key.removeprefix("synthetic-")), veh)
        return track(path, vehicle=veh, local_start=ls, disturbance=dist, seed=3)
    p = Planner(load_scenario(path_key)).plan() if plan is None else plan()
    sc = p.scenario
    return track(
        p.path,
        vehicle=sc.vehicle,
        controller=sc.controller,
        plant=sc.plant,
        disturbance=dist,
        seed=0,
        local_start=p.local_start,
    )


def record(result: Any) -> dict[str, Any]:
    """The reference record of a closed-loop result (floats exact in JSON)."""
    log = result.log
    n = len(log["t"])
    idx = sorted({0, n // 7, n // 3, n // 2, (2 * n) // 3, n - 1})
    out: dict[str, Any] = {"status": str(result.status), "n": n, "idx": idx}
    for col in SAMPLED:
        out[col] = [float(log[col][i]) for i in idx]
    out["sum_x"] = float(np.sum(log["x"]))
    out["sum_steer"] = float(np.sum(log["steer"]))
    out["rmse_lat"] = float(result.metrics["rmse_lat_m"])
    out["rmse_psi"] = float(result.metrics["rmse_psi_rad"])
    return out


def compare(got: dict[str, Any], ref: dict[str, Any]) -> list[str]:
    """The entries of ``got`` outside :data:`TOLERANCES` of ``ref`` (empty: agreed)."""
    bad = [k for k in ("status", "n", "idx") if got[k] != ref[k]]
    if bad:
        return [f"{k}: {got[k]!r} != {ref[k]!r}" for k in bad]
    out = []
    for k, (atol, rtol) in TOLERANCES.items():
        scale = ref["n"] if k.startswith("sum_") else 1
        g, r = np.atleast_1d(got[k]), np.atleast_1d(ref[k])
        dev = np.abs(g - r)
        lim = scale * atol + rtol * np.abs(r)
        if not np.all(dev <= lim):
            i = int(np.argmax(dev - lim))
            out.append(
                f"{k}[{i}]: {g[i]!r} vs reference {r[i]!r} (|d| {dev[i]:.3g} > {lim[i]:.3g})"
            )
    return out


#: Metrics that are measured times (wall clock, solver times), not results.
TIMING_METRICS = ("wall", "cpu", "solve_ms")


def log_digest(result: Any) -> str:
    """SHA-256 of every float of the whole log and of the metrics, measured times
    aside (:data:`TIMING_METRICS`): the same-machine bits."""
    h = hashlib.sha256()
    for col in sorted(result.log):
        arr = np.asarray(result.log[col])
        if arr.dtype.kind in "fiub":
            h.update(col.encode())
            h.update(np.ascontiguousarray(arr).tobytes())
    for k in sorted(result.metrics):
        v = result.metrics[k]
        if any(t in k for t in TIMING_METRICS):
            continue
        if isinstance(v, float | int) and not isinstance(v, bool):
            h.update(f"{k}={float(v).hex()}".encode())
    return h.hexdigest()


def load_references() -> dict[str, dict[str, Any]]:
    """The committed references by case."""
    return json.loads(DATA.read_text())


def _write(data: dict[str, Any]) -> None:
    """Write the references atomically (a temporary file, then a rename)."""
    text = json.dumps(dict(sorted(data.items())), indent=1) + "\n"
    fd, tmp = tempfile.mkstemp(dir=DATA.parent, prefix=".tracking_reference.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, DATA)
    except BaseException:
        os.unlink(tmp)
        raise


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--regen", action="store_true", help="recompute and write references")
    mode.add_argument("--check", action="store_true", help="compare with the references")
    mode.add_argument("--digest", action="store_true", help="print each case's log digest")
    ap.add_argument("cases", nargs="*", metavar="CASE", help=f"default all: {', '.join(CASES)}")
    args = ap.parse_args(argv)
    unknown = [c for c in args.cases if c not in CASES]
    if unknown:
        print(f"unknown case {unknown[0]!r}: expected one of {', '.join(CASES)}", file=sys.stderr)
        return 2
    keys = args.cases or list(CASES)
    data = load_references() if DATA.exists() else {}
    failed = 0
    for key in keys:
        res = run_case(key)
        if args.digest:
            print(key, log_digest(res))
        elif args.regen:
            data[key] = record(res)
            print(f"{key}: {data[key]['status']}, {data[key]['n']} samples")
        else:
            errors = compare(record(res), data[key]) if key in data else ["no reference"]
            failed += bool(errors)
            print(f"{key}: {'; '.join(errors) if errors else 'agrees'}")
    if args.regen:
        _write(data)
        print(f"wrote {DATA}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
