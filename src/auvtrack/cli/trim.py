"""``auvtrack trim``: level flight of a 6-DOF vehicle and the eigenvalues about it.

Solves straight, level flight at --speed (or at --shaft-rpm) with scipy and linearises the
compiled plant about it (finite differences, the motion states phi, theta, u, v, w, p, q, r).

Examples::

    auvtrack trim --speed 1.54 --vehicle remus100-6dof
    auvtrack trim --speed 1.54 --vehicle remus100-fossen --json
"""

from __future__ import annotations

import argparse
import json
import math
import sys


def _run(args: argparse.Namespace) -> int:
    from auvtrack.cli.maneuver import vehicle_from_args
    from auvtrack.vehicles.trim import NoTrimError, trim

    args.fin_lift_scale = args.rudder_limit_deg = None
    params = vehicle_from_args(args, dofs=(6,))
    if (args.speed is None) == (args.shaft_rpm is None):
        raise ValueError("give --speed or --shaft-rpm (one of them)")
    try:
        if args.speed is not None:
            if not (math.isfinite(args.speed) and args.speed > 0):
                raise ValueError(f"--speed must be a finite number > 0 [m/s], got {args.speed:g}")
            if args.speed > params.top_speed_m_s:
                raise ValueError(f"--speed {args.speed:g} is above the top speed "
                                 f"{params.top_speed_m_s:g} m/s of {params.name}")
            t = trim(params, args.speed)
        else:
            if not (math.isfinite(args.shaft_rpm) and args.shaft_rpm > 0):
                raise ValueError(f"--shaft-rpm must be a finite number > 0, got "
                                 f"{args.shaft_rpm:g}")
            t = trim(params, shaft_speed_rad_s=args.shaft_rpm * 2 * math.pi / 60)
    except NoTrimError as exc:
        raise ValueError(str(exc)) from None
    d = t.to_dict()
    d["vehicle_provenance"] = dict(params.provenance)
    if args.json:
        print(json.dumps(d, allow_nan=False))
        return 0
    w = sys.stdout.write
    w(f"trim: {d['vehicle']}, straight and level at {d['speed_m_s']:.4g} m/s through the water\n")
    w(f"  pitch        {d['pitch_deg']:8.3f} deg\n")
    w(f"  stern plane  {d['stern_plane_deg']:8.3f} deg (> 0 dives)\n")
    w(f"  rudder       {d['rudder_deg']:8.3f} deg (against the heeled buoyancy)\n")
    w(f"  shaft speed  {d['shaft_speed_rpm']:8.1f} rpm\n")
    w(f"  heel         {d['heel_deg']:8.3f} deg (propeller torque; roll is not controllable)\n")
    w(f"  u, v, w      {d['surge_speed_m_s']:.4f}, {d['sway_speed_m_s']:.4f}, "
      f"{d['heave_speed_m_s']:.4f} m/s\n")
    w("  eigenvalues of the linearisation (phi theta u v w p q r), largest real part first:\n")
    for mode in d["modes"]:
        re, im = mode["eigenvalue"]
        w(f"    {re:+10.4f} {im:+10.4f}j   ({mode['dominant_state']})\n")
    w(f"  open loop: {'stable' if d['stable'] else 'UNSTABLE'}\n")
    for reason in d["reasons"]:
        w(f"  beyond the limits: {reason}\n")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("trim", help="6-DOF level-flight trim and its eigenvalues",
                              description="Straight, level flight of a 6-DOF vehicle at --speed "
                              "(scipy.optimize on the compiled plant) and the eigenvalues of the "
                              "plant linearised about it (finite differences).")
    p.add_argument("--speed", type=float, default=None, metavar="U",
                   help="speed through the water [m/s]")
    p.add_argument("--shaft-rpm", type=float, default=None, metavar="N",
                   help="instead of --speed: the shaft speed [rpm]")
    p.add_argument("--vehicle", default="remus100-6dof",
                   help="a 6-DOF vehicle: remus100-6dof (Prestero, the default), remus100-fossen "
                        "(Fossen's), or a vehicle file with dof = 6")
    p.add_argument("--json", action="store_true", help="print only one JSON object on stdout")
    p.set_defaults(func=_run)
