"""``paper-6dof`` beside ``paper``: the same horizontal controllers on the coupled 6-DOF plant
(Prestero's Appendix C set, depth held by the depth autopilot) and on the horizontal plant, over
seeds (each seed draws the sea and the sensor noise anew; the LSSVM is trained per seed as
``auvtrack run`` trains it).

Run: ``python benchmarks/paper_6dof.py [--seeds 1,2,3,4,5] [--controllers di-pd,adaptive-lssvm]``.
Also ``paper`` at 5 m (``paper@5m``), the depth ``paper-6dof`` flies at: the waves decay with
depth, so the coupling's effect is ``paper-6dof`` against ``paper@5m``.
Prints one row per scenario, controller and seed and the means: cruise RMS and max horizontal
error, and for the 6-DOF runs max |depth error|, max |pitch| and max |heel|.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from auvtrack.analysis.runs import run_scenario
from auvtrack.scenarios.config import load_scenario

KEYS = ("rms_position_error_cruise_m", "max_position_error_m", "max_vertical_error_m",
        "max_abs_pitch_deg", "max_abs_heel_deg")
HEAD = ("cruise RMS [m]", "max err [m]", "max |dz| [m]", "max |pitch| [deg]", "max |heel| [deg]")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--controllers", default="di-pd,adaptive-lssvm")
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(",")]
    ctrls = tuple(a.controllers.split(","))
    rows: dict[tuple[str, str], list[list[float]]] = {}
    print(f"{'scenario':<11} {'controller':<16} {'seed':>4} " + " ".join(f"{h:>17}" for h in HEAD))
    # paper at 5 m too: the 6-DOF scenario flies at 5 m, where the waves are weaker than at the
    # paper's 2 m; the coupling is paper-6dof against paper@5m
    cases = (("paper", []), ("paper@5m", ["environment.depth_m=5.0"]), ("paper-6dof", []))
    for name, sets in cases:
        for seed in seeds:
            sc = load_scenario(name.split("@")[0], [f"seed={seed}", *sets])
            oc = run_scenario(sc, controllers=ctrls)
            for c in ctrls:
                m = oc.metrics[c]
                assert oc.results[c].status == "ok", (name, c, seed, oc.results[c].status)
                v = [float(m.get(k, math.nan)) for k in KEYS]
                rows.setdefault((name, c), []).append(v)
                print(f"{name:<11} {c:<16} {seed:>4} " + " ".join(f"{x:>17.3f}" for x in v),
                      flush=True)
    print("\nmeans over seeds " + ",".join(map(str, seeds)))
    for (name, c), vals in rows.items():
        arr = np.array(vals)
        mean = [np.mean(col) if np.all(np.isfinite(col)) else math.nan for col in arr.T]
        worst = [np.max(col) if np.all(np.isfinite(col)) else math.nan for col in arr.T]
        print(f"{name:<11} {c:<16} mean " + " ".join(f"{x:>17.3f}" for x in mean)
              + "\n" + f"{'':<11} {'':<16} max  " + " ".join(f"{x:>17.3f}" for x in worst))


if __name__ == "__main__":
    main()
