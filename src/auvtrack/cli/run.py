"""``auvtrack run SCENARIO``: offline training and the closed loop of one scenario."""

from __future__ import annotations

import sys
from pathlib import Path


def add_scenario_args(p, out_suffix: str = "") -> None:
    from auvtrack.cli.scenarios import scenario_names

    p.add_argument("scenario", help="a shipped scenario name (" + ", ".join(scenario_names())
                   + "; see `auvtrack scenarios`) or a TOML file")
    p.add_argument("--out", type=Path, default=None, help="output folder (default "
                   f"auvtrack-out/SCENARIO{out_suffix})")
    p.add_argument("--seed", type=int, default=None, help="run seed (default: the scenario's)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field by its dotted path, e.g. "
                   "--set current.speed_m_s=0.3 (repeatable)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--quiet", action="store_true", help="print only the summary")


def register(sub) -> None:
    from auvtrack.cli._trust import add_allow_code

    p = sub.add_parser("run", help="run a scenario (offline LSSVM training + closed loop)")
    add_scenario_args(p)
    p.add_argument("--print-scenario", action="store_true",
                   help="print the scenario fully resolved, as TOML (its extends chain merged, "
                   "--set and --seed applied, every default filled in), and exit without running")
    add_allow_code(p)
    p.set_defaults(func=main)


def _out_dir(args, sc, suffix: str = "") -> Path:
    """The output folder, checked before any work is done (a file there is an error); by
    default ``auvtrack-out/NAME`` with the scenario's name made one safe folder name."""
    from auvtrack._safe import safe_component

    out = args.out if args.out is not None else \
        Path("auvtrack-out") / (safe_component(sc.name, "scenario") + suffix)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a folder")
    try:  # before the run, not after it
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"--out {out}: cannot create the folder "
                         f"({exc.strerror or exc})") from None
    return out


def _progress(args):
    if args.quiet:
        return None
    return lambda msg: print(msg, file=sys.stderr, flush=True)


def vehicle_lines(sc) -> None:
    """The vehicle flown: its note or file, and one line per scenario value that replaces the
    vehicle's own (``vehicle.fin_lift_scale 2 from the scenario replaces 0.7 from my.toml``)."""
    from auvtrack.analysis.report import override_lines

    vname = sc.vehicle.name or (Path(sc.vehicle.file).name if sc.vehicle.file else "remus100")
    if sc.vehicle.note:
        print(f"vehicle: {vname} ({sc.vehicle.note})")
    elif sc.vehicle.file:
        print(f"vehicle: {vname} ({sc.vehicle.file})")
    for line in override_lines(sc):
        print(line)
    sys.stdout.flush()


def main(args) -> int:
    from auvtrack.analysis.formatting import controller_title
    from auvtrack.analysis.report import summary_table, write_run
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.cli._trust import command_line_code, plugin_code, refuse_code
    from auvtrack.scenarios.config import load_scenario

    if args.seed is not None and args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    sc = load_scenario(args.scenario, args.overrides)
    if getattr(args, "print_scenario", False):
        from auvtrack.cli.scenarios import scenario_toml

        if args.seed is not None:  # the run seed: a scenario flown with it is this run
            sc = sc.model_copy(update={"seed": args.seed})
        print(scenario_toml(sc, f"auvtrack run {args.scenario} --print-scenario"), end="")
        return 0
    # a controller (or a plug-in label) the file names is its code, unless --set names it
    refuse_code(plugin_code([sc.controller.name], sc.controller.plugins),
                f"scenario {args.scenario!r}", args.allow_code,
                " (or name the controller yourself: --set controller.name=...)",
                trusted=command_line_code(args.overrides))
    out = _out_dir(args, sc)
    name = sc.controller.name
    seed = sc.seed if args.seed is None else args.seed
    # the title first, then what the run is about to fly, then the work's progress (stderr)
    print(f"auvtrack run {sc.name}: controller {controller_title(name)}, seed {seed}",
          flush=True)
    vehicle_lines(sc)
    outcome = run_scenario(sc, args.seed, progress=_progress(args))
    write_run(outcome, out, figures=not args.no_figures)
    env = outcome.envelope
    rudder = env.get("required_rudder_deg")  # None: no steady turn exists
    rudder_txt = "(no steady turn)" if rudder is None else f"{rudder:.1f} deg"
    print(f"envelope: feasible={env.get('feasible')} required rudder {rudder_txt} of "
          f"±{sc.vehicle.rudder_limit_deg:g}")
    tight = env.get("worst_point", {})
    if "north_m" in tight:  # the envelope is taken at the path's tightest point
        k = abs(tight["curvature_1_m"])
        print(f"  at the path's tightest point: s = {tight['s_m']:.1f} m, radius "
              + (f"{1.0 / k:.2f} m" if k > 0 else "infinite (straight)"))
    acc = env.get("acceleration", {})
    if acc:
        print(f"propulsion: the planned ramp against the current needs {acc['required_thrust_n']:.1f} N "
              f"of {acc['max_thrust_n']:.1f} N (margin {100 * acc['margin_fraction']:.0f} %)")
    worst = env.get("with_current_worst_case")
    if worst and worst.get("required_rudder_deg") is not None:
        print(f"with the current: slowest water speed {worst['water_speed_m_s']:.2f} m/s needs about "
              f"{worst['required_rudder_deg']:.1f} deg of rudder in a steady turn")
    if args.quiet:  # otherwise the progress has said it while training
        for ch, rep in outcome.training.items():
            print(f"offline LSSVM {ch}: train RMSE {rep.train_rmse:.4g}, test RMSE "
                  f"{rep.test_rmse:.4g} (target std {rep.target_std:.3g}), C={rep.C:.3g}, "
                  f"sigma={rep.sigma:.3g}")
    print(summary_table(outcome.metrics))
    print(f"outputs in {out}/")
    report_incomplete(outcome)
    return 1 if report_failures(outcome, out) else 0


def report_incomplete(outcome) -> int:
    """One ``warning:`` line per path-following run that did not reach the path's end by its
    time limit (status ``incomplete``: a result, not an error); returns how many."""
    from auvtrack._safe import one_line
    from auvtrack.analysis.formatting import controller_label

    n = 0
    for name, r in outcome.results.items():
        if r.status == "incomplete":
            n += 1
            print(f"warning: {one_line(f'{controller_label(name)}: run incomplete: {r.message}')}"
                  " (raise trajectory.time_limit_factor to fly on)", file=sys.stderr)
    return n


def report_failures(outcome, out: Path, statuses: tuple[str, ...] | None = None) -> int:
    """One ``error:`` line per controller whose run did not end ``ok`` (or, with ``statuses``,
    ended with one of them; an ``incomplete`` run is a warning, :func:`report_incomplete`);
    returns how many. The outputs hold every sample up to the stop."""
    from auvtrack._safe import one_line
    from auvtrack.analysis.formatting import controller_label

    n = 0
    for name, r in outcome.results.items():
        if r.status in ("ok", "incomplete") or (statuses is not None
                                                and r.status not in statuses):
            continue
        n += 1
        if r.status == "failed":  # the message names the controller and the time
            msg = f"run failed: {r.message}"
        else:
            msg = f"{controller_label(name)}: run {r.status}: {r.message}"
        print(f"error: {one_line(msg)} (samples up to then saved in {out}/)", file=sys.stderr)
    return n
