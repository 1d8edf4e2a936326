"""``lssvm-mpc`` / ``lssvm-mpc-frozen``: the NMPC whose prediction model adds a learned
model-error element (``auvtrack.control.mpc.ModelErrorElement``) at every shooting interval.

Checked against things independent of the code under test: the CasADi expression against the
numpy one and a hand-written basis; the offline fit against a known change of the vehicle's
coefficients (the data made by the plant's own equations with the changed coefficient);
recursive least squares against the batch least-squares solution; a zero element against the
plain ``nmpc``; and a short run of each from the command line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

casadi = pytest.importorskip("casadi")

from auvtrack.cli import main  # noqa: E402
from auvtrack.control import mpc as M  # noqa: E402
from auvtrack.vehicles.remus100 import STATE, Remus100Params  # noqa: E402


def _states(rng, n):
    x = np.zeros((n, 8))
    x[:, STATE.u] = rng.uniform(0.3, 2.0, n)
    x[:, STATE.v] = rng.uniform(-0.3, 0.3, n)
    x[:, STATE.r] = rng.uniform(-0.4, 0.4, n)
    x[:, STATE.shaft_speed] = rng.uniform(0.0, 150.0, n)
    x[:, STATE.rudder_angle] = rng.uniform(-0.4, 0.4, n)
    x[:, STATE.psi] = rng.uniform(-3, 3, n)
    return x


def _rbf_element(rng, n_c=6):
    Z = np.array([M.element_inputs(x) for x in _states(rng, 200)])
    A = rng.normal(size=(200, 3))
    return M.ModelErrorElement.fit(Z, A, "rbf", n_c, 1.5, 1e-3)


@pytest.mark.parametrize("basis", ["physical", "rbf"])
def test_the_nlp_element_is_the_numpy_element(basis):
    rng = np.random.default_rng(3)
    el = _rbf_element(rng) if basis == "rbf" else M.ModelErrorElement(
        "physical", rng.normal(size=(8, 3)))
    w = rng.normal(size=el.weights0.shape)
    f = M.element_function(el.structure)
    for x in _states(rng, 30):
        want = el.accel(x, w)
        got = np.asarray(f(x, M.element_vector(el, w))).ravel()
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_the_physical_basis_is_the_terms_of_the_equations():
    u, v, r, n, d = 1.3, -0.2, 0.15, 110.0, -0.1
    x = np.zeros(8)
    x[[STATE.u, STATE.v, STATE.r, STATE.shaft_speed, STATE.rudder_angle]] = u, v, r, n, d
    n1 = n / 100.0
    want = [u * abs(u), v * abs(v), r * abs(r), u * v, u * r, v * r, u * u * d, n1 * abs(n1)]
    np.testing.assert_allclose(M.ModelErrorElement.zero().features(x), want, rtol=1e-15)


def test_the_rbf_features_are_gaussians_of_the_standardised_inputs():
    rng = np.random.default_rng(4)
    el = _rbf_element(rng, 4)
    x = _states(rng, 1)[0]
    zs = (np.array(M.element_inputs(x)) - el.mean) / el.scale
    want = [1.0] + [math.exp(-np.sum((el.centres[:, i] - zs) ** 2) / (2 * el.sigma**2))
                    for i in range(4)]
    np.testing.assert_allclose(el.features(x), want, rtol=1e-13)


def test_the_offline_fit_recovers_a_known_change_of_the_coefficients():
    """Data from the plant's own one-period step with X_u|u| and N_r|r| changed: the fitted
    element's u|u| weight on u' and r|r| weight on r' are the coefficients' changes through
    the mass matrix (closed form, to first order in the period), the thrust term's near zero."""
    nominal = Remus100Params.paper_fins()
    rec = nominal.record
    true = rec._replace(x_uu=1.3 * rec.x_uu, n_rr=0.6 * rec.n_rr)  # a NamedTuple
    T = 0.002  # a short period: the one-period error is the acceleration change to O(T)
    step = M._problem(5, 0.2, T, "sqp", 1, 1e-4).step
    rng = np.random.default_rng(9)
    X = _states(rng, 400)
    X[:, STATE.v] = 0.0  # the v-terms' columns vanish here (no sway): u', r' are checked
    cmd = np.column_stack([X[:, STATE.shaft_speed], X[:, STATE.rudder_angle]])
    Z, A = [], []
    for x, c in zip(X, cmd, strict=True):
        nxt = np.asarray(step(x, c, M.vehicle_vector(true), [0, 0], [0, 0, 0])).ravel()
        pred = np.asarray(step(x, c, M.vehicle_vector(rec), [0, 0], [0, 0, 0])).ravel()
        Z.append(M.element_inputs(x))
        A.append((nxt - pred)[[STATE.u, STATE.v, STATE.r]] / T)
    el = M.ModelErrorElement.fit(np.array(Z), np.array(A), "physical", ridge=1e-12)
    want_u = 0.3 * rec.x_uu / rec.m11
    assert el.weights0[0, 0] == pytest.approx(want_u, rel=0.05)
    # r' = (m22 N - m32 Y) / det: the N_r|r| change enters r' through m22 / det
    want_r = -0.4 * rec.n_rr * rec.m22 / rec.det
    assert el.weights0[2, 2] == pytest.approx(want_r, rel=0.05)
    assert abs(el.weights0[7, 0]) < 0.02 * abs(want_u) * 4  # the thrust term: no change


