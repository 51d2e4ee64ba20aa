"""Batch studies: parameter sweeps and controller tuning over scenarios and seeds.

* :func:`load_study` -- read and validate a study file (TOML);
* :func:`run_sweep` -- every point x seed as an independent simulation, on any
  :class:`concurrent.futures.Executor`, resumable, one row per run;
* :func:`run_tuning` -- Optuna tuning of the ``[tune]`` section (needs the ``study``
  extra: ``pip install 'reachpark[study]'``);
* :func:`run_holdout` -- the scenarios' own and the tuned values on held-out seeds;
* :func:`effect_rows` -- which real-car effect costs what (each effect of the
  "production" disturbance profile alone, then all together);
* :mod:`reachpark.studies.plots` -- figures of sweeps and tuning runs.
"""

from __future__ import annotations

from reachpark.studies.effects import effect_rows
from reachpark.studies.holdout import HoldoutResult, read_holdout, run_holdout, write_holdout
from reachpark.studies.study import (
    ParameterSpec,
    RunSpec,
    Study,
    TuneConfig,
    TuneParameter,
    load_study,
    study_from_mapping,
)
from reachpark.studies.sweep import SweepResult, read_results, run_sweep, write_results
from reachpark.studies.tune import TuningResult, run_tuning

__all__ = [
    "HoldoutResult",
    "ParameterSpec",
    "RunSpec",
    "Study",
    "SweepResult",
    "TuneConfig",
    "TuneParameter",
    "TuningResult",
    "effect_rows",
    "load_study",
    "read_holdout",
    "read_results",
    "run_holdout",
    "run_sweep",
    "run_tuning",
    "study_from_mapping",
    "write_holdout",
    "write_results",
]
