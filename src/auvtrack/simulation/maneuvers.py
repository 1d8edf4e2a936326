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


def _turning_metrics(res: SimulationResult, k_exec: int, sign: float) -> dict:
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
        wx, wy = _water_track(res)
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


def _reversal_indices(res: SimulationResult) -> list[int]:
    cmd = res["rudder_angle_cmd"]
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


def metrics_only(maneuver: dict) -> dict:
    """The JSON-serialisable part of a manoeuvre result (everything but the time series)."""
    return {k: v for k, v in maneuver.items() if k != "result"}
