"""Standard manoeuvres of the REMUS 100, simulated with the closed-loop machinery.

* :func:`turning_circle`: approach on a straight line at speed U with the shaft speed that holds
  U, then put the rudder over and hold it (and the shaft speed).  Reported with the standard
  definitions (IMO MSC.137(76) / ITTC 7.5-04-02-01), measured from the *execute*, the moment the
  rudder is ordered: advance = distance along the approach heading when the heading has changed
  by 90 deg, transfer = distance across it at 90 deg, tactical diameter = distance across it at
  180 deg; steady radius, yaw rate, speed and drift from the last full revolution.
* :func:`zigzag`: IMO-style zig-zag D/H: rudder to D; when the heading has changed by H in the
  direction of that turn, rudder to -D; when it has changed by H to the other side, rudder to D;
  and so on.  Reported: initial turning time (execute to the first rudder reversal), first and
  second overshoot angles (how far the heading goes past H after the first and second reversal).

Both run :func:`auvtrack.simulation.simulate` in still water by default; an optional
:class:`~auvtrack.simulation.Plant` brings current and waves.  The returned dict holds the scalar
results (JSON-serialisable) and, under ``"result"``, the :class:`SimulationResult` time series.

A six-degree-of-freedom vehicle (:class:`~auvtrack.vehicles.sixdof.SixDofParams`) flies both
from its level-flight trim (:func:`auvtrack.vehicles.trim.trim`) with the stern plane held at
the trim, open loop, in still water; the results add the vertical plane (``max_depth_change_m``,
``max_pitch_deg``, ``steady_heel_deg``, ...). Two manoeuvres need the vertical plane:

* :func:`dive_step`: from the trim at a shaft speed, a step on the stern plane and nothing
  holding depth; the steady pitch and depth rate, or ``"diverged"`` (an open-loop unstable
  vehicle, Prestero's REMUS, leaves the trim) with the time.
* :func:`roll_release`: at rest, released from a heel; the roll period and damping ratio.
"""

from __future__ import annotations

import math

import numpy as np

from auvtrack.simulation.loop import OpenLoop, simulate
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.result import SimulationResult
from auvtrack.vehicles.envelope import (
    NoSteadyTurnError,
    steady_turn_at_shaft_speed,
    straight_shaft_speed,
)
from auvtrack.vehicles.measurements import MEAS
from auvtrack.vehicles.remus100 import N_STATE, STATE, Remus100Params
from auvtrack.vehicles.sixdof import INPUT as INPUT6
from auvtrack.vehicles.sixdof import INPUT_LABELS as INPUT6_LABELS
from auvtrack.vehicles.sixdof import INPUT_UNITS as INPUT6_UNITS
from auvtrack.vehicles.sixdof import STATE as STATE6
from auvtrack.vehicles.sixdof import STATE_LABELS as STATE6_LABELS
from auvtrack.vehicles.sixdof import STATE_UNITS as STATE6_UNITS
from auvtrack.vehicles.sixdof import SixDofParams, SixDofStepper
from auvtrack.vehicles.trim import NoTrimError, Trim, trim

_MAX_DURATION_S = 1200.0


