"""The descent search over sigma: the grid's choice wherever the error profile is unimodal."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvtrack.learning import tuning
from auvtrack.learning.tuning import default_sigmas, tune


def _unimodal(profile):
    d = np.diff(profile)
    k = int(np.argmin(profile))
    return bool(np.all(d[:k] < 0) and np.all(d[k:] > 0))


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), noise=st.floats(0.01, 0.5), freq=st.floats(0.5, 6.0))
def test_descent_matches_the_grid_on_unimodal_profiles(seed, noise, freq):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (40, 2))
    y = np.sin(freq * X[:, 0]) * X[:, 1] + noise * rng.standard_normal(40)
    grid_model, grid = tune(X, y, search="grid")
    fast_model, part = tune(X, y)  # default sigmas: descent
    profile = grid.groupby("sigma", sort=True)["error"].min().to_numpy()
    # every row the descent evaluated is the grid's row, bit for bit
    merged = part.merge(grid, on=["sigma", "C"], suffixes=("", "_grid"))
    assert len(merged) == len(part) and (merged["error"] == merged["error_grid"]).all()
    if _unimodal(profile):
        assert (fast_model.C, fast_model.sigma) == (grid_model.C, grid_model.sigma)
        k = int(np.argmin(profile))
        assert part["sigma"].nunique() <= 3 + abs(k - 4)


def test_descent_stops_at_a_local_minimum_and_counts_evaluations(monkeypatch):
    # a hand-made profile over 10 sigmas with minima at index 2 (local) and 8 (global): from the
    # middle (index 4) the walk goes down to 2 and stops, after evaluating indices 1..5
    X = np.linspace(0.0, 1.0, 12)[:, None]
    sig = default_sigmas(X)
    values = dict(zip(sig, [5.0, 3.0, 1.0, 2.0, 4.0, 6.0, 3.0, 0.5, 0.1, 0.4], strict=True))
    calls = []

    def fake(X, Y, sigma, Cs, folds):
        calls.append(sigma)
        return np.full(Cs.size, values[sigma])

    monkeypatch.setattr(tuning, "_eigen_errors", fake)
    model, table = tune(X, X[:, 0])
    assert sorted(calls) == sorted(sig[1:6]) and len(calls) == 5
    assert model.sigma == sig[2]
    _, full = tune(X, X[:, 0], search="grid")
    assert full["sigma"].nunique() == 10 and full.loc[full["error"].idxmin(), "sigma"] == sig[8]


def test_search_is_validated():
    with pytest.raises(ValueError, match="search must be"):
        tune(np.zeros((5, 1)) + np.arange(5)[:, None], np.arange(5.0), search="golden")
