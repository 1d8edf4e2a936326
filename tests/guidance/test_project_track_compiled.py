"""The compiled projection (``project_track``, ``sample_path``) gives, bit for bit, what the
NumPy loop it replaced gave (kept here as the reference)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.guidance.paths import (
    TABLE_SPACING_M,
    FigureEightPath,
    LawnmowerPath,
    LinePath,
    project_track,
    sample_path,
)
from auvtrack.guidance.trajectory import CirclePath


def _reference(path, total_length, north, east, s_start=0.0, back=2.0, ahead=5.0):
    ds = min(TABLE_SPACING_M, total_length / 4.0)
    n = max(2, int(math.ceil(total_length / ds)) + 1)
    s_tab = np.linspace(0.0, total_length, n)
    pts = np.array([path.point(float(v)) for v in s_tab]).reshape(-1, 3)
    n_tab, e_tab = pts[:, 0], pts[:, 1]
    s_out, e_out = np.empty(north.shape[0]), np.empty(north.shape[0])
    prev, last = s_start, s_tab.shape[0] - 1
    for k in range(north.shape[0]):
        lo = max(0, int((prev - back) / ds))
        hi = min(last, int(math.ceil((prev + ahead) / ds)))
        if hi <= lo:
            lo, hi = max(0, hi - 1), max(1, hi)
        an, ae = n_tab[lo:hi], e_tab[lo:hi]
        vn, ve = n_tab[lo + 1:hi + 1] - an, e_tab[lo + 1:hi + 1] - ae
        l2 = vn * vn + ve * ve
        w = np.clip(((north[k] - an) * vn + (east[k] - ae) * ve) / np.where(l2 > 0, l2, 1.0),
                    0.0, 1.0)
        d2 = (north[k] - (an + w * vn)) ** 2 + (east[k] - (ae + w * ve)) ** 2
        j = int(np.argmin(d2))
        seg = math.sqrt(l2[j])
        s_out[k] = s_tab[lo + j] + w[j] * seg
        cross = (vn[j] * (east[k] - ae[j]) - ve[j] * (north[k] - an[j])) / max(seg, 1e-300)
        e_out[k] = math.copysign(math.sqrt(d2[j]), cross) if d2[j] > 0 else 0.0
        prev = s_out[k]
    return pts, s_out, e_out


PATHS = {
    "circle-2-laps": (CirclePath(4.8, (0.0, 4.8)), 2),
    "line": (LinePath((0.0, 0.0), 30.0, 25.0), 1),
    "lawnmower": (LawnmowerPath((0.0, 0.0), 0.0, 3, 12.0, 30.0, 6.0), 1),
    "figure-eight": (FigureEightPath(), 1),
    "short-line": (LinePath((0.0, 0.0), 0.0, 0.12), 1),  # ds = length / 4: windows clipped
}


@pytest.mark.parametrize("name", sorted(PATHS))
def test_compiled_projection_equals_the_numpy_loop(name):
    path, laps = PATHS[name]
    total = laps * path.length
    s = np.linspace(-0.5, total + 1.0, 1500)  # past both ends too
    pts = np.array([path.point(float(min(max(v, 0.0), total))) for v in s])
    rng = np.random.default_rng(5)
    north = pts[:, 0] + 0.6 * np.sin(0.01 * np.arange(s.size)) + rng.normal(0, 0.05, s.size)
    east = pts[:, 1] + 0.4 * np.cos(0.013 * np.arange(s.size))
    ref_pts, s_ref, e_ref = _reference(path, total, north, east)
    s_got, e_got = project_track(path, total, north, east)
    np.testing.assert_array_equal(s_got, s_ref)
    np.testing.assert_array_equal(e_got, e_ref)
    _, n_tab, e_tab, h_tab = sample_path(path, total, min(TABLE_SPACING_M, total / 4.0))
    np.testing.assert_array_equal(np.column_stack([n_tab, e_tab, h_tab]), ref_pts)
    # on the path itself (exactly on table points too) and a start away from 0
    ref = _reference(path, total, pts[:, 0], pts[:, 1], 0.3)[1:]
    got = project_track(path, total, pts[:, 0], pts[:, 1], 0.3)
    np.testing.assert_array_equal(got[0], ref[0])
    np.testing.assert_array_equal(got[1], ref[1])


def test_a_non_finite_position_is_refused_as_before():
    path = LinePath((0.0, 0.0), 0.0, 20.0)
    north, east = np.array([0.0, np.nan, 1.0]), np.zeros(3)
    with pytest.raises(ValueError):
        _reference(path, 20.0, north, east)
    with pytest.raises(ValueError):
        project_track(path, 20.0, north, east)
    s, e = project_track(path, 20.0, np.array([0.0, np.nan]), np.zeros(2))  # last: no raise
    r = _reference(path, 20.0, np.array([0.0, np.nan]), np.zeros(2))
    np.testing.assert_array_equal(s, r[1])
    np.testing.assert_array_equal(e, r[2])
