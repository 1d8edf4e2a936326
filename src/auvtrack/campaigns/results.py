"""What the runner, the summary and the figures share: the error metrics, reading
``results.csv`` and atomic writes (below all three, so that they import no circle)."""

from __future__ import annotations

from pathlib import Path

from auvtrack.simulation.io import atomic_write_text  # noqa: F401  (re-exported)

#: The error metrics that the summary and the figures report.
ERROR_METRICS = ("max_abs_error_x_m", "max_abs_error_y_m", "rms_position_error_cruise_m",
                 "max_position_error_m")


def read_results(out: Path):
    """``DIR/results.csv`` as a :class:`pandas.DataFrame`, floats read back exactly.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = atomic_write_text(Path(d) / "results.csv", "run,e\\n0,0.1\\n")
    ...     float(read_results(d)["e"][0])
    0.1
    """
    import pandas as pd

    # pandas >= 3 parses floats exactly by default and deprecates the option
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    return pd.read_csv(Path(out) / "results.csv", keep_default_na=False, na_values=[""], **exact)
