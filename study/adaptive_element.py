"""Study (issue 20), question 3: the element adapted inside the NMPC.

The physical-basis element of ``own_flight.py`` (u|u|, v|v|, r|r|, u v, u r, v r, u^2 delta,
n|n| per acceleration u', v', r') with its weights as NLP parameters, adapted every sample by
recursive least squares with forgetting on the model's one-period prediction error (the
offset-free estimate's raw quantity: a series-parallel identifier, not the DI's tracking-error
law), from the offline weights (``--init offline``: trained on a dithered nmpc flight of the
training seeds) or from zero (``--init zero``: no data-collection run at all).

    python study/adaptive_element.py --seeds 11,12 --lam 0.999 --init zero
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
import own_flight as OF


def build_problem_param(base, p):
    """The NLP with the element's weights Wp (8, 3) as trailing parameters."""
    import casadi as ca

    from auvtrack.control import mpc as M
    n, h = base.problem.n, base.problem.h
    Wsym = ca.SX.sym("Wp", 8, 3)

    def comp_accel(ca_, x, ref, cur, vp, dn, kind, pars, sweeps=2):
        z = [x[i] / s for i, s in zip(OF.INPUT_STATES, OF.INPUT_SCALE, strict=True)]
        return ca.mtimes(Wsym.T, ca.vertcat(*OF.phys(z, ca.fabs))), None
    saved = M._comp_accel
    M._comp_accel = comp_accel
    try:
        nlp, r = M._nlp(n, h, ("none", 0, 0, 0))
    finally:
        M._comp_accel = saved
    n_p = len(M.VEHICLE_FIELDS) + 2 + 3 + len(M.WEIGHTS) + M.N_REF * (n + 1)
    ptrim, extra = nlp["p"][:n_p], nlp["p"][n_p:]
    pnew = ca.vertcat(ptrim, ca.vec(Wsym))
    fx = ca.Function("tmp", [nlp["x"], ptrim, extra, Wsym], [nlp["f"], nlp["g"], r])
    fz, gz, rz = fx(nlp["x"], ptrim, ca.DM.zeros(extra.shape[0]), Wsym)
    nlp2 = {"x": nlp["x"], "p": pnew, "f": fz, "g": gz}
    qp = {"N": n, "nx": [8] * (n + 1), "nu": [2] * n + [0], "ng": [0] * (n + 1),
          "hpipm": {"iter_max": 100, "warm_start": 0}, "error_on_fail": False}
    opts = {"qpsol": "hpipm", "qpsol_options": qp,
            "hess_lag": M._gauss_newton(ca, nlp2, rz, False),
            "max_iter": p.iterations, "tol_pr": p.tolerance, "tol_du": p.tolerance,
            "print_header": False, "print_iteration": False, "print_status": False,
            "print_time": False, "error_on_fail": False, "expand": True}
    if p.iterations == 1:
        opts["max_iter_ls"] = 0
    return ca.nlpsol("nmpc_ad", "sqpmethod", nlp2, opts)


class _SolverWithW:
    def __init__(self, solver, owner):
        self.solver, self.owner = solver, owner

    def __call__(self, **args):
        args["p"] = np.concatenate([args["p"], self.owner.W.reshape(-1, order="F")])
        return self.solver(**args)

    def stats(self):
        return self.solver.stats()


