"""The offline tuning of ``paper``'s two channels: the whole sigma grid against the descent.

    python benchmarks/tuning_search.py --seeds 5

For each seed, the data-collection run (compiled loop), then each channel's 300 training samples
(as ``control.training.train_element`` picks and standardises them) tuned both ways, one BLAS
thread, interleaved: the time of each search (median over ``--repeat``), the eigendecompositions
it did (sigmas evaluated), the chosen (C, sigma) and the test RMSE on the 200 held-out samples.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
from threadpoolctl import threadpool_limits

from auvtrack.control.training import channel_dataset
from auvtrack.learning import tune
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation import scenario as S
from auvtrack.simulation.loop import simulate


def datasets(sc, seed):
    st = S.rngs(seed)
    dur = S.duration_of(sc)
    plant = S.make_plant(sc, st["collect_current"], st["collect_waves"], dur)
    res = simulate(plant, S.make_controller(sc, "di-pd"), S.initial_state(sc), dur,
                   sc.simulation.controller_period_s, sc.simulation.substeps, S.sensors_of(sc),
                   st["collect_sensors"])
    ls = sc.controller.lssvm
    for ch in ("speed", "heading"):  # the split generator is shared in this order
        X, y = channel_dataset(res, ch, ls.inputs)
        n_total = ls.n_train + ls.n_test
        idx = np.flatnonzero(np.all(np.isfinite(X), axis=1) & np.isfinite(y))
        pick = idx[np.round(np.linspace(0, idx.shape[0] - 1, n_total)).astype(int)]
        perm = st["split"].permutation(n_total)
        tr, te = pick[np.sort(perm[:ls.n_train])], pick[np.sort(perm[ls.n_train:])]
        mean = X[tr].mean(axis=0)
        scale = X[tr].std(axis=0)
        scale = np.where(scale > 1e-9, scale, 1.0)
        yield ch, (X[tr] - mean) / scale, y[tr], (X[te] - mean) / scale, y[te]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    sc = load_scenario("paper")
    rows = []
    with threadpool_limits(1):
        for seed in range(1, a.seeds + 1):
            for ch, Ztr, ytr, Zte, yte in datasets(sc, seed):
                row = {"seed": seed, "channel": ch}
                for search in ("grid", "descent"):
                    times = []
                    for _ in range(a.repeat):
                        t0 = time.perf_counter()
                        model, table = tune(Ztr, ytr, search=search)
                        times.append(time.perf_counter() - t0)
                    rmse = float(np.sqrt(np.mean((model.predict(Zte) - yte) ** 2)))
                    row[search] = {"ms": 1e3 * statistics.median(times),
                                   "eigh": int(table["sigma"].nunique()), "C": model.C,
                                   "sigma": model.sigma, "test_rmse": rmse}
                rows.append(row)
    tot = {s: sum(r[s]["ms"] for r in rows) for s in ("grid", "descent")}
    out = {"rows": rows, "total_ms": tot, "speedup": tot["grid"] / tot["descent"],
           "same_choice": all((r["grid"]["C"], r["grid"]["sigma"]) ==
                              (r["descent"]["C"], r["descent"]["sigma"]) for r in rows)}
    if a.json:
        print(json.dumps(out, indent=2))
        return
    for r in rows:
        g, d = r["grid"], r["descent"]
        print(f"seed {r['seed']} {r['channel']:<8} grid {g['ms']:6.1f} ms ({g['eigh']} eigh) "
              f"test RMSE {g['test_rmse']:.6g} | descent {d['ms']:6.1f} ms ({d['eigh']} eigh) "
              f"test RMSE {d['test_rmse']:.6g}")
    print(f"total {tot['grid']:.0f} ms -> {tot['descent']:.0f} ms ({out['speedup']:.1f}x); "
          f"same (C, sigma) everywhere: {out['same_choice']}")


if __name__ == "__main__":
    main()
