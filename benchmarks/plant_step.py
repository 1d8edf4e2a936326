"""Cost of one plant step: the 6-DOF plant against the horizontal-plane (3-DOF) one.

Three compiled RK4 steps, each driven by a compiled loop of ``N`` steps here, interleaved, best
of 7 batches each, in one run: the 6-DOF plant (``vehicles.sixdof.sixdof_steps``); the bare
3-DOF vehicle (an RK4 step of ``vehicles.remus100.dynamics_kernel`` written here, the like for
like); and the 3-DOF plant as the loop steps it (``simulation.plant.plant_steps``: the current
and wave kernels and the plant-change switch on top, in still water). Then the two plants as the
loop steps them in the paper's sea (``plant_steps`` of ``paper``'s plant against
``plant6_steps`` of ``paper-6dof``'s: the 0.2 m/s current and the sea-state-2 waves on the hull,
evaluated at every RK4 stage). It prints the time per step of each and the ratios
``sixdof_over_3dof`` (the bare vehicles), ``sixdof_over_3dof_still`` and
``sixdof_over_3dof_sea`` (the plants; the issue's bound: at most 3). Both fly a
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
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation.plant import (
    Plant,
    Plant6,
    make_plant6_scratch,
    make_plant_scratch,
    plant6_steps,
    plant_steps,
)
from auvtrack.simulation.scenario import make_plant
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


@jit
def _run6_plant(n, x, cmd, h, p, ps):
    for k in range(n):
        plant6_steps(k * h, x, cmd, h, 1, p, ps)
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
    rec6s = Plant6(SixDofParams(), depth_m=10.0).record
    ps6s = make_plant6_scratch(rec6s)
    duration = n * h + 10.0  # the sea realised over the whole timed run
    sea3 = make_plant(load_scenario("paper"), np.random.default_rng(1), np.random.default_rng(2),
                      duration).record
    sea6 = make_plant(load_scenario("paper-6dof"), np.random.default_rng(1),
                      np.random.default_rng(2), duration).record
    assert isinstance(sea6.waves, type(sea3.waves)) and sea3.waves.has and sea6.waves.has
    ps3w, ps6w = make_plant_scratch(sea3), make_plant6_scratch(sea6)
    x6w = x6.copy()
    x6w[STATE.z_d] = 5.0
    cases = {  # name: (kernel, state, command, record, scratch)
        "3dof": (_run3_bare, x3, cmd3, rec3.vehicle, ps3),
        "6dof": (_run6, x6, cmd6, rec6, ps6),
        "3dof_plant": (_run3, x3, cmd3, rec3, ps3),
        "6dof_plant": (_run6_plant, x6, cmd6, rec6s, ps6s),
        "3dof_sea": (_run3, x3, cmd3, sea3, ps3w),
        "6dof_sea": (_run6_plant, x6w, cmd6, sea6, ps6w),
    }
    for fn, x, cmd, rec, ps in cases.values():
        fn(10, x.copy(), cmd, h, rec, ps)  # compile (or load the cache)
    best = {k: math.inf for k in cases}
    for _ in range(7):  # interleaved: a busy moment slows every case alike
        for k, (fn, x, cmd, rec, ps) in cases.items():
            best[k] = min(best[k], _time(fn, n, x, cmd, h, rec, ps))
    out = {"jit": jit_mode(), "steps": n, **{f"step_{k}_us": v * 1e6 for k, v in best.items()},
           "sixdof_over_3dof": best["6dof"] / best["3dof"],
           "sixdof_over_3dof_still": best["6dof_plant"] / best["3dof_plant"],
           "sixdof_over_3dof_sea": best["6dof_sea"] / best["3dof_sea"]}
    if "--json" in argv:
        print(json.dumps(out))
    else:
        for k, what in (("3dof", "3-DOF vehicle (RK4 of dynamics_kernel)"),
                        ("6dof", "6-DOF vehicle (sixdof_steps)"),
                        ("3dof_plant", "3-DOF plant, still water (plant_steps)"),
                        ("6dof_plant", "6-DOF plant, still water (plant6_steps)"),
                        ("3dof_sea", "3-DOF plant, paper's sea (plant_steps)"),
                        ("6dof_sea", "6-DOF plant, paper-6dof's sea (plant6_steps)")):
            print(f"{what:<46} {out[f'step_{k}_us']:8.3f} us per step")
        print(f"ratio 6-DOF / 3-DOF: vehicles {out['sixdof_over_3dof']:.2f}, plants in still "
              f"water {out['sixdof_over_3dof_still']:.2f}, plants in the sea "
              f"{out['sixdof_over_3dof_sea']:.2f} (bound 3)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
