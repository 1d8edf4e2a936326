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

ALLOW_HELP = ("fly a plug-in label the scenario file defines ([controller.plugins.LABEL]: "
              "Python code the file names); without it such a label is refused, naming the code "
              "it would run")


def register(sub) -> None:
    from auvtrack.cli._trust import add_allow_code

    p = sub.add_parser("compare", help="run every controller on the same seed and compare")
    add_scenario_args(p, out_suffix="-compare")
    p.add_argument("--controllers", default=None, metavar="NAME[,NAME...]",
                   help="the controllers to compare (default: every built-in controller "
                   "but nmpc, which needs the mpc extra and flies only where named): "
                   "built-in names, your own, 'package.module:ClassName' or "
                   "'path/to/file.py:ClassName' (a relative path is relative to the working "
                   "directory; it gets the scenario's shared [controller.options]), and labels "
                   "of the scenario's [controller.plugins] (each with its own options; code "
                   "the file names, so flown only with --allow-code). Only these controllers "
                   "fly: a controller the scenario names is not")
    add_allow_code(p, ALLOW_HELP)
    p.set_defaults(func=main)


def controllers_option(value: str | None) -> tuple[str, ...]:
    """The ``--controllers`` list: built-in names, labels and user controllers, relative files
    made absolute against the working directory, each user controller checked (a label is
    checked against the scenario's ``controller.plugins`` by :func:`check_labels`).

    Examples
    --------
    >>> controllers_option("di-pd,smc-soft")
    ('di-pd', 'smc-soft')
    """
    from pathlib import Path

    from auvtrack.control.user import is_user_spec, resolve_controller_spec
    from auvtrack.scenarios.config import (
        CONTROLLER_NAMES,
        OPTIONAL_CONTROLLERS,
        PLUGIN_LABEL,
        check_controller_name,
    )

    if value is None:
        return tuple(CONTROLLER_NAMES)
    names = [n.strip() for n in value.split(",")]
    if not value.strip() or any(not n for n in names):
        raise ValueError(f"--controllers expects NAME[,NAME...], got {value!r}")
    out = []
    for n in names:
        n = resolve_controller_spec(n, Path.cwd())
        if is_user_spec(n) or not PLUGIN_LABEL.fullmatch(n) or \
                n in CONTROLLER_NAMES + OPTIONAL_CONTROLLERS:
            try:
                check_controller_name(n)
            except ValueError as exc:
                raise ValueError(f"--controllers: {exc}") from None
        if n in out:
            raise ValueError(f"--controllers: {n!r} is named twice")
        out.append(n)
    return tuple(out)


def check_labels(controllers: tuple[str, ...], sc) -> None:
    """Each ``--controllers`` name that is neither a built-in nor a plug-in named directly is a
    label of the scenario's ``[controller.plugins]``; ValueError (one line) otherwise.

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> check_labels(("di-pd",), load_scenario("paper"))
    >>> check_labels(("di-pd", "mine"), load_scenario("paper"))
    Traceback (most recent call last):
    ...
    ValueError: --controllers: controller 'mine' is not one of di-pd, ...
    """
    from auvtrack.scenarios.config import check_controller_name

    for n in controllers:
        try:
            check_controller_name(n, sc.controller.plugins)
        except ValueError as exc:
            raise ValueError(f"--controllers: {exc}") from None


def main(args) -> int:
    from auvtrack.analysis.report import summary_table, write_run
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.cli._trust import command_line_code, plugin_code, refuse_code
    from auvtrack.scenarios.config import load_scenario

    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    controllers = controllers_option(args.controllers)
    sc = load_scenario(args.scenario, args.overrides)
    check_labels(controllers, sc)
    # a plug-in named on the command line is the user's; a label the scenario defines names
    # the file's code (unless --set names its class)
    trusted = command_line_code(args.overrides) | set(controllers)
    refuse_code(plugin_code(controllers, sc.controller.plugins), f"scenario {args.scenario!r}",
                args.allow_code, " (or name the file yourself: --controllers path/to/file.py:Class)",
                trusted=trusted)
    out = _out_dir(args, sc, "-compare")
    seed = sc.seed if args.seed is None else args.seed
    given = [n.strip() for n in args.controllers.split(",")] if args.controllers \
        else controllers  # as typed
    print(f"auvtrack compare {sc.name}: seed {seed}, controllers " + ", ".join(given),
          flush=True)
    vehicle_lines(sc)
    outcome = run_scenario(sc, args.seed, controllers=controllers, progress=_progress(args))
    write_run(outcome, out, figures=not args.no_figures)
    print(summary_table(outcome.metrics))
    print(f"outputs in {out}/")
    report_incomplete(outcome)  # a path left incomplete at the time limit: a warning
    # a controller whose code failed is an error; one that diverged is a result of the comparison
    return 1 if report_failures(outcome, out, ("failed",)) else 0
