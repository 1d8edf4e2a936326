"""Study (issue 20): the learning element trained on the NMPC's own flight, used inside it.

1. fly ``nmpc`` (disturbance estimate on by default) on ``learning`` for one seed (the
   training seed), record the model's acceleration error along the flight,
   a_err_k = (nu_{k+1} - nu_pred(x_k, cmd_k)) / T, nu_pred the NMPC model's one-period
   prediction (the offset-free estimate's quantity, unfiltered), inputs z = (u, v, r, rudder,
   shaft / 100) the NMPC forms from its own state;
2. fit a fixed-size LSSVM (RBF, N centres by farthest-point sampling, bias, ridge) per
   acceleration (u', v', r');
3. fly the NMPC with that element frozen in its prediction model (baked as constants in the
   NLP, held over each shooting interval as the estimates are), with / without the
   disturbance estimate, on evaluation seeds.

    python study/own_flight.py --train-seeds 11 --seeds 1,2 --centres 40 --sigma 1.0
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

from auvtrack.vehicles.remus100 import STATE

NU = [STATE.u, STATE.v, STATE.r]
INPUT_STATES = [STATE.u, STATE.v, STATE.r, STATE.rudder_angle, STATE.shaft_speed]
INPUT_SCALE = np.array([1.0, 1.0, 1.0, 1.0, 100.0])


def flight(sc, seed, ctrl):
    from auvtrack.analysis.runs import evaluate_controller
    from auvtrack.simulation.scenario import faults_of, make_plant, rngs, run_duration
    streams = rngs(seed)
    plant = make_plant(sc, streams["current"], streams["waves"], run_duration(sc),
                       faults_of(sc), changed=True)
    return evaluate_controller(sc, ctrl, seed, streams, plant)


class Recorder:
    """Wraps a controller; keeps (x_k measured, applied cmd_k, current estimate_k)."""

    def __init__(self, ctrl, dither=(0.0, 0.0), hold_s=1.0, rng=None):
        self.ctrl, self.rows = ctrl, []
        self.dither, self.hold, self.rng = np.asarray(dither, float), hold_s, rng
        self.d, self.t_next = np.zeros(2), -1.0
        self.name = ctrl.name
        self.output_labels, self.output_units = ctrl.output_labels, ctrl.output_units

    def initial_state(self, t0, y0):
        return self.ctrl.initial_state(t0, y0)

    def update(self, t, y, st):
        from auvtrack.control.mpc import _x_of
        cmd, new, out = self.ctrl.update(t, y, st)
        if self.rng is not None and np.any(self.dither > 0):
            if t >= self.t_next:  # a new random level every hold_s (excitation)
                self.d = self.dither * self.rng.uniform(-1, 1, 2)
                self.t_next = t + self.hold
            cmd = cmd + self.d
            rec = self.ctrl.rec
            cmd[0] = np.clip(cmd[0], -rec.n_max, rec.n_max)
            cmd[1] = np.clip(cmd[1], -rec.rudder_limit, rec.rudder_limit)
            from dataclasses import replace
            new = replace(new, last_cmd=cmd.copy(), pending=cmd.copy())
        self.rows.append((t, _x_of(np.asarray(y, float)), np.asarray(cmd, float).copy(),
                          new.current.copy()))
        return cmd, new, out

    def __getattr__(self, k):
        return getattr(self.ctrl, k)


def training_set(ctrl, rows, t_min=5.0, smooth=10):
    """(inputs, targets); the targets smoothed by a centred moving average of ``smooth``
    samples (offline, non-causal: the raw one-period error is measurement noise / T)."""
    T = ctrl.period
    Z, A = [], []
    for (t, x, cmd, cur), (_, x1, _, _) in zip(rows[:-1], rows[1:], strict=True):
        if t < t_min:
            continue
        pred = ctrl._predict(x, cmd, cur, np.zeros(3))
        Z.append(x[INPUT_STATES] / INPUT_SCALE)
        A.append((x1[NU] - pred[NU]) / T)
    Z, A = np.array(Z), np.array(A)
    if smooth > 1:
        k = np.ones(smooth) / smooth
        A = np.column_stack([np.convolve(A[:, j], k, mode="same") for j in range(3)])
        Z, A = Z[smooth:-smooth], A[smooth:-smooth]
    return Z, A


def phys(z, fabs):
    """Terms of the surge / sway / yaw equations in the raw inputs z = (u, v, r, delta, n/100):
    u|u|, v|v|, r|r|, u v, u r, v r, u^2 delta, n|n| (zero at rest)."""
    u, v, r, d, n = z[0], z[1], z[2], z[3], z[4]
    return [u * fabs(u), v * fabs(v), r * fabs(r), u * v, u * r, v * r, u * u * d, n * fabs(n)]


def fit(Z, A, n_centres, sigma, ridge, basis="rbf"):
    if basis == "phys":
        P = np.column_stack(phys(Z.T, np.abs))
        Wp = np.linalg.solve(P.T @ P + ridge * np.eye(P.shape[1]), P.T @ A)
        return {"basis": "phys", "C": np.zeros((0, Z.shape[1])), "W": np.vstack([np.zeros((1, 3)), Wp]),
                "Wp": Wp, "feats": lambda Zq: np.column_stack([np.zeros(len(Zq)), *phys(Zq.T, np.abs)])}
    mean, scale = Z.mean(0), Z.std(0) + 1e-9
    Zs = (Z - mean) / scale
    # farthest-point sampling of the centres (deterministic)
    idx = [0] if n_centres > 0 else []
    d = np.sum((Zs - Zs[0]) ** 2, 1)
    for _ in range(n_centres - 1):
        i = int(np.argmax(d))
        idx.append(i)
        d = np.minimum(d, np.sum((Zs - Zs[i]) ** 2, 1))
    C = Zs[idx]
    def feats(Zq):
        d2 = np.sum((Zq[:, None, :] - C[None]) ** 2, 2)
        return np.hstack([np.ones((len(Zq), 1)), np.exp(-d2 / (2 * sigma**2))])
    P = feats(Zs)
    reg = ridge * np.eye(P.shape[1])
    reg[0, 0] = 0
    W = np.linalg.solve(P.T @ P + reg, P.T @ A)  # (N+1, 3)
    return {"C": C, "mean": mean, "scale": scale, "sigma": sigma, "W": W, "feats":
            lambda Zq: feats((Zq - mean) / scale)}


def element_casadi(ca, x, el):
    z = ca.vertcat(*[x[i] / s for i, s in zip(INPUT_STATES, INPUT_SCALE, strict=True)])
    if el.get("basis") == "phys":
        return ca.mtimes(ca.DM(el["Wp"]).T, ca.vertcat(*phys([z[i] for i in range(5)], ca.fabs)))
    zs = (z - ca.DM(el["mean"])) / ca.DM(el["scale"])
    W = ca.DM(el["W"])
    if len(el["C"]) == 0:
        return W[0, :].T
    C = ca.DM(el["C"].T)  # (d, N)
    n = C.shape[1]
    diff = C - ca.repmat(zs, 1, n)
    k = ca.exp(-ca.sum1(diff * diff) / (2 * el["sigma"] ** 2))  # (1, N)
    W = ca.DM(el["W"])
    return (W[0, :] + ca.mtimes(k, W[1:, :])).T  # (3,)


def build_problem(base, el, p):
    """base._problem with the element added to the model acceleration of each interval."""
    import casadi as ca

    from auvtrack.control import mpc as M
    n, h = base.problem.n, base.problem.h

    # the NLP built by M._nlp with the rate rhs wrapped: accel + g(x at the interval start)
    # is what the compensator path does; here: g evaluated inside f at every RK4 stage is
    # heavier, so the interval-start value is used (a_k) -- done by patching _comp_accel.
    def comp_accel(ca_, x, ref, cur, vp, dn, kind, pars, sweeps=2):
        return element_casadi(ca_, x, el), None
    saved = M._comp_accel
    M._comp_accel = comp_accel
    try:
        nlp, r = M._nlp(n, h, ("none", 0, 0, 0))
    finally:
        M._comp_accel = saved
    # drop the compensator's (unused) parameters: dn and the two empty elements
    nlp_p_len = len(M.VEHICLE_FIELDS) + 2 + 3 + len(M.WEIGHTS) + M.N_REF * (n + 1)
    ptrim = nlp["p"][:nlp_p_len]
    extra = nlp["p"][nlp_p_len:]
    fx = ca.Function("tmp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"], r])
    zeros = ca.DM.zeros(extra.shape[0])
    fz, gz, rz = fx(nlp["x"], ca.vertcat(ptrim, zeros))
    nlp2 = {"x": nlp["x"], "p": ptrim, "f": fz, "g": gz}
    qp = {"N": n, "nx": [8] * (n + 1), "nu": [2] * n + [0], "ng": [0] * (n + 1),
          "hpipm": {"iter_max": 100, "warm_start": 0}, "error_on_fail": False}
    opts = {"qpsol": "hpipm", "qpsol_options": qp,
            "hess_lag": M._gauss_newton(ca, nlp2, rz, False),
            "max_iter": p.iterations, "tol_pr": p.tolerance, "tol_du": p.tolerance,
            "print_header": False, "print_iteration": False, "print_status": False,
            "print_time": False, "error_on_fail": False, "expand": True}
    if p.iterations == 1:
        opts["max_iter_ls"] = 0
    solver = ca.nlpsol("nmpc_el", "sqpmethod", nlp2, opts)
    return base.problem._replace(solver=solver, nx_var=int(nlp2["x"].shape[0]),
                                 n_par=int(nlp2["p"].shape[0]))


class ElementNMPC:
    """nmpc with the frozen element g(x) in the model: the solver's model and the one-period
    prediction of the disturbance estimate (prior = g(x_{k-1}))."""

    def __init__(self, base, el, name):
        import casadi as ca
        self.base, self.el, self.name = base, el, name
        base.problem = build_problem(base, el, base.params)
        x = ca.SX.sym("x", 8)
        self.g = ca.Function("g", [x], [element_casadi(ca, x, el)])
        self.output_labels, self.output_units = base.output_labels, base.output_units

    def initial_state(self, t0, y0):
        return self.base.initial_state(t0, y0)

    def update(self, t, y, st):
        from dataclasses import replace
        if st.last_x is not None:
            st = replace(st, comp=np.asarray(self.g(st.last_x)).reshape(-1))
        cmd, new, out = self.base.update(t, y, st)
        return cmd, new, out

    def __getattr__(self, k):
        return getattr(self.base, k)


SCENARIO = ["learning"]


def load(sets):
    from auvtrack.scenarios.config import load_scenario
    if SCENARIO[0] != "learning":
        sets = [s for s in sets if not s.startswith("trajectory.laps")]
    return load_scenario(SCENARIO[0], sets)


def metrics_line(tag, res, m):
    laps = m.get("per_lap_cruise_rms_m") or [float("nan")]
    st = res["mpc_status"]
    ms = res["mpc_solve_ms"]
    k = res.time > 10
    du, dr = res["dist_u"][k], res["dist_r"][k]
    return (f"  {tag:28s} status {res.status:8s} cruise {m.get('rms_position_error_cruise_m', math.nan):.3f}"
            f" last lap {laps[-1]:.3f} m; failed {int(np.sum(st == 2))}, p95 "
            f"{np.percentile(ms, 95):.1f} ms; est. RMS u' {np.sqrt(np.mean(du**2)):.3f} "
            f"r' {np.sqrt(np.mean(dr**2)):.3f}")


def main():
    from auvtrack.simulation.scenario import make_controller
    ap = argparse.ArgumentParser()
    ap.add_argument("--laps", type=int, default=2)
    ap.add_argument("--scenario", default="learning")
    ap.add_argument("--train-seeds", default="11")
    ap.add_argument("--train-estimate", default="true")
    ap.add_argument("--seeds", default="1,2")
    ap.add_argument("--centres", type=int, default=40)
    ap.add_argument("--sigma", type=float, default=1.0)
    ap.add_argument("--ridge", type=float, default=1e-3)
    ap.add_argument("--basis", default="rbf", choices=("rbf", "phys"))
    ap.add_argument("--dither-shaft", type=float, default=0.0)
    ap.add_argument("--dither-rudder-deg", type=float, default=0.0)
    ap.add_argument("--dither-hold", type=float, default=1.0)
    ap.add_argument("--zero", action="store_true")
    ap.add_argument("--smooth", type=int, default=10)
    ap.add_argument("--fit-only", action="store_true")
    ap.add_argument("--modes", default="est-off,est-on")
    ap.add_argument("--baseline", action="store_true")
    args = ap.parse_args()
    SCENARIO[0] = args.scenario
    base_sets = [f"trajectory.laps={args.laps}", 'controller.name="di-pd"']
    sc_tr = load(base_sets + [f"controller.mpc.disturbance_estimate={args.train_estimate}"])
    Zs, As = [], []
    for s in (int(v) for v in args.train_seeds.split(",")):
        rec = Recorder(make_controller(sc_tr, "nmpc"), (args.dither_shaft,
                       np.radians(args.dither_rudder_deg)), args.dither_hold,
                       np.random.default_rng(1000 + s))
        res, m = flight(sc_tr, s, rec)
        Z, A = training_set(rec.ctrl, rec.rows, smooth=args.smooth)
        Zs.append(Z)
        As.append(A)
        print(f"train seed {s}: {metrics_line('nmpc (training flight)', res, m)[2:]}; "
              f"{len(Z)} samples", flush=True)
    Z, A = np.vstack(Zs), np.vstack(As)
    # hold-out: every fourth block of 100 samples
    ho = (np.arange(len(Z)) // 100) % 4 == 3
    el = fit(Z[~ho], A[~ho], args.centres, args.sigma, args.ridge, args.basis)
    pred = el["feats"](Z[ho]) @ el["W"]
    rm = np.sqrt(np.mean((pred - A[ho]) ** 2, 0))
    sd = A[ho].std(0)
    print(f"mean target u' {A.mean(0)[0]:.4f} v' {A.mean(0)[1]:.4f} r' {A.mean(0)[2]:.4f}; "
          f"|W| {np.linalg.norm(el['W'][1:], axis=0).round(2)}")
    print(f"fit N={args.centres} sigma={args.sigma} ridge={args.ridge}: hold-out RMSE "
          f"u' {rm[0]:.4f} (std {sd[0]:.4f}), v' {rm[1]:.4f} ({sd[1]:.4f}), r' {rm[2]:.4f} "
          f"({sd[2]:.4f})", flush=True)
    el = fit(Z, A, args.centres, args.sigma, args.ridge, args.basis)
    if args.zero:  # the plumbing check: a zero element must fly as nmpc
        el["W"] = 0 * el["W"]
        if "Wp" in el:
            el["Wp"] = 0 * el["Wp"]
    if args.fit_only:
        return
    for s in (int(v) for v in args.seeds.split(",")):
        print(f"seed {s}:", flush=True)
        for mode in args.modes.split(","):
            est = "true" if mode == "est-on" else "false"
            sc = load(base_sets + [f"controller.mpc.disturbance_estimate={est}"])
            if args.baseline:
                t0 = time.time()
                res, m = flight(sc, s, make_controller(sc, "nmpc"))
                print(metrics_line(f"nmpc {mode}", res, m) + f" [{time.time()-t0:.0f} s]",
                      flush=True)
            t0 = time.time()
            ctrl = ElementNMPC(make_controller(sc, "nmpc"), el, "nmpc+element")
            res, m = flight(sc, s, ctrl)
            bad = np.flatnonzero(res["mpc_status"] == 2)
            first = f"; first failure t = {res.time[bad[0]]:.1f} s" if len(bad) else ""
            print(metrics_line(f"nmpc+element {mode}", res, m) + f" [{time.time()-t0:.0f} s]"
                  + first, flush=True)


if __name__ == "__main__":
    main()
