"""A campaign of ten million runs costs what one of twenty does: time to the first result and the
campaign process's peak memory, side by side, then the big one resumed to 40 runs.

    python benchmarks/campaign_scale.py                    # 20 runs vs 10**7 runs (20 flown)
    python benchmarks/campaign_scale.py --baseline-src /path/to/other/src   # and another tree

Each campaign runs as ``auvtrack campaign`` in a subprocess (the local executor, ``--workers``
processes) on a tiny campaign (DI + PD and PID on a 3 m circle, about 20 ms a run); the big one
runs with every run pending and is stopped by SIGTERM once it has flown as many runs as the small
one has (what it computed is kept). Peak memory is ``VmHWM`` of the campaign's
main process (where runs are planned) and of its largest worker, read from /proc until they end
(Linux). The big campaign resumed to 40 runs must hold a 40-run campaign's rows byte for byte: run
``k``'s inputs depend on the seed and ``k`` only, not on ``runs``.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TINY = """
name = "scale"
scenario = "paper"
controllers = ["di-pd", "pid"]
runs = {runs}
seed = 11
[parameters]
"current.speed_m_s" = {{dist = "uniform", low = 0.0, high = 0.3}}
"current.direction_from_deg" = {{dist = "uniform", low = 0.0, high = 360.0}}
"waves.significant_height_m" = {{dist = "choice", values = [0.1, 0.3]}}
[scenario_overrides]
"trajectory.radius_m" = 3.0
"trajectory.cruise_speed_m_s" = 1.0
"controller.name" = "di-pd"
"""


def _hwm_kib(pid: int) -> int | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except OSError:
        return None
    return None


def _children(pid: int) -> list[int]:
    kids = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return kids


def fly(cfg: Path, out: Path, max_runs: int | None, workers: int, src: str | None,
        timeout: float, stop_after_rows: int | None = None) -> dict:
    """Run one ``auvtrack campaign`` and watch it: time to the first row, peak memory; stop it
    with SIGTERM (as a batch scheduler would) once ``stop_after_rows`` new rows are on disk."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = src
    cmd = [sys.executable, "-m", "auvtrack", "campaign", str(cfg), "--out", str(out),
           "--workers", str(workers), "--quiet", "--no-figures"]
    if max_runs is not None:
        cmd += ["--max-runs", str(max_runs)]
    results = out / "results.csv"
    rows0 = len(results.read_text().splitlines()) if results.is_file() else 1
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    first = None
    main_kib = worker_kib = 0
    kids: set[int] = set()
    stopped = False
    while proc.poll() is None:
        now = time.perf_counter() - t0
        n = len(results.read_text().splitlines()) if results.is_file() else rows0
        if first is None and n > rows0:
            first = now
        if stop_after_rows is not None and n - rows0 >= stop_after_rows and not stopped:
            proc.terminate()  # SIGTERM: the campaign stops as after Ctrl-C, keeping its rows
            stopped = True
        main_kib = max(main_kib, _hwm_kib(proc.pid) or 0)
        for kid in _children(proc.pid):
            kids.add(kid)
            worker_kib = max(worker_kib, _hwm_kib(kid) or 0)
        if now > timeout:
            proc.kill()
            proc.wait()
            break
        time.sleep(0.05)
    wall = time.perf_counter() - t0
    if first is None and results.is_file() and len(results.read_text().splitlines()) > rows0:
        first = wall
    # the orphan check: workers still running 5 s after their campaign ended (a tree without a
    # watchdog leaves them); then each is stopped by its pid (this process started the tree)
    deadline = time.monotonic() + (5.0 if stopped or wall > timeout else 0.5)
    while any(_running(k) for k in kids) and time.monotonic() < deadline:
        time.sleep(0.1)
    orphans = [k for k in kids if _running(k)]
    for kid in orphans:
        try:
            os.kill(kid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    return {"first_s": first, "wall_s": wall, "main_mib": main_kib / 1024,
            "worker_mib": worker_kib / 1024, "rc": proc.returncode, "orphans": len(orphans),
            "timed_out": wall > timeout, "stderr": proc.stderr.read().decode()[-300:]}


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def _runs_on_disk(out: Path) -> int:
    path = out / "results.csv"
    if not path.is_file():
        return 0
    return len({line.split(",", 1)[0] for line in path.read_text().splitlines()[1:]})


def _fmt(x, spec=".1f"):
    return "-" if x is None else format(x, spec)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--small", type=int, default=20, help="runs of the small campaign (20)")
    ap.add_argument("--large", type=int, default=10**7, help="runs of the big one (10**7)")
    ap.add_argument("--resume-to", type=int, default=40, help="resume the big one to N runs")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--baseline-src", default=None,
                    help="also fly the big campaign with the auvtrack of this src folder")
    ap.add_argument("--baseline-timeout", type=float, default=120.0, metavar="S")
    a = ap.parse_args()
    if not Path("/proc/self/status").exists():
        sys.exit("needs Linux /proc to read the processes' peak memory")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cfgs = {}
        for n in (a.small, a.large, a.resume_to):
            cfgs[n] = tmp / f"scale-{n}.toml"
            cfgs[n].write_text(TINY.format(runs=n))
        n_ctl = 2  # rows per run
        small = fly(cfgs[a.small], tmp / "small", None, a.workers, None, 3600)
        # the big one without --max-runs (every run pending), stopped once it has flown as many
        large = fly(cfgs[a.large], tmp / "large", None, a.workers, None, 3600,
                    stop_after_rows=n_ctl * a.small)
        n_large = _runs_on_disk(tmp / "large")
        rows = [("runs", f"{a.small}", f"{a.large:.0e}"),
                ("runs flown", f"{a.small}", f"{n_large} (then SIGTERM)"),
                ("time to first result [s]", _fmt(small["first_s"]), _fmt(large["first_s"])),
                ("wall time [s]", _fmt(small["wall_s"]), _fmt(large["wall_s"])),
                ("peak RSS, main process [MiB]", _fmt(small["main_mib"]),
                 _fmt(large["main_mib"])),
                ("peak RSS, largest worker [MiB]", _fmt(small["worker_mib"]),
                 _fmt(large["worker_mib"])),
                ("workers alive 5 s after the end", str(small["orphans"]),
                 str(large["orphans"]))]
        base = None
        if a.baseline_src:
            base = fly(cfgs[a.large], tmp / "base", None, a.workers, a.baseline_src,
                       a.baseline_timeout, stop_after_rows=n_ctl * a.small)
            rows = [(*r, v) for r, v in zip(rows, [
                f"{a.large:.0e}", f"{_runs_on_disk(tmp / 'base')}", _fmt(base["first_s"]) + (
                    f" (none in {a.baseline_timeout:.0f} s)" if base["first_s"] is None else ""),
                _fmt(base["wall_s"]), _fmt(base["main_mib"]), _fmt(base["worker_mib"]),
                str(base["orphans"])],
                strict=True)]
        width = max(len(r[0]) for r in rows)
        head = ("", "small", "large") + (("large, baseline",) if base else ())
        for r in [head, *rows]:
            print(f"{r[0]:<{width}}  " + "  ".join(f"{c:>16}" for c in r[1:]))
        print(f"large / small: peak RSS of the main process "
              f"{large['main_mib'] / small['main_mib']:.2f}x, time to first result "
              f"{large['first_s'] / small['first_s']:.2f}x")
        for name, r, want in (("small", small, 0), ("large", large, 143)):
            if r["rc"] != want:
                print(f"{name}: exit status {r['rc']}: {r['stderr']!r}")
        # resume the big one to resume_to runs; its rows must be a resume_to-run campaign's
        more = a.resume_to - n_large
        resumed = fly(cfgs[a.large], tmp / "large", more, a.workers, None, 3600)
        ref = fly(cfgs[a.resume_to], tmp / "ref", None, a.workers, None, 3600)

        def lines(folder):
            return sorted((folder / "results.csv").read_text().splitlines()[1:])

        got, want = lines(tmp / "large"), lines(tmp / "ref")
        print(f"resumed to {a.resume_to} runs in {resumed['wall_s']:.1f} s (first new row after "
              f"{_fmt(resumed['first_s'])} s): {len(got)} rows, "
              f"{'identical to' if got == want else 'DIFFERENT from'} a {a.resume_to}-run "
              f"campaign's ({len(want)} rows, in {ref['wall_s']:.1f} s)")


if __name__ == "__main__":
    main()
