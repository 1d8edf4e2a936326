"""Runs per minute of a campaign with the local process pool and with a loopback Dask cluster.

    python benchmarks/campaign.py --runs 8            # first 8 runs of the paper-mc example
    python benchmarks/campaign.py --runs 8 --json

Both sides run the same runs (run k's inputs depend on k only), the tables are checked equal, and
the Dask side is timed without the cluster start-up (reported separately).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import pandas as pd

from auvtrack.campaigns.executors import DaskExecutor, LocalExecutor
from auvtrack.campaigns.runner import read_results, run_campaign
from auvtrack.campaigns.spec import load_campaign


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign", nargs="?", default="paper-mc")
    ap.add_argument("--runs", type=int, default=None, help="run only the first N runs")
    ap.add_argument("--workers", type=int, default=2, help="processes on each side (default 2)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    spec = load_campaign(a.campaign)
    if a.runs is not None:
        spec = spec.model_copy(update={"runs": a.runs})
    res = {"campaign": spec.name, "runs": spec.runs, "controllers": spec.controllers,
           "workers": a.workers, "cpu_count": os.cpu_count()}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        run_campaign(spec, tmp / "local", LocalExecutor(a.workers), figures=False)
        t_local = time.perf_counter() - t0
        t0 = time.perf_counter()
        ex = DaskExecutor(local_workers=a.workers)
        t_start = time.perf_counter() - t0
        t0 = time.perf_counter()
        run_campaign(spec, tmp / "dask", ex, figures=False)
        t_dask = time.perf_counter() - t0
        key = ["run", "controller"]
        same = read_results(tmp / "local").sort_values(key).reset_index(drop=True).equals(
            read_results(tmp / "dask").sort_values(key).reset_index(drop=True))
    res.update(local_s=t_local, dask_s=t_dask, dask_cluster_start_s=t_start,
               local_runs_per_min=60 * spec.runs / t_local,
               dask_runs_per_min=60 * spec.runs / t_dask, dask_over_local=t_local / t_dask,
               tables_equal=bool(same))
    if a.json:
        print(json.dumps(res, indent=2))
        return
    print(pd.DataFrame({"executor": ["local processes", "dask LocalCluster"],
                        "wall_s": [t_local, t_dask],
                        "runs_per_min": [res["local_runs_per_min"], res["dask_runs_per_min"]]}
                       ).to_string(index=False, float_format=lambda x: f"{x:.2f}"))
    print(f"{spec.runs} runs x {len(spec.controllers)} controllers, {a.workers} workers each; "
          f"dask/local speed ratio {res['dask_over_local']:.2f}; cluster start "
          f"{t_start:.1f} s (not timed); tables equal: {same}")


if __name__ == "__main__":
    main()