# ----- validation ------------------------------------------------------------------------------
def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if not math.isfinite(float(value)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def check_rudder_deg(params: Remus100Params, rudder_deg, name: str = "rudder_deg") -> float:
    """Validate a manoeuvre rudder angle [deg]: finite, non-zero, within the vehicle's limit."""
    d = _finite(name, rudder_deg)
    if d == 0:
        raise ValueError(f"{name} must be non-zero, got {rudder_deg!r}")
    if abs(d) > params.rudder_limit_deg + 1e-9:
        raise ValueError(f"{name}={d:g} is beyond the rudder limit +/-{params.rudder_limit_deg:g} "
                         f"deg of vehicle {params.name!r}")
    return d


def check_speed(params: Remus100Params, speed_m_s, name: str = "speed_m_s") -> float:
    """Validate an approach speed [m/s]: finite, > 0, at most the vehicle's top speed."""
    s = _finite(name, speed_m_s)
    if s <= 0:
        raise ValueError(f"{name} must be > 0, got {speed_m_s!r}")
    if s > params.top_speed_m_s + 1e-12:
        raise ValueError(f"{name}={s:g} is above the top speed {params.top_speed_m_s:g} m/s of "
                         f"vehicle {params.name!r}")
    return s


def check_heading_deg(heading_deg, name: str = "heading_deg") -> float:
    """Validate a zig-zag heading change [deg]: 0 < H < 180."""
    h = _finite(name, heading_deg)
    if not 0 < h < 180:
        raise ValueError(f"{name} must be in (0, 180) deg, got {heading_deg!r}")
    return h


def _plant_for(params: Remus100Params, plant: Plant | None) -> Plant:
    if not isinstance(params, Remus100Params):
        raise TypeError(f"params must be a Remus100Params, got {type(params).__name__}")
    if plant is None:
        return Plant(params)
    if not isinstance(plant, Plant):
        raise TypeError(f"plant must be a Plant, got {type(plant).__name__}")
    if plant.vehicle != params:
        raise ValueError(f"plant.vehicle ({plant.vehicle.name!r}) is not params ({params.name!r})")
    return plant


def _turn_sign(params: Remus100Params, rudder_rad: float) -> float:
    """+1 if this rudder turns the vehicle to starboard (r > 0), -1 to port."""
    return math.copysign(1.0, params.fin_lift_scale * params.n_uudr * rudder_rad)


def _approach_state(params: Remus100Params, speed: float) -> tuple[np.ndarray, float]:
    n = straight_shaft_speed(params, speed)
    x0 = np.zeros(N_STATE)
    x0[STATE.u], x0[STATE.shaft_speed] = speed, n
    return x0, n


# ----- measurements on a track -----------------------------------------------------------------
def _crossing(t: np.ndarray, s: np.ndarray, level: float, start: int = 0) -> tuple[int, float]:
    """First index k >= start with s[k] >= level and the interpolation weight on (k-1, k)."""
    idx = np.flatnonzero(s[start:] >= level)
    if idx.size == 0:
        return -1, math.nan
    k = start + int(idx[0])
    if k == 0 or s[k] == s[k - 1]:
        return k, 1.0
    return k, float((level - s[k - 1]) / (s[k] - s[k - 1]))


def _interp(a: np.ndarray, k: int, w: float):
    return a[k - 1] + w * (a[k] - a[k - 1]) if k > 0 else a[k]


def fit_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares circle through points (algebraic fit, Kasa 1976): centre and radius.

    Examples
    --------
    >>> th = np.linspace(0, 6, 50)
    >>> [round(v, 6) for v in fit_circle(1 + 3 * np.cos(th), -2 + 3 * np.sin(th))]
    [1.0, -2.0, 3.0]
    """
    xm, ym = float(np.mean(x)), float(np.mean(y))
    dx, dy = x - xm, y - ym
    a = np.column_stack([dx, dy, np.ones_like(dx)])
    b = -(dx * dx + dy * dy)
    (c1, c2, c3), *_ = np.linalg.lstsq(a, b, rcond=None)
    cx, cy = -c1 / 2, -c2 / 2
    return float(cx + xm), float(cy + ym), float(math.sqrt(cx * cx + cy * cy - c3))


def _water_track(res: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """Positions relative to the water (ground track minus the integrated current) [m]."""
    c, s = np.cos(res["psi"]), np.sin(res["psi"])
    vc_n = res["meas_vel_north"] - (c * res["u"] - s * res["v"])
    vc_e = res["meas_vel_east"] - (s * res["u"] + c * res["v"])
    dt = np.diff(res.time)
    drift_n = np.concatenate([[0.0], np.cumsum(0.5 * dt * (vc_n[1:] + vc_n[:-1]))])
    drift_e = np.concatenate([[0.0], np.cumsum(0.5 * dt * (vc_e[1:] + vc_e[:-1]))])
    return res["x_n"] - drift_n, res["y_e"] - drift_e


# ----- turning circle --------------------------------------------------------------------------
def turning_circle(params: Remus100Params, rudder_deg: float, speed_m_s: float, *,
                   approach_s: float = 5.0, duration_s: float | None = None,
                   plant: Plant | None = None, controller_period_s: float = 0.05,
                   substeps: int = 2) -> dict:
    """Turning-circle manoeuvre: straight approach at ``speed_m_s``, then rudder held.

    Parameters
    ----------
    params : Remus100Params
    rudder_deg : float
        Rudder angle ordered at the execute [deg], non-zero, within ``params.rudder_limit_deg``
        (> 0 turns to port with Prestero's N_uudr < 0).
    speed_m_s : float
        Approach speed [m/s]; the shaft speed is the one that holds it on a straight line and is
        kept through the turn (so the vehicle slows down in the turn).
    approach_s : float
        Straight running before the execute [s].
    duration_s : float, optional
        Total simulated time [s]; by default long enough for 30 s of settling plus two full
        revolutions at the predicted steady yaw rate.
    plant : Plant, optional
        With current and/or waves; its vehicle must be ``params``. Still water by default.
    controller_period_s, substeps : float, int
        Loop timing, see :func:`auvtrack.simulation.simulate`.

    Returns
    -------
    dict
        ``steady_radius_m`` (circle fit over the last revolution of the water-relative track),
        ``steady_yaw_rate_deg_s`` (signed), ``steady_speed_m_s``, ``steady_drift_angle_deg``,
        ``advance_m``, ``transfer_m``, ``tactical_diameter_m``, ``time_to_90_s``,
        ``time_to_180_s``, the inputs, and ``"result"`` (the SimulationResult).

    Examples
    --------
    >>> tc = turning_circle(Remus100Params(), 13.6, 1.4)
    >>> round(tc["steady_radius_m"], 2), tc["turn_direction"]
    (6.04, 'port')
    """
    if isinstance(params, SixDofParams):
        return _turning_circle6(params, rudder_deg, speed_m_s, approach_s=approach_s,
                                duration_s=duration_s, plant=plant,
                                controller_period_s=controller_period_s, substeps=substeps)
    rudder_deg = check_rudder_deg(params, rudder_deg)
    speed = check_speed(params, speed_m_s)
    plant = _plant_for(params, plant)
    approach_s = _finite("approach_s", approach_s)
    if approach_s < 0:
        raise ValueError(f"approach_s must be >= 0, got {approach_s!r}")
    delta = math.radians(rudder_deg)
    x0, n = _approach_state(params, speed)
    if duration_s is None:
        try:
            r_ss = abs(steady_turn_at_shaft_speed(params, n, delta).yaw_rate_rad_s)
            duration_s = approach_s + 30.0 + 2 * (2 * math.pi) / r_ss
        except NoSteadyTurnError:
            duration_s = approach_s + 300.0
        duration_s = min(duration_s, _MAX_DURATION_S)
    duration_s = _finite("duration_s", duration_s)
    k_exec = round(approach_s / controller_period_s)
    t_switch = (k_exec - 0.5) * controller_period_s

    def command(t: float) -> tuple[float, float]:
        return (n, delta if t >= t_switch else 0.0)

    res = simulate(plant, OpenLoop(command), x0, duration_s, controller_period_s, substeps,
                   config={"maneuver": "turning-circle", "vehicle": params.to_dict(),
                           "rudder_deg": rudder_deg, "speed_m_s": speed,
                           "approach_s": approach_s})
    metrics = _turning_metrics(res, k_exec, _turn_sign(params, delta))
    out = {"kind": "turning-circle", "vehicle": params.name, "rudder_deg": rudder_deg,
           "approach_speed_m_s": speed, "shaft_speed_rpm": n * 60 / (2 * math.pi),
           "rudder_limit_deg": params.rudder_limit_deg, "fin_lift_scale": params.fin_lift_scale,
           "status": res.status, "message": res.message, **metrics}
    out["result"] = res
    return out


def _turning_metrics(res: SimulationResult, k_exec: int, sign: float,
                     still_water: bool = False) -> dict:
    t = res.time
    xn, ye, psi = res["x_n"], res["y_e"], np.unwrap(res["psi"])
    if k_exec >= t.size:
        raise ValueError("the run ended before the execute; lengthen duration_s")
    psi0 = float(psi[k_exec])
    change = sign * (psi - psi0)  # heading change in the direction of the turn [rad]
    along = np.array([math.cos(psi0), math.sin(psi0)])
    across = sign * np.array([-math.sin(psi0), math.cos(psi0)])  # toward the turn's centre
    rel = np.column_stack([xn - xn[k_exec], ye - ye[k_exec]])
    m: dict = {"turn_direction": "starboard" if sign > 0 else "port",
               "execute_time_s": float(t[k_exec]),
               "execute_position_ne_m": [float(xn[k_exec]), float(ye[k_exec])],
               "execute_heading_deg": math.degrees(psi0)}
    for name, angle in (("90", math.pi / 2), ("180", math.pi)):
        k, w = _crossing(t, change, angle, k_exec)
        if k < 0:
            m[f"time_to_{name}_s"] = None
            m[f"point_{name}_ne_m"] = None
            if name == "90":
                m["advance_m"] = m["transfer_m"] = None
            else:
                m["tactical_diameter_m"] = None
            continue
        p = _interp(rel, k, w)
        m[f"time_to_{name}_s"] = float(_interp(t, k, w) - t[k_exec])
        m[f"point_{name}_ne_m"] = [float(p[0] + xn[k_exec]), float(p[1] + ye[k_exec])]
        if name == "90":
            m["advance_m"] = float(p @ along)
            m["transfer_m"] = float(p @ across)
        else:
            m["tactical_diameter_m"] = float(p @ across)
    # steady state: the last full revolution, if it starts after the 180 deg point
    total = float(change[-1])
    k0, _ = _crossing(t, change, total - 2 * math.pi, k_exec)
    k180, _ = _crossing(t, change, math.pi, k_exec)
    steady_ok = total >= 3 * math.pi and k180 >= 0 and k0 >= k180
    m["steady_window_s"] = [float(t[k0]), float(t[-1])] if steady_ok else None
    if steady_ok:
        sl = slice(k0, None)
        wx, wy = (res["x_n"], res["y_e"]) if still_water else _water_track(res)
        cx, cy, radius = fit_circle(wx[sl], wy[sl])
        speed = np.hypot(res["u"][sl], res["v"][sl])
        m.update(steady_radius_m=radius, steady_yaw_rate_deg_s=math.degrees(float(np.mean(
            res["r"][sl]))), steady_speed_m_s=float(np.mean(speed)),
            steady_drift_angle_deg=math.degrees(float(np.mean(np.arctan2(res["v"][sl],
                                                                         res["u"][sl])))),
            steady_circle_centre_ne_m=[float(cx), float(cy)])
    else:
        m.update(steady_radius_m=None, steady_yaw_rate_deg_s=None, steady_speed_m_s=None,
                 steady_drift_angle_deg=None, steady_circle_centre_ne_m=None)
    return m


# ----- zig-zag ---------------------------------------------------------------------------------
class ZigzagController:
    """Rudder logic of the zig-zag test, on the measured heading (the Controller protocol).

    State: (rudder sign +1/-1 relative to the first rudder, heading at the execute, executed).
    """

    output_labels: tuple[str, ...] = ("heading_change",)
    output_units: tuple[str, ...] = ("rad",)

    def __init__(self, shaft_speed: float, rudder_rad: float, heading_change_rad: float,
                 turn_sign: float, execute_time_s: float):
        self.shaft_speed = shaft_speed
        self.rudder_rad = rudder_rad
        self.heading_change_rad = heading_change_rad
        self.turn_sign = turn_sign
        self.execute_time_s = execute_time_s

    def initial_state(self, t0: float, y0: np.ndarray):
        return (1.0, float(y0[MEAS.psi]), False, float(y0[MEAS.psi]))

    def update(self, t: float, y: np.ndarray, state):
        side, psi0, executed, psi_prev = state
        # unwrap the measured heading against the previous sample
        psi = psi_prev + math.remainder(float(y[MEAS.psi]) - psi_prev, 2 * math.pi)
        if not executed and t >= self.execute_time_s:
            executed, psi0 = True, psi
        change = self.turn_sign * (psi - psi0)
        if executed:
            if side > 0 and change >= self.heading_change_rad:
                side = -1.0
            elif side < 0 and change <= -self.heading_change_rad:
                side = 1.0
        rudder = side * self.rudder_rad if executed else 0.0
        return (np.array([self.shaft_speed, rudder]), (side, psi0, executed, psi),
                np.array([change if executed else 0.0]))


def zigzag(params: Remus100Params, rudder_deg: float, heading_deg: float, speed_m_s: float, *,
           approach_s: float = 5.0, duration_s: float | None = None, plant: Plant | None = None,
           controller_period_s: float = 0.05, substeps: int = 2) -> dict:
    """IMO-style zig-zag test D/H at approach speed U.

    Parameters
    ----------
    params : Remus100Params
    rudder_deg : float
        First rudder angle D [deg]; the rudder alternates between D and -D.
    heading_deg : float
        Heading change H [deg] at which the rudder is reversed, 0 < H < 180.
    speed_m_s : float
        Approach speed [m/s]; its straight-line shaft speed is held throughout.
    duration_s : float, optional
        Total simulated time [s]; by default the run is extended until the third rudder
        reversal (so both overshoots are complete), up to 1200 s.
    plant : Plant, optional
        With current and/or waves; still water by default.

    Returns
    -------
    dict
        ``first_overshoot_deg``, ``second_overshoot_deg``, ``initial_turning_time_s``,
        ``time_to_first_overshoot_s``, ``reversal_times_s``, the inputs, and ``"result"``.

    Examples
    --------
    >>> zz = zigzag(Remus100Params(), 10.0, 10.0, 1.4)
    >>> zz["first_overshoot_deg"] > 0
    True
    """
    if isinstance(params, SixDofParams):
        return _zigzag6(params, rudder_deg, heading_deg, speed_m_s, approach_s=approach_s,
                        duration_s=duration_s, plant=plant,
                        controller_period_s=controller_period_s, substeps=substeps)
    rudder_deg = check_rudder_deg(params, rudder_deg)
    heading_deg = check_heading_deg(heading_deg)
    speed = check_speed(params, speed_m_s)
    plant = _plant_for(params, plant)
    approach_s = _finite("approach_s", approach_s)
    if approach_s < 0:
        raise ValueError(f"approach_s must be >= 0, got {approach_s!r}")
    delta = math.radians(rudder_deg)
    sign = _turn_sign(params, delta)
    x0, n = _approach_state(params, speed)
    k_exec = round(approach_s / controller_period_s)
    ctrl = ZigzagController(n, delta, math.radians(heading_deg), sign,
                            (k_exec - 0.5) * controller_period_s)
    config = {"maneuver": "zigzag", "vehicle": params.to_dict(), "rudder_deg": rudder_deg,
              "heading_deg": heading_deg, "speed_m_s": speed, "approach_s": approach_s}
    fixed = duration_s is not None
    duration = _finite("duration_s", duration_s) if fixed else approach_s + 60.0
    while True:
        res = simulate(plant, ctrl, x0, duration, controller_period_s, substeps, config=config)
        reversals = _reversal_indices(res)
        if fixed or len(reversals) >= 3 or res.status != "ok" or duration >= _MAX_DURATION_S:
            break
        duration = min(2 * duration, _MAX_DURATION_S)
    metrics = _zigzag_metrics(res, k_exec, math.radians(heading_deg), sign, reversals)
    out = {"kind": "zigzag", "vehicle": params.name, "rudder_deg": rudder_deg,
           "heading_deg": heading_deg, "approach_speed_m_s": speed,
           "shaft_speed_rpm": n * 60 / (2 * math.pi), "rudder_limit_deg": params.rudder_limit_deg,
           "fin_lift_scale": params.fin_lift_scale, "status": res.status,
           "message": res.message, **metrics}
    out["result"] = res
    return out


def _reversal_indices(res: SimulationResult, k_exec: int | None = None) -> list[int]:
    cmd = res["rudder_angle_cmd"]
    if k_exec is not None:  # a trim rudder before the execute (6-DOF): changes after it
        return [int(k) for k in k_exec + 1 + np.flatnonzero(np.diff(cmd[k_exec:]) != 0)]
    nz = np.flatnonzero(cmd != 0)
    if nz.size == 0:
        return []
    first = int(nz[0])
    return [int(k) for k in first + 1 + np.flatnonzero(np.diff(cmd[first:]) != 0)]


def _zigzag_metrics(res: SimulationResult, k_exec: int, h: float, sign: float,
                    reversals: list[int]) -> dict:
    t = res.time
    psi = np.unwrap(res["psi"])
    psi0 = float(psi[k_exec]) if k_exec < t.size else float(psi[0])
    change = sign * (psi - psi0)
    m: dict = {"turn_direction": "starboard" if sign > 0 else "port",
               "execute_time_s": float(t[min(k_exec, t.size - 1)]),
               "reversal_times_s": [float(t[k]) for k in reversals],
               "initial_turning_time_s": None, "first_overshoot_deg": None,
               "time_to_first_overshoot_s": None, "second_overshoot_deg": None,
               "time_to_second_overshoot_s": None}
    k, w = _crossing(t, change, h, k_exec)
    if k >= 0:
        m["initial_turning_time_s"] = float(_interp(t, k, w) - t[k_exec])
    # overshoot i: the extreme heading change between reversal i and reversal i+1, past H
    for i, (key, side) in enumerate((("first", 1.0), ("second", -1.0))):
        if len(reversals) < i + 2:
            break
        seg = slice(reversals[i], reversals[i + 1] + 1)
        j = int(np.argmax(side * change[seg]))
        m[f"{key}_overshoot_deg"] = math.degrees(float(side * change[seg][j]) - h)
        m[f"time_to_{key}_overshoot_s"] = float(t[seg][j] - t[k_exec])
    return m


# ----- six degrees of freedom --------------------------------------------------------------------
_PITCH_GUARD = math.radians(85.0)  # the Euler angles are singular at 90 deg of pitch


def _six(params) -> SixDofParams:
    if not isinstance(params, SixDofParams):
        raise TypeError(f"params must be a SixDofParams (a vehicle file with dof = 6), got "
                        f"{type(params).__name__}")
    return params


def _no_environment6(plant) -> None:
    if plant is not None:
        raise ValueError("plant: current and waves are not available for a 6-DOF vehicle yet; "
                         "it flies in still water")


def _timing6(controller_period_s, substeps) -> tuple[float, int]:
    period = _finite("controller_period_s", controller_period_s)
    if period <= 0:
        raise ValueError(f"controller_period_s must be > 0, got {controller_period_s!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
    return period, substeps


def _trim6(params: SixDofParams, **how) -> Trim:
    try:
        return trim(params, **how)
    except NoTrimError as exc:
        raise ValueError(str(exc)) from None


def fly6(params: SixDofParams, x0: np.ndarray, duration_s: float, command, *,
         controller_period_s: float = 0.05, substeps: int = 2, stop=None,
         config: dict | None = None) -> SimulationResult:
    """Fly the 6-DOF plant open loop in still water: at every sample ``k`` (t = k T) the
    command ``command(k, t, x)`` (3,) is held for one period of ``substeps`` compiled RK4
    steps (:class:`~auvtrack.vehicles.sixdof.SixDofStepper`); ``stop(k, t, x)`` (optional)
    ends the run after sample ``k``. The run also ends, ``"diverged"``, when the pitch passes
    85 deg (the Euler angles are singular at 90) and ``"nonfinite"`` at a NaN/inf.

    Returns a :class:`SimulationResult` of the plant state and the commands, one row per
    sample (labels of ``auvtrack.vehicles.sixdof.STATE`` and ``INPUT``).

    Examples
    --------
    >>> p = SixDofParams()
    >>> x0 = np.zeros(15); x0[STATE6.z_d] = 10.0
    >>> res = fly6(p, x0, 2.0, lambda k, t, x: np.zeros(3))
    >>> res.status, bool(res["z_d"][-1] < 10.0)  # positively buoyant: it rises
    ('ok', True)
    """
    _six(params)
    period, substeps = _timing6(controller_period_s, substeps)
    duration = _finite("duration_s", duration_s)
    n = round(duration / period)
    if n < 1:
        raise ValueError(f"duration_s={duration_s} is shorter than one period {period}")
    x = np.array(x0, dtype=np.float64)
    if x.shape != (len(STATE6),) or not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be a finite array of shape ({len(STATE6)},)")
    stepper = SixDofStepper(params.record)
    ns = len(STATE6)
    log = np.full((n + 1, ns + len(INPUT6)), np.nan)
    h = period / substeps
    status, message, last = "ok", "", n
    for k in range(n + 1):
        t = k * period
        cmd = np.asarray(command(k, t, x), dtype=np.float64)
        log[k, :ns] = x
        log[k, ns:] = cmd
        if not np.all(np.isfinite(log[k])):
            bad = int(np.argmax(~np.isfinite(log[k])))
            label = (STATE6_LABELS + INPUT6_LABELS)[bad]
            status, message, last = "nonfinite", f"non-finite {label!r} at t = {t:.3f} s", k
            break
        if abs(x[STATE6.theta]) > _PITCH_GUARD:
            status, last = "diverged", k
            message = (f"pitch {math.degrees(x[STATE6.theta]):.1f} deg at t = {t:.3f} s is "
                       "beyond +/-85 deg (the Euler angles are singular at 90 deg)")
            break
        if k == n or (stop is not None and stop(k, t, x)):
            last = k
            break
        stepper.step(x, cmd, h, substeps)
    cfg = dict(config or {})
    cfg.setdefault("controller_period_s", period)
    cfg.setdefault("substeps", substeps)
    return SimulationResult(time=np.arange(last + 1) * period, data=log[:last + 1],
                            labels=STATE6_LABELS + INPUT6_LABELS,
                            units=STATE6_UNITS + INPUT6_UNITS, config=cfg, status=status,
                            message=message, engine="python")


def _trim_summary(tr: Trim) -> dict:
    d = tr.to_dict()
    return {k: d[k] for k in ("speed_m_s", "pitch_deg", "stern_plane_deg", "rudder_deg",
                              "shaft_speed_rpm", "heel_deg", "stable", "within_limits")}


def _signed_extreme(a: np.ndarray) -> float | None:
    if a.size == 0:
        return None
    return float(a[int(np.argmax(np.abs(a)))])


def _vertical_metrics(res: SimulationResult, k_exec: int, window) -> dict:
    """The vertical plane and roll of a 6-DOF turn or zig-zag after the execute."""
    sl = slice(min(k_exec, res.time.size - 1), None)
    z, theta, phi = res["z_d"], res["theta"], res["phi"]
    out = {"max_depth_change_m": _signed_extreme(z[sl] - z[sl][0]),
           "max_pitch_deg": _deg(_signed_extreme(theta[sl])),
           "max_heel_deg": _deg(_signed_extreme(phi[sl])),
           "steady_heel_deg": None, "steady_pitch_deg": None, "steady_depth_rate_m_s": None}
    if window is not None:
        k0 = int(np.searchsorted(res.time, window[0] - 1e-9))
        w = slice(k0, None)
        t = res.time[w]
        out.update(steady_heel_deg=math.degrees(float(np.mean(phi[w]))),
                   steady_pitch_deg=math.degrees(float(np.mean(theta[w]))),
                   steady_depth_rate_m_s=float((z[w][-1] - z[w][0]) / (t[-1] - t[0])))
    return out


def _deg(v: float | None) -> float | None:
    return None if v is None else math.degrees(v)


def _start6(params: SixDofParams, rudder_deg, speed_m_s, approach_s, plant,
            controller_period_s, substeps):
    """The checked inputs and the start of a 6-DOF rudder manoeuvre: (rudder [deg], speed
    [m/s], period [s], substeps, approach [s], the trim at the speed, the rudder [rad], the
    turn's sign, the execute sample)."""
    rudder_deg = check_rudder_deg(params, rudder_deg)
    speed = check_speed(params, speed_m_s)
    _no_environment6(plant)
    period, substeps = _timing6(controller_period_s, substeps)
    approach_s = _finite("approach_s", approach_s)
    if approach_s < 0:
        raise ValueError(f"approach_s must be >= 0, got {approach_s!r}")
    tr = _trim6(params, speed_m_s=speed)
    delta = math.radians(rudder_deg)
    sign = _turn_sign(params, delta)
    return (rudder_deg, speed, period, substeps, approach_s, tr, delta, sign,
            round(approach_s / period))


def _turning_circle6(params: SixDofParams, rudder_deg, speed_m_s, *, approach_s, duration_s,
                     plant, controller_period_s, substeps) -> dict:
    """:func:`turning_circle` of a 6-DOF vehicle: from the trim at the approach speed, the
    rudder put over at the execute, the shaft and the stern plane held at the trim."""
    rudder_deg, speed, period, substeps, approach_s, tr, delta, sign, k_exec = _start6(
        params, rudder_deg, speed_m_s, approach_s, plant, controller_period_s, substeps)
    turn = tr.command.copy()
    turn[INPUT6.rudder_angle_cmd] = delta
    stop = None
    if duration_s is None:
        # 30 s of settling, then two full revolutions (the default of the 3-DOF manoeuvre)
        duration_s = _MAX_DURATION_S
        track = {"psi": float(tr.state[STATE6.psi]), "change": 0.0, "at_settled": None}

        def stop(k, t, x):
            psi = float(x[STATE6.psi])
            track["change"] += sign * math.remainder(psi - track["psi"], 2 * math.pi)
            track["psi"] = psi
            if k < k_exec:
                track["change"] = 0.0
                return False
            if track["at_settled"] is None and t >= k_exec * period + 30.0:
                track["at_settled"] = track["change"]
            return track["at_settled"] is not None and \
                track["change"] - track["at_settled"] >= 4 * math.pi
    duration_s = _finite("duration_s", duration_s)

    def command(k, t, x):
        return turn if k >= k_exec else tr.command

    res = fly6(params, tr.state, duration_s, command, controller_period_s=period,
               substeps=substeps, stop=stop,
               config={"maneuver": "turning-circle", "vehicle": params.to_dict(),
                       "rudder_deg": rudder_deg, "speed_m_s": speed, "approach_s": approach_s})
    metrics = _turning_metrics(res, k_exec, sign, still_water=True)
    metrics.update(_vertical_metrics(res, k_exec, metrics["steady_window_s"]))
    out = {"kind": "turning-circle", "vehicle": params.name, "dof": 6, "rudder_deg": rudder_deg,
           "approach_speed_m_s": speed, "shaft_speed_rpm": tr.shaft_speed_rpm,
           "rudder_limit_deg": params.rudder_limit_deg, "fin_lift_scale": params.fin_lift_scale,
           "trim": _trim_summary(tr), "status": res.status, "message": res.message, **metrics}
    out["result"] = res
    return out


def _zigzag6(params: SixDofParams, rudder_deg, heading_deg, speed_m_s, *, approach_s,
             duration_s, plant, controller_period_s, substeps) -> dict:
    """:func:`zigzag` of a 6-DOF vehicle from its trim, the stern plane held at the trim; the
    rudder logic of :class:`ZigzagController` on the true heading."""
    heading_deg = check_heading_deg(heading_deg)
    rudder_deg, speed, period, substeps, approach_s, tr, delta, sign, k_exec = _start6(
        params, rudder_deg, speed_m_s, approach_s, plant, controller_period_s, substeps)
    logic = ZigzagController(tr.shaft_speed_rad_s, delta, math.radians(heading_deg), sign,
                             (k_exec - 0.5) * period)
    y = np.zeros(len(MEAS))
    state = {"s": None, "reversals": 0, "side": 1.0}
    fixed = duration_s is not None
    duration = _finite("duration_s", duration_s) if fixed else _MAX_DURATION_S

    def command(k, t, x):
        y[MEAS.psi] = x[STATE6.psi]
        if state["s"] is None:
            state["s"] = logic.initial_state(t, y)
        cmd2, state["s"], _ = logic.update(t, y, state["s"])
        if state["s"][0] != state["side"]:
            state["reversals"] += 1
            state["side"] = state["s"][0]
        cmd = tr.command.copy()
        if state["s"][2]:  # executed: the zig-zag rudder, the shaft and the plane at the trim
            cmd[INPUT6.rudder_angle_cmd] = cmd2[1]
        return cmd

    def stop(k, t, x):  # the third reversal ends the default run (both overshoots complete)
        return (not fixed) and state["reversals"] >= 3

    res = fly6(params, tr.state, duration, command, controller_period_s=period,
               substeps=substeps, stop=stop,
               config={"maneuver": "zigzag", "vehicle": params.to_dict(), "rudder_deg": rudder_deg,
                       "heading_deg": heading_deg, "speed_m_s": speed, "approach_s": approach_s})
    metrics = _zigzag_metrics(res, k_exec, math.radians(heading_deg), sign,
                              _reversal_indices(res, k_exec))
    metrics.update(_vertical_metrics(res, k_exec, None))
    metrics["steady_heel_deg"] = tr.to_dict()["heel_deg"]  # the approach: the only steady part
    out = {"kind": "zigzag", "vehicle": params.name, "dof": 6, "rudder_deg": rudder_deg,
           "heading_deg": heading_deg, "approach_speed_m_s": speed,
           "shaft_speed_rpm": tr.shaft_speed_rpm, "rudder_limit_deg": params.rudder_limit_deg,
           "fin_lift_scale": params.fin_lift_scale, "trim": _trim_summary(tr),
           "status": res.status, "message": res.message, **metrics}
    out["result"] = res
    return out


def _settled(res: SimulationResult, window_s: float) -> tuple[bool, slice]:
    """Whether the last ``window_s`` of a run is steady: pitch within 0.05 deg, heel within
    0.05 deg, yaw rate within 0.05 deg/s and depth rate within 1 mm/s (max - min)."""
    t = res.time
    k0 = int(np.searchsorted(t, t[-1] - window_s - 1e-9))
    w = slice(k0, None)
    if t[-1] - t[k0] < 0.5 * window_s or res.status != "ok":
        return False, w
    zdot = np.gradient(res["z_d"][w], t[w])
    spans = (np.ptp(res["theta"][w]) < math.radians(0.05),
             np.ptp(res["phi"][w]) < math.radians(0.05),
             np.ptp(res["r"][w]) < math.radians(0.05), np.ptp(zdot) < 1e-3)
    return bool(all(spans)), w


def check_stern_plane_step(params: SixDofParams, trim_plane_rad: float, step_deg,
                           name: str = "stern_plane_deg") -> float:
    """Validate a stern-plane step [deg]: finite, non-zero, and the trim plus the step within
    the stern-plane limit."""
    d = _finite(name, step_deg)
    if d == 0:
        raise ValueError(f"{name} must be non-zero, got {step_deg!r}")
    total = math.degrees(trim_plane_rad) + d
    if abs(total) > params.stern_plane_limit_deg + 1e-9:
        raise ValueError(f"{name}={d:g}: the trim {math.degrees(trim_plane_rad):.2f} deg plus the "
                         f"step is {total:.2f} deg, beyond the stern-plane limit "
                         f"+/-{params.stern_plane_limit_deg:g} deg of vehicle {params.name!r}")
    return d


def dive_step(params: SixDofParams, stern_plane_deg: float, shaft_rpm: float, *,
              approach_s: float = 5.0, duration_s: float = 120.0,
              settle_window_s: float = 20.0, controller_period_s: float = 0.05,
              substeps: int = 2) -> dict:
    """Stern-plane step from level flight, nothing holding depth (open loop).

    From the trim at ``shaft_rpm`` (:func:`auvtrack.vehicles.trim.trim`), the stern plane is
    stepped by ``stern_plane_deg`` at the execute (``approach_s``) and held with the shaft speed
    and the rudder of the trim.

    Parameters
    ----------
    params : SixDofParams
    stern_plane_deg : float
        The step [deg], added to the trim's stern plane (> 0 dives, Prestero's sign); the sum
        must be within the stern-plane limit.
    shaft_rpm : float
        Shaft speed [rpm] of the trim, held.
    duration_s : float
        Simulated time [s].
    settle_window_s : float
        The last part of the run that must be steady (pitch, heel within 0.05 deg, yaw rate
        within 0.05 deg/s, depth rate within 1 mm/s) for a steady state to be reported.

    Returns
    -------
    dict
        ``status`` ``"ok"`` with ``steady_pitch_deg``, ``steady_depth_rate_m_s`` (> 0 diving),
        ``steady_speed_m_s``, ``steady_heel_deg``, ``steady_yaw_rate_deg_s`` (a vehicle
        unstable in yaw may settle in a helix: the message says so); or ``"diverged"`` (no
        steady state) with ``diverged_at_s``, the time from the execute at which the pitch
        first left the trim by more than 10 deg (the end of the run if it never did); also
        ``linear_pitch_change_deg`` (the static response of the linearisation, -A^-1 B; not
        reached when the trim is unstable), ``max_pitch_deg``, ``max_depth_change_m``, the
        trim and ``"result"``.

    Examples
    --------
    >>> from auvtrack.vehicles.sixdof import load_vehicle6
    >>> d = dive_step(load_vehicle6("remus100-fossen"), 5.0, 900.0)
    >>> d["status"], round(d["steady_pitch_deg"], 1), round(d["steady_depth_rate_m_s"], 2)
    ('ok', -7.1, 0.17)
    >>> from dataclasses import replace  # Prestero's with Z_w|w| = -131 (Table C.2)
    >>> d = dive_step(replace(SixDofParams(), z_ww=-131.0), 1.0, 1500.0)
    >>> d["status"], round(d["diverged_at_s"], 2)
    ('diverged', 4.4)
    """
    _six(params)
    rpm = _finite("shaft_rpm", shaft_rpm)
    if rpm <= 0:
        raise ValueError(f"shaft_rpm must be > 0, got {shaft_rpm!r}")
    n = rpm * 2 * math.pi / 60
    if n > params.record.n_max * (1 + 1e-12):
        raise ValueError(f"shaft_rpm={rpm:g} is above the maximum "
                         f"{params.record.n_max * 60 / (2 * math.pi):.0f} rpm of vehicle "
                         f"{params.name!r}")
    period, substeps = _timing6(controller_period_s, substeps)
    approach_s = _finite("approach_s", approach_s)
    if approach_s < 0:
        raise ValueError(f"approach_s must be >= 0, got {approach_s!r}")
    window = _finite("settle_window_s", settle_window_s)
    if window <= 0:
        raise ValueError(f"settle_window_s must be > 0, got {settle_window_s!r}")
    duration = _finite("duration_s", duration_s)
    if duration < approach_s + 2 * window:
        raise ValueError(f"duration_s={duration:g} must be at least approach_s + 2 "
                         f"settle_window_s = {approach_s + 2 * window:g}")
    tr = _trim6(params, shaft_speed_rad_s=n)
    step = check_stern_plane_step(params, tr.stern_plane_rad, stern_plane_deg)
    dive = tr.command.copy()
    dive[INPUT6.stern_plane_cmd] = tr.stern_plane_rad + math.radians(step)
    k_exec = round(approach_s / period)
    res = fly6(params, tr.state, duration, lambda k, t, x: dive if k >= k_exec else tr.command,
               controller_period_s=period, substeps=substeps,
               config={"maneuver": "dive-step", "vehicle": params.to_dict(),
                       "stern_plane_deg": step, "shaft_rpm": rpm, "approach_s": approach_s})
    lin = _linear_pitch_change(params, tr, math.radians(step))
    bound = math.radians(10.0)
    theta = res["theta"]
    t_exec = float(res.time[min(k_exec, res.time.size - 1)])
    after = slice(min(k_exec, res.time.size - 1), None)
    out = {"kind": "dive-step", "vehicle": params.name, "dof": 6, "stern_plane_deg": step,
           "stern_plane_total_deg": math.degrees(dive[INPUT6.stern_plane_cmd]),
           "shaft_speed_rpm": rpm, "trim": _trim_summary(tr), "execute_time_s": t_exec,
           "linear_pitch_change_deg": math.degrees(lin),
           "max_pitch_deg": _deg(_signed_extreme(theta[after])),
           "max_depth_change_m": _signed_extreme(res["z_d"][after] - res["z_d"][after][0]),
           "steady_pitch_deg": None, "steady_depth_rate_m_s": None, "steady_speed_m_s": None,
           "steady_heel_deg": None, "steady_yaw_rate_deg_s": None, "diverged_at_s": None}
    ok, w = _settled(res, window)
    if ok:
        t = res.time[w]
        z = res["z_d"][w]
        r_ss = float(np.mean(res["r"][w]))
        note = (f"the vehicle left straight flight: it settled in a helix, yaw rate "
                f"{math.degrees(r_ss):.2f} deg/s" if abs(r_ss) > math.radians(0.5) else "")
        out.update(status="ok", message=note,
                   steady_pitch_deg=math.degrees(float(np.mean(theta[w]))),
                   steady_depth_rate_m_s=float((z[-1] - z[0]) / (t[-1] - t[0])),
                   steady_speed_m_s=float(np.mean(np.sqrt(res["u"][w] ** 2 + res["v"][w] ** 2
                                                          + res["w"][w] ** 2))),
                   steady_heel_deg=math.degrees(float(np.mean(res["phi"][w]))),
                   steady_yaw_rate_deg_s=math.degrees(float(np.mean(res["r"][w]))))
    else:
        off = np.flatnonzero(np.abs(theta[after] - tr.pitch_rad) > bound)
        t_off = float(res.time[after][off[0]] - t_exec) if off.size else None
        out["diverged_at_s"] = t_off if t_off is not None else float(res.time[-1] - t_exec)
        why = (f"the pitch left the trim by more than 10 deg {t_off:.2f} s after the step"
               if t_off is not None else "the motion did not settle")
        out.update(status="diverged", message=f"no steady state: {why}"
                   + (f"; {res.message}" if res.message else ""))
    out["result"] = res
    return out


def _linear_pitch_change(params: SixDofParams, tr: Trim, step_rad: float) -> float:
    """The steady pitch change [rad] of the linearisation about the trim for a stern-plane
    step (-A^-1 B step; of an unstable linearisation too: its static response)."""
    from auvtrack.vehicles.trim import MOTION_STATES, linearise

    h = 1e-6
    xp, xm = tr.state.copy(), tr.state.copy()
    xp[STATE6.stern_plane_angle] += h
    xm[STATE6.stern_plane_angle] -= h
    from auvtrack.vehicles.sixdof import dynamics as _dyn

    idx = [getattr(STATE6, s) for s in MOTION_STATES]
    b = (_dyn(0.0, xp, tr.command, params)[idx] - _dyn(0.0, xm, tr.command, params)[idx]) / (2 * h)
    a = linearise(params, tr.state, tr.command)
    dx = -np.linalg.solve(a, b * step_rad)
    return float(dx[MOTION_STATES.index("theta")])


def roll_release(params: SixDofParams, heel_deg: float, *, duration_s: float = 20.0,
                 controller_period_s: float = 0.01, substeps: int = 2,
                 depth_m: float = 10.0) -> dict:
    """Roll release: the vehicle at rest, heeled by ``heel_deg``, let go (no thrust, fins
    neutral).

    The heel swings about the upright at the hydrostatic roll period
    2 pi sqrt((I_xx - K_pdot) / (z_g W)), a little shorter for the sway it drags along; a
    positively buoyant vehicle rises meanwhile (there is no free surface in the model).

    Returns
    -------
    dict
        ``period_s`` (mean time between upward zero crossings of the heel), ``damping_ratio``
        (from the logarithmic decrement of the first swing, ln(phi_0 / phi_1); quadratic roll
        damping makes it depend on the amplitude), ``decrements`` (of the successive maxima),
        ``peaks_deg``, ``hydrostatic_period_s``, ``heave_rate_end_m_s`` and ``"result"``.

    Examples
    --------
    >>> r = roll_release(SixDofParams(), 10.0)
    >>> round(r["period_s"], 2), round(r["hydrostatic_period_s"], 2)
    (1.27, 1.29)
    """
    _six(params)
    a = _finite("heel_deg", heel_deg)
    if a == 0 or abs(a) > 60.0:
        raise ValueError(f"heel_deg must be non-zero and within +/-60 deg, got {heel_deg!r}")
    if params.cg_z <= 0:
        raise ValueError(f"vehicle {params.name!r} has its CG at or above the CB (cg_z = "
                         f"{params.cg_z:g} m): no righting moment, nothing to release")
    period, substeps = _timing6(controller_period_s, substeps)
    x0 = np.zeros(len(STATE6))
    x0[STATE6.z_d] = _finite("depth_m", depth_m)
    x0[STATE6.phi] = math.radians(a)
    zero = np.zeros(len(INPUT6))
    res = fly6(params, x0, duration_s, lambda k, t, x: zero, controller_period_s=period,
               substeps=substeps, config={"maneuver": "roll-release", "vehicle": params.to_dict(),
                                          "heel_deg": a})
    t, phi = res.time, res["phi"] * math.copysign(1.0, a)  # the first swing from a maximum
    amp0 = abs(math.radians(a))
    # upward zero crossings while the swing is above 1 % of the release
    ups = [t[k - 1] + (t[k] - t[k - 1]) * (-phi[k - 1]) / (phi[k] - phi[k - 1])
           for k in range(1, t.size) if phi[k - 1] < 0 <= phi[k]]
    peaks_t, peaks = [0.0], [amp0]
    for k in range(1, t.size - 1):
        if phi[k] > phi[k - 1] and phi[k] >= phi[k + 1] and phi[k] > 0:
            # parabola through the three samples
            y0, y1, y2 = phi[k - 1], phi[k], phi[k + 1]
            den = y0 - 2 * y1 + y2
            off = 0.5 * (y0 - y2) / den if den != 0 else 0.0
            peaks_t.append(float(t[k] + off * (t[1] - t[0])))
            peaks.append(float(y1 - 0.25 * (y0 - y2) * off))
    keep = [i for i, v in enumerate(peaks) if v > 0.01 * amp0]
    peaks = [peaks[i] for i in keep]
    ups = [u for u in ups if u <= (peaks_t[keep[-1]] if keep else 0.0) + 1e-12]
    period_s = float(np.mean(np.diff(ups))) if len(ups) >= 2 else None
    decs = [math.log(peaks[i] / peaks[i + 1]) for i in range(len(peaks) - 1)]
    zeta = (decs[0] / math.sqrt(4 * math.pi ** 2 + decs[0] ** 2)) if decs else None
    hydro = 2 * math.pi * math.sqrt((params.ixx - params.k_pdot)
                                    / (params.cg_z * params.weight_n))
    out = {"kind": "roll-release", "vehicle": params.name, "dof": 6, "heel_deg": a,
           "period_s": period_s, "damping_ratio": zeta, "decrements": decs,
           "peaks_deg": [math.degrees(v) * math.copysign(1.0, a) for v in peaks],
           "hydrostatic_period_s": hydro,
           "heave_rate_end_m_s": float(res["w"][-1]), "status": res.status,
           "message": res.message}
    if period_s is None:
        out["message"] = (out["message"] + "; " if out["message"] else "") + \
            "fewer than two swings above 1 % of the release: no period"
    out["result"] = res
    return out


def metrics_only(maneuver: dict) -> dict:
    """The JSON-serialisable part of a manoeuvre result (everything but the time series)."""
    return {k: v for k, v in maneuver.items() if k != "result"}