class AdaptiveElementNMPC:
    """nmpc (estimate off) + the physical-basis element, adapted by RLS with forgetting."""

    def __init__(self, base, W0, lam, p0, name="nmpc+adaptive element", trace_max=1e4,
                 filter_s=0.0):
        self.base, self.name = base, name
        # the same first-order low pass on the target and the regressor (filtered-regressor
        # RLS: err ~ W^T phi holds for the filtered pair too; waves averaged out)
        self.a_f = 1.0 if filter_s == 0 else min(1.0, base.period / filter_s)
        self.err_f, self.phi_f = None, None
        self.W0, self.W = W0.copy(), W0.copy()
        self.lam, self.P, self.trace_max = lam, p0 * np.eye(8), 8 * p0 if trace_max is None \
            else trace_max
        base.problem = base.problem._replace(
            solver=_SolverWithW(build_problem_param(base, base.params), self))
        self.output_labels = base.output_labels + ("w_change",)
        self.output_units = base.output_units + ("-",)
        self.prev = None
        self.w_hist = []

    def initial_state(self, t0, y0):
        return self.base.initial_state(t0, y0)

    def phi(self, x):
        z = x[OF.INPUT_STATES] / OF.INPUT_SCALE
        return np.array(OF.phys(z, np.abs))

    def update(self, t, y, st):
        from auvtrack.control.mpc import _x_of
        x = _x_of(np.asarray(y, float))
        if self.prev is not None and np.all(np.isfinite(x)):
            xp, cmd, cur = self.prev
            pred = self.base._predict(xp, cmd, cur, np.zeros(3))
            err = (x[OF.NU] - pred[OF.NU]) / self.base.period  # the model's error, raw
            ph = self.phi(xp)
            if np.all(np.isfinite(err)) and np.all(np.isfinite(ph)):
                if self.err_f is None:
                    self.err_f, self.phi_f = err.copy(), ph.copy()
                self.err_f += self.a_f * (err - self.err_f)
                self.phi_f += self.a_f * (ph - self.phi_f)
                err, ph = self.err_f, self.phi_f
                Pp = self.P @ ph
                k = Pp / (self.lam + ph @ Pp)
                self.W += np.outer(k, err - ph @ self.W)
                self.P = (self.P - np.outer(k, Pp)) / self.lam
                tr = np.trace(self.P)
                if tr > self.trace_max:  # covariance bound (no wind-up without excitation)
                    self.P *= self.trace_max / tr
        if st.last_x is not None:  # the prior of the disturbance estimate, if on
            st = replace(st, comp=self.W.T @ self.phi(st.last_x))
        cmd, new, out = self.base.update(t, y, st)
        self.prev = (x, np.asarray(cmd, float).copy(), new.current.copy())
        return cmd, new, np.concatenate([out, [np.linalg.norm(self.W - self.W0)]])

    def __getattr__(self, k):
        return getattr(self.base, k)


def main():
    from auvtrack.simulation.scenario import make_controller
    ap = argparse.ArgumentParser()
    ap.add_argument("--laps", type=int, default=2)
    ap.add_argument("--seeds", default="11,12")
    ap.add_argument("--lam", type=float, default=0.999)
    ap.add_argument("--p0", type=float, default=10.0)
    ap.add_argument("--trace-max", type=float, default=None)
    ap.add_argument("--init", default="zero", choices=("zero", "offline"))
    ap.add_argument("--estimate", default="false")
    ap.add_argument("--scenario", default="learning")
    ap.add_argument("--baseline", action="store_true")
    ap.add_argument("--filter-s", type=float, default=0.0)
    ap.add_argument("--set", action="append", default=[], dest="sets")
    args = ap.parse_args()
    base_sets = [f"trajectory.laps={args.laps}", 'controller.name="di-pd"']
    W0 = np.zeros((8, 3))
    if args.init == "offline":  # the dithered training flight of own_flight.py (seeds 11, 12)
        sc_tr = OF.load(base_sets + ["controller.mpc.disturbance_estimate=true"])
        Zs, As = [], []
        for s in (11, 12):
            rec = OF.Recorder(make_controller(sc_tr, "nmpc"), (50.0, np.radians(10.0)), 1.0,
                              np.random.default_rng(1000 + s))
            OF.flight(sc_tr, s, rec)
            Z, A = OF.training_set(rec.ctrl, rec.rows, smooth=10)
            Zs.append(Z)
            As.append(A)
        W0 = OF.fit(np.vstack(Zs), np.vstack(As), 0, 1.0, 1e-2, "phys")["Wp"]
    from auvtrack.scenarios.config import load_scenario
    sets = (base_sets if args.scenario == "learning" else ['controller.name="di-pd"'])
    sc = load_scenario(args.scenario, sets + args.sets + [f"controller.mpc.disturbance_estimate="
                                              f"{args.estimate}"])
    for s in (int(v) for v in args.seeds.split(",")):
        if args.baseline:
            res, m = OF.flight(sc, s, make_controller(sc, "nmpc"))
            print(f"seed {s} nmpc est {args.estimate}:" + OF.metrics_line("", res, m)[30:])
        t0 = time.time()
        ctrl = AdaptiveElementNMPC(make_controller(sc, "nmpc"), W0, args.lam, args.p0,
                                   trace_max=args.trace_max, filter_s=args.filter_s)
        res, m = OF.flight(sc, s, ctrl)
        wc = res["w_change"]
        half = len(wc) // 2
        print(f"seed {s} lam {args.lam} p0 {args.p0} init {args.init} est {args.estimate}:"
              + OF.metrics_line("", res, m)[30:] + f"; ||W-W0|| at 1/4,1/2,3/4,end "
              f"{wc[half // 2]:.2f} {wc[half]:.2f} {wc[3 * half // 2]:.2f} {wc[-1]:.2f}; per-lap "
              f"{[round(v, 3) for v in (m.get('per_lap_cruise_rms_m') or [])]} "
              f"[{time.time() - t0:.0f} s]", flush=True)


if __name__ == "__main__":
    main()
