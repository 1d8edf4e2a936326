"""Cost of one plant step: the 6-DOF plant against the horizontal-plane (3-DOF) one.

Three compiled RK4 steps, each driven by a compiled loop of ``N`` steps here, interleaved, best
of 7 batches each, in one run: the 6-DOF plant (``vehicles.sixdof.sixdof_steps``); the bare
3-DOF vehicle (an RK4 step of ``vehicles.remus100.dynamics_kernel`` written here, the like for
like); and the 3-DOF plant as the loop steps it (``simulation.plant.plant_steps``: the current
and wave kernels and the plant-change switch on top, in still water). It prints the time per
step of each and the ratios ``sixdof_over_3dof`` (against the bare vehicle; the brief's bound:
at most 3) and ``sixdof_over_3dof_plant``. Both fly a
turning manoeuvre from a straight run (the rudder held at 10 deg, the stern plane at 2 deg), so
neither the branches of the rate limits nor ``abs`` see a special case.

    python benchmarks/plant_step.py [--json] [--steps N]
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np

from auvtrack._jit import jit, jit_mode
from auvtrack.simulation.plant import Plant, make_plant_scratch, plant_steps
from auvtrack.vehicles.remus100 import N_STATE as N_STATE3
from auvtrack.vehicles.remus100 import STATE as STATE3
from auvtrack.vehicles.remus100 import Remus100Params, dynamics_kernel
from auvtrack.vehicles.sixdof import CURRENT, LOAD, STATE, SixDofParams, make_sixdof_scratch, sixdof_steps


@jit
def _run3(n, x, cmd, h, p, ps):
    for k in range(n):
        plant_steps(k * h, x, cmd, h, 1, p, ps)
    return x[STATE3.x_n]


@jit
def _run3_bare(n, x, cmd, h, v, ps):
    xs, k1, k2, k3, k4 = ps.xs, ps.k1, ps.k2, ps.k3, ps.k4
    for _ in range(n):
        dynamics_kernel(x, cmd, v, 0.0, 0.0, 0.0, 0.0, 0.0, k1)
        for i in range(N_STATE3):
            xs[i] = x[i] + 0.5 * h * k1[i]
        dynamics_kernel(xs, cmd, v, 0.0, 0.0, 0.0, 0.0, 0.0, k2)
        for i in range(N_STATE3):
            xs[i] = x[i] + 0.5 * h * k2[i]
        dynamics_kernel(xs, cmd, v, 0.0, 0.0, 0.0, 0.0, 0.0, k3)
        for i in range(N_STATE3):
            xs[i] = x[i] + h * k3[i]
        dynamics_kernel(xs, cmd, v, 0.0, 0.0, 0.0, 0.0, 0.0, k4)
        for i in range(N_STATE3):
            x[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return x[STATE3.x_n]


@jit
def _run6(n, x, cmd, h, p, ps):
    cur, tau, ws = ps
    for _ in range(n):
        sixdof_steps(x, cmd, h, 1, p, cur, tau, ws)
    return x[STATE.x_n]


def _time(fn, n: int, x0: np.ndarray, cmd: np.ndarray, h: float, rec, scratch) -> float:
    x = x0.copy()
    t0 = time.perf_counter()
    fn(n, x, cmd, h, rec, scratch)
    return (time.perf_counter() - t0) / n


def main(argv: list[str]) -> int:
    n = 20000
    if "--steps" in argv:
        n = int(argv[argv.index("--steps") + 1])
    h = 0.025
    rec3 = Plant(Remus100Params()).record
    rec6 = SixDofParams().record
    ps3 = make_plant_scratch(rec3)
    ps6 = (np.zeros(len(CURRENT)), np.zeros(len(LOAD)), make_sixdof_scratch())
    x3 = np.zeros(N_STATE3)
    x3[STATE3.u], x3[STATE3.shaft_speed] = 1.5, 157.0
    cmd3 = np.array([157.0, math.radians(10.0)])
    x6 = np.zeros(15)
    x6[STATE.u], x6[STATE.shaft_speed], x6[STATE.z_d] = 1.5, 157.0, 10.0
    cmd6 = np.array([157.0, math.radians(10.0), math.radians(2.0)])
    _run3(10, x3.copy(), cmd3, h, rec3, ps3)  # compile (or load the cache)
    _run3_bare(10, x3.copy(), cmd3, h, rec3.vehicle, ps3)
    _run6(10, x6.copy(), cmd6, h, rec6, ps6)
    t3, tb, t6 = [], [], []
    for _ in range(7):
        t3.append(_time(_run3, n, x3, cmd3, h, rec3, ps3))
        tb.append(_time(_run3_bare, n, x3, cmd3, h, rec3.vehicle, ps3))
        t6.append(_time(_run6, n, x6, cmd6, h, rec6, ps6))
    out = {"jit": jit_mode(), "steps": n, "step_3dof_us": min(tb) * 1e6,
           "step_3dof_plant_us": min(t3) * 1e6, "step_6dof_us": min(t6) * 1e6,
           "sixdof_over_3dof": min(t6) / min(tb), "sixdof_over_3dof_plant": min(t6) / min(t3)}
    if "--json" in argv:
        print(json.dumps(out))
    else:
        print(f"3-DOF vehicle step (RK4 of dynamics_kernel):        {out['step_3dof_us']:.3f} us")
        print(f"3-DOF plant step (plant_steps, still water):        "
              f"{out['step_3dof_plant_us']:.3f} us")
        print(f"6-DOF plant step (sixdof_steps, still water):       {out['step_6dof_us']:.3f} us")
        print(f"ratio 6-DOF / 3-DOF vehicle: {out['sixdof_over_3dof']:.2f} (bound 3); "
              f"6-DOF / 3-DOF plant: {out['sixdof_over_3dof_plant']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
