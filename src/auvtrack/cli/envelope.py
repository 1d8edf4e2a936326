"""``auvtrack envelope``: can the vehicle fly a circle of radius R at speed U?

From the steady-state equations (no simulation): the steady rudder and thrust the circle needs,
whether the vehicle's limits allow them, and the smallest feasible radius at that speed.

Example::

    auvtrack envelope --radius 4.8 --speed 1.4 --fin-lift-scale 2 --rudder-limit-deg 25
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from auvtrack.cli.maneuver import add_vehicle_arguments, vehicle_from_args


def _run(args: argparse.Namespace) -> int:
    from auvtrack.vehicles.envelope import envelope

    params = vehicle_from_args(args)
    if not (math.isfinite(args.radius) and args.radius != 0):
        raise ValueError(f"--radius must be a finite, non-zero radius [m], got {args.radius:g}")
    if not (math.isfinite(args.speed) and args.speed > 0):
        raise ValueError(f"--speed must be a finite number > 0 [m/s], got {args.speed:g}")
    res = envelope(params, args.radius, args.speed)
    d = res.to_dict()
    d["vehicle_provenance"] = dict(params.provenance)  # in every output
    if args.json:
        print(json.dumps(d, allow_nan=False))
        return 0
    w = sys.stdout.write
    w(f"envelope: {d['vehicle']}, circle R = {abs(d['radius_m']):g} m to {d['turn_direction']} "
      f"at {d['speed_m_s']:g} m/s (yaw rate {abs(d['yaw_rate_deg_s']):.2f} deg/s)\n")
    if d["required_rudder_deg"] is not None:
        w(f"  required rudder  {d['required_rudder_deg']:.2f} deg (limit "
          f"+/-{d['rudder_limit_deg']:g} deg)\n")
        w(f"  required thrust  {d['required_thrust_n']:.2f} N (max {d['max_thrust_n']:.2f} N)\n")
        w(f"  shaft speed      {d['required_shaft_speed_rpm']:.0f} rpm (max "
          f"{d['max_shaft_speed_rpm']:.0f} rpm)\n")
        w(f"  drift angle      {d['drift_angle_deg']:.2f} deg; open-loop "
          f"{'stable' if d['open_loop_stable'] else 'unstable'} equilibrium\n")
    r_min = d["min_feasible_radius_m"]
    w(f"  min feasible radius at this speed: "
      f"{'none' if r_min is None else f'{r_min:.2f} m'}\n")
    w(f"  feasible: {'yes' if d['feasible'] else 'no'}\n")
    for reason in d["reasons"]:
        w(f"    - {reason}\n")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("envelope", help="steady-turn envelope: rudder and thrust a circle "
                              "needs, and whether the vehicle allows it",
                              description="Steady rudder angle and thrust for a circle of radius "
                              "--radius at --speed, from the steady-state equations.")
    p.add_argument("--radius", type=float, required=True, metavar="R",
                   help="circle radius [m]; > 0 a starboard (clockwise) circle, < 0 port")
    p.add_argument("--speed", type=float, required=True, metavar="U",
                   help="speed along the circle [m/s]")
    add_vehicle_arguments(p)
    p.add_argument("--json", action="store_true", help="print only one JSON object on stdout")
    p.set_defaults(func=_run)
