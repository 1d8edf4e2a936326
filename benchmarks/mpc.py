"""The built-in NMPC beside DI + PD and the adaptive LSSVM: tracking and solve statistics.

For each scenario and seed, ``run_scenario`` flies ``di-pd``, ``adaptive-lssvm`` (the compiled
loop) and ``nmpc`` (the Python loop on the same compiled plant, CasADi) on the same
realisation, then the NMPC variants (``--variants``) on the same seed: ``delay`` (the command
applied one period late, ``controller.mpc.computation_delay``), ``nodist`` (without the
offset-free disturbance estimate), and any further ``--controllers`` (``lssvm-mpc``, ...)
beside them. The script prints, per scenario, the mean cruise RMS of each (``learning``: the
last lap's, ``per_lap_cruise_rms_m[-1]``), each NMPC's solve statistics over all its samples:
wall-clock median / p95 / max [ms], the process-time median / p95 (what the solver itself
costs on a busy machine), failures (a plan not used) and overruns (a solve longer than the
controller period); and, for scale, the wall-clock time of one plain DI + PD ``update()``
(the Python entry to the compiled step) timed in the same process. Runs go to ``--workers``
processes (default 1: the wall-clock solve times are only meaningful on an otherwise idle core).

    python benchmarks/mpc.py                                   # paper, learning, line; seeds 1-5
    python benchmarks/mpc.py --scenarios paper --seeds 11-14 --set controller.mpc.horizon_s=3
    python benchmarks/mpc.py --variants "" --controllers lssvm-mpc,lssvm-mpc-frozen
    python benchmarks/mpc.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

VARIANTS = {"delay": ("controller.mpc.computation_delay=true",),
            "nodist": ("controller.mpc.disturbance_estimate=false",)}
BASE = ("di-pd", "adaptive-lssvm", "nmpc")


def seeds_of(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def di_update_ms(sc, seed: int, calls: int = 2000) -> float:
    """Median wall-clock time [ms] of one DI + PD ``update()`` along a measured run."""
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.simulation.scenario import make_controller
    from auvtrack.vehicles.measurements import MEAS

    res = run_scenario(sc, seed, ("di-pd",)).results["di-pd"]
    ys = np.column_stack([res["meas_" + f] for f in MEAS._fields])
    ctrl = make_controller(sc, "di-pd")
    st = ctrl.initial_state(0.0, ys[0])
    times = []
    for k in range(min(calls, len(ys))):
        t0 = time.perf_counter()
        _, st, _ = ctrl.update(float(res.time[k]), ys[k], st)
        times.append((time.perf_counter() - t0) * 1e3)
    return float(np.median(times))


def one(job):
    """(scenario, seed, overrides, variants, extra controllers) -> each controller's error and
    each NMPC's solve log."""
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    name, seed, sets, variants, extra = job
    sc = load_scenario(name, list(sets) + ['controller.name="di-pd"'])
    laps = name.startswith("learning")

    def error(m):
        per_lap = m.get("per_lap_cruise_rms_m")
        return float(per_lap[-1]) if laps and per_lap else float(m["rms_position_error_cruise_m"])

    row = {"scenario": name, "seed": seed, "period_s": sc.simulation.controller_period_s,
           "errors": {}, "solves": {}}
    t0 = time.perf_counter()

    def fly(scen, ctrls, label_of):
        out = run_scenario(scen, seed, ctrls)
        for c in ctrls:
            lab = label_of(c)
            row["errors"][lab] = error(out.metrics[c])
            res = out.results[c]
            if "mpc_solve_ms" in res:
                row["solves"][lab] = {"ms": res["mpc_solve_ms"].tolist(),
                                      "cpu": res["mpc_solve_cpu_ms"].tolist(),
                                      "status": res["mpc_status"].tolist(),
                                      "run_status": res.status}

    fly(sc, BASE + tuple(extra), lambda c: c)
    for v in variants:
        scv = load_scenario(name, list(sets) + ['controller.name="di-pd"', *VARIANTS[v]])
        fly(scv, ("nmpc",), lambda c, v=v: f"nmpc-{v}")
    row["wall_s"] = time.perf_counter() - t0
    row["di_update_ms"] = di_update_ms(sc, seed)
    return row


