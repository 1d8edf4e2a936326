"""``auvtrack campaign CAMPAIGN --out DIR``: a Monte Carlo campaign, resumable, on any executor.

Ctrl-C (SIGINT) and SIGTERM (what ``timeout`` and batch schedulers send) stop it the same way:
the runs finished are on disk, the workers are stopped, one ``error:`` line, exit status 130
(SIGINT) or 143 (SIGTERM); the same command resumes.
"""

from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager
from pathlib import Path

from auvtrack.cli._trust import add_allow_code


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread; a ``KeyboardInterrupt`` so that every clean-up that
    Ctrl-C runs (stop the workers, cancel the Dask runs) runs for it too."""


#: exit status after SIGTERM (128 + 15, the shell's convention)
EXIT_SIGTERM = 143


def _positive_seconds(text: str) -> float:
    import argparse
    import math

    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text!r}")
    return value


def register(sub) -> None:
    p = sub.add_parser("campaign", help="run (or resume) a Monte Carlo campaign",
                       description="Run a campaign file's runs on local processes or Dask, "
                       "streaming rows to DIR/results.csv; the same command on the same DIR "
                       "resumes and skips the runs already complete. Ctrl-C or SIGTERM stops it "
                       "(exit 130 or 143) keeping what finished; one campaign at a time per DIR.")
    p.add_argument("campaign", help="a shipped campaign name (e.g. paper-mc) or a TOML file")
    p.add_argument("--out", type=Path, default=None,
                   help="campaign folder (default auvtrack-out/campaign-NAME)")
    p.add_argument("--executor", choices=("local", "dask", "serial"), default="local",
                   help="local processes (default), a Dask cluster, or this process")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDR",
                   help="Dask scheduler address, tcp://HOST:PORT or tls://HOST:PORT")
    p.add_argument("--local-workers", type=int, default=None, metavar="N",
                   help="start a loopback Dask LocalCluster with N single-thread workers")
    p.add_argument("--tls-ca-file", default=None, metavar="FILE",
                   help="tls:// scheduler: the CA certificate that signed the cluster's "
                   "certificates (PEM)")
    p.add_argument("--tls-cert", default=None, metavar="FILE",
                   help="tls:// scheduler: this client's certificate (PEM)")
    p.add_argument("--tls-key", default=None, metavar="FILE",
                   help="tls:// scheduler: this client's private key (PEM)")
    p.add_argument("--dask-no-worker-warning-s", type=_positive_seconds, default=None,
                   metavar="S", help="warn (once, on stderr) when no Dask worker has been "
                   "connected for S seconds, then keep waiting (default 60)")
    p.add_argument("--max-runs", type=int, default=None, metavar="N",
                   help="execute at most N new runs now (resume later with the same command)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_allow_code(p)
    p.set_defaults(func=main)


@contextmanager
def _sigterm_stops():
    """SIGTERM raises :class:`Terminated` in the main thread while the campaign runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        raise Terminated

    old = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def main(args) -> int:
    from auvtrack._safe import safe_component
    from auvtrack.analysis.report import literal_figure_text
    from auvtrack.campaigns.executors import make_executor
    from auvtrack.campaigns.runner import run_campaign
    from auvtrack.campaigns.spec import campaign_code, load_campaign
    from auvtrack.cli._trust import refuse_code

    spec = load_campaign(args.campaign)
    refuse_code(campaign_code(spec), f"campaign {args.campaign!r}", args.allow_code)
    tls = {k: v for k, v in (("ca_file", args.tls_ca_file), ("cert", args.tls_cert),
                             ("key", args.tls_key)) if v is not None}
    if args.executor != "dask" and (args.scheduler or args.local_workers is not None or tls
                                    or args.dask_no_worker_warning_s is not None):
        used = [flag for flag, v in (("--scheduler", args.scheduler),
                                     ("--local-workers", args.local_workers),
                                     ("--tls-*", tls or None),
                                     ("--dask-no-worker-warning-s",
                                      args.dask_no_worker_warning_s)) if v is not None]
        raise ValueError(f"{', '.join(used)} {'needs' if len(used) == 1 else 'need'} "
                         "--executor dask")
    if args.executor != "local" and args.workers is not None:
        raise ValueError("--workers applies to --executor local only")
    if args.max_runs is not None and args.max_runs < 0:
        raise ValueError(f"--max-runs must be >= 0, got {args.max_runs}")
    if args.executor == "dask" and args.scheduler is not None:
        from auvtrack.campaigns.executors import check_scheduler_address

        check_scheduler_address(args.scheduler, tls)  # before Dask is imported or connected
    out = args.out if args.out is not None else \
        Path("auvtrack-out") / f"campaign-{safe_component(spec.name, 'campaign')}"
    warn_s = args.dask_no_worker_warning_s
    from auvtrack.analysis.formatting import controller_title

    with _sigterm_stops():
        try:
            executor = make_executor(args.executor, args.workers, args.scheduler,
                                     args.local_workers, tls=tls or None,
                                     **({} if warn_s is None else {"no_worker_warning_s": warn_s}))
            # the title first (once the executor is there), then the work, then what it found
            print(f"auvtrack campaign {spec.name}: {spec.runs} runs of {spec.scenario}, "
                  "controllers " + ", ".join(controller_title(c) for c in spec.keys),
                  flush=True)
            with literal_figure_text():  # a '$' in a name is text, not mathtext
                res = run_campaign(spec, out, executor, max_runs=args.max_runs,
                                   quiet=args.quiet, figures=not args.no_figures)
        except Terminated:
            print("error: terminated (SIGTERM); the runs finished are kept: run the same command "
                  "again to resume", file=sys.stderr)
            return EXIT_SIGTERM
    print(f"{res.n_complete}/{res.n_runs} runs complete ({res.n_skipped} already done) in "
          f"{out}")
    if res.complete:
        print(res.summary)
    else:
        print("incomplete: run the same command again to resume")
    if res.lost:  # not user errors: the runs are retried by a resume
        print(f"error: {len(res.lost)} run(s) lost with their worker, not recorded (first: "
              f"{res.lost[0]}); run the same command again to retry them", file=sys.stderr)
        return 1
    return 0
