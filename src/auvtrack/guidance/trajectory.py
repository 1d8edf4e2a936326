"""Time-parametrised trajectories: a path, a trapezoidal speed profile, and their composition."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import cached_property
from typing import NamedTuple

import numpy as np

from auvtrack._jit import jit
from auvtrack._layout import layout
from auvtrack.guidance.paths import _NO_TABLE, POINT, PathForm, PathRecord, path_at, path_kernel

# a sample of a speed profile (what profile_kernel writes, and the columns of a profile table):
# arc length [m], speed ds/dt [m/s], acceleration d2s/dt2 [m/s^2]
PROFILE = layout("ProfileSample", "s speed accel", units="m m/s m/s^2")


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


# the desired motion at one time as the kernels write it (TrajectorySample's fields in order)
TRAJ = layout("TrajectorySample", tuple(f.name for f in fields(TrajectorySample)))


class ProfileRecord(NamedTuple):
    """A speed profile as the kernels read it: a trapezoid (``timed`` false; accel ``a``,
    decel ``d``, peak speed ``vp``, accel and cruise times, duration, accel distance, length)
    or a table ``table`` (m, 3) of s, ds/dt, d2s/dt2 (``PROFILE`` columns) every ``dt`` [s]
    (``timed`` true)."""

    timed: bool
    a: float
    d: float
    vp: float
    ta: float
    tc: float
    dur: float
    accd: float
    length: float
    dt: float
    table: np.ndarray


class TrajectoryRecord(NamedTuple):
    path: PathRecord
    profile: ProfileRecord




@jit
def profile_kernel(t, pr, out):
    """s [m], ds/dt [m/s], d2s/dt2 [m/s^2] of profile record ``pr`` at ``t`` into ``out``
    (``PROFILE``)."""
    S, SPEED, ACCEL = PROFILE.s, PROFILE.speed, PROFILE.accel
    if pr.timed:
        tab = pr.table
        n = tab.shape[0]
        if t <= 0.0:
            out[S], out[SPEED], out[ACCEL] = tab[0, S], 0.0, 0.0
            return
        if t >= pr.dt * (n - 1):
            out[S], out[SPEED], out[ACCEL] = tab[n - 1, S], 0.0, 0.0
            return
        x = t / pr.dt
        i = min(int(x), n - 2)
        f = x - i
        out[S] = tab[i, S] + f * (tab[i + 1, S] - tab[i, S])
        out[SPEED] = tab[i, SPEED] + f * (tab[i + 1, SPEED] - tab[i, SPEED])
        out[ACCEL] = tab[i, ACCEL] + f * (tab[i + 1, ACCEL] - tab[i, ACCEL])
        return
    a, d, vp = pr.a, pr.d, pr.vp
    ta, tc = pr.ta, pr.tc
    if t <= 0:
        s, ds, dds = 0.0, 0.0, 0.0
    elif t < ta:
        s, ds, dds = 0.5 * a * t * t, a * t, a
    elif t < ta + tc:
        s, ds, dds = pr.accd + vp * (t - ta), vp, 0.0
    elif t < pr.dur:
        tau = t - ta - tc
        s = pr.accd + vp * tc + vp * tau - 0.5 * d * tau * tau
        ds = vp - d * tau
        dds = -d
    else:
        s, ds, dds = pr.length, 0.0, 0.0
    out[S] = s
    out[SPEED] = ds
    out[ACCEL] = dds


# The trajectory's sample writes the profile's sample into its s..accel slots and the path's
# point over its first four (curvature in the slot of s, read before s is written there).
if TRAJ._fields[TRAJ.s:TRAJ.accel + 1] != PROFILE._fields \
        or TRAJ._fields[:POINT.curvature] != POINT._fields[:POINT.curvature] \
        or POINT.curvature != TRAJ.s:  # pragma: no cover - a layout edit that breaks the reuse
    raise ImportError("the TRAJ, PROFILE and POINT layouts no longer line up")


@jit
def trajectory_kernel(t, tr, out):
    """north, east, heading, s, speed, accel, yaw_rate, yaw_accel at ``t`` into ``out``
    (``TRAJ``)."""
    profile_kernel(t, tr.profile, out[TRAJ.s:TRAJ.accel + 1])
    s, ds, dds = out[TRAJ.s], out[TRAJ.speed], out[TRAJ.accel]
    path_kernel(s, tr.path, out)
    k = out[POINT.curvature]
    out[TRAJ.s] = s
    out[TRAJ.speed] = ds
    out[TRAJ.accel] = dds
    out[TRAJ.yaw_rate] = k * ds
    out[TRAJ.yaw_accel] = k * dds


@jit
def trajectory_many(times, tr, out):
    """:func:`trajectory_kernel` at every time of ``times`` into the rows of ``out``
    (n, ``TRAJ``)."""
    for k in range(times.shape[0]):
        trajectory_kernel(times[k], tr, out[k])


def _profile_at(profile, t: float) -> tuple[float, float, float]:
    out = np.empty(len(PROFILE))
    profile_kernel(float(t), profile.record, out)
    return tuple(float(out[c]) for c in PROFILE)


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
        # 2 L a d / (a + d), written so that a tiny accel cannot underflow it to zero
        v_tri = math.sqrt(2 * self.length / (1.0 / a + 1.0 / d))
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

    def phases(self, times) -> np.ndarray:
        """:meth:`phase` at every time of ``times`` (an array of str)."""
        t = np.asarray(times, dtype=float)
        ta = self.accel_time
        return np.select([t < 0, t < ta, t < ta + self.cruise_time, t < self.duration],
                         ["rest", "accelerate", "cruise", "decelerate"], "rest")

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """Arc length s [m], speed ds/dt [m/s] and acceleration [m/s^2] at time t [s]."""
        return _profile_at(self, t)

    @cached_property
    def record(self) -> ProfileRecord:
        """The kernels' typed record of this profile."""
        return ProfileRecord(timed=False, a=float(self.accel), d=float(self._dec),
                             vp=float(self.peak_speed), ta=float(self.accel_time),
                             tc=float(self.cruise_time), dur=float(self.duration),
                             accd=float(self.accel_distance), length=float(self.length), dt=0.0,
                             table=np.zeros((2, len(PROFILE))))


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

    closed = True

    def curvature(self, s: float = 0.0) -> float:
        """Signed curvature [1/m] (the same at every ``s``): positive for a starboard
        (clockwise) turn."""
        return (1.0 if self.clockwise else -1.0) / self.radius

    def point(self, s: float) -> tuple[float, float, float]:
        """North, east [m] and path heading [rad, unwrapped] at arc length s [m]."""
        north, east, heading, _ = path_at(self, s)
        return north, east, heading

    @cached_property
    def record(self) -> PathRecord:
        """The kernels' typed record of this path."""
        north, east = self.centre
        return PathRecord(form=int(PathForm.CIRCLE), phi0=math.radians(self.start_angle_deg),
                          sign=1.0 if self.clockwise else -1.0, radius=float(self.radius),
                          cn=float(north), ce=float(east), curvature=self.curvature(0.0),
                          length=self.length, closed=True, lap_heading=0.0, ds=0.0,
                          table=_NO_TABLE)