def table(rows: list[dict]) -> str:
    labels = list(dict.fromkeys(k for r in rows for k in r["errors"]))
    lines = ["mean cruise RMS position error [m] (learning: the last lap), per scenario",
             f"{'scenario':10s} {'seeds':>5s} " + " ".join(f"{lab:>16s}" for lab in labels),
             "-" * (17 + 17 * len(labels))]
    for name in dict.fromkeys(r["scenario"] for r in rows):
        rs = [r for r in rows if r["scenario"] == name]
        lines.append(f"{name:10s} {len(rs):5d} " + " ".join(
            f"{np.mean([r['errors'][lab] for r in rs]):16.3f}" for lab in labels))
        for lab in labels:
            lines.append(f"    {lab:18s} per seed: " + " ".join(
                f"{r['errors'][lab]:.3f}" for r in rs))
    head = (f"{'scenario':10s} {'controller':16s} {'median':>7s} {'p95':>6s} {'max':>6s} "
            f"{'cpu med':>8s} {'cpu p95':>8s} {'fail':>5s} {'over':>5s} {'samples':>8s} "
            f"{'DI+PD update':>13s}")
    lines += ["", "NMPC solve statistics: wall-clock [ms], process time [ms], failures, "
              "overruns (> period), and one DI + PD update() [ms] for scale", head,
              "-" * len(head)]
    for name in dict.fromkeys(r["scenario"] for r in rows):
        rs = [r for r in rows if r["scenario"] == name]
        period_ms = rs[0]["period_s"] * 1e3
        di = np.median([r["di_update_ms"] for r in rs])
        for lab in labels:
            if lab not in rs[0]["solves"]:
                continue
            ms = np.concatenate([r["solves"][lab]["ms"] for r in rs])
            cpu = np.concatenate([r["solves"][lab]["cpu"] for r in rs])
            st = np.concatenate([r["solves"][lab]["status"] for r in rs])
            lines.append(f"{name:10s} {lab:16s} {np.median(ms):7.2f} "
                         f"{np.percentile(ms, 95):6.2f} {ms.max():6.1f} {np.median(cpu):8.2f} "
                         f"{np.percentile(cpu, 95):8.2f} {int(np.sum(st == 2)):5d} "
                         f"{int(np.sum(ms > period_ms)):5d} {ms.size:8d} {di:13.4f}")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", default="paper,learning,line")
    ap.add_argument("--seeds", default="1-5")
    ap.add_argument("--set", action="append", default=[], dest="sets", metavar="KEY=VALUE")
    ap.add_argument("--variants", default="delay,nodist",
                    help=f"NMPC variants flown beside it: a subset of {', '.join(VARIANTS)}")
    ap.add_argument("--controllers", default="",
                    help="further controllers flown beside di-pd, adaptive-lssvm and nmpc")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--json", default=None, help="write every run's numbers here")
    args = ap.parse_args()
    variants = tuple(v for v in args.variants.split(",") if v)
    for v in variants:
        if v not in VARIANTS:
            ap.error(f"--variants: {v!r} is not one of {', '.join(VARIANTS)}")
    extra = tuple(c for c in args.controllers.split(",") if c)
    jobs = [(n, s, tuple(args.sets), variants, extra) for n in args.scenarios.split(",")
            for s in seeds_of(args.seeds)]
    t0 = time.perf_counter()
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as ex:
            rows = list(ex.map(one, jobs))
    else:
        rows = []
        for j in jobs:
            rows.append(one(j))
            print(f"  {j[0]} seed {j[1]}: " + ", ".join(
                f"{k} {v:.3f}" for k, v in rows[-1]["errors"].items())
                + f" ({rows[-1]['wall_s']:.0f} s)", flush=True)
    print(table(rows))
    bad = [(r["scenario"], r["seed"], k, s["run_status"]) for r in rows
           for k, s in r["solves"].items() if s["run_status"] != "ok"]
    print(f"{sum(len(r['errors']) for r in rows)} runs in "
          f"{time.perf_counter() - t0:.0f} s" + (f"; not ok: {bad}" if bad else ""))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args),
                       "runs": [{k: v for k, v in r.items() if k != "solves"} for r in rows]},
                      f, indent=1)


if __name__ == "__main__":
    main()
