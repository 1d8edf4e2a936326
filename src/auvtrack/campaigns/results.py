"""What the runner, the summary and the figures share: the error metrics, reading
``results.csv`` and atomic writes (below all three, so that they import no circle)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

#: The error metrics that the summary and the figures report.
ERROR_METRICS = ("max_abs_error_x_m", "max_abs_error_y_m", "rms_position_error_cruise_m",
                 "max_position_error_m")


def atomic_write_text(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file and ``os.replace``.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     atomic_write_text(Path(d) / "a.txt", "hello").read_text()
    'hello'
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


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
