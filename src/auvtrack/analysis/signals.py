"""What a run's metrics are computed from: the true position against the plan, the phase masks,
the path projection, the lap of each sample, each derived once per run (:class:`RunSignals`)
and shared by every metric of :mod:`auvtrack.analysis.metrics` that reads it.

Every signal comes from the plant's TRUE state (``x_n``, ``y_e``, ``psi``, ``u``,
``shaft_speed``, ``rudder_angle`` of the result) and the time-parametrised plan; none from the
measurements.
"""

from __future__ import annotations

import math
from functools import cached_property

import numpy as np

from auvtrack._jit import jit
from auvtrack.guidance.paths import COMPLETION_TOLERANCE_M  # the path's end [m]
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.simulation.result import SimulationResult
from auvtrack.vehicles.remus100 import Remus100Params, thrust_kernel

__all__ = ["COMPLETION_TOLERANCE_M", "RunSignals", "desired_positions", "lap_of_samples",
           "n_laps", "per_lap_cruise_rms", "planned_arc_length", "propeller_thrust",
           "trapezoid"]



def desired_positions(traj: Trajectory, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Planned north and east [m] at every time of ``t`` (``Trajectory.sample``: the compiled
    kernel ``Trajectory.position`` evaluates one time at a time)."""
    rows = traj.sample(t)
    return rows[:, 0], rows[:, 1]


def planned_arc_length(traj: Trajectory, t: np.ndarray) -> np.ndarray:
    """The profile's arc length s_d(t) [m] at every time of ``t`` (``profile.evaluate(t)[0]``,
    from ``Trajectory.sample``)."""
    return traj.sample(t)[:, 3]


def trapezoid(y: np.ndarray, x: np.ndarray) -> float:
    """The trapezoid rule on the samples, sum of (x_k+1 - x_k) (y_k + y_k+1) / 2 (0 for fewer
    than two samples): exact for a piecewise-linear y.

    Examples
    --------
    >>> trapezoid(np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 2.0]))  # ramp: t^2 / 2
    2.0
    >>> trapezoid(np.array([3.0]), np.array([1.0]))
    0.0
    """
    y = np.asarray(y, dtype=float)
    x = np.asarray(x, dtype=float)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


@jit
def _thrust_many(shaft_speed, rec, out):
    for i in range(shaft_speed.shape[0]):
        out[i] = thrust_kernel(shaft_speed[i], rec)


def propeller_thrust(shaft_speed: np.ndarray, vehicle: Remus100Params) -> np.ndarray:
    """The plant's propeller thrust [N] at each shaft speed [rad/s]: the plant's own thrust
    law (:func:`auvtrack.vehicles.remus100.thrust_kernel`, k_T n|n|), not written a second time.

    Examples
    --------
    >>> p = Remus100Params()
    >>> thrust = propeller_thrust(np.array([100.0, -50.0]), p)
    >>> bool(thrust[0] == p.thrust_coefficient * 100.0 * 100.0), bool(thrust[1] < 0)
    (True, True)
    """
    n = np.ascontiguousarray(shaft_speed, dtype=np.float64)
    out = np.empty(n.shape[0])
    _thrust_many(n, vehicle.record, out)
    return out


def n_laps(traj: Trajectory) -> int | None:
    """Laps of a closed path (profile length / path length), None for an open path."""
    path = traj.path
    if not getattr(path, "closed", True):
        return None
    return max(1, int(round(traj.profile.length / path.length)))


def lap_of_samples(traj: Trajectory, t: np.ndarray) -> np.ndarray | None:
    """Lap index (0-based) of the planned position at each time: floor(s_plan / lap length),
    the last sample of the last lap counted in it; None for an open path.

    Examples
    --------
    >>> traj = Trajectory.circle(1.0, (0.0, 1.0), 1.0, 0.5, laps=2)
    >>> lap_of_samples(traj, np.array([0.0, traj.duration])).tolist()
    [0, 1]
    """
    laps = n_laps(traj)
    if laps is None:
        return None
    s = planned_arc_length(traj, t)
    return np.clip(np.floor(s / traj.path.length).astype(int), 0, laps - 1)


def per_lap_cruise_rms(error: np.ndarray, lap: np.ndarray, cruise: np.ndarray, laps: int
                       ) -> list[float | None]:
    """RMS of ``error`` over each lap's constant-speed samples (None where a lap has none).

    Examples
    --------
    >>> per_lap_cruise_rms(np.array([3.0, 4.0, 1.0, 9.0]), np.array([0, 0, 1, 1]),
    ...                    np.array([True, True, True, False]), 2)
    [3.5355339059327378, 1.0]
    """
    out: list[float | None] = []
    for k in range(laps):
        sel = (lap == k) & cruise
        out.append(float(np.sqrt(np.mean(error[sel] ** 2))) if np.any(sel) else None)
    return out


class RunSignals:
    """The signals of one run that its metrics read, each computed on first use and kept.

    Parameters
    ----------
    res : SimulationResult
        The run (the true state is read from it).
    traj : Trajectory
        The plan it flew.
    scenario : Scenario, optional
        Its scenario: the vehicle (rudder limit, propeller) and the guidance mode; metrics that
        need it are NaN without it.
    following : bool, optional
        Path following (no time constraint along the path); by default, whether the scenario's
        guidance mode is not ``"tracking"``.
    speed_tolerance : float
        [m/s] the ground speed counts as the cruise speed this close to it.

    Examples
    --------
    >>> traj = Trajectory.circle(2.0, (0.0, 2.0), 1.0, 0.5)
    >>> t = np.arange(0.0, traj.duration, 0.5)
    >>> north, east = desired_positions(traj, t)
    >>> res = SimulationResult(t, np.column_stack([north, east + 0.25]), ("x_n", "y_e"),
    ...                        ("m", "m"))
    >>> sig = RunSignals(res, traj)
    >>> bool(np.allclose(sig.e, 0.25)), int(sig.cruise.sum()) < t.size
    (True, True)
    """

    def __init__(self, res: SimulationResult, traj: Trajectory, scenario=None, *,
                 following: bool | None = None, speed_tolerance: float = 0.02) -> None:
        self.res, self.traj, self.scenario = res, traj, scenario
        if following is None:
            following = scenario is not None and scenario.controller.guidance.mode != "tracking"
        self.following = bool(following)
        self.speed_tolerance = speed_tolerance

    @property
    def mode(self) -> str:
        """How the run is judged: ``"following"`` (against the path) or ``"tracking"``
        (against the timed reference), :data:`auvtrack.analysis.metrics.MODES`."""
        return "following" if self.following else "tracking"

    # ----- time and the plan ---------------------------------------------------------------
    @property
    def t(self) -> np.ndarray:
        """Sample times [s]."""
        return self.res.time

    @cached_property
    def dt(self) -> float:
        """The sample period [s] (1 for a single sample)."""
        t = self.t
        return float(t[1] - t[0]) if t.shape[0] > 1 else 1.0

    def integrate(self, y: np.ndarray, where: np.ndarray | None = None) -> float:
        """The time integral of the sampled signal ``y``, by the trapezoid rule on the logged
        samples (:func:`trapezoid`): over the whole run, or from the first to the last sample
        of ``where`` (one contiguous span of samples, e.g. :attr:`cruise`; NaN if it holds
        none). The bits of a phase between its boundary and the nearest sample are not in it.

        Examples
        --------
        >>> traj = Trajectory.circle(2.0, (0.0, 2.0), 1.0, 0.5)
        >>> t = np.arange(0.0, 10.0, 0.5)
        >>> sig = RunSignals(SimulationResult(t, t[:, None], ("x_n",), ("m",)), traj)
        >>> sig.integrate(np.ones_like(t)), sig.integrate(t, t >= 5.0)  # 9.5 s; (9.5^2-5^2)/2
        (9.5, 32.625)
        """
        if where is None:
            return trapezoid(y, self.t)
        idx = np.flatnonzero(where)
        if idx.size == 0:
            return float("nan")
        if idx[-1] - idx[0] + 1 != idx.size:
            raise ValueError("where must select one contiguous span of samples")
        return trapezoid(np.asarray(y)[idx], self.t[idx])

    @cached_property
    def _desired(self) -> tuple[np.ndarray, np.ndarray]:
        return desired_positions(self.traj, self.t)

    @cached_property
    def ex(self) -> np.ndarray:
        """North error of the true position against the plan at the same time [m]."""
        return self.res["x_n"] - self._desired[0]

    @cached_property
    def ey(self) -> np.ndarray:
        """East error [m]."""
        return self.res["y_e"] - self._desired[1]

    @cached_property
    def e(self) -> np.ndarray:
        """Position error norm [m]."""
        return np.hypot(self.ex, self.ey)

    @cached_property
    def in_lap(self) -> np.ndarray:
        """Samples up to the end of the plan (t <= trajectory duration)."""
        return self.t <= self.traj.duration + 1e-9

    @cached_property
    def cruise(self) -> np.ndarray:
        """Samples in the profile's cruise phase (constant planned speed, in time)."""
        return self.traj.profile.phases(self.t) == "cruise"

    @cached_property
    def cruise_in_lap(self) -> np.ndarray:
        """Cruise samples up to the end of the plan."""
        return self.cruise & self.in_lap

    @cached_property
    def cruise_start_s(self) -> float:
        """Time the profile's cruise phase starts [s]."""
        return float(self.traj.profile.accel_time)

    @cached_property
    def lap(self) -> np.ndarray | None:
        """Lap index of each sample (:func:`lap_of_samples`), None for an open path."""
        return lap_of_samples(self.traj, self.t)

    # ----- motion --------------------------------------------------------------------------
    @cached_property
    def travelled(self) -> np.ndarray:
        """Ground distance flown up to each sample [m] (sum of the steps between positions)."""
        res = self.res
        return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(res["x_n"]),
                                                         np.diff(res["y_e"])))])

    @cached_property
    def speed_reached(self) -> np.ndarray:
        """Indices of the samples whose ground speed (central differences of the position) is
        within ``speed_tolerance`` of the profile's peak speed."""
        res, t = self.res, self.t
        dt = t[1] - t[0] if t.shape[0] > 1 else 1.0
        vn = np.gradient(res["x_n"], dt) if t.shape[0] > 2 else np.zeros_like(t)
        ve = np.gradient(res["y_e"], dt) if t.shape[0] > 2 else np.zeros_like(t)
        ground_speed = np.hypot(vn, ve)
        target = self.traj.profile.peak_speed
        return np.flatnonzero(np.abs(ground_speed - target) <= self.speed_tolerance)

    # ----- actuators -----------------------------------------------------------------------
    @cached_property
    def rudder_limit(self) -> float | None:
        """The vehicle's rudder angle limit [rad] (None without a scenario)."""
        if self.scenario is None:
            return None
        return math.radians(self.scenario.vehicle.rudder_limit_deg)

    @cached_property
    def thrust(self) -> np.ndarray:
        """The propeller thrust [N] at each sample from the logged shaft speed
        (:func:`propeller_thrust` of the scenario's vehicle; a plant change leaves the
        propeller as it is); NaN without a scenario."""
        n = self.res["shaft_speed"]
        if self.scenario is None:
            return np.full(n.shape, np.nan)
        from auvtrack.simulation.scenario import vehicle_of

        return propeller_thrust(n, vehicle_of(self.scenario))

    # ----- the path ------------------------------------------------------------------------
    @cached_property
    def _projection(self) -> tuple[np.ndarray, np.ndarray]:
        from auvtrack.guidance.paths import project_track

        return project_track(self.traj.path, self.traj.profile.length, self.res["x_n"],
                             self.res["y_e"])

    @property
    def s_proj(self) -> np.ndarray:
        """Arc length of each true position's projection onto the path [m]
        (:func:`auvtrack.guidance.paths.project_track`)."""
        return self._projection[0]

    @property
    def e_cross(self) -> np.ndarray:
        """Signed cross-track error [m] (> 0 to starboard of the path)."""
        return self._projection[1]

    @cached_property
    def path_cruise(self) -> np.ndarray:
        """The constant-speed samples of the path metrics: the cruise phase in time when
        tracking; the cruise span of arc length (after the acceleration time) when following."""
        prof = self.traj.profile
        if self.following:
            total = prof.length
            a = getattr(prof, "accel_distance", 0.0)
            b = total - getattr(prof, "decel_distance", 0.0)
            return (self.s_proj >= a) & (self.s_proj <= b) & (self.t >= prof.accel_time)
        return prof.phases(self.t) == "cruise"

    @cached_property
    def along(self) -> np.ndarray | None:
        """Along-track error s_proj - s_d(t) [m] (> 0 ahead of the plan); None in path
        following, which has no time constraint."""
        if self.following:
            return None
        return self.s_proj - planned_arc_length(self.traj, self.t)

    @cached_property
    def completed_at(self) -> np.ndarray:
        """Indices of the samples whose projection is within ``COMPLETION_TOLERANCE_M`` of the
        path's end."""
        return np.flatnonzero(self.s_proj >= self.traj.profile.length - COMPLETION_TOLERANCE_M)
