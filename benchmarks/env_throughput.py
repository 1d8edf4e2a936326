"""Steps per second of ``auvtrack/Tracking-v0``: one environment, Gymnasium's SyncVectorEnv and
the native vector environment, at several N, in calm water and in the scenario's sea.

    python benchmarks/env_throughput.py                       # N = 1, 8, 64, 256; paper
    python benchmarks/env_throughput.py --sizes 1,64 --seconds 2 --json out.json
    python benchmarks/env_throughput.py --mode residual --scenario learning
    python benchmarks/env_throughput.py --repeat 3            # the spread over 3 passes
    python benchmarks/env_throughput.py --sizes 1,64 --six-dof paper-6dof  # and the 6-DOF env

Every configuration steps uniform random actions (drawn beforehand) for about ``--seconds``
of wall time after a warm-up, autoresets included (an episode of ``paper`` is 591 steps), and
reports sub-environment steps per second of wall time and per second of this process's CPU
time (the steps a core gives when it is not shared: with ``parallel`` the CPU time counts
both threads). "single" is ``gymnasium.make`` (with its wrappers),
"sync" ``gymnasium.make_vec(..., vectorization_mode="sync")``, "native"
``vectorization_mode="vector_entry_point"``. Calm water is the same scenario with
``waves.spectrum=none``. The machine's load average is printed beside the numbers: on a shared
machine the ratios matter more than the absolute rates. With ``--repeat R`` the whole
measurement runs R times (the passes interleaved, so that each meets the machine's load of its
time) and the summary gives each rate's median and its range over the passes; the ratios are
those of the medians, and their range the worst and best pass's own ratio.

``--six-dof SCENARIO`` measures, in the same run and after the 3-DOF rows, the environment of
a 6-DOF scenario (``paper-6dof``: three actions, the 6-DOF plant and, in residual mode, the
depth autopilot): one environment and the native vector environment at ``--six-sizes``
(default 64), calm and in the sea; the summary gives its ratios over its own single
environment and its rates over the 3-DOF ones of the same configuration.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np


def _rate(env, n_envs: int, seconds: float, vector: bool, seed: int = 0) -> tuple[float, float]:
    """(sub-environment steps per wall second, per CPU second of this process)."""
    rng = np.random.default_rng(seed)
    dim = (env.single_action_space if vector else env.action_space).shape[0]
    shape = (n_envs, dim) if vector else (dim,)
    actions = rng.uniform(-1.0, 1.0, (4096, *shape)).astype(np.float32)
    env.reset(seed=seed)
    for j in range(20):  # warm-up (compiled code loaded, caches warm)
        out = env.step(actions[j])
        if not vector and (out[2] or out[3]):
            env.reset()
    steps = 0
    t0, c0 = time.perf_counter(), time.process_time()
    while True:
        for j in range(64):
            out = env.step(actions[(steps + j) % 4096])
            if not vector and (out[2] or out[3]):
                env.reset()
        steps += 64
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds:
            break
    cpu = time.process_time() - c0
    return steps * n_envs / elapsed, steps * n_envs / cpu


def measure(scenario: str, mode: str, sizes: list[int], seconds: float,
            kinds: tuple[str, ...] = ("single", "sync", "native"),
            parallel: bool | None = None) -> list[dict]:
    import gymnasium

    import auvtrack.envs as envs

    rows = []
    for sea, overrides in (("calm", ["waves.spectrum=none"]), ("waves", [])):
        kw = {"scenario": scenario, "overrides": overrides}
        if mode != "direct":
            kw["action_mode"] = mode
        if "single" in kinds:
            env = gymnasium.make(envs.ENV_ID, **kw)
            wall, cpu = _rate(env, 1, seconds, vector=False)
            rows.append({"sea": sea, "kind": "single", "n": 1, "steps_per_s": wall,
                         "steps_per_cpu_s": cpu})
            env.close()
            env = envs.TrackingEnv(**kw)
            wall, cpu = _rate(env, 1, seconds, vector=False)
            rows.append({"sea": sea, "kind": "single-unwrapped", "n": 1, "steps_per_s": wall,
                         "steps_per_cpu_s": cpu})
            _print(rows[-2:])
        for n in sizes:
            for kind in ("sync", "native"):
                if kind not in kinds:
                    continue
                mode_name = "sync" if kind == "sync" else "vector_entry_point"
                extra = {"parallel": parallel} if kind == "native" else {}
                venv = gymnasium.make_vec(envs.ENV_ID, num_envs=n, vectorization_mode=mode_name,
                                          **kw, **extra)
                wall, cpu = _rate(venv, n, seconds, vector=True)
                row = {"sea": sea, "kind": kind, "n": n, "steps_per_s": wall,
                       "steps_per_cpu_s": cpu}
                if kind == "native":
                    row["parallel"] = bool(venv.unwrapped.parallel)
                rows.append(row)
                venv.close()
                _print([row])
    return rows


def _print(rows):
    for r in rows:
        extra = f"  (parallel={r['parallel']})" if "parallel" in r else ""
        print(f"{r['sea']:>5}  {r['kind']:>16}  N={r['n']:<4d} {r['steps_per_s']:>11,.0f} "
              f"steps/s  {r['steps_per_cpu_s']:>11,.0f} per CPU s{extra}", flush=True)


def summary(rows: list[dict]) -> dict:
    """Each vector row's rate over the single environment's (wall and CPU), per vehicle; a
    6-DOF row's rate also over the 3-DOF row of the same configuration."""
    out = {}
    for dof in (3, 6):
        tag = "" if dof == 3 else "6-DOF "
        mine = [r for r in rows if r.get("dof", 3) == dof]
        for sea in ("calm", "waves"):
            one = next((r for r in mine if r["sea"] == sea and r["kind"] == "single"), None)
            if one is None:
                continue
            for r in mine:
                if r["sea"] == sea and r["kind"] in ("native", "sync"):
                    out[f"{tag}{sea} {r['kind']} N={r['n']} / single"] = (
                        r["steps_per_s"] / one["steps_per_s"],
                        r["steps_per_cpu_s"] / one["steps_per_cpu_s"])
        if dof == 6:
            for r in mine:
                twin = next((q for q in rows if q.get("dof", 3) == 3 and q["sea"] == r["sea"]
                             and q["kind"] == r["kind"] and q["n"] == r["n"]), None)
                if twin is not None:
                    out[f"6-DOF / 3-DOF {r['sea']} {r['kind']} N={r['n']}"] = (
                        r["steps_per_s"] / twin["steps_per_s"],
                        r["steps_per_cpu_s"] / twin["steps_per_cpu_s"])
    return out


