"""The built-in NMPC beside a plain DI + PD: tracking and solve statistics over seeds.

For each scenario and seed, ``run_scenario`` flies ``di-pd`` (the compiled loop, for scale) and
``nmpc`` (the Python loop on the same compiled plant, CasADi) on the same realisation; the
script prints, per scenario, the mean cruise RMS of each (``learning``: the last lap's,
``per_lap_cruise_rms_m[-1]``), their ratio, and the NMPC's solve statistics over all its
samples: wall-clock median / p95 / max [ms], the process-time median / p95 (what the solver
itself costs on a busy machine), failures (a plan not used) and overruns (a solve longer than
the controller period). Runs go to ``--workers`` processes (default 1: the wall-clock solve
times are only meaningful on an otherwise idle core).

    python benchmarks/mpc.py                                   # paper, learning, line; seeds 1-5
    python benchmarks/mpc.py --scenarios paper --seeds 11-14 --set controller.mpc.horizon_s=3
    python benchmarks/mpc.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def seeds_of(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def one(job):
    """(scenario, seed, overrides) -> the two controllers' errors and the NMPC's solve log."""
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    name, seed, sets = job
    sc = load_scenario(name, list(sets) + ['controller.name="di-pd"'])
    t0 = time.perf_counter()
    out = run_scenario(sc, seed, ("di-pd", "nmpc"))
    wall = time.perf_counter() - t0

    def error(m):
        laps = m.get("per_lap_cruise_rms_m")
        return float(laps[-1]) if name.startswith("learning") and laps else \
            float(m["rms_position_error_cruise_m"])

    res = out.results["nmpc"]
    return {"scenario": name, "seed": seed, "di-pd": error(out.metrics["di-pd"]),
            "nmpc": error(out.metrics["nmpc"]), "status": res.status,
            "solve_ms": res["mpc_solve_ms"].tolist(), "cpu_ms": res["mpc_solve_cpu_ms"].tolist(),
            "mpc_status": res["mpc_status"].tolist(), "period_s": sc.simulation.controller_period_s,
            "wall_s": wall}


def table(rows: list[dict]) -> str:
    head = (f"{'scenario':10s} {'seeds':>6s} {'di-pd [m]':>10s} {'nmpc [m]':>9s} {'ratio':>6s} "
            f"{'median':>7s} {'p95':>6s} {'max':>6s} {'cpu med':>8s} {'cpu p95':>8s} "
            f"{'fail':>5s} {'over':>5s} {'samples':>8s}")
    lines = [head, " " * 48 + "solve wall-clock [ms]       solve cpu [ms]", "-" * len(head)]
    for name in dict.fromkeys(r["scenario"] for r in rows):
        rs = [r for r in rows if r["scenario"] == name]
        ms = np.concatenate([r["solve_ms"] for r in rs])
        cpu = np.concatenate([r["cpu_ms"] for r in rs])
        st = np.concatenate([r["mpc_status"] for r in rs])
        period_ms = rs[0]["period_s"] * 1e3
        d, n = np.mean([r["di-pd"] for r in rs]), np.mean([r["nmpc"] for r in rs])
        lines.append(f"{name:10s} {len(rs):6d} {d:10.3f} {n:9.3f} {n / d:6.2f} "
                     f"{np.median(ms):7.1f} {np.percentile(ms, 95):6.1f} {ms.max():6.0f} "
                     f"{np.median(cpu):8.1f} {np.percentile(cpu, 95):8.1f} "
                     f"{int(np.sum(st == 2)):5d} {int(np.sum(ms > period_ms)):5d} {ms.size:8d}")
        lines.append("           per seed nmpc: " + " ".join(f"{r['nmpc']:.3f}" for r in rs)
                     + "   di-pd: " + " ".join(f"{r['di-pd']:.3f}" for r in rs))
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenarios", default="paper,learning,line")
    ap.add_argument("--seeds", default="1-5")
    ap.add_argument("--set", action="append", default=[], dest="sets", metavar="KEY=VALUE")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--json", default=None, help="write every run's numbers here")
    args = ap.parse_args()
    jobs = [(n, s, tuple(args.sets)) for n in args.scenarios.split(",")
            for s in seeds_of(args.seeds)]
    t0 = time.perf_counter()
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as ex:
            rows = list(ex.map(one, jobs))
    else:
        rows = [one(j) for j in jobs]
    print(table(rows))
    bad = [(r["scenario"], r["seed"], r["status"]) for r in rows if r["status"] != "ok"]
    print(f"{len(rows)} runs in {time.perf_counter() - t0:.0f} s" + (f"; not ok: {bad}" if bad
                                                                      else ""))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "runs": [{k: v for k, v in r.items()
                                                      if k not in ("solve_ms", "cpu_ms",
                                                                   "mpc_status")}
                                                     for r in rows]}, f, indent=1)


if __name__ == "__main__":
    main()
