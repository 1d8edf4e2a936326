"""Soak: about an hour of simulated `paper` laps with a Gauss-Markov current, sea state 2 and
sensor noise, for the paper's adaptation law and a robust combination (issue 7).

Both laws fly the same realisation (current, waves, sensor noise) with the same offline LSSVM,
trained on the standard data-collection run of the soak scenario. Reported per law:

* ||W|| growth: max ||W|| over the last ten minutes / max over the first ten, per channel
  (the issue asks for <= 1.10);
* cruise RMS position error over the soak / the cruise RMS of a single lap (same law, same
  scenario with laps = 1; the issue asks for <= 1.5).

and one figure of ||W|| - ||W0|| over time for both laws.

    .venv/bin/python benchmarks/soak.py --duration 3600 --out soak-out

Runs the two evaluations in parallel (``--jobs 2``).
"""

from __future__ import annotations

import argparse
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

SOAK_SETS = [
    'current.model="gauss-markov"', "current.speed_noise_std=0.02",
    "current.speed_time_constant_s=300", "current.speed_max_m_s=0.4",
    "current.direction_noise_std_deg=5", "current.direction_time_constant_s=600",
    "sensors.noise_std.x_n=0.05", "sensors.noise_std.y_e=0.05", "sensors.noise_std.psi=0.005",
    "sensors.noise_std.r=0.002", "sensors.noise_std.u=0.01", "sensors.noise_std.v=0.01",
    "sensors.noise_std.vel_north=0.01", "sensors.noise_std.vel_east=0.01",
]
ROBUST_SETS = ['controller.adaptation.law="robust"', 'controller.adaptation.robust_base="sigma"',
               "controller.adaptation.sigma=0.01", "controller.adaptation.projection_radius=10",
               "controller.adaptation.smooth_dead_zone_delta=0.5",
               "controller.adaptation.freeze_when_saturated=true"]
LAWS = {"paper": ['controller.adaptation.law="paper"'], "robust": ROBUST_SETS,
        # one ingredient at a time, for the ablation (--laws)
        "sigma-only": ['controller.adaptation.law="sigma"', "controller.adaptation.sigma=0.01"],
        "projection-only": ['controller.adaptation.law="projection"',
                            "controller.adaptation.projection_radius=10"],
        "freeze-only": ['controller.adaptation.law="robust"', 'controller.adaptation.robust_base="none"',
                        "controller.adaptation.projection_radius=1e9",
                        "controller.adaptation.freeze_when_saturated=true"],
        "smooth-dz-only": ['controller.adaptation.law="robust"',
                           'controller.adaptation.robust_base="none"',
                           "controller.adaptation.projection_radius=1e9",
                           "controller.adaptation.smooth_dead_zone_delta=0.5"]}


def _scenario(laps: int, law: str):
    from auvtrack.scenarios.config import load_scenario

    return load_scenario("paper", [f"trajectory.laps={laps}", *SOAK_SETS, *LAWS[law]])


def _cruise_rms(res, traj, accel_s: float, t_end: float) -> float:
    t = res.time
    ref = np.array([traj.position(ti) for ti in t])
    err = np.hypot(res["x_n"] - ref[:, 0], res["y_e"] - ref[:, 1])
    m = (t >= accel_s) & (t <= t_end - accel_s)
    return float(np.sqrt(np.mean(err[m] ** 2)))


def _evaluate(args):
    """One law on the soak (its own collection run: same seed, so the same elements)."""
    laps, law, seed = args
    from auvtrack.simulation.scenario import run_scenario, trajectory_of

    t0 = time.perf_counter()
    sc = _scenario(laps, law)
    out = run_scenario(sc, seed)
    res = out.results["adaptive-lssvm"]
    traj = trajectory_of(sc)
    tc = sc.trajectory.cruise_speed_m_s / sc.trajectory.accel_m_s2
    one = run_scenario(_scenario(1, law), seed)
    r1 = one.results["adaptive-lssvm"]
    t1 = trajectory_of(one.scenario)
    t = res.time
    first, last = t <= 600.0, t >= t[-1] - 600.0
    row = {"law": law, "status": res.status, "message": res.message,
           "simulated_s": float(t[-1]), "wall_s": time.perf_counter() - t0,
           "cruise_rms_soak_m": _cruise_rms(res, traj, tc, traj.duration),
           "cruise_rms_one_lap_m": _cruise_rms(r1, t1, tc, t1.duration)}
    row["cruise_rms_ratio"] = row["cruise_rms_soak_m"] / row["cruise_rms_one_lap_m"]
    for ch, lab in (("speed", "w_norm_s"), ("heading", "w_norm_psi")):
        w = res[lab]
        row[f"w_norm_{ch}_initial"] = float(w[0])
        row[f"w_norm_{ch}_max_first_10min"] = float(np.max(w[first]))
        row[f"w_norm_{ch}_max_last_10min"] = float(np.max(w[last]))
        row[f"w_growth_{ch}"] = row[f"w_norm_{ch}_max_last_10min"] / row[
            f"w_norm_{ch}_max_first_10min"]
        row[f"w_dev_{ch}_max"] = float(np.max(np.abs(w - w[0])))
    series = {"t": t, "w_s": res["w_norm_s"], "w_psi": res["w_norm_psi"]}
    return row, series


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3600.0, help="simulated time [s], approx.")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("soak-out"))
    ap.add_argument("--laws", nargs="+", default=["paper", "robust"], choices=sorted(LAWS))
    a = ap.parse_args(argv)
    from auvtrack.simulation.scenario import trajectory_of

    lap_s = trajectory_of(_scenario(2, "paper")).duration - trajectory_of(
        _scenario(1, "paper")).duration
    laps = max(1, int(math.ceil(a.duration / lap_s)))
    print(f"soak: {laps} laps of {lap_s:.2f} s = {laps * lap_s:.0f} s simulated per law")
    jobs = [(laps, law, a.seed) for law in a.laws]
    with ProcessPoolExecutor(max_workers=a.jobs) as ex:
        results = list(ex.map(_evaluate, jobs))
    a.out.mkdir(parents=True, exist_ok=True)
    rows = [r for r, _ in results]
    from auvtrack.simulation.io import atomic_write_json

    atomic_write_json(a.out / "soak.json", rows)
    for r in rows:
        print(f"{r['law']:>7}: status {r['status']}, {r['simulated_s']:.0f} s in {r['wall_s']:.0f} s;"
              f" ||W|| growth (max last 10 min / max first 10 min) speed {r['w_growth_speed']:.6f},"
              f" heading {r['w_growth_heading']:.6f}; max | ||W|| - ||W0|| | speed "
              f"{r['w_dev_speed_max']:.3g}, heading {r['w_dev_heading_max']:.3g}; cruise RMS "
              f"{r['cruise_rms_soak_m']:.3f} m vs one lap {r['cruise_rms_one_lap_m']:.3f} m "
              f"(ratio {r['cruise_rms_ratio']:.2f})")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for (row, s) in results:
        for ax, key, ch in ((axes[0], "w_s", "speed"), (axes[1], "w_psi", "heading")):
            ax.plot(s["t"] / 60.0, s[key] - s[key][0], label=row["law"], lw=0.8)
            ax.set_ylabel(f"||W|| - ||W0||, {ch}")
    axes[1].set_xlabel("time [min]")
    axes[0].legend()
    axes[0].set_title(f"soak: {laps} laps, Gauss-Markov current, sea state 2, sensor noise")
    fig.tight_layout()
    fig.savefig(a.out / "soak_w_norm.png", dpi=120)
    print(f"outputs in {a.out}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
