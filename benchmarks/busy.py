"""`auvtrack run paper --no-figures` beside two busy processes, against the same run without them.

    python benchmarks/busy.py              # median of 3 each, printed as a ratio
    python benchmarks/busy.py --repeat 5 --json

Both sides run in this benchmark run, alternately (quiet, busy, quiet, busy, ...), so a change
of the machine's load hits both. The busy processes are ``python -c 'while True: pass'``, one
per core of a 2-core machine by default (``--busy N``). The issue's target: ratio <= 2.

As a control, the same is measured for a strictly single-threaded pure-Python loop of about a
second (``control_ratio``): what the machine's scheduler alone does to one thread beside the busy
processes (on a machine shared with other work, this is well above the ideal 1.5 of 3 threads on
2 cores). A run that uses no more than its one thread has ``ratio`` close to ``control_ratio``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def one_run(out: Path, scenario: str) -> float:
    cmd = [sys.executable, "-m", "auvtrack", "run", scenario, "--no-figures", "--quiet",
           "--out", str(out)]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


CONTROL = "import time; t = time.perf_counter(); sum(i * i for i in range(12_000_000))"


def one_control() -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", CONTROL], check=True)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--busy", type=int, default=2, help="busy processes (default 2)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    quiet, busy, c_quiet, c_busy = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        one_run(Path(tmp) / "warm", a.scenario)  # compile caches, page cache
        for i in range(a.repeat):
            quiet.append(one_run(Path(tmp) / f"q{i}", a.scenario))
            c_quiet.append(one_control())
            hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                    for _ in range(a.busy)]
            try:
                time.sleep(0.5)  # let them take the cores
                busy.append(one_run(Path(tmp) / f"b{i}", a.scenario))
                c_busy.append(one_control())
            finally:
                for h in hogs:
                    h.kill()
                    h.wait()
    res = {"scenario": a.scenario, "busy_processes": a.busy, "quiet_s": quiet, "busy_s": busy,
           "quiet_median_s": statistics.median(quiet), "busy_median_s": statistics.median(busy)}
    res["ratio"] = res["busy_median_s"] / res["quiet_median_s"]
    res["control_ratio"] = statistics.median(c_busy) / statistics.median(c_quiet)
    if a.json:
        print(json.dumps(res, indent=2))
        return
    print(f"auvtrack run {a.scenario} --no-figures: median of {a.repeat}: "
          f"{res['quiet_median_s']:.2f} s alone, {res['busy_median_s']:.2f} s beside {a.busy} "
          f"busy processes; ratio {res['ratio']:.2f} (target <= 2); a single-threaded "
          f"control loop: ratio {res['control_ratio']:.2f}")


if __name__ == "__main__":
    main()
