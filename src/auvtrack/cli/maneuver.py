"""``auvtrack maneuver``: turning circle and zig-zag of a vehicle, with figures; for a
six-degree-of-freedom vehicle also the stern-plane step and the roll release.

Examples::

    auvtrack maneuver turning-circle --rudder-deg 13.6 --speed 1.4
    auvtrack maneuver zigzag --rudder-deg 10 --heading-deg 10 --speed 1.4 --json
    auvtrack maneuver turning-circle --rudder-deg 4 --speed 1.54 --vehicle remus100-6dof
    auvtrack maneuver dive-step --stern-plane-deg 5 --shaft-rpm 900 --vehicle remus100-fossen
    auvtrack maneuver roll-release --heel-deg 10 --json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from auvtrack.vehicles.remus100 import VEHICLES, Remus100Params, get_vehicle
from auvtrack.vehicles.sixdof import SixDofParams


def add_vehicle_arguments(p: argparse.ArgumentParser) -> None:
    """``--vehicle``, ``--fin-lift-scale``, ``--rudder-limit-deg`` (shared with ``envelope``)."""
    p.add_argument("--vehicle", default="remus100",
                   help=f"vehicle and variant, one of {', '.join(sorted(VEHICLES))} "
                        "(default remus100, the stock vehicle), a shipped vehicle file's name "
                        "(remus100-6dof, remus100-fossen: six degrees of freedom), or a vehicle "
                        "file (.toml, the form of auvtrack/vehicles/remus100.toml)")
    p.add_argument("--fin-lift-scale", type=float, default=None, metavar="S",
                   help="declared fin change: multiply the fins' lift derivatives by S")
    p.add_argument("--rudder-limit-deg", type=float, default=None, metavar="L",
                   help="declared fin change: rudder angle limit +/-L [deg]")


def vehicle_from_args(args: argparse.Namespace, dofs: tuple[int, ...] = (3,)
                      ) -> Remus100Params | SixDofParams:
    """The vehicle the flags select, of one of the degrees of freedom ``dofs``; a bad value
    raises ValueError naming the flag."""
    from auvtrack.vehicles.sixdof import load_vehicle6
    from auvtrack.vehicles.vehicle_file import shipped_vehicles, vehicle_dof

    if args.vehicle not in VEHICLES and args.vehicle not in shipped_vehicles() \
            and not Path(args.vehicle).is_file():
        raise ValueError(f"--vehicle {args.vehicle!r} is neither one of "
                         f"{', '.join(sorted(set(VEHICLES) | set(shipped_vehicles())))} nor a "
                         "vehicle file")
    dof = 3 if args.vehicle in VEHICLES else vehicle_dof(args.vehicle)
    if dof not in dofs:
        need = " or ".join(f"{d}-DOF" for d in dofs)
        raise ValueError(f"--vehicle {args.vehicle!r} is a {dof}-DOF vehicle; this command "
                         f"needs a {need} vehicle")
    for flag, value in (("--fin-lift-scale", args.fin_lift_scale),
                        ("--rudder-limit-deg", args.rudder_limit_deg)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ValueError(f"{flag} must be a finite number > 0, got {value:g}")
    if args.rudder_limit_deg is not None and args.rudder_limit_deg >= 60:
        raise ValueError(f"--rudder-limit-deg must be < 60 (the fins stall), got "
                         f"{args.rudder_limit_deg:g}")
    if dof == 6:
        p6 = load_vehicle6(args.vehicle)
        if args.fin_lift_scale is not None or args.rudder_limit_deg is not None:
            p6 = p6.with_fins(float(args.fin_lift_scale if args.fin_lift_scale is not None
                                    else p6.fin_lift_scale),
                              float(args.rudder_limit_deg if args.rudder_limit_deg is not None
                                    else p6.rudder_limit_deg))
        return p6
    return get_vehicle(args.vehicle, args.fin_lift_scale, args.rudder_limit_deg)


def check_speed_flag(value: float, params: Remus100Params | SixDofParams) -> float:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"--speed must be a finite number > 0 [m/s], got {value:g}")
    if value > params.top_speed_m_s:
        raise ValueError(f"--speed {value:g} is above the top speed {params.top_speed_m_s:g} m/s "
                         f"of {params.name}")
    return value


def _check_rudder_flag(value: float, params: Remus100Params | SixDofParams) -> float:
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


def _finite_flag(flag: str, value: float, *, positive: bool = False) -> float:
    if not math.isfinite(value) or (positive and value <= 0):
        raise ValueError(f"{flag} must be a finite number{' > 0' if positive else ''}, got "
                         f"{value:g}")
    return value


def _run(args: argparse.Namespace) -> int:
    from auvtrack.simulation import maneuvers

    if args.kind in ("dive-step", "roll-release"):
        params = vehicle_from_args(args, dofs=(6,))
        if args.kind == "dive-step":
            step = _finite_flag("--stern-plane-deg", args.stern_plane_deg)
            if step == 0:
                raise ValueError("--stern-plane-deg must be non-zero, got 0")
            rpm = _finite_flag("--shaft-rpm", args.shaft_rpm, positive=True)
            duration = _finite_flag("--duration-s", args.duration_s, positive=True)
            try:
                result = maneuvers.dive_step(params, step, rpm, duration_s=duration)
            except ValueError as exc:  # name the flags, not the arguments
                raise ValueError(str(exc).replace("stern_plane_deg=", "--stern-plane-deg ")
                                 .replace("shaft_rpm=", "--shaft-rpm ")
                                 .replace("duration_s=", "--duration-s ")) from None
        else:
            heel = _finite_flag("--heel-deg", args.heel_deg)
            if heel == 0 or abs(heel) > 60:
                raise ValueError(f"--heel-deg must be non-zero and within +/-60 deg, got "
                                 f"{heel:g}")
            duration = _finite_flag("--duration-s", args.duration_s, positive=True)
            result = maneuvers.roll_release(params, heel, duration_s=duration)
    else:
        params = vehicle_from_args(args, dofs=(3, 6))
        speed = check_speed_flag(args.speed, params)
        rudder = _check_rudder_flag(args.rudder_deg, params)
        if args.kind == "turning-circle":
            result = maneuvers.turning_circle(params, rudder, speed)
        else:
            result = maneuvers.zigzag(params, rudder, _check_heading_flag(args.heading_deg),
                                      speed)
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
        return _exit_status(result)
    _print_summary(metrics)
    return _exit_status(result)


def _exit_status(result: dict) -> int:
    # a dive step that diverges has answered the question asked: status 0 with "diverged"
    if result["kind"] == "dive-step":
        return 0 if result["status"] in ("ok", "diverged") else 1
    return 0 if result["status"] == "ok" else 1


def _fmt(value, unit: str, fmt: str = ".2f") -> str:
    return "n/a (run too short)" if value is None else f"{value:{fmt}} {unit}"


def _print_vertical(m: dict) -> None:
    w = sys.stdout.write
    if "trim" in m:
        tr = m["trim"]
        w(f"  trim: pitch {tr['pitch_deg']:.2f} deg, stern plane {tr['stern_plane_deg']:.2f} deg, "
          f"rudder {tr['rudder_deg']:.2f} deg, heel {tr['heel_deg']:.2f} deg at "
          f"{tr['speed_m_s']:.3f} m/s; open loop {'stable' if tr['stable'] else 'UNSTABLE'}\n")
    if m["kind"] in ("turning-circle", "zigzag"):
        w(f"  max depth change  {_fmt(m['max_depth_change_m'], 'm')}\n")
        w(f"  max pitch         {_fmt(m['max_pitch_deg'], 'deg')}\n")
        w(f"  steady heel       {_fmt(m['steady_heel_deg'], 'deg')}\n")


def _print_summary(m: dict) -> None:
    w = sys.stdout.write
    if m["kind"] == "dive-step":
        w(f"stern-plane step {m['stern_plane_deg']:+g} deg: {m['vehicle']}, "
          f"{m['shaft_speed_rpm']:g} rpm, from trim, nothing holding depth\n")
        _print_vertical(m)
        if m["status"] == "ok":
            w(f"  steady pitch      {m['steady_pitch_deg']:.3f} deg\n")
            w(f"  steady depth rate {m['steady_depth_rate_m_s']:.4f} m/s (> 0 diving)\n")
            w(f"  steady speed      {m['steady_speed_m_s']:.3f} m/s\n")
            w(f"  steady yaw rate   {m['steady_yaw_rate_deg_s']:.3f} deg/s\n")
        else:
            w(f"  DIVERGED {m['diverged_at_s']:.2f} s after the step: {m['message']}\n")
        w("files:\n" + "".join(f"  {f}\n" for f in m["files"]))
        return
    if m["kind"] == "roll-release":
        w(f"roll release from {m['heel_deg']:g} deg at rest: {m['vehicle']}\n")
        w(f"  period            {_fmt(m['period_s'], 's', '.3f')} (hydrostatic "
          f"{m['hydrostatic_period_s']:.3f} s)\n")
        w(f"  damping ratio     {_fmt(m['damping_ratio'], '', '.4f')}(first swing)\n")
        if m["status"] != "ok":
            w(f"  run ended early: {m['status']}: {m['message']}\n")
        w("files:\n" + "".join(f"  {f}\n" for f in m["files"]))
        return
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
    if m.get("dof") == 6:
        _print_vertical(m)
    if m["status"] != "ok":
        w(f"  run ended early: {m['status']}: {m['message']}\n")
    w("files:\n" + "".join(f"  {f}\n" for f in m["files"]))


def register(subparsers) -> None:
    p = subparsers.add_parser("maneuver", help="standard manoeuvres (turning circle, zig-zag, "
                              "6-DOF dive step and roll release)",
                              description="Simulate a standard manoeuvre of a vehicle in still "
                              "water and write its figures (trajectory, heading, rudder; depth, "
                              "pitch and heel for a 6-DOF vehicle). A 6-DOF vehicle flies open "
                              "loop from its level-flight trim, the stern plane held.")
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
        _output_arguments(k, kind)
    k = kinds.add_parser("dive-step", help="6-DOF: from trim, a step on the stern plane, "
                         "nothing holding depth", description="From level-flight trim at "
                         "--shaft-rpm, step the stern plane by --stern-plane-deg (> 0 dives) and "
                         "hold it, open loop: the steady pitch and depth rate, or 'diverged' "
                         "with the time.")
    k.add_argument("--stern-plane-deg", type=float, required=True, metavar="D",
                   help="stern-plane step [deg] added to the trim (> 0 dives, Prestero's sign)")
    k.add_argument("--shaft-rpm", type=float, required=True, metavar="N",
                   help="shaft speed of the trim, held [rpm]")
    k.add_argument("--duration-s", type=float, default=120.0, metavar="T",
                   help="simulated time [s] (default 120)")
    _vehicle6_arguments(k)
    _output_arguments(k, "dive-step")
    k = kinds.add_parser("roll-release", help="6-DOF: at rest, released from a heel",
                         description="The vehicle at rest, heeled by --heel-deg, let go: the "
                         "roll period and damping ratio.")
    k.add_argument("--heel-deg", type=float, required=True, metavar="A",
                   help="initial heel [deg] (starboard down > 0)")
    k.add_argument("--duration-s", type=float, default=20.0, metavar="T",
                   help="simulated time [s] (default 20)")
    _vehicle6_arguments(k)
    _output_arguments(k, "roll-release")


def _vehicle6_arguments(k: argparse.ArgumentParser) -> None:
    k.add_argument("--vehicle", default="remus100-6dof",
                   help="a 6-DOF vehicle: remus100-6dof (Prestero, the default), "
                        "remus100-fossen (Fossen's), or a vehicle file with dof = 6")
    k.set_defaults(fin_lift_scale=None, rudder_limit_deg=None)


def _output_arguments(k: argparse.ArgumentParser, kind: str) -> None:
    k.add_argument("--out", default=None, metavar="DIR",
                   help=f"output directory (default auvtrack-out/maneuver-{kind})")
    k.add_argument("--json", action="store_true",
                   help="print only one JSON object with the results on stdout")
    k.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    k.set_defaults(func=_run, kind=kind)
