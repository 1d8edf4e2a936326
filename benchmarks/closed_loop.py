"""Closed-loop speed of the one compiled loop on ``paper`` (adaptive LSSVM), issue 5 / 12.

Prints (or with ``--json`` writes to stdout) ``rtf_fast``: simulated seconds per wall second of
``simulation.loop.simulate`` for the adaptive-LSSVM controller of ``paper`` (training excluded,
the compiled cache warm), best of 7; and ``controller_update_median_us``: one controller
sample (guidance, reference models, inversion, the 300-centre element, adaptation) measured
by running the compiled ``di_update`` over the run's logged measurements, median of 7 batches
per update. Both on one core (the BLAS limit does not matter here: no linear algebra runs).

Side by side, as the machine's own yardstick (it is shared, and its speed varies by 2x between
sessions): ``baseline_us``, arithmetic of the size no controller update can avoid, written
plainly here (the two elements' Gaussian kernels, centres and widths, with libm ``exp`` and the
W^T beta sums, evaluated at the logged measurements rather than the elements' scaled inputs),
timed interleaved with the update; ``update_over_baseline`` is the ratio of the two medians.

    python benchmarks/closed_loop.py [--json]
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np

from auvtrack._jit import jit, jit_mode
from auvtrack.control.controllers import (
    DI_OUT,
    di_update,
    make_controller_scratch,
    make_controller_state,
)
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation import scenario as S
from auvtrack.simulation.loop import LOG_MEAS, simulate
from auvtrack.vehicles.remus100 import INPUT, N_INPUT


@jit
def _batch(times, ys, c, st, sc):
    cmd, out = np.empty(N_INPUT), np.empty(len(DI_OUT))
    acc = 0.0
    for k in range(times.shape[0]):
        di_update(times[k], ys[k], c, st, sc, cmd, out)
        acc += cmd[INPUT.rudder_angle_cmd]
    return acc


@jit
def _baseline(ys, cen_s, cen_p, w_s, w_p, inv_s, inv_p):
    acc = 0.0
    for k in range(ys.shape[0]):
        for cen, w, inv in ((cen_s, w_s, inv_s), (cen_p, w_p, inv_p)):
            dot = w[0]
            for i in range(cen.shape[0]):
                d2 = 0.0
                for q in range(cen.shape[1]):
                    diff = cen[i, q] - ys[k, q]
                    d2 += diff * diff
                dot += w[i + 1] * math.exp(-d2 * inv)
            acc += dot
    return acc


def _best(fn, n):
    best = np.inf
    for _ in range(n):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> dict:
    sc = load_scenario("paper")
    st = S.rngs(1)
    _, elements, _, _ = S.collect_and_train(sc, st)
    dur = S.duration_of(sc)
    plant = S.make_plant(sc, st["current"], st["waves"], dur)
    ctrl = S.make_controller(sc, "adaptive-lssvm", elements)
    args = (plant, ctrl, S.initial_state(sc), dur, sc.simulation.controller_period_s,
            sc.simulation.substeps, S.sensors_of(sc), np.random.default_rng(3))
    res = simulate(*args)  # compile / load the cache
    t_run = _best(lambda: simulate(*args[:7], np.random.default_rng(3)), 7)
    ys = np.ascontiguousarray(res.data[:, LOG_MEAS])
    times = np.ascontiguousarray(res.time)
    y0 = ys[0]
    s0 = ctrl.initial_state(0.0, y0)

    def fresh():
        st = make_controller_state(s0)  # copies
        return st, make_controller_scratch(st)

    el_s, el_p = ctrl.speed.element, ctrl.heading.element
    base_args = (ys, el_s.centres, el_p.centres, el_s.weights0, el_p.weights0,
                 1.0 / (2 * el_s.sigma ** 2), 1.0 / (2 * el_p.sigma ** 2))
    _batch(times[:2], ys[:2], ctrl.record, *fresh())
    _baseline(ys[:2], *base_args[1:])
    per, base = [], []
    for _ in range(7):  # interleaved: a change of the machine's load hits both
        state = fresh()
        t = time.perf_counter()
        _batch(times, ys, ctrl.record, *state)
        per.append((time.perf_counter() - t) / times.shape[0] * 1e6)
        t = time.perf_counter()
        _baseline(*base_args)
        base.append((time.perf_counter() - t) / times.shape[0] * 1e6)
    upd, bl = float(np.median(per)), float(np.median(base))
    return {"scenario": "paper", "controller": ctrl.name, "jit_mode": jit_mode(),
            "engine": res.engine, "simulated_s": dur, "wall_s": t_run, "rtf_fast": dur / t_run,
            "steps": int(times.shape[0]), "controller_update_median_us": upd,
            "baseline_us": bl, "update_over_baseline": upd / bl}


if __name__ == "__main__":
    out = main()
    if "--json" in sys.argv:
        print(json.dumps(out, indent=1))
    else:
        print(f"paper adaptive-lssvm: {out['rtf_fast']:.0f}x real time on one core "
              f"({out['wall_s'] * 1e3:.1f} ms for {out['simulated_s']:.1f} s), controller update "
              f"{out['controller_update_median_us']:.2f} us (median); the unavoidable kernel "
              f"arithmetic written plainly {out['baseline_us']:.2f} us: ratio "
              f"{out['update_over_baseline']:.2f}")
