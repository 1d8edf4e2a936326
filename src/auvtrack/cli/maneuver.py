"""``auvtrack maneuver``: turning circle and zig-zag of a vehicle, with figures.

Examples::

    auvtrack maneuver turning-circle --rudder-deg 13.6 --speed 1.4
    auvtrack maneuver zigzag --rudder-deg 10 --heading-deg 10 --speed 1.4 --json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from auvtrack.vehicles.remus100 import VEHICLES, Remus100Params, get_vehicle


def add_vehicle_arguments(p: argparse.ArgumentParser) -> None:
    """``--vehicle``, ``--fin-lift-scale``, ``--rudder-limit-deg`` (shared with ``envelope``)."""
    p.add_argument("--vehicle", default="remus100",
                   help=f"vehicle and variant, one of {', '.join(sorted(VEHICLES))} "
                        "(default remus100, the stock vehicle), or a vehicle file (.toml, "
                        "the form of auvtrack/vehicles/remus100.toml)")
    p.add_argument("--fin-lift-scale", type=float, default=None, metavar="S",
                   help="declared fin change: multiply the fins' lift derivatives by S")
    p.add_argument("--rudder-limit-deg", type=float, default=None, metavar="L",
                   help="declared fin change: rudder angle limit +/-L [deg]")


def vehicle_from_args(args: argparse.Namespace) -> Remus100Params:
    """The vehicle the flags select; a bad value raises ValueError naming the flag."""
    from auvtrack.vehicles.vehicle_file import shipped_vehicles

    if args.vehicle not in VEHICLES and args.vehicle not in shipped_vehicles() \
            and not Path(args.vehicle).is_file():
        raise ValueError(f"--vehicle {args.vehicle!r} is neither one of "
                         f"{', '.join(sorted(VEHICLES))} nor a vehicle file")
    for flag, value in (("--fin-lift-scale", args.fin_lift_scale),
                        ("--rudder-limit-deg", args.rudder_limit_deg)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ValueError(f"{flag} must be a finite number > 0, got {value:g}")
    if args.rudder_limit_deg is not None and args.rudder_limit_deg >= 60:
        raise ValueError(f"--rudder-limit-deg must be < 60 (the fins stall), got "
                         f"{args.rudder_limit_deg:g}")
    return get_vehicle(args.vehicle, args.fin_lift_scale, args.rudder_limit_deg)


def check_speed_flag(value: float, params: Remus100Params) -> float:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"--speed must be a finite number > 0 [m/s], got {value:g}")
    if value > params.top_speed_m_s:
        raise ValueError(f"--speed {value:g} is above the top speed {params.top_speed_m_s:g} m/s "
                         f"of {params.name}")
    return value


def _check_rudder_flag(value: float, params: Remus100Params) -> float:
    if not math.isfinite(value) or value == 0:
        raise ValueError(f"--rudder-deg must be a finite, non-zero angle [deg], got {value:g}")
    if abs(value) > params.rudder_limit_deg:
        raise ValueError(f"--rudder-deg {value:g} is beyond the rudder limit "
                         f"+/-{params.rudder_limit_deg:g} deg of {params.name} (declare larger "
                         "fins with --fin-lift-scale/--rudder-limit-deg)")
    return value


def _check_heading_flag(value: float) -> float:
    if not (math.isfinite(value) and 0 < value < 180):
        raise ValueError(f"--heading-deg must be in (0, 180) deg, got {value:g}")
    return value


def _run(args: argparse.Namespace) -> int:
    from auvtrack.simulation import maneuvers

    params = vehicle_from_args(args)
    speed = check_speed_flag(args.speed, params)
    rudder = _check_rudder_flag(args.rudder_deg, params)
    if args.kind == "turning-circle":
        result = maneuvers.turning_circle(params, rudder, speed)
    else:
        result = maneuvers.zigzag(params, rudder, _check_heading_flag(args.heading_deg), speed)
    out_dir = Path(args.out) if args.out else Path("auvtrack-out") / f"maneuver-{args.kind}"
    metrics = maneuvers.metrics_only(result)
    files: list[str] = []
    if not args.no_figures:
        from auvtrack.analysis.maneuver_plots import plot_maneuver
        from auvtrack.analysis.report import literal_figure_text

        with literal_figure_text():  # a '$' in a vehicle file's name is text
            files += [str(p) for p in plot_maneuver(result, out_dir)]
    from auvtrack.simulation.io import atomic_write_json

    files.append(str(result["result"].save(out_dir / "timeseries.npz")))
    metrics["files"] = files
    metrics["vehicle_provenance"] = dict(params.provenance)  # in every output
    files.append(str(atomic_write_json(out_dir / "metrics.json", metrics)))
    if args.json:
        print(json.dumps(metrics, allow_nan=False, default=str))
        return 0 if result["status"] == "ok" else 1
    _print_summary(metrics)
    return 0 if result["status"] == "ok" else 1


def _fmt(value, unit: str, fmt: str = ".2f") -> str:
    return "n/a (run too short)" if value is None else f"{value:{fmt}} {unit}"


def _print_summary(m: dict) -> None:
    w = sys.stdout.write
    if m["kind"] == "turning-circle":
        w(f"turning circle: {m['vehicle']}, rudder {m['rudder_deg']:g} deg, approach "
          f"{m['approach_speed_m_s']:g} m/s ({m['shaft_speed_rpm']:.0f} rpm held), "
          f"turn to {m['turn_direction']}\n")
        w(f"  advance           {_fmt(m['advance_m'], 'm')}\n")
        w(f"  transfer          {_fmt(m['transfer_m'], 'm')}\n")
        w(f"  tactical diameter {_fmt(m['tactical_diameter_m'], 'm')}\n")
        w(f"  steady radius     {_fmt(m['steady_radius_m'], 'm', '.3f')}\n")
        w(f"  steady yaw rate   {_fmt(m['steady_yaw_rate_deg_s'], 'deg/s', '.3f')}\n")
        w(f"  steady speed      {_fmt(m['steady_speed_m_s'], 'm/s', '.3f')}\n")
        w(f"  steady drift      {_fmt(m['steady_drift_angle_deg'], 'deg')}\n")
    else:
        w(f"zig-zag {m['rudder_deg']:g}/{m['heading_deg']:g}: {m['vehicle']}, approach "
          f"{m['approach_speed_m_s']:g} m/s ({m['shaft_speed_rpm']:.0f} rpm held), first turn to "
          f"{m['turn_direction']}\n")
        w(f"  initial turning time {_fmt(m['initial_turning_time_s'], 's')}\n")
        w(f"  first overshoot      {_fmt(m['first_overshoot_deg'], 'deg')}\n")
        w(f"  second overshoot     {_fmt(m['second_overshoot_deg'], 'deg')}\n")
    if m["status"] != "ok":
        w(f"  run ended early: {m['status']}: {m['message']}\n")
    w("files:\n" + "".join(f"  {f}\n" for f in m["files"]))


def register(subparsers) -> None:
    p = subparsers.add_parser("maneuver", help="standard manoeuvres (turning circle, zig-zag)",
                              description="Simulate a standard manoeuvre of a vehicle in still "
                              "water and write its figures (trajectory, heading, rudder).")
    kinds = p.add_subparsers(dest="kind", metavar="KIND", required=True)
    for kind, help_ in (("turning-circle", "straight approach at --speed, then hold --rudder-deg"),
                        ("zigzag", "IMO zig-zag --rudder-deg / --heading-deg at --speed")):
        k = kinds.add_parser(kind, help=help_, description=help_)
        k.add_argument("--rudder-deg", type=float, required=True, metavar="D",
                       help="rudder angle [deg] (> 0 turns to port with Prestero's signs)")
        if kind == "zigzag":
            k.add_argument("--heading-deg", type=float, required=True, metavar="H",
                           help="heading change that reverses the rudder [deg]")
        k.add_argument("--speed", type=float, required=True, metavar="U",
                       help="approach speed [m/s]")
        add_vehicle_arguments(k)
        k.add_argument("--out", default=None, metavar="DIR",
                       help=f"output directory (default auvtrack-out/maneuver-{kind})")
        k.add_argument("--json", action="store_true",
                       help="print only one JSON object with the results on stdout")
        k.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
        k.set_defaults(func=_run, kind=kind)
