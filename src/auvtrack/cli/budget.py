"""``auvtrack budget SCENARIO``: what limits tracking, over several seeds.

Runs DI + PD, the frozen and the adaptive LSSVM as configured; DI + PD with a perfect nominal
model; an ideal compensator (the inversion error cancelled exactly, one period late); calm
water; and more actuator authority (see :mod:`auvtrack.analysis.error_budget`). Writes
``budget.json`` (after every seed, so an interrupted run keeps what it finished),
``budget.txt`` and ``budget.png`` to DIR (default ``auvtrack-out/SCENARIO-budget``).
"""

from __future__ import annotations

import sys
from pathlib import Path


def _seeds(text: str) -> tuple[int, ...]:
    """``10`` (seeds 1-10), ``3-7`` or ``1,4,9``."""
    t = text.strip()
    try:
        if "," in t:
            seeds = tuple(int(x) for x in t.split(","))
        elif "-" in t[1:]:
            a, b = t.split("-", 1)
            seeds = tuple(range(int(a), int(b) + 1))
        else:
            n = int(t)
            if n < 1:
                raise ValueError
            seeds = tuple(range(1, n + 1))
    except ValueError:
        raise ValueError(f"--seeds must be a count >= 1 (10), a range (3-7) or a list (1,4,9) "
                         f"of seeds >= 0, got {text!r}") from None
    if not seeds or min(seeds) < 0 or len(seeds) > 1000:
        raise ValueError(f"--seeds must give 1 to 1000 seeds >= 0, got {text!r}")
    return seeds


def register(sub) -> None:
    p = sub.add_parser("budget", help="error budget: which part of the loop limits tracking")
    p.add_argument("scenario", help="a shipped scenario name or a TOML file")
    p.add_argument("--seeds", default="10", help="a count (10: seeds 1-10, the default), a range "
                   "(3-7) or a list (1,4,9)")
    p.add_argument("--out", type=Path, default=None, help="output folder (default "
                   "auvtrack-out/SCENARIO-budget)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field by its dotted path (repeatable)")
    p.add_argument("--rudder-limit", type=float, default=40.0, help="rudder limit of the "
                   "more-authority rows [deg] (default 40)")
    p.add_argument("--top-speed-factor", type=float, default=1.5, help="factor on the top speed "
                   "(maximum shaft speed) of the more-authority rows; thrust grows with its "
                   "square (default 1.5)")
    p.add_argument("--no-figures", action="store_true", help="skip budget.png")
    p.add_argument("--quiet", action="store_true", help="print only the table")
    p.set_defaults(func=main)


def main(args) -> int:
    from auvtrack.analysis import error_budget as eb
    from auvtrack.cli.run import _out_dir
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation.io import atomic_write_json, atomic_write_text

    seeds = _seeds(args.seeds)
    eb.check_authority((args.rudder_limit, args.top_speed_factor))
    sc = load_scenario(args.scenario, args.overrides)
    out = _out_dir(args, sc, "-budget")
    out.mkdir(parents=True, exist_ok=True)

    def save(rows, complete=False):
        atomic_write_json(out / "budget.json", {
            "scenario": sc.name, "seeds_requested": list(seeds), "complete": complete,
            "authority": {"rudder_limit_deg": args.rudder_limit,
                          "top_speed_factor": args.top_speed_factor},
            "rows": [r.to_dict() for r in rows]})

    progress = None if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    rows = eb.error_budget(sc, seeds, (args.rudder_limit, args.top_speed_factor), progress,
                        on_seed=save)
    save(rows, complete=True)
    table = eb.format_budget(rows)
    atomic_write_text(out / "budget.txt", table + "\n")
    if not args.no_figures:
        eb.plot_budget(rows, out / "budget.png")
    print(f"auvtrack budget {sc.name}: seeds {seeds[0]}..{seeds[-1]} ({len(seeds)})")
    print(table)
    print("what a row cannot show: a controller of another structure on the same nominal model "
          "and actuators; the nonlinear MPC (auvtrack compare NAME --controllers di-pd,nmpc, "
          "the mpc extra) shows how much of what is left is the DI + PD structure (on paper "
          "most of it: 0.089 m against 0.283 m, benchmarks/mpc.py)")
    print(f"outputs in {out}/")
    return 0
