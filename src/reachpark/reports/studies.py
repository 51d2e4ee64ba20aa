"""The comparison runs of ``reachpark reproduce``, now run by the studies layer:
:mod:`reachpark.studies.comparison` (every name stays importable from here)."""

from reachpark.studies.comparison import (
    CONTROLLER_EKF_PROFILES,
    CONTROLLER_PROFILES,
    CONTROLLERS,
    ESTIMATOR_PROFILES,
    ROW_METRICS,
    STUDY_SEEDS,
    comparison_rows,
    paper_method_scenario,
    rows_where,
    study_row,
)

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_EKF_PROFILES",
    "CONTROLLER_PROFILES",
    "ESTIMATOR_PROFILES",
    "ROW_METRICS",
    "STUDY_SEEDS",
    "comparison_rows",
    "paper_method_scenario",
    "rows_where",
    "study_row",
]
