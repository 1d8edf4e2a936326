"""The adaptation issue's targets over seeds: what `auvtrack compare SCENARIO --seed S` gives.

For each seed, every controller of the comparison is flown (compiled loop where it can be; the
ideal compensator in the Python loop); the script prints the last-lap cruise RMS of each, the
ratios the targets are stated in (ratios of means over the seeds, each mean of the last-lap
entry of ``per_lap_cruise_rms_m``), the learning ratios (adaptive last lap / its lap 2,
learned-frozen / adaptive, adaptive / di-pd-i) and the actuator activity of adaptive against
DI + PD.

    python benchmarks/learning_targets.py learning --seeds 1-5
    python benchmarks/learning_targets.py learning --seeds 11-16 --set controller.adaptation.speed_gamma=100
    python benchmarks/learning_targets.py learning --seeds 1-5 --json out.json
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from auvtrack.analysis.runs import run_scenario
from auvtrack.scenarios.config import CONTROLLER_NAMES, load_scenario


def seeds_of(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def last(m) -> float:
    return float(m["per_lap_cruise_rms_m"][-1])


def summarise(per_seed: dict[int, dict[str, dict]]) -> dict[str, float]:
    """Ratios of means over the seeds (the issue's definition)."""
    def mean(name, f=last):
        return float(np.mean([f(ms[name]) for ms in per_seed.values()]))

    names = next(iter(per_seed.values())).keys()
    out = {f"mean_last_lap_{n}": mean(n) for n in names}
    a = out["mean_last_lap_adaptive-lssvm"]
    out["adaptive/frozen"] = a / out["mean_last_lap_di-pd-lssvm-frozen"]
    out["adaptive/ideal"] = a / out["mean_last_lap_ideal-compensator"]
    out["adaptive/di-pd-i"] = a / out["mean_last_lap_di-pd-i"]
    out["learned-frozen/adaptive"] = out["mean_last_lap_lssvm-learned-frozen"] / a
    out["adaptive last lap/lap 2"] = a / mean("adaptive-lssvm",
                                              lambda m: float(m["per_lap_cruise_rms_m"][1]))
    for key in ("rms_rudder_rate_deg_s", "rms_shaft_accel_rad_s2"):
        out[f"adaptive/di-pd {key}"] = (mean("adaptive-lssvm", lambda m, k=key: m[k])
                                        / mean("di-pd", lambda m, k=key: m[k]))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--seeds", default="1-5")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    sc = load_scenario(args.scenario, args.overrides)
    per_seed = {}
    for seed in seeds_of(args.seeds):
        out = run_scenario(sc, seed, CONTROLLER_NAMES)
        per_seed[seed] = out.metrics
        row = "  ".join(f"{n}={last(m):.3f}" for n, m in out.metrics.items())
        laps = " ".join(f"{v:.3f}" for v in out.metrics["adaptive-lssvm"]["per_lap_cruise_rms_m"])
        print(f"seed {seed}: last lap {row} | adaptive laps {laps}", flush=True)
    summary = summarise(per_seed)
    for k, v in summary.items():
        print(f"{k:>45}: {v:.3f}")
    if args.json:
        keep = ("per_lap_cruise_rms_m", "rms_rudder_rate_deg_s", "rms_shaft_accel_rad_s2",
                "rudder_saturated_fraction_cruise", "w_change_norm_speed",
                "w_change_norm_heading", "rms_adaptive_contribution_speed",
                "rms_adaptive_contribution_heading", "rms_position_error_cruise_m", "status")
        with open(args.json, "w") as fh:
            json.dump({"scenario": args.scenario, "overrides": args.overrides, "summary": summary,
                       "per_seed": {s: {n: {k: m.get(k) for k in keep} for n, m in ms.items()}
                                    for s, ms in per_seed.items()}}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