@dataclass(frozen=True, eq=False)
class TimedProfile:
    """Arc length as a function of time read from data (a path given with times): s(t), its
    rate and acceleration sampled every ``dt`` [s] from t = 0 and interpolated linearly.

    ``phase`` calls "cruise" the span from the first to the last time the speed is within 2 %
    of its largest value (``accel_time`` and ``cruise_time`` delimit it).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 11)
    >>> p = TimedProfile.from_samples(t, 1.5 * t, np.full(11, 1.5), np.zeros(11))
    >>> p.evaluate(4.5), p.duration, p.phase(5.0)
    ((6.75, 1.5, 0.0), 10.0, 'cruise')
    """

    dt: float
    table: np.ndarray  # (n, PROFILE): s [m], ds/dt [m/s], d2s/dt2 [m/s^2] at t_j = j dt

    @classmethod
    def from_samples(cls, t, s, speed, accel) -> TimedProfile:
        """From samples at equally spaced times ``t`` starting at 0."""
        t = np.asarray(t, dtype=float)
        dt = float(t[1] - t[0])
        table = np.empty((np.shape(s)[0], len(PROFILE)))
        table[:, PROFILE.s], table[:, PROFILE.speed], table[:, PROFILE.accel] = s, speed, accel
        return cls(dt, table)

    @property
    def length(self) -> float:
        return float(self.table[-1, PROFILE.s])

    @property
    def duration(self) -> float:
        return self.dt * (self.table.shape[0] - 1)

    @property
    def peak_speed(self) -> float:
        return float(np.max(self.table[:, PROFILE.speed]))

    def _cruise_span(self) -> tuple[float, float]:
        v = self.table[:, PROFILE.speed]
        fast = np.flatnonzero(v >= 0.98 * self.peak_speed)
        return float(fast[0] * self.dt), float(fast[-1] * self.dt)

    @property
    def accel_time(self) -> float:
        return self._cruise_span()[0]

    @property
    def cruise_time(self) -> float:
        a, b = self._cruise_span()
        return b - a

    def phase(self, t: float) -> str:
        """``"accelerate"``, ``"cruise"``, ``"decelerate"`` or ``"rest"`` (see the class)."""
        if t < 0 or t > self.duration:
            return "rest"
        a, b = self._cruise_span()
        if t < a:
            return "accelerate"
        if t <= b:
            return "cruise"
        return "decelerate"

    def phases(self, times) -> np.ndarray:
        """:meth:`phase` at every time of ``times`` (an array of str)."""
        t = np.asarray(times, dtype=float)
        a, b = self._cruise_span()
        return np.select([(t < 0) | (t > self.duration), t < a, t <= b],
                         ["rest", "accelerate", "cruise"], "decelerate")

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """Arc length s [m], speed [m/s] and acceleration [m/s^2] at time t [s]; at rest at
        the ends outside the data's span."""
        return _profile_at(self, t)

    @cached_property
    def record(self) -> ProfileRecord:
        """The kernels' typed record of this profile."""
        return ProfileRecord(timed=True, a=0.0, d=0.0, vp=self.peak_speed, ta=self.accel_time,
                             tc=self.cruise_time, dur=self.duration, accd=0.0, length=self.length,
                             dt=float(self.dt),
                             table=np.ascontiguousarray(self.table, dtype=np.float64))


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A path flown with a speed profile: p_d(t).

    ``path`` is a :class:`CirclePath` or any path of :mod:`auvtrack.guidance.paths`;
    ``profile`` a :class:`TrapezoidalSpeedProfile` along ``laps`` x ``path.length`` (laps only
    for closed paths) or a :class:`TimedProfile` read from data.

    Examples
    --------
    >>> traj = Trajectory.circle(radius=4.8, centre=(0.0, 4.8), cruise_speed=1.4, accel=0.2)
    >>> round(traj.duration, 2)
    28.54
    """

    path: object
    profile: TrapezoidalSpeedProfile | TimedProfile

    @classmethod
    def circle(cls, radius: float, centre: tuple[float, float], cruise_speed: float, accel: float,
               start_angle_deg: float = -90.0, clockwise: bool = True, laps: int = 1
               ) -> Trajectory:
        if not isinstance(laps, int) or isinstance(laps, bool) or laps < 1:
            raise ValueError(f"laps must be an integer >= 1, got {laps!r}")
        path = CirclePath(radius, tuple(centre), start_angle_deg, clockwise)
        return cls(path, TrapezoidalSpeedProfile(laps * path.length, cruise_speed, accel))

    @classmethod
    def along(cls, path, cruise_speed: float, accel: float, laps: int = 1) -> Trajectory:
        """``path`` flown from rest to rest with a trapezoidal profile; ``laps`` > 1 only for a
        closed path.

        Examples
        --------
        >>> from auvtrack.guidance.paths import LinePath
        >>> traj = Trajectory.along(LinePath((0.0, 0.0), 0.0, 30.0), 1.4, 0.2)
        >>> round(traj.duration, 3), traj.at(traj.duration).north
        (28.429, 30.0)
        """
        if not isinstance(laps, int) or isinstance(laps, bool) or laps < 1:
            raise ValueError(f"laps must be an integer >= 1, got {laps!r}")
        if laps > 1 and not path.closed:
            raise ValueError(f"laps={laps}: only a closed path can be flown more than once")
        return cls(path, TrapezoidalSpeedProfile(laps * path.length, cruise_speed, accel))

    @classmethod
    def timed(cls, points, times, dt: float = 0.01) -> Trajectory:
        """A path given as points (north, east) [m] at ``times`` [s], flown as given: the path
        is the spline through the points (:class:`auvtrack.guidance.paths.PointsPath`), the
        profile the points' arc lengths against their times, interpolated monotonically
        (:class:`scipy.interpolate.PchipInterpolator`: no backing up between points) and
        sampled every ``dt`` [s] (:class:`TimedProfile`), time shifted to start at 0.

        Examples
        --------
        >>> traj = Trajectory.timed([(0.0, 0.0), (5.0, 0.0), (10.0, 0.0), (15.0, 0.0)],
        ...                         [0.0, 5.0, 10.0, 15.0])
        >>> [round(v, 9) + 0.0 for v in traj.profile.evaluate(7.5)]
        [7.5, 1.0, 0.0]
        """
        from scipy.interpolate import PchipInterpolator

        from auvtrack.guidance.paths import PointsPath

        tt = np.asarray(times, dtype=float)
        pts = np.asarray(points, dtype=float)
        if tt.ndim != 1 or tt.shape[0] != pts.shape[0] or tt.shape[0] < 2 \
                or not np.all(np.diff(tt) > 0):
            raise ValueError("times must increase strictly, one per point")
        path = PointsPath(tuple(map(tuple, pts)))
        prof = PchipInterpolator(tt - tt[0], path.arc_length_of_points)
        n = max(2, int(math.ceil((tt[-1] - tt[0]) / dt)) + 1)
        grid = np.linspace(0.0, tt[-1] - tt[0], n)
        s = np.minimum(prof(grid), path.length)
        return cls(path, TimedProfile.from_samples(grid, s, prof(grid, 1), prof(grid, 2)))

    @property
    def duration(self) -> float:
        return self.profile.duration

    @cached_property
    def record(self) -> TrajectoryRecord:
        """The kernels' typed record: the path's and the profile's (a path or profile without a
        ``record`` cannot be flown by the kernels, and this says so)."""
        for what, obj in (("path", self.path), ("speed profile", self.profile)):
            if not hasattr(obj, "record"):
                raise TypeError(f"{what} {type(obj).__name__} has no kernel record; give it a "
                                f"`record` (auvtrack.guidance.trajectory.PathRecord / "
                                f"ProfileRecord) to fly it")
        return TrajectoryRecord(path=self.path.record, profile=self.profile.record)

    def at(self, t: float) -> TrajectorySample:
        """The desired motion at time ``t`` [s]."""
        out = np.empty(len(TRAJ))
        trajectory_kernel(float(t), self.record, out)
        return TrajectorySample(**{f: float(out[c]) for f, c in TRAJ._asdict().items()})

    def sample(self, times) -> np.ndarray:
        """The desired motion at every time of ``times``: (n, 8) rows of north, east, heading,
        s, speed, accel, yaw_rate, yaw_accel (``TRAJ``: the fields of :class:`TrajectorySample`).

        Examples
        --------
        >>> traj = Trajectory.circle(4.8, (0.0, 4.8), 1.4, 0.2)
        >>> rows = traj.sample([0.0, traj.duration])
        >>> rows.shape, [round(float(v), 9) + 0.0 for v in rows[0, :2]]
        ((2, 8), [0.0, 0.0])
        """
        t = np.ascontiguousarray(times, dtype=np.float64).reshape(-1)
        out = np.empty((t.shape[0], len(TRAJ)))
        trajectory_many(t, self.record, out)
        return out

    def position(self, t: float) -> tuple[float, float]:
        smp = self.at(t)
        return smp.north, smp.east
