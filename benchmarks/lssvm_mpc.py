"""lssvm-mpc against nmpc on ``learning``: the tracking error and what each prediction model
misses (issue 20).

For each seed, ``run_scenario`` flies ``nmpc``, ``lssvm-mpc-frozen`` and ``lssvm-mpc`` on the
same realisation and prints, per controller, the cruise RMS and the last lap's, the RMS of the
offset-free disturbance estimate after t = 10 s (the acceleration error on u' and r' that the
prediction model, with the compensator where there is one, leaves: the smaller, the better the
model predicts), the solver's failures and p95, and for the compensated ones the RMS of v_ad and
how far the weights moved; and the offline fit's test RMSE against its target's spread.

    python benchmarks/lssvm_mpc.py                 # 2 laps, seed 1
    python benchmarks/lssvm_mpc.py --laps 5 --seeds 1,2 --set controller.mpc.horizon_s=3
"""

from __future__ import annotations

import argparse

import numpy as np

CONTROLLERS = ("nmpc", "lssvm-mpc-frozen", "lssvm-mpc")


def main() -> None:
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--laps", type=int, default=2)
    ap.add_argument("--seeds", default="1")
    ap.add_argument("--set", action="append", default=[], dest="sets", metavar="KEY=VALUE")
    args = ap.parse_args()
    sets = [f"trajectory.laps={args.laps}", 'controller.name="di-pd"', *args.sets]
    sc = load_scenario("learning", sets)
    for seed in (int(s) for s in args.seeds.split(",")):
        out = run_scenario(sc, seed, CONTROLLERS)
        m0 = out.metrics["nmpc"]
        print(f"seed {seed}: offline fit test RMSE speed {m0['lssvm_test_rmse_speed']:.3f} "
              f"(target std {m0['lssvm_target_std_speed']:.3f}), heading "
              f"{m0['lssvm_test_rmse_heading']:.3f} (target std "
              f"{m0['lssvm_target_std_heading']:.3f})")
        for c in CONTROLLERS:
            r, m = out.results[c], out.metrics[c]
            k = r.time > 10
            laps = m.get("per_lap_cruise_rms_m") or [float("nan")]
            line = (f"  {c:17s} cruise {m['rms_position_error_cruise_m']:.3f} m, last lap "
                    f"{laps[-1]:.3f} m; residual RMS u' {np.sqrt(np.mean(r['dist_u'][k]**2)):.3f}"
                    f" r' {np.sqrt(np.mean(r['dist_r'][k]**2)):.3f}; failures "
                    f"{m['mpc_solve_failures']}, p95 {m['mpc_solve_p95_ms']:.1f} ms")
            if "v_ad_s" in r:
                line += (f"; v_ad RMS {np.sqrt(np.mean(r['v_ad_s'][k]**2)):.3f} / "
                         f"{np.sqrt(np.mean(r['v_ad_psi'][k]**2)):.3f}, ||W - W0|| "
                         f"{m['w_change_norm_speed']:.2f} / {m['w_change_norm_heading']:.2f}")
            print(line, flush=True)


if __name__ == "__main__":
    main()
