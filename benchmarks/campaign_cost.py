"""Cost of one campaign run against one compiled evaluation run, and runs/second of paper-mc.

    python benchmarks/campaign_cost.py            # ratio (target <= 12) and paper-mc on 2 cores
    python benchmarks/campaign_cost.py --json --no-mc

A campaign run is what a campaign worker does for one run of ``paper`` with di-pd and
adaptive-lssvm: the data-collection run, the offline training of both channels, both evaluation
runs and their metrics (``campaigns.runner._run_scenario``: one BLAS thread, compiled loop). The
baseline, timed in the same process and interleaved with it, is one compiled evaluation run of
the same scenario (``auvtrack.simulation.loop.simulate``, the one compiled loop, of di-pd with
the scenario's sensors and divergence bound; also reported with its metrics). Medians over the
repeats. Then the shipped ``paper-mc`` runs on a local pool of ``--workers`` processes (default
2) into a temporary folder: runs per second.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from auvtrack.analysis.metrics import compute_metrics
from auvtrack.campaigns import runner
from auvtrack.campaigns.executors import LocalExecutor
from auvtrack.campaigns.spec import load_campaign
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation import scenario as S
from auvtrack.simulation.loop import simulate


def evaluation(sc, seed: int, with_metrics: bool) -> float:
    streams = S.rngs(seed)
    plant = S.make_plant(sc, streams["current"], streams["waves"], S.duration_of(sc))
    ctrl = S.make_controller(sc, "di-pd")
    traj = S.trajectory_of(sc)
    sensor_seed = streams["sensors"].bit_generator.seed_seq
    t0 = time.perf_counter()
    res = simulate(plant, ctrl, S.initial_state(sc), S.duration_of(sc),
                   sc.simulation.controller_period_s, sc.simulation.substeps, S.sensors_of(sc),
                   np.random.default_rng(sensor_seed), sc.simulation.divergence_bound_m,
                   traj.position)
    if with_metrics:
        compute_metrics(res, traj, sc)
    dt = time.perf_counter() - t0
    assert res.engine == "compiled" and res.status == "ok"
    return dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="campaign runs timed (default 5)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--no-mc", action="store_true", help="skip the paper-mc campaign")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    sc = load_scenario("paper")
    controllers = ("di-pd", "adaptive-lssvm")
    camp, ev, ev_m = [], [], []
    with threadpool_limits(1):
        runner._run_scenario(sc, 99, controllers)  # compile / load caches
        evaluation(sc, 99, True)
        for i in range(a.repeat):
            t0 = time.perf_counter()
            out = runner._run_scenario(sc, i + 1, controllers)
            camp.append(time.perf_counter() - t0)
            assert {m["engine"] for m in out.metrics.values()} == {"compiled"}
            for _ in range(3):
                ev.append(evaluation(sc, i + 1, False))
            ev_m.append(evaluation(sc, i + 1, True))
    res = {"campaign_run_s": statistics.median(camp), "evaluation_run_s": statistics.median(ev),
           "evaluation_with_metrics_s": statistics.median(ev_m)}
    res["ratio"] = res["campaign_run_s"] / res["evaluation_run_s"]
    res["ratio_to_evaluation_with_metrics"] = res["campaign_run_s"] / res[
        "evaluation_with_metrics_s"]
    if not a.no_mc:
        spec = load_campaign("paper-mc")
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            done = runner.run_campaign(spec, Path(tmp) / "mc", LocalExecutor(a.workers),
                                       figures=False)
            wall = time.perf_counter() - t0
        assert done.complete
        res.update(paper_mc_runs=spec.runs, paper_mc_workers=a.workers, paper_mc_wall_s=wall,
                   paper_mc_runs_per_s=spec.runs / wall)
    if a.json:
        print(json.dumps(res, indent=2))
        return
    print(f"campaign run (paper, di-pd + adaptive-lssvm, training included): "
          f"{1e3 * res['campaign_run_s']:.0f} ms; compiled evaluation run: "
          f"{1e3 * res['evaluation_run_s']:.1f} ms ({1e3 * res['evaluation_with_metrics_s']:.1f} "
          f"ms with metrics); ratio {res['ratio']:.1f} (target <= 12; "
          f"{res['ratio_to_evaluation_with_metrics']:.1f} against the run with metrics)")
    if not a.no_mc:
        print(f"paper-mc: {res['paper_mc_runs']} runs on {a.workers} workers in "
              f"{res['paper_mc_wall_s']:.1f} s: {res['paper_mc_runs_per_s']:.2f} runs/s")


if __name__ == "__main__":
    main()