def spread(passes: list[list[dict]]) -> list[dict]:
    """The passes' rows merged: each configuration's median rate (wall, CPU) and its range
    over the passes (``steps_per_s_min`` / ``_max``, ``passes``)."""
    out = []
    for j, first in enumerate(passes[0]):
        walls = [p[j]["steps_per_s"] for p in passes]
        cpus = [p[j]["steps_per_cpu_s"] for p in passes]
        row = {**first, "steps_per_s": float(np.median(walls)),
               "steps_per_cpu_s": float(np.median(cpus)), "steps_per_s_min": min(walls),
               "steps_per_s_max": max(walls), "passes": len(passes)}
        if "parallel" in first:
            row["parallel"] = [p[j]["parallel"] for p in passes]
        out.append(row)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--mode", default="direct", choices=("direct", "residual"))
    ap.add_argument("--sizes", default="1,8,64,256", help="comma-separated N")
    ap.add_argument("--seconds", type=float, default=3.0, help="wall time per configuration")
    ap.add_argument("--kinds", default="single,sync,native")
    ap.add_argument("--repeat", type=int, default=1, help="passes over every configuration")
    ap.add_argument("--parallel", default="auto", choices=("auto", "true", "false"),
                    help="the native loop: chosen by timing (auto), on every core, or in turn")
    ap.add_argument("--json", default=None, help="write the rows and the ratios here")
    ap.add_argument("--six-dof", default=None, metavar="SCENARIO",
                    help="also measure this 6-DOF scenario's environment (e.g. paper-6dof)")
    ap.add_argument("--six-sizes", default="64",
                    help="comma-separated N of the 6-DOF native vector environment")
    args = ap.parse_args(argv)
    sizes = [int(v) for v in args.sizes.split(",")]
    load0 = os.getloadavg()
    print(f"load average {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} on {os.cpu_count()} "
          f"cores; scenario {args.scenario}, {args.mode} actions", flush=True)
    t0 = time.time()
    passes = []
    for p in range(max(1, args.repeat)):
        if args.repeat > 1:
            print(f"pass {p + 1} of {args.repeat}", flush=True)
        par = {"auto": None, "true": True, "false": False}[args.parallel]
        rows = measure(args.scenario, args.mode, sizes, args.seconds,
                       tuple(args.kinds.split(",")), par)
        if args.six_dof:
            print(f"6-DOF: scenario {args.six_dof}", flush=True)
            six = measure(args.six_dof, args.mode, [int(v) for v in args.six_sizes.split(",")],
                          args.seconds, tuple(k for k in args.kinds.split(",") if k != "sync"),
                          par)
            rows += [{**r, "dof": 6} for r in six]
        passes.append(rows)
    rows = spread(passes)
    load1 = os.getloadavg()
    ratios = summary(rows) if "single" in args.kinds else {}
    each = [summary(p) for p in passes] if "single" in args.kinds else []
    if args.repeat > 1:
        print(f"median over {len(passes)} passes [min, max]:")
        for r in rows:
            dof = "6-DOF " if r.get("dof", 3) == 6 else ""
            print(f"{dof}{r['sea']:>5}  {r['kind']:>16}  N={r['n']:<4d} {r['steps_per_s']:>11,.0f} "
                  f"steps/s  [{r['steps_per_s_min']:,.0f}, {r['steps_per_s_max']:,.0f}]")
    for k, (wall, cpu) in ratios.items():
        rng = ""
        if len(each) > 1:
            lo, hi = min(e[k][0] for e in each), max(e[k][0] for e in each)
            rng = f"  (passes {lo:.1f}x-{hi:.1f}x)"
        print(f"{k:>40}: {wall:7.2f}x wall  {cpu:7.2f}x CPU{rng}")
    print(f"load average {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f} after "
          f"{time.time() - t0:.0f} s", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": rows, "passes": passes, "ratios": ratios,
                       "ratios_per_pass": each, "load_before": load0,
                       "load_after": load1, "cores": os.cpu_count(),
                       "scenario": args.scenario, "six_dof_scenario": args.six_dof,
                       "mode": args.mode,
                       "parallel": args.parallel}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
