"""Campaign statistics (issue 14): bootstrap intervals and paired tests, checked against
independent computations (hand-made resampling, normal theory, exact sign enumeration)."""

import itertools
import json

import numpy as np
import pandas as pd
import pytest

from auvtrack.campaigns.executors import SerialExecutor
from auvtrack.campaigns.runner import ERROR_METRICS, read_results, run_campaign
from auvtrack.campaigns.spec import load_campaign
from auvtrack.campaigns.statistics import bootstrap_mean_ci, paired_comparisons, stats_rng
from auvtrack.campaigns.summary import summarize, write_summary


def test_bootstrap_interval_agrees_with_a_hand_made_bootstrap_and_normal_theory():
    x = np.random.default_rng(5).normal(2.0, 0.7, 400)
    mean, low, high = bootstrap_mean_ci(x, stats_rng(3))
    assert mean == pytest.approx(x.mean(), rel=1e-15)
    # hand-made percentile bootstrap from another generator
    rng = np.random.default_rng(99)
    means = x[rng.integers(0, x.size, (20000, x.size))].mean(axis=1)
    ref_low, ref_high = np.percentile(means, [2.5, 97.5])
    se = x.std() / np.sqrt(x.size)
    assert low == pytest.approx(ref_low, abs=0.05 * se)
    assert high == pytest.approx(ref_high, abs=0.05 * se)
    # normal theory: mean -/+ 1.96 standard errors, to Monte Carlo and skew accuracy
    assert low == pytest.approx(mean - 1.96 * se, abs=0.1 * se)
    assert high == pytest.approx(mean + 1.96 * se, abs=0.1 * se)


def test_bootstrap_edge_cases():
    assert bootstrap_mean_ci([], stats_rng(0))[0] != bootstrap_mean_ci([], stats_rng(0))[0]  # nan
    m, lo, hi = bootstrap_mean_ci([1.5], stats_rng(0))
    assert m == 1.5 and np.isnan(lo) and np.isnan(hi)
    assert bootstrap_mean_ci([0.25] * 5, stats_rng(0)) == (0.25, 0.25, 0.25)


def _exact_wilcoxon_p(d):
    """Two-sided exact signed-rank p-value by enumerating all sign patterns (no ties/zeros)."""
    ranks = np.argsort(np.argsort(np.abs(d))) + 1
    w = ranks[d > 0].sum()
    dist = np.array([sum(r for r, s in zip(ranks, signs, strict=True) if s)
                     for signs in itertools.product((0, 1), repeat=d.size)])
    return min(1.0, 2 * min(np.mean(dist <= w), np.mean(dist >= w)))


def _table(a, b):
    n = len(a)
    return pd.DataFrame({"run": np.repeat(np.arange(n), 2), "controller": ["a", "b"] * n,
                         "status": ["ok"] * (2 * n),
                         "e": np.column_stack([a, b]).ravel()})


def test_paired_difference_known_shift_and_exact_wilcoxon():
    b = np.array([1.0, 2.5, 0.75, 3.0, 1.25, 2.0])
    r, = paired_comparisons(_table(b + 0.5, b), ["a", "b"], ("e",), stats_rng(1))
    assert r["n_pairs"] == 6 and r["paired_mean_diff"] == 0.5
    assert (r["paired_ci95_low"], r["paired_ci95_high"]) == (0.5, 0.5)
    assert r["wilcoxon_p"] == pytest.approx(2 / 2**6)  # all six differences positive
    d = np.array([0.31, -0.12, 0.45, 0.08, -0.27, 0.52, 0.19, 0.66])
    a = 1.0 + d
    r, = paired_comparisons(_table(a, np.ones(8)), ["a", "b"], ("e",), stats_rng(1))
    diffs = a - 1.0
    assert r["paired_mean_diff"] == pytest.approx(diffs.mean(), rel=1e-12)
    assert r["wilcoxon_p"] == pytest.approx(_exact_wilcoxon_p(diffs), rel=1e-9)
    assert r["paired_ci95_low"] < diffs.mean() < r["paired_ci95_high"]


def test_pairs_use_only_runs_where_both_are_ok():
    df = _table(np.array([2.0, 3.0, 4.0, 50.0]), np.array([1.0, 1.0, 1.0, 1.0]))
    df.loc[(df["run"] == 3) & (df["controller"] == "a"), "status"] = "diverged"
    r, = paired_comparisons(df, ["a", "b"], ("e",), stats_rng(0))
    assert r["n_pairs"] == 3 and r["paired_mean_diff"] == 2.0
    rec = summarize(df.rename(columns={"e": ERROR_METRICS[0]}).assign(
        **{m: 1.0 for m in ERROR_METRICS[1:]}), ["a"], stats_rng(0))[0]
    assert rec["n_ok"] == 3 and rec["mean"] == 3.0


def test_summary_files_hold_the_statistics_reproducibly(tiny_campaign, tmp_path):
    spec = load_campaign(tiny_campaign(runs=4))
    out = tmp_path / "out"
    assert run_campaign(spec, out, SerialExecutor(), figures=False).complete
    doc = json.loads((out / "summary.json").read_text())
    df = read_results(out)
    m = "rms_position_error_cruise_m"
    for c in ("di-pd", "pid"):
        st = doc[c]["metrics"][m]
        vals = df[df["controller"] == c][m].to_numpy()
        assert st["mean"] == pytest.approx(vals.mean(), rel=1e-12)
        assert vals.min() <= st["ci95_low"] <= st["mean"] <= st["ci95_high"] <= vals.max()
    ab, ba = doc["di-pd"]["paired"]["pid"][m], doc["pid"]["paired"]["di-pd"][m]
    d = (df[df["controller"] == "di-pd"][m].to_numpy() - df[df["controller"] == "pid"][m].to_numpy())
    assert ab["n_pairs"] == 4 and ab["paired_mean_diff"] == pytest.approx(d.mean(), rel=1e-12)
    assert ab["wilcoxon_p"] == pytest.approx(_exact_wilcoxon_p(d), rel=1e-9)
    assert (ba["paired_mean_diff"], ba["paired_ci95_low"], ba["paired_ci95_high"]) == (
        -ab["paired_mean_diff"], -ab["paired_ci95_high"], -ab["paired_ci95_low"])
    summ = pd.read_csv(out / "summary.csv")
    assert {"mean", "ci95_low", "ci95_high"} <= set(summ.columns)
    paired = pd.read_csv(out / "summary_paired.csv")
    assert len(paired) == len(ERROR_METRICS) and set(paired["controller_a"]) == {"di-pd"}
    # the bootstrap draws from the campaign's seed: the same summary again, bit for bit
    before = (out / "summary.json").read_bytes()
    write_summary(spec, out, figures=False)
    assert (out / "summary.json").read_bytes() == before
