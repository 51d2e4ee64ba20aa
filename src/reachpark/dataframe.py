"""Tables as :class:`pandas.DataFrame` (pandas is optional: the ``dataframe`` extra).

Results that hold tables (a run's closed-loop log, a sweep's rows) offer
``to_pandas()`` (alias ``to_dataframe()``) through :func:`dataframe`; without pandas
installed it raises :class:`~reachpark.errors.MissingDependencyError` saying how to
install it.
"""

from __future__ import annotations

import importlib
from typing import Any

from reachpark.errors import MissingDependencyError

__all__ = ["dataframe"]


def dataframe(data: Any, **kwargs: Any) -> Any:
    """``pandas.DataFrame(data, **kwargs)``.

    Raises
    ------
    MissingDependencyError
        pandas is not installed.

    Examples
    --------
    >>> dataframe({"a": [1, 2]}).shape  # doctest: +SKIP
    (2, 1)
    """
    try:
        pd = importlib.import_module("pandas")
    except ImportError:
        raise MissingDependencyError(
            "to_pandas() needs pandas, which is not installed: pip install 'reachpark[dataframe]'"
        ) from None
    return pd.DataFrame(data, **kwargs)
