"""Time-parametrised trajectories: a path, a trapezoidal speed profile, and their composition."""

from __future__ import annotations

import math
from dataclasses import dataclass


def _positive(name: str, value: float) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value) \
            or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


@dataclass(frozen=True)
class TrapezoidalSpeedProfile:
    """Speed along the path: accelerate at ``accel`` to ``cruise_speed``, cruise, decelerate to
    rest at the end of ``length`` [m].

    If the path is too short to reach the cruise speed the profile is triangular.

    Examples
    --------
    >>> p = TrapezoidalSpeedProfile(length=30.159, cruise_speed=1.4, accel=0.2)
    >>> round(p.accel_time, 3), round(p.accel_distance, 3)
    (7.0, 4.9)
    >>> s, ds, dds = p.evaluate(p.duration)
    >>> round(s, 3), ds
    (30.159, 0.0)
    """

    length: float
    cruise_speed: float
    accel: float
    decel: float | None = None

    def __post_init__(self) -> None:
        _positive("length", self.length)
        _positive("cruise_speed", self.cruise_speed)
        _positive("accel", self.accel)
        if self.decel is not None:
            _positive("decel", self.decel)

    @property
    def _dec(self) -> float:
        return self.decel if self.decel is not None else self.accel

    @property
    def peak_speed(self) -> float:
        a, d = self.accel, self._dec
        v_tri = math.sqrt(2 * self.length * a * d / (a + d))
        return min(self.cruise_speed, v_tri)

    @property
    def accel_time(self) -> float:
        return self.peak_speed / self.accel

    @property
    def accel_distance(self) -> float:
        return 0.5 * self.peak_speed**2 / self.accel

    @property
    def decel_distance(self) -> float:
        return 0.5 * self.peak_speed**2 / self._dec

    @property
    def cruise_time(self) -> float:
        return (self.length - self.accel_distance - self.decel_distance) / self.peak_speed

    @property
    def duration(self) -> float:
        return self.accel_time + self.cruise_time + self.peak_speed / self._dec

    def phase(self, t: float) -> str:
        """``"accelerate"``, ``"cruise"``, ``"decelerate"`` or ``"rest"``."""
        if t < 0:
            return "rest"
        if t < self.accel_time:
            return "accelerate"
        if t < self.accel_time + self.cruise_time:
            return "cruise"
        if t < self.duration:
            return "decelerate"
        return "rest"

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """Arc length s [m], speed ds/dt [m/s] and acceleration [m/s^2] at time t [s]."""
        a, d, vp = self.accel, self._dec, self.peak_speed
        ta, tc = self.accel_time, self.cruise_time
        if t <= 0:
            return 0.0, 0.0, 0.0
        if t < ta:
            return 0.5 * a * t * t, a * t, a
        if t < ta + tc:
            return self.accel_distance + vp * (t - ta), vp, 0.0
        if t < self.duration:
            tau = t - ta - tc
            return (self.accel_distance + vp * tc + vp * tau - 0.5 * d * tau * tau,
                    vp - d * tau, -d)
        return self.length, 0.0, 0.0


@dataclass(frozen=True)
class CirclePath:
    """A circle in NED of radius ``radius`` [m] about ``centre`` (north, east) [m].

    ``start_angle_deg`` is the bearing of the start point seen from the centre (clockwise from
    north); ``clockwise=True`` is travel with increasing heading (a starboard turn).

    Examples
    --------
    >>> c = CirclePath(radius=4.8, centre=(0.0, 4.8), start_angle_deg=-90.0)
    >>> [round(v, 9) + 0.0 for v in c.point(0.0)[:2]]
    [0.0, 0.0]
    """

    radius: float
    centre: tuple[float, float] = (0.0, 0.0)
    start_angle_deg: float = -90.0
    clockwise: bool = True

    def __post_init__(self) -> None:
        _positive("radius", self.radius)

    @property
    def length(self) -> float:
        return 2.0 * math.pi * self.radius

    @property
    def curvature(self) -> float:
        """Signed curvature [1/m]: positive for a starboard (clockwise) turn."""
        return (1.0 if self.clockwise else -1.0) / self.radius

    def point(self, s: float) -> tuple[float, float, float]:
        """North, east [m] and path heading [rad, unwrapped] at arc length s [m]."""
        sign = 1.0 if self.clockwise else -1.0
        phi = math.radians(self.start_angle_deg) + sign * s / self.radius
        north = self.centre[0] + self.radius * math.cos(phi)
        east = self.centre[1] + self.radius * math.sin(phi)
        heading = phi + sign * 0.5 * math.pi
        return north, east, heading


@dataclass(frozen=True)
class TrajectorySample:
    """Desired motion at one time."""

    north: float
    east: float
    heading: float  # path tangent [rad], unwrapped
    s: float  # arc length [m]
    speed: float  # ds/dt [m/s]
    accel: float  # d2s/dt2 [m/s^2]
    yaw_rate: float  # d heading / dt [rad/s]
    yaw_accel: float  # [rad/s^2]


@dataclass(frozen=True)
class Trajectory:
    """A path flown with a speed profile: p_d(t).

    Examples
    --------
    >>> traj = Trajectory.circle(radius=4.8, centre=(0.0, 4.8), cruise_speed=1.4, accel=0.2)
    >>> round(traj.duration, 2)
    28.54
    """

    path: CirclePath
    profile: TrapezoidalSpeedProfile

    @classmethod
    def circle(cls, radius: float, centre: tuple[float, float], cruise_speed: float, accel: float,
               start_angle_deg: float = -90.0, clockwise: bool = True, laps: int = 1
               ) -> Trajectory:
        if not isinstance(laps, int) or isinstance(laps, bool) or laps < 1:
            raise ValueError(f"laps must be an integer >= 1, got {laps!r}")
        path = CirclePath(radius, tuple(centre), start_angle_deg, clockwise)
        return cls(path, TrapezoidalSpeedProfile(laps * path.length, cruise_speed, accel))

    @property
    def duration(self) -> float:
        return self.profile.duration

    def at(self, t: float) -> TrajectorySample:
        s, ds, dds = self.profile.evaluate(t)
        n, e, h = self.path.point(s)
        k = self.path.curvature
        return TrajectorySample(n, e, h, s, ds, dds, k * ds, k * dds)

    def position(self, t: float) -> tuple[float, float]:
        smp = self.at(t)
        return smp.north, smp.east
