"""``auvtrack compare SCENARIO``: every controller on the same seed."""

from __future__ import annotations

from auvtrack.cli.run import (
    _out_dir,
    _progress,
    add_scenario_args,
    report_failures,
    report_incomplete,
    vehicle_lines,
)


def register(sub) -> None:
    p = sub.add_parser("compare", help="run every controller on the same seed and compare")
    add_scenario_args(p, out_suffix="-compare")
    p.add_argument("--controllers", default=None, metavar="NAME[,NAME...]",
                   help="the controllers to compare (default: every built-in controller "
                   "but nmpc, which needs the mpc extra and flies only where named): "
                   "built-in names and your own, 'package.module:ClassName' or "
                   "'path/to/file.py:ClassName' (a relative path is relative to the working "
                   "directory). Only these controllers fly: a controller the scenario names is "
                   "not, so compare needs no --allow-code")
    p.set_defaults(func=main)


def controllers_option(value: str | None) -> tuple[str, ...]:
    """The ``--controllers`` list: built-in names and user controllers, relative files made
    absolute against the working directory, each checked."""
    from pathlib import Path

    from auvtrack.control.user import resolve_controller_spec
    from auvtrack.scenarios.config import CONTROLLER_NAMES, check_controller_name

    if value is None:
        return tuple(CONTROLLER_NAMES)
    names = [n.strip() for n in value.split(",")]
    if not value.strip() or any(not n for n in names):
        raise ValueError(f"--controllers expects NAME[,NAME...], got {value!r}")
    out = []
    for n in names:
        n = resolve_controller_spec(n, Path.cwd())
        try:
            check_controller_name(n)
        except ValueError as exc:
            raise ValueError(f"--controllers: {exc}") from None
        if n in out:
            raise ValueError(f"--controllers: {n!r} is named twice")
        out.append(n)
    return tuple(out)


def given_names(value: str | None, controllers: tuple[str, ...]) -> tuple[str, ...]:
    """The ``--controllers`` names as the user typed them, one per resolved controller."""
    if value is None:
        return controllers
    return tuple(n.strip() for n in value.split(","))


def main(args) -> int:
    from auvtrack.analysis.report import summary_table, write_run
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    controllers = controllers_option(args.controllers)
    sc = load_scenario(args.scenario, args.overrides)
    out = _out_dir(args, sc, "-compare")
    seed = sc.seed if args.seed is None else args.seed
    print(f"auvtrack compare {sc.name}: seed {seed}, controllers "
          + ", ".join(given_names(args.controllers, controllers)), flush=True)
    vehicle_lines(sc)
    outcome = run_scenario(sc, args.seed, controllers=controllers, progress=_progress(args))
    for c, given in zip(controllers, given_names(args.controllers, controllers), strict=True):
        if given != c:  # a plug-in named by a relative path: the report shows it so
            outcome.metrics[c]["controller_given"] = given
    write_run(outcome, out, figures=not args.no_figures)
    print(summary_table(outcome.metrics))
    print(f"outputs in {out}/")
    report_incomplete(outcome)  # a path left incomplete at the time limit: a warning
    # a controller whose code failed is an error; one that diverged is a result of the comparison
    return 1 if report_failures(outcome, out, ("failed",)) else 0
