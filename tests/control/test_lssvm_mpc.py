"""``lssvm-mpc`` / ``lssvm-mpc-frozen``: the NMPC whose prediction model adds each channel's
LSSVM compensator at every node of the horizon. The CasADi expression of the element against
the compiled kernel's beta, the compensator's sign (v_ad ~ -Delta enters as -v_ad), and a short
run of each from the command line (the frozen one keeps its weights, the adapted one moves)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

casadi = pytest.importorskip("casadi")

from auvtrack.cli import main  # noqa: E402
from auvtrack.control import mpc as M  # noqa: E402
from auvtrack.control.adaptive import LSSVMElement  # noqa: E402


def _element(kind: str, n: int, rng) -> LSSVMElement:
    d = 6 if kind == "stationary" else 5
    return LSSVMElement(centres=rng.normal(size=(n, d)), sigma=0.8,
                        feature_mean=rng.normal(size=d), feature_scale=rng.uniform(0.5, 2, d),
                        weights0=rng.normal(size=n + 1), v_saturation=1.0, inputs=kind)


@pytest.mark.parametrize("kind", ["stationary", "paper"])
def test_the_casadi_element_is_the_compiled_kernels_w_beta(kind):
    rng = np.random.default_rng(5)
    el = _element(kind, 17, rng)
    d = el.centres.shape[1]
    xb = casadi.SX.sym("xb", d)
    pars, vec = M._comp_parameters(casadi, d, 17, "s")
    f = casadi.Function("el", [xb, vec], [M.element_expr(casadi, xb, *pars)])
    for _ in range(50):
        x = rng.normal(size=d) * 2
        w = rng.normal(size=18)
        want = float(w @ el.beta(x))
        got = float(f(x, M.comp_vector(el, w)))
        assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_the_compensator_makes_u_and_r_the_dis_models_minus_v_ad():
    """A bias-only element (beta = [1]) of weight b: u' and r' of the model become the DI's
    nominal channel models (the compiled speed_accel / yaw_accel) minus b."""
    from auvtrack.control.nominal import ModelErrors, NominalModel, speed_accel, yaw_accel
    from auvtrack.vehicles.remus100 import Remus100Params

    p = Remus100Params.paper_fins()
    nominal = NominalModel.from_vehicle(p, ModelErrors(-0.3, -0.3, 0.3, True))
    vehicle = M.nominal_vehicle(p, ModelErrors(-0.3, -0.3, 0.3, True))
    vp = M.vehicle_vector(vehicle.record)
    fn = M.comp_function("stationary", 6, 0, 0)
    f3 = M.rhs_function("rate")
    ref = np.zeros(M.N_REF)
    ref[M.NODE.cos_heading] = 1.0
    x = np.array([0.0, 0.0, 0.1, 1.2, 0.05, 0.05, 100.0, 0.1])
    sp, hd = LSSVMElement.bias_only("stationary"), LSSVMElement.bias_only("stationary")
    acc, q = fn(x, ref, [0.0, 0.0], vp, M.di_vector(nominal), M.comp_vector(sp, [0.3]),
                M.comp_vector(hd, [-0.2]))
    xdot = np.asarray(f3(x, [0.0, 0.0], vp, [0.0, 0.0], np.asarray(acc).ravel())).ravel()
    rec = nominal.record
    assert xdot[3] == pytest.approx(speed_accel(rec, 1.2, 100.0) - 0.3, rel=1e-12)
    assert xdot[5] == pytest.approx(yaw_accel(rec, 1.2, 0.05, 0.05, 0.1) + 0.2, rel=1e-12)
    assert np.asarray(acc).ravel()[1] == 0.0
    q = np.asarray(q).ravel()
    # the speed channel's x' is the ground speed along the planned heading, e' its excess over
    # the planned speed (0 here); the heading channel's e is psi - psi_d, x' = r
    assert q[1] == pytest.approx(1.2 * np.cos(0.1) - 0.05 * np.sin(0.1))
    assert q[7] == pytest.approx(0.1)
    assert q[6] == pytest.approx(0.05)


SHORT = ["--set", "trajectory.laps=1", "--set", "controller.mpc.horizon_s=1.0",
         "--set", "controller.mpc.step_s=0.25", "--set", "waves.spectrum='none'",
         "--set", "controller.lssvm.n_train=40", "--set", "controller.lssvm.n_test=20"]


def test_lssvm_mpc_and_its_frozen_baseline_fly_from_the_command_line(tmp_path, capsys):
    """A short run of each (the targets of issue 20 are measured by benchmarks/mpc.py): the
    frozen compensator keeps its offline weights, the adapted one moves them, both report
    the solver's statistics and the compensator's log."""
    out = tmp_path / "cmp"
    rc = main(["compare", "learning", "--controllers", "lssvm-mpc,lssvm-mpc-frozen",
               "--out", str(out), "--no-figures", "--quiet", *SHORT])
    assert rc == 0, capsys.readouterr().err
    doc = json.loads((out / "metrics.json").read_text())["controllers"]
    for name in ("lssvm-mpc", "lssvm-mpc-frozen"):
        m = doc[name]
        assert m["status"] == "ok" and m["engine"] == "python", name
        assert m["mpc_solve_median_ms"] <= m["mpc_solve_max_ms"], name
        assert math.isfinite(m["rms_adaptive_contribution_speed"]), name
    assert doc["lssvm-mpc-frozen"]["w_change_norm_speed"] == 0.0
    assert doc["lssvm-mpc-frozen"]["w_change_norm_heading"] == 0.0
    assert doc["lssvm-mpc"]["w_change_norm_speed"] > 0.0
    assert doc["lssvm-mpc"]["w_change_norm_heading"] > 0.0
    capsys.readouterr()