def test_recursive_least_squares_reaches_the_batch_solution_and_bounds_its_covariance():
    rng = np.random.default_rng(2)
    phi = rng.normal(size=(300, 8))
    y = phi @ rng.normal(size=(8, 3)) + 0.1 * rng.normal(size=(300, 3))
    w, p = np.zeros((8, 3)), 1e8 * np.eye(8)
    for f, e in zip(phi, y, strict=True):
        w, p = M.rls_step(w, p, f, e, 1.0, 1e12)
    np.testing.assert_allclose(w, np.linalg.lstsq(phi, y, rcond=None)[0], atol=1e-6)
    w, p = np.zeros((8, 3)), 10 * np.eye(8)
    for f, e in zip(phi, y, strict=True):
        w, p = M.rls_step(w, p, 1e-3 * f, e, 0.99, 1.0)  # weak excitation: P would wind up
        assert np.trace(p) <= 1.0 + 1e-12


def test_the_offline_fit_continues_as_the_identifiers_prior():
    """RLS started from the fit's weights and covariance on more data of the same model ends
    at the batch fit of all the data (forgetting 1, no bound): the online law continues the
    offline least squares."""
    rng = np.random.default_rng(5)
    X = _states(rng, 400)
    Z = np.array([M.element_inputs(x) for x in X])
    W = rng.normal(size=(8, 3))
    el0 = M.ModelErrorElement("physical", W)
    A = np.array([el0.features(x) for x in X]) @ W + 0.01 * rng.normal(size=(400, 3))
    first = M.ModelErrorElement.fit(Z[:200], A[:200], "physical", ridge=1e-3)
    w, p = first.weights0.copy(), first.covariance0.copy()
    for x, a in zip(X[200:], A[200:], strict=True):
        w, p = M.rls_step(w, p, first.features(x), a, 1.0, 1e12)
    # the batch fit of all 400 with the first 200's ridge (ridge n of the first fit)
    P = np.array([first.features(x) for x in X])
    want = np.linalg.solve(P.T @ P + 1e-3 * 200 * np.eye(8), P.T @ A)
    np.testing.assert_allclose(w, want, rtol=1e-6, atol=1e-8)


def test_settings_are_validated_in_one_line():
    with pytest.raises(ValueError, match=r"^controller.mpc_element.initial_weights='zero' needs"):
        M.MPCElementParams(basis="rbf", initial_weights="zero")
    with pytest.raises(ValueError, match=r"^controller.mpc_element.trace_max must be"):
        M.MPCElementParams(trace_max=0.0)
    from auvtrack.scenarios.config import load_scenario

    with pytest.raises(Exception, match="mpc_element.basis"):
        load_scenario("learning", ["controller.mpc_element.basis='cubic'"])


SHORT = ["--set", "trajectory.laps=1", "--set", "controller.mpc.horizon_s=1.0",
         "--set", "controller.mpc.step_s=0.25", "--set", "waves.spectrum='none'"]


