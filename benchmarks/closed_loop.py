"""Closed-loop speed of the fast (compiled) and reference (NumPy) paths on ``paper`` (issue 5).

Run:  python benchmarks/closed_loop.py [--json] [--quick]

Everything is measured in this process side by side (the CLI and memory rows in subprocesses),
after compilation, as the minimum of a few repeats. One core: OPENBLAS/OMP/MKL threads are set
to 1 before NumPy is imported unless already set (the machine has 2 cores shared with others).

Rows
----
* real-time factor (simulated s per wall s) and controller steps/s of both paths: the whole
  ``paper`` evaluation run with the adaptive LSSVM controller (waves, current, RK4 2 substeps).
* one controller update: the compiled ``di_update`` over the logged measurements of a paper
  run, in batches of 50 inside one compiled call; the per-update time is the median over
  batches of (batch time - empty-call time) / 50 (the plant is not stepped).
* ``auvtrack run paper --no-figures`` whole process, warm cache (reference engine, as the CLI
  runs it) and the same work with ``run_scenario(engine="fast")``.
* one hour (and ten minutes) simulated at the controller rate, logged: wall time and peak RSS
  of a subprocess (its own high-water mark, ``VmHWM``: ``ru_maxrss`` would carry the
  parent's over fork + exec), with DI + PD (no training, so the learning
  stack, scikit-learn and pandas, is not loaded) and with the adaptive LSSVM (trained first on
  one lap of ``paper``, which loads it).
* flop estimate of one controller step and the floor it implies at the measured dgemm rate.
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from auvtrack.scenarios.config import load_scenario  # noqa: E402
from auvtrack.simulation import fast  # noqa: E402
from auvtrack.simulation import fast_kernels as K  # noqa: E402
from auvtrack.simulation import scenario as S  # noqa: E402
from auvtrack.simulation.loop import simulate  # noqa: E402


def _setup():
    sc = load_scenario("paper")
    st = S.rngs(sc.seed)
    duration = S.duration_of(sc)
    plant = S.make_plant(sc, st["current"], st["waves"], duration)
    _, elements, _, _ = S.collect_and_train(sc, S.rngs(sc.seed))
    ctrl = S.make_controller(sc, "adaptive-lssvm", elements)
    args = (plant, ctrl, S.initial_state(sc), duration, sc.simulation.controller_period_s,
            sc.simulation.substeps, S.sensors_of(sc), None, sc.simulation.divergence_bound_m,
            S.trajectory_of(sc).position)
    return sc, plant, ctrl, duration, args


def _best(fn, repeats):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def controller_update_us(ctrl, y_log, times, batch=50, n_batches=2000):
    """Median per-update time [us] of the compiled DI update (see the module docstring)."""
    cp, (cs_, ms, ss, w0s), (cp_, mp, sp, w0p), _ = fast._controller_vectors(ctrl)
    tp = fast._trajectory_vector(ctrl.trajectory)
    gp = fast._guidance_vector(ctrl.guidance, float(ctrl.period))
    cstate = ctrl.initial_state(0.0, y_log[0])
    cs, yf, w_s, w_p = fast._controller_state(ctrl, cstate)
    n = y_log.shape[0]
    K.di_update_batch(times[:2], y_log[:2], cs, yf, cp, tp, gp, w_s, w_p, w0s, w0p, cs_, ms, ss,
                      cp_, mp, sp)  # compile / load
    empty, full = [], []
    for b in range(n_batches):
        i0 = (b * batch) % (n - batch)
        tb, yb = times[i0:i0 + batch], y_log[i0:i0 + batch]
        t0 = time.perf_counter()
        K.di_update_batch(tb[:0], yb[:0], cs, yf, cp, tp, gp, w_s, w_p, w0s, w0p, cs_, ms, ss, cp_,
                          mp, sp)
        t1 = time.perf_counter()
        K.di_update_batch(tb, yb, cs, yf, cp, tp, gp, w_s, w_p, w0s, w0p, cs_, ms, ss, cp_, mp, sp)
        t2 = time.perf_counter()
        empty.append(t1 - t0)
        full.append(t2 - t1)
    per = (np.array(full) - np.median(empty)) / batch
    return float(np.median(per) * 1e6)


_CLI_FAST = (
    "import sys\n"
    "from auvtrack.analysis.report import summary_table, write_run\n"
    "from auvtrack.scenarios.config import load_scenario\n"
    "from auvtrack.analysis.runs import run_scenario\n"
    "sc = load_scenario('paper')\n"
    "out = run_scenario(sc, engine='fast')\n"
    "write_run(out, sys.argv[1], figures=False)\n"
    "print(summary_table(out.metrics))\n"
)


def cli_seconds(out_dir, repeats=3):
    exe = os.path.join(os.path.dirname(sys.executable), "auvtrack")
    ref_cmd = [exe, "run", "paper", "--no-figures", "--quiet", "--out", out_dir + "/ref"]
    fast_cmd = [sys.executable, "-c", _CLI_FAST, out_dir + "/fast"]
    res = {}
    for name, cmd in (("reference", ref_cmd), ("fast", fast_cmd)):
        subprocess.run(cmd, check=True, capture_output=True)  # warm the caches
        res[name] = _best(lambda cmd=cmd: subprocess.run(cmd, check=True, capture_output=True),
                          repeats)
    return res


_LONG = (
    "import resource, sys, time, numpy as np\n"
    "def peak_mb():  # VmHWM: this process's own high-water mark (ru_maxrss carries the\n"
    "    try:        # parent's over fork + exec on Linux)\n"
    "        with open('/proc/self/status') as f:\n"
    "            for line in f:\n"
    "                if line.startswith('VmHWM:'):\n"
    "                    return int(line.split()[1]) / 1024.0\n"
    "    except OSError:\n"
    "        pass\n"
    "    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0\n"
    "from auvtrack.scenarios.config import load_scenario\n"
    "from auvtrack.simulation import scenario as S\n"
    "from auvtrack.simulation.fast import simulate_fast\n"
    "dur, name = float(sys.argv[1]), sys.argv[2]\n"
    "sc = load_scenario('paper', ['trajectory.laps=1000'])\n"
    "st = S.rngs(1)\n"
    "elements = None\n"
    "if name != 'di-pd':  # trains the LSSVM on one lap (loads scikit-learn)\n"
    "    _, elements, _, _ = S.collect_and_train(load_scenario('paper'), S.rngs(1), engine='fast')\n"
    "plant = S.make_plant(sc, st['current'], st['waves'], dur)\n"
    "ctrl = S.make_controller(sc, name, elements)\n"
    "simulate_fast(plant, ctrl, S.initial_state(sc), 1.0)\n"
    "base = peak_mb()\n"
    "t0 = time.perf_counter()\n"
    "r = simulate_fast(plant, ctrl, S.initial_state(sc), dur, 0.05, 2, S.sensors_of(sc), None, "
    "20.0, S.trajectory_of(sc).position)\n"
    "wall = time.perf_counter() - t0\n"
    "rss = peak_mb()\n"
    "print(wall, rss, r.data.shape[0], r.status, r.data.nbytes / 2**20, base)\n"
)


def long_run(duration_s, controller="di-pd"):
    out = subprocess.run([sys.executable, "-c", _LONG, str(duration_s), controller], check=True,
                         capture_output=True, text=True).stdout.split()
    return {"wall_s": float(out[0]), "peak_rss_mb": float(out[1]), "samples": int(out[2]),
            "status": out[3], "log_mb": float(out[4]), "rss_before_run_mb": float(out[5])}


def flops_per_step(n_comp, n_strips, n_centres_s, n_centres_p, substeps):
    """Operation count of one controller step of the fast formulation (a libm call as 20 flops).

    Waves per evaluation and component: phase or phase change 8, axial wavenumber 3, strip step
    sin/cos series 2 x 11 x 3 + 1; on an RK4 step's first stage two libm calls (40), on the
    other three the rotation of the anchored phase (series 67 + 6); 12 strips x (4 accumulate
    + 6 rotate), loads 10. Dynamics ~70 per evaluation; 4 evaluations per RK4 step. Element per
    centre: 5 x 3 (distance) + 2 + the vectorised exp (~35), then W.beta (2) and the adaptation
    (2).
    """
    per_comp_stage = 8 + 3 + 67 + n_strips * 10 + 10
    wave = n_comp * (4 * per_comp_stage + 40 + 3 * 73)  # one RK4 step
    plant = substeps * (wave + 4 * (70 + 40))  # + the current's interpolation and 2 trig
    element = sum(n * (15 + 2 + 35 + 4) for n in (n_centres_s, n_centres_p))
    rest = 400  # sensors, guidance (4 trig), reference models, inversion, logging
    return plant + element + rest, {"waves": substeps * wave, "element": element}


def dgemm_gflops(n=1000, repeats=5):
    a = np.random.default_rng(0).standard_normal((n, n))
    b = a.T.copy()
    a @ b
    t = _best(lambda: a @ b, repeats)
    return 2.0 * n**3 / t / 1e9


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--quick", action="store_true", help="skip the subprocess rows")
    a = ap.parse_args(argv)
    sc, plant, ctrl, duration, args = _setup()
    fast.simulate_fast(*args)  # compile / load the cache
    t_fast = _best(lambda: fast.simulate_fast(*args), 7)
    t_ref = _best(lambda: simulate(*args), 3)
    res_fast = fast.simulate_fast(*args)
    n_steps = res_fast.data.shape[0] - 1
    period = sc.simulation.controller_period_s
    sim_s = n_steps * period
    y_log = np.ascontiguousarray(res_fast.data[:, 10:20])
    update_us = controller_update_us(ctrl, y_log, np.ascontiguousarray(res_fast.time))
    el_s, el_p = ctrl.speed.element, ctrl.heading.element
    flops, parts = flops_per_step(plant.waves.n_components, plant.strips.x.size,
                                  el_s.n_centres, el_p.n_centres, sc.simulation.substeps)
    gf = dgemm_gflops()
    out = {
        "scenario": "paper", "controller": ctrl.name, "jit_mode": fast.jit_mode(),
        "controller_rate_hz": 1.0 / period, "substeps": sc.simulation.substeps,
        "wave_components": plant.waves.n_components, "hull_strips": int(plant.strips.x.size),
        "lssvm_centres": [el_s.n_centres, el_p.n_centres],
        "simulated_s": sim_s, "wall_fast_s": t_fast, "wall_reference_s": t_ref,
        "rtf_fast": sim_s / t_fast, "rtf_reference": sim_s / t_ref,
        "speedup": t_ref / t_fast,
        "steps_per_s_fast": n_steps / t_fast, "steps_per_s_reference": n_steps / t_ref,
        "us_per_step_fast": t_fast / n_steps * 1e6,
        "controller_update_median_us": update_us,
        "flops_per_step_estimate": flops, "flops_breakdown": parts,
        "dgemm_gflops_1thread": gf,
        "floor_us_per_step_at_dgemm_rate": flops / (gf * 1e9) * 1e6,
        "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
    }
    if not a.quick:
        with tempfile.TemporaryDirectory() as tmp:
            cli = cli_seconds(tmp)
        out["cli_run_paper_s_reference"] = cli["reference"]
        out["cli_run_paper_s_fast"] = cli["fast"]
        ten, hour = long_run(600.0), long_run(3600.0)
        out["run_10min"] = ten
        out["run_60min"] = hour
        out["run_60min_adaptive"] = long_run(3600.0, "adaptive-lssvm")
        out["time_ratio_60_over_10"] = hour["wall_s"] / ten["wall_s"]
    if a.json:
        print(json.dumps(out))
        return 0
    w = 46
    print(f"{'paper, adaptive-lssvm, ' + str(out['controller_rate_hz']) + ' Hz, RK4 x2':<{w}}"
          f"{'fast':>12}{'reference':>12}")
    print(f"{'real-time factor [sim s / wall s]':<{w}}{out['rtf_fast']:>12.0f}"
          f"{out['rtf_reference']:>12.1f}")
    print(f"{'controller steps/s':<{w}}{out['steps_per_s_fast']:>12.0f}"
          f"{out['steps_per_s_reference']:>12.0f}")
    print(f"{'speed-up fast / reference':<{w}}{out['speedup']:>12.1f}")
    print(f"{'one controller update, median [us]':<{w}}{update_us:>12.2f}")
    if not a.quick:
        print(f"{'auvtrack run paper --no-figures [s]':<{w}}{out['cli_run_paper_s_fast']:>12.2f}"
              f"{out['cli_run_paper_s_reference']:>12.2f}")
        for k in ("run_10min", "run_60min", "run_60min_adaptive"):
            r = out[k]
            print(f"{k + ' wall [s] / peak RSS [MB]':<{w}}{r['wall_s']:>12.2f}"
                  f"{r['peak_rss_mb']:>12.0f}  (before the run {r['rss_before_run_mb']:.0f} MB,"
                  f" log {r['log_mb']:.1f} MB)")
        print(f"{'60 min / 10 min wall time':<{w}}{out['time_ratio_60_over_10']:>12.2f}")
    print(f"{'flops per step (estimate)':<{w}}{flops:>12.0f}")
    print(f"{'dgemm rate, 1 thread [GFlop/s]':<{w}}{gf:>12.1f}")
    print(f"{'floor at that rate [us/step] vs measured':<{w}}"
          f"{out['floor_us_per_step_at_dgemm_rate']:>12.2f}{out['us_per_step_fast']:>12.1f}")
    print(f"jit mode: {out['jit_mode']}; BLAS threads: {out['blas_threads']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
