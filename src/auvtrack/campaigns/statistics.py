"""Campaign statistics a claim "controller A beats B" needs.

Per controller and error metric: the mean over the runs whose status is ``"ok"`` and its 95 %
percentile-bootstrap confidence interval. Per pair of controllers: the paired per-run
difference (A minus B, over the runs where both are ``"ok"``), the bootstrap interval of its
mean, and the two-sided Wilcoxon signed-rank p-value (:func:`scipy.stats.wilcoxon`; zero
differences dropped, the exact distribution for small samples).

The bootstrap resamples come from one generator, ``numpy.random.SeedSequence(seed,
spawn_key=(STATS_SPAWN_KEY,))`` of the campaign's seed: a child no run uses (run k's is
``spawn_key=(k,)``, k < 10**7), so the summary is the same on every machine and executor, and
independent of the runs' random streams.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["N_RESAMPLES", "STATS_SPAWN_KEY", "bootstrap_mean_ci", "paired_comparisons",
           "stats_rng"]

#: Spawn key of the statistics' SeedSequence child (runs use 0 .. runs - 1 < 10**7).
STATS_SPAWN_KEY = 2**32 - 1
#: Bootstrap resamples per interval.
N_RESAMPLES = 9999


def stats_rng(seed: int) -> np.random.Generator:
    """The generator of a campaign's bootstrap, from its seed.

    Examples
    --------
    >>> float(stats_rng(2024).random()) == float(stats_rng(2024).random())
    True
    """
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(STATS_SPAWN_KEY,)))


def bootstrap_mean_ci(values, rng: np.random.Generator, confidence: float = 0.95,
                      n_resamples: int = N_RESAMPLES) -> tuple[float, float, float]:
    """(mean, low, high): the sample mean and its percentile-bootstrap confidence interval.

    NaN for the interval with fewer than two values (and for the mean with none).

    Examples
    --------
    >>> bootstrap_mean_ci([0.5, 0.5, 0.5], stats_rng(1))
    (0.5, 0.5, 0.5)
    """
    from scipy.stats import bootstrap

    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(np.mean(x))
    if x.size < 2:
        return mean, math.nan, math.nan
    if np.all(x == x[0]):  # every resample has the same mean
        return mean, mean, mean
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy's note on nearly degenerate resamples
        res = bootstrap((x,), np.mean, n_resamples=n_resamples, confidence_level=confidence,
                        method="percentile", vectorized=True, rng=rng)
    ci = res.confidence_interval
    return mean, float(ci.low), float(ci.high)


def _wilcoxon_p(d: np.ndarray) -> float:
    from scipy.stats import wilcoxon

    if d.size == 0 or np.all(d == 0):
        return math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # small-sample notes
        return float(wilcoxon(d).pvalue)


def paired_comparisons(df, controllers: list[str], metrics: tuple[str, ...],
                       rng: np.random.Generator | Mapping[str, np.random.Generator]
                       ) -> list[dict[str, Any]]:
    """One record per (pair of controllers in the given order, metric): the paired statistics.

    ``df`` is a campaign's results table (columns ``run``, ``controller``, ``status`` and the
    metrics); the difference is ``controller_a`` minus ``controller_b`` run by run. The
    bootstrap resamples come from ``rng``, or from ``rng[metric]`` when it maps each metric to
    its generator.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"run": [0, 0, 1, 1, 2, 2], "controller": ["a", "b"] * 3,
    ...                    "status": ["ok"] * 6, "e": [1.0, 0.5, 2.0, 1.5, 3.0, 2.5]})
    >>> r, = paired_comparisons(df, ["a", "b"], ("e",), stats_rng(0))
    >>> r["n_pairs"], r["paired_mean_diff"], r["paired_ci95_low"], r["paired_ci95_high"]
    (3, 0.5, 0.5, 0.5)
    """
    ok = df[df["status"] == "ok"]
    records = []
    for a, b in itertools.combinations(controllers, 2):
        both = ok[ok["controller"] == a].merge(ok[ok["controller"] == b], on="run",
                                               suffixes=("_a", "_b"))
        for m in metrics:
            d = (both[f"{m}_a"].to_numpy(dtype=float) - both[f"{m}_b"].to_numpy(dtype=float))
            mean, low, high = bootstrap_mean_ci(d, rng[m] if isinstance(rng, Mapping) else rng)
            records.append({"controller_a": a, "controller_b": b, "metric": m,
                            "n_pairs": int(d.size), "paired_mean_diff": mean,
                            "paired_ci95_low": low, "paired_ci95_high": high,
                            "wilcoxon_p": _wilcoxon_p(d)})
    return records
