"""``auvtrack compare SCENARIO``: every controller on the same seed."""

from __future__ import annotations

from auvtrack.cli.run import _out_dir, _progress, add_scenario_args


def register(sub) -> None:
    p = sub.add_parser("compare", help="run every controller on the same seed and compare")
    add_scenario_args(p, out_suffix="-compare")
    p.set_defaults(func=main)


def main(args) -> int:

    from auvtrack.analysis.report import summary_table, write_run
    from auvtrack.scenarios.config import CONTROLLER_NAMES, load_scenario
    from auvtrack.simulation.scenario import run_scenario

    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    sc = load_scenario(args.scenario, args.overrides)
    out = _out_dir(args, sc, "-compare")
    outcome = run_scenario(sc, args.seed, controllers=CONTROLLER_NAMES, progress=_progress(args),
                           engine=args.engine)
    write_run(outcome, out, figures=not args.no_figures)
    print(f"auvtrack compare {sc.name}: seed {outcome.seed}")
    print(summary_table(outcome.metrics))
    print(f"outputs in {out}/")
    return 0
