"""What the runner, the summary and the figures share: the metric columns and the summarised
metrics (both from the registry :data:`auvtrack.analysis.metrics.METRICS`), reading
``results.csv`` and atomic writes (below all three, so that they import no circle)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from auvtrack.analysis.metrics import MODES, column_names, metrics_in, mode_of
from auvtrack.simulation.io import atomic_write_text  # noqa: F401  (re-exported)

#: Metric columns of ``results.csv``, in order (the registry's ``column`` metrics); any other
#: metric goes to ``extra_metrics`` (JSON).
METRIC_COLUMNS = column_names()
#: The metrics that the summary, its paired comparisons and the figures report, in order.
SUMMARY_METRICS = tuple(m.name for m in metrics_in("summary"))
#: The name :data:`SUMMARY_METRICS` had while all of them were tracking errors.
ERROR_METRICS = SUMMARY_METRICS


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


def campaign_modes(df) -> tuple[str, ...]:
    """The modes (:data:`auvtrack.analysis.metrics.MODES`) of the runs of results table ``df``:
    each row's ``headline_metric`` (a column, or a key of ``extra_metrics``); a row without one
    (written before it was recorded, or a run that did not run) counts as tracking only when no
    row says otherwise.

    Examples
    --------
    >>> import pandas as pd
    >>> campaign_modes(pd.DataFrame({"extra_metrics": [
    ...     '{"headline_metric": "rms_cross_track_error_cruise_m"}', ""]}))
    ('following',)
    >>> campaign_modes(pd.DataFrame({"run": [0]}))
    ('tracking',)
    """
    heads: list[Any] = []
    if "headline_metric" in df.columns:
        heads = [h for h in df["headline_metric"] if isinstance(h, str) and h]
    elif "extra_metrics" in df.columns:
        for text in df["extra_metrics"]:
            if isinstance(text, str) and text:
                h = json.loads(text).get("headline_metric")
                if h:
                    heads.append(h)
    found = {mode_of({"headline_metric": h}) for h in heads}
    return tuple(m for m in MODES if m in found) or ("tracking",)
