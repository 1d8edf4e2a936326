"""Every shipped scenario x every built-in controller, digested bit for bit, for refactors.

Runs ``auvtrack.analysis.runs.run_scenario`` on every shipped scenario (and, for the path
scenarios, in ``los`` and ``ilos`` guidance too) with every built-in controller, and records for
each run a SHA-256 of the logged time and data arrays (their raw float64 bytes), the labels, and
every metric value (``repr``). ``--write FILE`` stores the digests; ``--check FILE`` compares a
new run with them and prints each difference: a changed array or metric is a failure, a metric
that the stored run did not have is listed as new (a refactor may add metrics).

Usage::

    python benchmarks/bit_identity.py --write before.json     # on the old code
    python benchmarks/bit_identity.py --check before.json     # on the new code (exit 1 if not)
    python benchmarks/bit_identity.py --check before.json --only paper,line
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time

import numpy as np

PATH_SCENARIOS = ("line", "waypoints", "lawnmower", "figure-eight", "csv")


def _flat(x, prefix=""):
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _flat(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(x, (list, tuple)):
        for i, v in enumerate(x):
            yield from _flat(v, f"{prefix}[{i}]")
    else:
        yield prefix, repr(x)


def _digest(arr) -> str:
    return hashlib.sha256(np.ascontiguousarray(arr, dtype=np.float64).tobytes()).hexdigest()


def cases(only: set[str] | None):
    from auvtrack.scenarios.config import shipped_scenarios

    for name in shipped_scenarios():
        if only and name not in only:
            continue
        yield name, name, ()
        if name in PATH_SCENARIOS:
            for mode in ("los", "ilos"):
                yield f"{name}@{mode}", name, (f'controller.guidance.mode="{mode}"',)


def run(only: set[str] | None) -> dict:
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import CONTROLLER_NAMES, ScenarioError, load_scenario

    out = {}
    for key, name, sets in cases(only):
        t0 = time.perf_counter()
        try:
            sc = load_scenario(name, list(sets))
        except ScenarioError as exc:  # e.g. a timed csv path in los: refused, and stays so
            out[key] = {"refused": {"labels": [], "time": "", "data": "", "status": str(exc),
                                    "metrics": {}}}
            print(f"{key}: refused ({exc})", flush=True)
            continue
        oc = run_scenario(sc, controllers=tuple(CONTROLLER_NAMES))
        entry = {}
        for ctrl, res in oc.results.items():
            entry[ctrl] = {
                "labels": list(res.labels),
                "time": _digest(res.time),
                "data": _digest(res.data),
                "status": res.status,
                "metrics": dict(_flat(oc.metrics.get(ctrl, {}))),
            }
        out[key] = entry
        print(f"{key}: {len(entry)} runs in {time.perf_counter() - t0:.1f} s", flush=True)
    return out


#: metrics renamed since a digests file may have been written: old name -> new name (the value
#: must be the same)
RENAMED = {"is_bound": "is_reference"}


def check(old: dict, new: dict) -> int:
    bad = 0
    for key, runs in old.items():
        if key not in new:
            continue
        for ctrl, o in runs.items():
            if ctrl == "refused":  # the message names the file: only its being refused counts
                if "refused" not in new[key]:
                    print(f"FAIL {key}: was refused, now runs")
                    bad += 1
                continue
            n = new[key].get(ctrl)
            if n is None:
                print(f"FAIL {key}/{ctrl}: missing")
                bad += 1
                continue
            for part in ("labels", "time", "data", "status"):
                if o[part] != n[part]:
                    print(f"FAIL {key}/{ctrl}: {part} differs")
                    bad += 1
            renamed = {}
            for m, v in o["metrics"].items():
                if m in RENAMED and m not in n["metrics"] and RENAMED[m] in n["metrics"]:
                    renamed[RENAMED[m]] = m
                    m = RENAMED[m]
                if m not in n["metrics"]:
                    print(f"FAIL {key}/{ctrl}: metric {m} gone")
                    bad += 1
                elif n["metrics"][m] != v:
                    print(f"FAIL {key}/{ctrl}: metric {m} {v} -> {n['metrics'][m]}")
                    bad += 1
            added = sorted(set(n["metrics"]) - set(o["metrics"]) - set(renamed))
            if added:
                print(f"new  {key}/{ctrl}: {', '.join(added)}")
    n_runs = sum(len(r) for k, r in old.items() if k in new)
    print(f"{n_runs} runs compared, {bad} differences")
    return 1 if bad else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", metavar="FILE")
    g.add_argument("--check", metavar="FILE")
    ap.add_argument("--only", default=None, help="comma-separated scenario names")
    a = ap.parse_args(argv)
    only = set(a.only.split(",")) if a.only else None
    new = run(only)
    if a.write:
        with open(a.write, "w") as fh:
            json.dump(new, fh, indent=1, sort_keys=True)
        print(f"wrote {a.write}")
        return 0
    with open(a.check) as fh:
        old = json.load(fh)
    return check(old, new)


if __name__ == "__main__":
    sys.exit(main())
