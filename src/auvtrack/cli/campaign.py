"""``auvtrack campaign CAMPAIGN --out DIR``: a Monte Carlo campaign, resumable, on any executor."""

from __future__ import annotations

import sys
from pathlib import Path

from auvtrack.cli._trust import add_allow_code


def register(sub) -> None:
    p = sub.add_parser("campaign", help="run (or resume) a Monte Carlo campaign",
                       description="Run a campaign file's runs on local processes or Dask, "
                       "streaming rows to DIR/results.csv; the same command on the same DIR "
                       "resumes and skips the runs already complete.")
    p.add_argument("campaign", help="a shipped campaign name (e.g. paper-mc) or a TOML file")
    p.add_argument("--out", type=Path, default=None,
                   help="campaign folder (default auvtrack-out/campaign-NAME)")
    p.add_argument("--executor", choices=("local", "dask", "serial"), default="local",
                   help="local processes (default), a Dask cluster, or this process")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="Dask scheduler address, e.g. tcp://10.0.0.5:8786")
    p.add_argument("--local-workers", type=int, default=None, metavar="N",
                   help="start a loopback Dask LocalCluster with N single-thread workers")
    p.add_argument("--max-runs", type=int, default=None, metavar="N",
                   help="execute at most N new runs now (resume later with the same command)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_allow_code(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from auvtrack._safe import safe_component
    from auvtrack.analysis.report import literal_figure_text
    from auvtrack.campaigns.executors import make_executor
    from auvtrack.campaigns.runner import run_campaign
    from auvtrack.campaigns.spec import load_campaign
    from auvtrack.cli._trust import refuse_code

    spec = load_campaign(args.campaign)
    refuse_code(spec.controllers, f"campaign {args.campaign!r}", args.allow_code)
    if args.executor != "dask" and (args.scheduler or args.local_workers is not None):
        raise ValueError("--scheduler and --local-workers need --executor dask")
    if args.executor != "local" and args.workers is not None:
        raise ValueError("--workers applies to --executor local only")
    out = args.out if args.out is not None else \
        Path("auvtrack-out") / f"campaign-{safe_component(spec.name, 'campaign')}"
    executor = make_executor(args.executor, args.workers, args.scheduler, args.local_workers)
    with literal_figure_text():  # a '$' in a name is text, not mathtext
        res = run_campaign(spec, out, executor, max_runs=args.max_runs, quiet=args.quiet,
                           figures=not args.no_figures)
    print(f"auvtrack campaign {spec.name}: {res.n_complete}/{res.n_runs} runs complete "
          f"({res.n_skipped} already done) in {out}")
    if res.complete:
        print(res.summary)
    else:
        print("incomplete: run the same command again to resume")
    if res.lost:  # not user errors: the runs are retried by a resume
        print(f"error: {len(res.lost)} run(s) lost with their worker, not recorded (first: "
              f"{res.lost[0]}); run the same command again to retry them", file=sys.stderr)
        return 1
    return 0
