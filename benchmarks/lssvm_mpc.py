"""lssvm-mpc beside nmpc: the learning element inside the predictive model (issue 20).

For each scenario and seed, ``run_scenario`` flies ``nmpc``, ``lssvm-mpc-frozen`` (the
model-error element fitted offline on a dithered NMPC collection run, frozen) and
``lssvm-mpc`` (the same, adapted online by the bounded-covariance identifier) on the same
realisation, and ``lssvm-mpc`` started from zero weights (``initial_weights = "zero"``: no
collection run; the row ``lssvm-mpc-zero``). Printed per controller: the cruise RMS (the last
lap's on a closed path of several laps), the offset-free residual the prediction model leaves
(RMS of the disturbance estimate after t = 10 s: u', r'), failed solves, solve p95 (wall clock),
how far the weights moved; then the means over the seeds and the ratios the issue names
(lssvm-mpc / nmpc, lssvm-mpc / lssvm-mpc-frozen).

    python benchmarks/lssvm_mpc.py                                  # learning, seeds 1-5
    python benchmarks/lssvm_mpc.py --scenarios learning,paper,line --json out.json
    python benchmarks/lssvm_mpc.py --scenarios learning-fin-loss --seeds 1,2
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

CONTROLLERS = ("nmpc", "lssvm-mpc-frozen", "lssvm-mpc")


def _row(name, r, m):
    laps = m.get("per_lap_cruise_rms_m") or []
    score = laps[-1] if len(laps) > 1 and laps[-1] is not None else \
        m.get("rms_position_error_cruise_m")
    k = r.time > 10
    res = {key: float(np.sqrt(np.mean(r[key][k] ** 2))) if np.any(k) else math.nan
           for key in ("dist_u", "dist_r")}
    return {"controller": name, "status": r.status, "score_m": score,
            "failures": m.get("mpc_solve_failures"), "p95_ms": m.get("mpc_solve_p95_ms"),
            "max_ms": m.get("mpc_solve_max_ms"), "w_change": m.get("mpc_element_w_change"),
            "residual_u": res["dist_u"], "residual_r": res["dist_r"]}


def main() -> None:
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", default="learning")
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--no-zero", action="store_true", help="skip the lssvm-mpc-zero row")
    ap.add_argument("--set", action="append", default=[], dest="sets", metavar="KEY=VALUE")
    ap.add_argument("--json", default=None, help="write every row to this file")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    rows = []
    for scen in args.scenarios.split(","):
        sc = load_scenario(scen, ['controller.name="di-pd"', *args.sets])
        zero = load_scenario(scen, ['controller.name="di-pd"', *args.sets,
                                    'controller.mpc_element.initial_weights="zero"'])
        for seed in seeds:
            t0 = time.time()
            out = run_scenario(sc, seed, CONTROLLERS)
            got = [_row(c, out.results[c], out.metrics[c]) for c in CONTROLLERS]
            if not args.no_zero:
                oz = run_scenario(zero, seed, ("lssvm-mpc",))
                got.append(_row("lssvm-mpc-zero", oz.results["lssvm-mpc"],
                                oz.metrics["lssvm-mpc"]))
            fit = out.metrics["lssvm-mpc"].get("mpc_element_fit", {})
            print(f"{scen} seed {seed} ({time.time() - t0:.0f} s); offline fit on "
                  f"{fit.get('samples')} samples, RMS u' v' r' "
                  + ", ".join(f"{a:.3g} -> {b:.3g}" for a, b in
                              zip(fit.get("target_rms", []), fit.get("residual_rms", []),
                                  strict=True)), flush=True)
            for g in got:
                g.update(scenario=scen, seed=seed)
                print(f"  {g['controller']:17s} {g['status']:9s} {g['score_m']:.4f} m; residual "
                      f"u' {g['residual_u']:.3f} r' {g['residual_r']:.3f}; failed "
                      f"{g['failures']}, p95 {g['p95_ms']:.1f} ms, max {g['max_ms']:.0f} ms; "
                      f"||W - W0|| {g['w_change'] if g['w_change'] is not None else 0:.3f}",
                      flush=True)
            rows += got
    print("\nmeans over seeds", ",".join(map(str, seeds)), "(the last lap's cruise RMS where "
          "the path has several laps) [m]")
    names = [*CONTROLLERS] + ([] if args.no_zero else ["lssvm-mpc-zero"])
    print(f"| scenario | {' | '.join(names)} | lssvm-mpc / nmpc | lssvm-mpc / frozen |")
    print("|---" * (len(names) + 3) + "|")
    for scen in args.scenarios.split(","):
        mean = {n: float(np.mean([r["score_m"] for r in rows if r["scenario"] == scen and
                                  r["controller"] == n])) for n in names}
        print(f"| {scen} | " + " | ".join(f"{mean[n]:.4f}" for n in names)
              + f" | {mean['lssvm-mpc'] / mean['nmpc']:.2f} | "
              f"{mean['lssvm-mpc'] / mean['lssvm-mpc-frozen']:.2f} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