def test_a_zero_element_flies_as_the_plain_nmpc():
    """The element's plumbing: lssvm-mpc-frozen with zero weights commands what nmpc does."""
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation.scenario import make_controller

    sc = load_scenario("learning", [s for s in SHORT if s != "--set"])
    plain = make_controller(sc, "nmpc")
    zero = make_controller(sc, "lssvm-mpc-frozen", {"mpc": M.ModelErrorElement.zero()})
    rng = np.random.default_rng(1)
    y = np.zeros(10)
    y[3] = 0.5
    sp, sz = plain.initial_state(0.0, y), zero.initial_state(0.0, y)
    for k in range(20):
        y = y + 0.01 * rng.normal(size=10)
        cp, sp, _ = plain.update(0.05 * k, y, sp)
        cz, sz, out = zero.update(0.05 * k, y, sz)
        np.testing.assert_allclose(cz, cp, rtol=1e-9, atol=1e-9)
    assert out[-len(M.COMP_OUT):][M.COMP_OUT.element_w_change] == 0.0


def test_the_dithered_collection_run_is_the_commands_plus_held_levels():
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation.scenario import make_controller

    sc = load_scenario("learning", [s for s in SHORT if s != "--set"])
    params = M.MPCElementParams(dither_hold_s=0.2)
    base = make_controller(sc, "nmpc")
    issued = []

    class Spy:  # the NMPC's own commands, before the dither
        def __getattr__(self, k):
            return getattr(base, k)

        def update(self, t, y, st):
            cmd, new, out = base.update(t, y, st)
            issued.append(np.array(cmd))
            return cmd, new, out

    dith = M.DitheredNMPC(Spy(), params, np.random.default_rng(7))
    y = np.zeros(10)
    y[3] = 1.0
    st = dith.initial_state(0.0, y)
    applied = []
    for k in range(12):
        cmd, st, _ = dith.update(0.05 * k, y, st)
        applied.append(cmd)
        assert np.array_equal(st.last_cmd, cmd)  # the estimates see what was applied
    # a level uniform within the amplitudes is held for dither_hold_s = 4 samples, then a new
    # one is drawn, from the generator handed in; the sum is clipped to the actuators' limits
    rng = np.random.default_rng(7)
    amp = np.array([50.0, math.radians(10.0)])
    levels = np.repeat([amp * rng.uniform(-1, 1, 2) for _ in range(3)], 4, axis=0)
    lim = np.array([base.rec.n_max, base.rec.rudder_limit])
    want = np.clip(np.array(issued) + levels, -lim, lim)
    np.testing.assert_allclose(np.array(applied), want, rtol=1e-12, atol=1e-12)
    assert [r[0] for r in dith.rows] == pytest.approx([0.05 * k for k in range(12)])


def test_lssvm_mpc_and_its_frozen_baseline_fly_from_the_command_line(tmp_path, capsys):
    """A short run of each (issue 20's targets are measured by benchmarks/lssvm_mpc.py): the
    frozen element keeps its offline weights, the adapted one moves them; both report the
    solver's statistics and the offline fit."""
    out = tmp_path / "cmp"
    rc = main(["compare", "learning", "--controllers", "lssvm-mpc,lssvm-mpc-frozen",
               "--out", str(out), "--no-figures", "--quiet", *SHORT])
    assert rc == 0, capsys.readouterr().err
    doc = json.loads((out / "metrics.json").read_text())["controllers"]
    for name in ("lssvm-mpc", "lssvm-mpc-frozen"):
        m = doc[name]
        assert m["status"] == "ok" and m["engine"] == "python", name
        assert m["mpc_solve_median_ms"] <= m["mpc_solve_max_ms"], name
        fit = m["mpc_element_fit"]
        assert fit["samples"] > 100
        # the fit explains part of what the nominal model gets wrong
        assert all(r < t for r, t in zip(fit["residual_rms"], fit["target_rms"], strict=True))
    assert doc["lssvm-mpc-frozen"]["mpc_element_w_change"] == 0.0
    assert doc["lssvm-mpc"]["mpc_element_w_change"] > 0.0
    capsys.readouterr()
