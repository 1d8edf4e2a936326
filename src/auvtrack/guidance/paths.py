"""Paths in the horizontal plane (NED): lines, waypoints with fillets, lawnmowers, figure-eights
and paths read from data, all flown through one arc-length table.

Every path exposes ``length`` [m] (one lap for a closed path), ``closed``, ``point(s)`` ->
(north [m], east [m], heading [rad, unwrapped]) and ``curvature(s)`` [1/m, > 0 turning to
starboard], at the arc length ``s`` [m] from the start (beyond one lap for closed paths).

How a path is evaluated
-----------------------
Apart from the circle (:class:`auvtrack.guidance.trajectory.CirclePath`, closed form), a path
is sampled once, at construction, at equally spaced arc lengths s_i = i ds (``ds`` <= 5 cm):
north, east, unwrapped heading and curvature, each from the exact geometry (lines and arcs in
closed form; the lemniscate and the spline through data points on a fine parameter grid,
re-parametrised by arc length). ``point`` and ``curvature`` interpolate linearly in that table,
through one kernel (:func:`path_kernel`) that the compiled loop
calls too. The
interpolation error is below k ds^2 / 8 in position (8e-5 m on a 4 m radius) and zero in
heading on lines and arcs. A closed path adds its heading change per lap (2 pi n) for each lap.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from auvtrack._jit import jit
from auvtrack._layout import layout

TABLE_SPACING_M = 0.05  # target arc-length spacing of the path tables [m]
MAX_TABLE_ROWS = 400_000


def _finite(name: str, value) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def _positive(name: str, value) -> float:
    v = _finite(name, value)
    if v <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


# a point of a path: what path_kernel writes, and the columns of a path's table
POINT = layout("PathPoint", "north east heading curvature", units="m m rad 1/m")


class PathForm(IntEnum):
    """How :func:`path_kernel` evaluates a :class:`PathRecord` (its ``form``): ``CIRCLE`` in
    closed form from the centre, radius and start angle, ``TABLE`` by linear interpolation in
    the record's table (every path of this module).

    Examples
    --------
    >>> LinePath((0.0, 0.0), 0.0, 10.0).record.form == PathForm.TABLE
    True
    """

    CIRCLE = 0
    TABLE = 1


class PathRecord(NamedTuple):
    """A path as the kernels read it: its ``form`` (a :class:`PathForm` code), the circle's
    parameters (``PathForm.CIRCLE``) or a table (n, 4) of north, east, heading, curvature at
    s_i = i ``ds`` (``PathForm.TABLE``).

    Examples
    --------
    >>> rec = LinePath((0.0, 0.0), 0.0, 10.0).record
    >>> PathForm(rec.form).name, rec.length, path_at(LinePath((0.0, 0.0), 0.0, 10.0), 2.5)[0]
    ('TABLE', 10.0, 2.5)
    """

    form: int
    phi0: float
    sign: float
    radius: float
    cn: float
    ce: float
    curvature: float
    length: float
    closed: bool
    lap_heading: float
    ds: float
    table: np.ndarray


_NO_TABLE = np.zeros((2, len(POINT)))


@jit
def path_kernel(s, pa, out):
    """North, east, heading (unwrapped), curvature of path record ``pa`` at arc length ``s``
    into ``out`` (``POINT``): the circle in closed form, a table by linear interpolation (a
    closed path adds its heading change per lap for each lap)."""
    if pa.form == PathForm.CIRCLE:
        sign = pa.sign
        phi = pa.phi0 + sign * s / pa.radius
        out[POINT.north] = pa.cn + pa.radius * math.cos(phi)
        out[POINT.east] = pa.ce + pa.radius * math.sin(phi)
        out[POINT.heading] = phi + sign * 0.5 * math.pi
        out[POINT.curvature] = pa.curvature
        return
    tab = pa.table
    length = pa.length
    n = tab.shape[0]
    q = 0.0
    if pa.closed:
        q = math.floor(s / length)
        s = s - q * length
    s = min(max(s, 0.0), length)
    x = s / pa.ds
    i = min(int(x), n - 2)
    f = x - i
    nn, ee, hh, kk = POINT.north, POINT.east, POINT.heading, POINT.curvature
    out[nn] = tab[i, nn] + f * (tab[i + 1, nn] - tab[i, nn])
    out[ee] = tab[i, ee] + f * (tab[i + 1, ee] - tab[i, ee])
    out[hh] = tab[i, hh] + f * (tab[i + 1, hh] - tab[i, hh]) + q * pa.lap_heading
    out[kk] = tab[i, kk] + f * (tab[i + 1, kk] - tab[i, kk])


def path_at(path, s: float) -> tuple[float, float, float, float]:
    """(north, east, heading, curvature) of ``path`` (any path with a ``record``) at ``s``.

    Examples
    --------
    >>> path_at(LinePath((0.0, 0.0), 90.0, 10.0), 4.0)[1]
    4.0
    """
    out = np.empty(len(POINT))
    path_kernel(float(s), path.record, out)
    return tuple(float(out[c]) for c in POINT)


@dataclass(frozen=True, eq=False)
class _TablePath:
    """Common part of the tabulated paths: the table and its evaluation."""

    ds: float = field(init=False, repr=False, default=0.0)
    table: np.ndarray = field(init=False, repr=False, default=None)  # type: ignore[assignment]
    lap_heading: float = field(init=False, repr=False, default=0.0)

    closed = False

    @property
    def length(self) -> float:
        """Path length [m] (one lap for a closed path)."""
        return self.ds * (self.table.shape[0] - 1)

    def point(self, s: float) -> tuple[float, float, float]:
        """North, east [m] and path heading [rad, unwrapped] at arc length ``s`` [m]."""
        return path_at(self, s)[:3]

    def curvature(self, s: float = 0.0) -> float:
        """Signed curvature [1/m] at arc length ``s`` (> 0: turning to starboard)."""
        return path_at(self, s)[POINT.curvature]

    @property
    def record(self) -> PathRecord:
        """The kernels' typed record of this path (the table, interpolated linearly)."""
        rec = self.__dict__.get("_record")
        if rec is None:
            rec = PathRecord(form=int(PathForm.TABLE), phi0=0.0, sign=1.0, radius=0.0, cn=0.0, ce=0.0,
                             curvature=0.0, length=self.length, closed=bool(self.closed),
                             lap_heading=float(self.lap_heading), ds=float(self.ds),
                             table=self.table)
            self.__dict__["_record"] = rec
        return rec

    def _set_table(self, length: float, fn) -> None:
        """Sample ``fn(s_array) -> (north, east, heading, curvature)`` on the table grid."""
        n = max(2, int(math.ceil(length / TABLE_SPACING_M)) + 1)
        if n > MAX_TABLE_ROWS:
            raise ValueError(f"the path is {length:.4g} m long; at most "
                             f"{(MAX_TABLE_ROWS - 1) * TABLE_SPACING_M:.4g} m are supported")
        s = np.linspace(0.0, length, n)
        north, east, heading, curv = fn(s)
        tab = np.empty((n, len(POINT)))
        tab[:, POINT.north], tab[:, POINT.east] = north, east
        tab[:, POINT.heading], tab[:, POINT.curvature] = np.unwrap(heading), curv
        if not np.all(np.isfinite(tab)):
            raise ValueError("the path geometry gives non-finite points")
        object.__setattr__(self, "ds", float(length / (n - 1)))
        object.__setattr__(self, "table", tab)
        if self.closed:
            object.__setattr__(self, "lap_heading", float(
                2.0 * math.pi * round((tab[-1, POINT.heading] - tab[0, POINT.heading])
                                      / (2.0 * math.pi))))


# ----- line and arc pieces -------------------------------------------------------------------------
def _pieces_eval(pieces: list[tuple[float, float, float, float, float, float]], s: np.ndarray):
    """Evaluate a chain of pieces (s0, length, north0, east0, heading0, curvature) at ``s``."""
    s0 = np.array([p[0] for p in pieces])
    idx = np.clip(np.searchsorted(s0, s, side="right") - 1, 0, len(pieces) - 1)
    north, east = np.empty_like(s), np.empty_like(s)
    heading, curv = np.empty_like(s), np.empty_like(s)
    for j, (a, _, n0, e0, h0, k) in enumerate(pieces):
        m = idx == j
        u = s[m] - a
        h = h0 + k * u
        if k == 0.0:
            north[m] = n0 + u * math.cos(h0)
            east[m] = e0 + u * math.sin(h0)
        else:
            north[m] = n0 + (np.sin(h) - math.sin(h0)) / k
            east[m] = e0 - (np.cos(h) - math.cos(h0)) / k
        heading[m] = h
        curv[m] = k
    return north, east, heading, curv


class _Chain:
    """Builds a G1 chain of straight and circular pieces."""

    def __init__(self, north: float, east: float, heading: float) -> None:
        self.n, self.e, self.h, self.s = north, east, heading, 0.0
        self.pieces: list[tuple[float, float, float, float, float, float]] = []

    def straight(self, length: float) -> None:
        if length <= 1e-12:
            return
        self.pieces.append((self.s, length, self.n, self.e, self.h, 0.0))
        self.n += length * math.cos(self.h)
        self.e += length * math.sin(self.h)
        self.s += length

    def arc(self, radius: float, angle: float) -> None:
        """Turn by ``angle`` [rad] (> 0 starboard) on a circle of ``radius`` [m]."""
        if abs(angle) <= 1e-12:
            return
        k = math.copysign(1.0 / radius, angle)
        length = radius * abs(angle)
        self.pieces.append((self.s, length, self.n, self.e, self.h, k))
        h1 = self.h + angle
        self.n += (math.sin(h1) - math.sin(self.h)) / k
        self.e -= (math.cos(h1) - math.cos(self.h)) / k
        self.h = h1
        self.s += length


@dataclass(frozen=True, eq=False)
class LinePath(_TablePath):
    """A straight line from ``start`` (north, east) [m] on ``heading_deg`` for ``length_m``.

    Examples
    --------
    >>> p = LinePath((0.0, 0.0), 90.0, 50.0)
    >>> [round(v, 9) + 0.0 for v in p.point(10.0)], p.curvature(10.0), p.closed
    ([0.0, 10.0, 1.570796327], 0.0, False)
    """

    start: tuple[float, float] = (0.0, 0.0)
    heading_deg: float = 0.0
    length_m: float = 50.0

    def __post_init__(self) -> None:
        n0, e0 = (_finite("line start", v) for v in self.start)
        h = math.radians(_finite("line heading_deg", self.heading_deg))
        c = _Chain(n0, e0, h)
        c.straight(_positive("line length_m", self.length_m))
        self._set_table(c.s, lambda s: _pieces_eval(c.pieces, s))


def _fillet_chain(points: Sequence[tuple[float, float]], radius: float) -> _Chain:
    """Straight legs between ``points`` (north, east) [m] joined by circular fillets of
    ``radius`` [m] tangent to both legs; raises ValueError if two fillets overlap on a leg."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
        raise ValueError(f"waypoints must be at least two [north, east] pairs, got {points!r}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("waypoints must be finite numbers")
    legs = np.diff(pts, axis=0)
    lens = np.hypot(legs[:, 0], legs[:, 1])
    if np.any(lens <= 1e-9):
        i = int(np.flatnonzero(lens <= 1e-9)[0])
        raise ValueError(f"waypoints {i} and {i + 1} coincide at {pts[i].tolist()}")
    heads = np.arctan2(legs[:, 1], legs[:, 0])
    turns = [math.remainder(heads[i + 1] - heads[i], 2.0 * math.pi) for i in range(len(heads) - 1)]
    for i, a in enumerate(turns):
        if abs(abs(a) - math.pi) < 1e-9:
            raise ValueError(f"waypoint {i + 1} reverses the path (a 180 deg turn cannot be "
                             "filleted)")
    tan_d = [radius * math.tan(abs(a) / 2.0) for a in turns]  # fillet's tangent distance
    for i in range(len(lens)):
        need = (tan_d[i - 1] if i > 0 else 0.0) + (tan_d[i] if i < len(tan_d) else 0.0)
        if need > lens[i] + 1e-9:
            raise ValueError(f"trajectory.fillet_radius_m={radius:g}: the fillets at the ends of "
                             f"the leg from waypoint {i} to {i + 1} need {need:.3g} m of it, the "
                             f"leg is {lens[i]:.3g} m long")
    c = _Chain(pts[0, 0], pts[0, 1], heads[0])
    for i in range(len(lens)):
        before = tan_d[i - 1] if i > 0 else 0.0
        after = tan_d[i] if i < len(tan_d) else 0.0
        c.straight(lens[i] - before - after)
        if i < len(turns):
            c.arc(radius, turns[i])
    return c


@dataclass(frozen=True, eq=False)
class WaypointPath(_TablePath):
    """Waypoints (north, east) [m] joined by straight legs and circular fillets of
    ``fillet_radius_m`` tangent to both legs (the path cuts each corner; it passes through the
    first and the last waypoint).

    Examples
    --------
    >>> p = WaypointPath(((0.0, 0.0), (20.0, 0.0), (20.0, 20.0)), 5.0)
    >>> round(p.length, 4) == round(2 * 15.0 + 0.5 * math.pi * 5.0, 4)
    True
    >>> round(p.curvature(17.0), 6)
    0.2
    """

    waypoints: tuple[tuple[float, float], ...] = ((0.0, 0.0), (50.0, 0.0))
    fillet_radius_m: float = 5.0

    def __post_init__(self) -> None:
        r = _positive("trajectory.fillet_radius_m", self.fillet_radius_m)
        c = _fillet_chain(self.waypoints, r)
        self._set_table(c.s, lambda s: _pieces_eval(c.pieces, s))

    @property
    def turn_radii(self) -> list[float]:
        """Radii [m] of the fillets (one per interior waypoint)."""
        return [self.fillet_radius_m] * (len(self.waypoints) - 2)


@dataclass(frozen=True, eq=False)
class LawnmowerPath(_TablePath):
    """A lawnmower (boustrophedon) survey: ``lanes`` parallel lanes of ``lane_length_m``,
    ``lane_spacing_m`` apart, the first from ``start`` (north, east) [m] on ``heading_deg``,
    joined by turns of ``turn_radius_m`` (two quarter circles and a straight between them when
    the spacing exceeds the turn's diameter); ``first_turn`` is "starboard" or "port".

    Examples
    --------
    >>> p = LawnmowerPath((0.0, 0.0), 0.0, lanes=2, lane_spacing_m=10.0, lane_length_m=30.0,
    ...                   turn_radius_m=5.0)
    >>> round(p.length, 6) == round(60.0 + math.pi * 5.0, 6)
    True
    >>> [round(v, 6) + 0.0 for v in p.point(p.length)[:2]]
    [0.0, 10.0]
    """

    start: tuple[float, float] = (0.0, 0.0)
    heading_deg: float = 0.0
    lanes: int = 4
    lane_spacing_m: float = 10.0
    lane_length_m: float = 40.0
    turn_radius_m: float = 5.0
    first_turn: str = "starboard"

    def __post_init__(self) -> None:
        n0, e0 = (_finite("lawnmower start", v) for v in self.start)
        if not isinstance(self.lanes, int) or isinstance(self.lanes, bool) or self.lanes < 1:
            raise ValueError(f"trajectory.lanes must be an integer >= 1, got {self.lanes!r}")
        spacing = _positive("trajectory.lane_spacing_m", self.lane_spacing_m)
        lane = _positive("trajectory.lane_length_m", self.lane_length_m)
        r = _positive("trajectory.turn_radius_m", self.turn_radius_m)
        if self.first_turn not in ("starboard", "port"):
            raise ValueError(f"trajectory.first_turn must be 'starboard' or 'port', got "
                             f"{self.first_turn!r}")
        if spacing < 2.0 * r - 1e-9:
            raise ValueError(f"trajectory.lane_spacing_m={spacing:g} is below the turn's diameter "
                             f"2 x turn_radius_m = {2 * r:g} m")
        c = _Chain(n0, e0, math.radians(_finite("trajectory.heading_deg", self.heading_deg)))
        side = 1.0 if self.first_turn == "starboard" else -1.0
        for i in range(self.lanes):
            c.straight(lane)
            if i < self.lanes - 1:
                c.arc(r, side * 0.5 * math.pi)
                c.straight(spacing - 2.0 * r)
                c.arc(r, side * 0.5 * math.pi)
                side = -side
        self._set_table(c.s, lambda s: _pieces_eval(c.pieces, s))

    @property
    def turn_radii(self) -> list[float]:
        return [self.turn_radius_m] * (2 * (self.lanes - 1))


# ----- smooth curves ---------------------------------------------------------------------------
def _by_arc_length(north: np.ndarray, east: np.ndarray, dn: np.ndarray, de: np.ndarray,
                   ddn: np.ndarray, dde: np.ndarray):
    """Arc length along a finely sampled parametric curve and a function sampling north, east,
    heading and curvature at given arc lengths (linear in the fine grid)."""
    speed = np.hypot(dn, de)
    seg = np.hypot(np.diff(north), np.diff(east))
    s_fine = np.concatenate([[0.0], np.cumsum(seg)])
    heading = np.unwrap(np.arctan2(de, dn))
    curv = (dn * dde - de * ddn) / np.maximum(speed, 1e-300) ** 3

    def fn(s):
        return (np.interp(s, s_fine, north), np.interp(s, s_fine, east),
                np.interp(s, s_fine, heading), np.interp(s, s_fine, curv))

    return float(s_fine[-1]), fn


@dataclass(frozen=True, eq=False)
class FigureEightPath(_TablePath):
    """A figure-eight: the lemniscate of Bernoulli r^2 = a^2 cos(2 theta), ``size_m`` = 2a tip
    to tip along its axis ``heading_deg``, centred at ``centre`` (north, east) [m]. It starts
    at the centre (the crossing), 45 deg off the axis, into the lobe ahead of it along the
    axis, which it flies turning to ``first_turn`` ("starboard" or "port"). Its curvature is
    3 r / a^2: zero at the crossing, largest (3/a) at the tips. Closed: one lap is the eight.

    Examples
    --------
    >>> p = FigureEightPath((0.0, 0.0), 40.0)
    >>> round(max(abs(p.curvature(s)) for s in np.linspace(0, p.length, 2001)), 4)
    0.15
    >>> round(p.length, 2)  # 5.2441 a, the lemniscate's perimeter
    104.88
    """

    centre: tuple[float, float] = (0.0, 0.0)
    size_m: float = 40.0
    heading_deg: float = 0.0
    first_turn: str = "starboard"

    closed = True

    def __post_init__(self) -> None:
        cn, ce = (_finite("figure-eight centre", v) for v in self.centre)
        a = 0.5 * _positive("trajectory.size_m", self.size_m)
        if self.first_turn not in ("starboard", "port"):
            raise ValueError(f"trajectory.first_turn must be 'starboard' or 'port', got "
                             f"{self.first_turn!r}")
        ax = math.radians(_finite("trajectory.heading_deg", self.heading_deg))
        # parameter t from 0 at the crossing; x along the axis, y across
        t = np.linspace(0.0, 2.0 * math.pi, 200_001)
        st, ct = np.sin(t), np.cos(t)
        x = a * st / (1.0 + ct * ct)
        y = a * st * ct / (1.0 + ct * ct)
        h = t[1] - t[0]
        dx, dy = np.gradient(x, h, edge_order=2), np.gradient(y, h, edge_order=2)
        ddx, ddy = np.gradient(dx, h, edge_order=2), np.gradient(dy, h, edge_order=2)
        # with y to starboard of the axis, this lobe turns to port: mirror it for starboard
        if self.first_turn == "starboard":
            y, dy, ddy = -y, -dy, -ddy
        c, s = math.cos(ax), math.sin(ax)
        north = cn + c * x - s * y
        east = ce + s * x + c * y
        dn, de = c * dx - s * dy, s * dx + c * dy
        ddn, dde = c * ddx - s * ddy, s * ddx + c * ddy
        length, fn = _by_arc_length(north, east, dn, de, ddn, dde)
        self._set_table(length, fn)


@dataclass(frozen=True, eq=False)
class SpiralPath(_TablePath):
    """An Archimedean spiral about ``centre`` (north, east) [m]: the distance from the centre
    changes linearly with the angle turned, r = r0 + b theta, from ``start_radius_m`` r0 to
    ``end_radius_m`` over ``turns`` turns (b = (r1 - r0) / (2 pi turns) [m/rad]; inward if the
    end radius is the smaller), starting at the bearing ``start_angle_deg`` from the centre and
    turning ``clockwise`` (to starboard) or not. Its curvature at distance r from the centre is
    (r^2 + 2 b^2) / (r^2 + b^2)^(3/2), largest at the inner end (:meth:`tightest_radius`).
    Open; equal radii give a circle flown ``turns`` times.

    Examples
    --------
    >>> p = SpiralPath((0.0, 0.0), 20.0, 10.0, 2.0)
    >>> [round(v, 6) + 0.0 for v in p.point(0.0)[:2] + p.point(p.length)[:2]]
    [20.0, 0.0, 10.0, 0.0]
    >>> round(p.length, 4), round(SpiralPath.tightest_radius(20.0, 10.0, 2.0), 3)
    (188.7711, 9.969)
    """

    centre: tuple[float, float] = (0.0, 0.0)
    start_radius_m: float = 20.0
    end_radius_m: float = 10.0
    turns: float = 2.0
    start_angle_deg: float = 0.0
    clockwise: bool = True

    def __post_init__(self) -> None:
        cn, ce = (_finite("spiral centre", v) for v in self.centre)
        r0 = _positive("trajectory.start_radius_m", self.start_radius_m)
        r1 = _positive("trajectory.end_radius_m", self.end_radius_m)
        turns = _positive("trajectory.turns", self.turns)
        if not isinstance(self.clockwise, bool):
            raise ValueError(f"trajectory.clockwise must be true or false, got {self.clockwise!r}")
        phi0 = math.radians(_finite("trajectory.start_angle_deg", self.start_angle_deg))
        sign = 1.0 if self.clockwise else -1.0
        span = 2.0 * math.pi * turns
        b = (r1 - r0) / span
        # the parameter theta, the angle turned; the bearing from the centre is phi0 + sign theta
        n = int(min(max(20_001, math.ceil(span * max(r0, r1) / 0.01) + 1), MAX_TABLE_ROWS))
        theta = np.linspace(0.0, span, n)
        r = r0 + b * theta
        u = phi0 + sign * theta
        cu, su = np.cos(u), np.sin(u)
        north, east = cn + r * cu, ce + r * su
        dn, de = b * cu - sign * r * su, b * su + sign * r * cu
        ddn, dde = -2.0 * sign * b * su - r * cu, 2.0 * sign * b * cu - r * su
        length, fn = _by_arc_length(north, east, dn, de, ddn, dde)
        self._set_table(length, fn)

    @staticmethod
    def tightest_radius(start_radius_m: float, end_radius_m: float, turns: float) -> float:
        """The spiral's smallest radius of curvature [m], at its inner end:
        (r^2 + b^2)^(3/2) / (r^2 + 2 b^2) at r = min(r0, r1)."""
        b = (end_radius_m - start_radius_m) / (2.0 * math.pi * turns)
        r = min(start_radius_m, end_radius_m)
        return (r * r + b * b) ** 1.5 / (r * r + 2.0 * b * b)


@dataclass(frozen=True, eq=False)
class PointsPath(_TablePath):
    """A smooth path through data points (north, east) [m]: an interpolating cubic spline
    (:class:`scipy.interpolate.CubicSpline`, not-a-knot) parametrised by chord length,
    re-sampled by arc length. Repeated consecutive points (a vehicle at rest in timed data) are
    one point of the path.

    Examples
    --------
    >>> p = PointsPath(((0.0, 0.0), (10.0, 0.0), (20.0, 0.0)))
    >>> round(p.length, 9), round(p.curvature(5.0), 9) + 0.0
    (20.0, 0.0)
    """

    points: tuple[tuple[float, float], ...] = ((0.0, 0.0), (10.0, 0.0))

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline

        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
            raise ValueError("a points path needs at least two (north, east) points")
        if not np.all(np.isfinite(pts)):
            raise ValueError("the path's points must be finite")
        chord = np.hypot(*np.diff(pts, axis=0).T)
        keep = np.concatenate([[True], chord > 1e-9])
        uniq = pts[keep]
        if uniq.shape[0] < 2:
            raise ValueError("the path's points all coincide")
        u = np.concatenate([[0.0], np.cumsum(chord[chord > 1e-9])])
        bc = "not-a-knot" if uniq.shape[0] >= 4 else "natural"
        sp = CubicSpline(u, uniq, bc_type=bc)
        fine = np.linspace(u[0], u[-1], max(20_001, 200 * uniq.shape[0] + 1))
        p, dp, ddp = sp(fine), sp(fine, 1), sp(fine, 2)
        length, fn = _by_arc_length(p[:, 0], p[:, 1], dp[:, 0], dp[:, 1], ddp[:, 0], ddp[:, 1])
        self._set_table(length, fn)
        seg = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
        s_fine = np.concatenate([[0.0], np.cumsum(seg)])
        u_all = np.concatenate([[0.0], np.cumsum(chord * (chord > 1e-9))])
        object.__setattr__(self, "_point_s", np.minimum(np.interp(u_all, fine, s_fine),
                                                        self.length))

    @property
    def arc_length_of_points(self) -> np.ndarray:
        """Arc length [m] along the path of each given point."""
        return self._point_s  # type: ignore[attr-defined]


def max_abs_curvature(path, n: int | None = None) -> tuple[float, float]:
    """(|curvature| max [1/m], the arc length [m] where it is) along one lap of ``path``.

    Examples
    --------
    >>> max_abs_curvature(LinePath((0.0, 0.0), 0.0, 10.0))
    (0.0, 0.0)
    """
    if hasattr(path, "table") and path.table is not None:
        k = np.abs(path.table[:, POINT.curvature])
        i = int(np.argmax(k))
        return float(k[i]), float(i * path.ds)
    k = abs(path.curvature(0.0))
    return float(k), 0.0


@jit
def path_many(s, pa, out):
    """:func:`path_kernel` at every arc length of ``s`` into the rows of ``out`` (n, ``POINT``)."""
    for k in range(s.shape[0]):
        path_kernel(s[k], pa, out[k])


def sample_path(path, total_length: float, ds: float = TABLE_SPACING_M):
    """(s, north, east, heading) at arc lengths 0..``total_length`` spaced <= ``ds`` [m].

    Examples
    --------
    >>> s, n, e, h = sample_path(LinePath((0.0, 0.0), 90.0, 1.0), 1.0, 0.5)
    >>> s.tolist(), np.round(e, 9).tolist()
    ([0.0, 0.5, 1.0], [0.0, 0.5, 1.0])
    """
    n = max(2, int(math.ceil(total_length / ds)) + 1)
    s = np.linspace(0.0, total_length, n)
    out = np.empty((n, len(POINT)))
    path_many(s, path.record, out)
    return s, out[:, POINT.north], out[:, POINT.east], out[:, POINT.heading]


@jit
def track_kernel(s_tab, n_tab, e_tab, ds, north, east, s_start, back, ahead, s_out, e_out):
    """The loop of :func:`project_track`; returns the index of a sample whose search window is
    not finite (-1 if none)."""
    prev = s_start
    last = s_tab.shape[0] - 1
    for k in range(north.shape[0]):
        a = (prev - back) / ds
        b = (prev + ahead) / ds
        if not (math.isfinite(a) and math.isfinite(b)):
            return k
        lo = max(0, int(a))
        hi = min(last, int(math.ceil(b)))
        if hi <= lo:
            lo, hi = max(0, hi - 1), max(1, hi)
        pn_k, pe_k = north[k], east[k]
        jb, wb, db = lo, 0.0, 0.0
        for j in range(lo, hi):
            an, ae = n_tab[j], e_tab[j]
            vn, ve = n_tab[j + 1] - an, e_tab[j + 1] - ae
            l2 = vn * vn + ve * ve
            w = ((pn_k - an) * vn + (pe_k - ae) * ve) / (l2 if l2 > 0 else 1.0)
            if w < 0.0:
                w = 0.0
            elif w > 1.0:
                w = 1.0
            dn, de = pn_k - (an + w * vn), pe_k - (ae + w * ve)
            d2 = dn * dn + de * de
            if j == lo or d2 < db or d2 != d2:  # np.argmin: the first minimum, or first NaN
                jb, wb, db = j, w, d2
                if d2 != d2:
                    break
        an, ae = n_tab[jb], e_tab[jb]
        vn, ve = n_tab[jb + 1] - an, e_tab[jb + 1] - ae
        seg_len = math.sqrt(vn * vn + ve * ve)
        s_out[k] = s_tab[jb] + wb * seg_len
        cross = (vn * (pe_k - ae) - ve * (pn_k - an)) / max(seg_len, 1e-300)
        e_out[k] = math.copysign(math.sqrt(db), cross) if db > 0 else 0.0
        prev = s_out[k]
    return -1


#: A path counts as completed once the projection of the position comes this close to its end
#: [m] (the run's stop in path following, the metrics' completion time).
COMPLETION_TOLERANCE_M = 0.1


def projection_table(path, total_length: float):
    """(s, north, east, ds): the table :func:`project_track` searches, ``total_length`` of
    ``path`` at spacing ds = min(``TABLE_SPACING_M``, total / 4) (the loop's stop at the path's
    end searches the same table, sample by sample, with :func:`track_kernel`).

    Examples
    --------
    >>> s, n, e, ds = projection_table(LinePath((0.0, 0.0), 90.0, 2.0), 2.0)  # east, 2 m
    >>> ds, len(s), float(s[-1]), round(float(e[-1]), 9), round(float(np.max(np.abs(n))), 9)
    (0.05, 41, 2.0, 2.0, 0.0)
    """
    ds = min(TABLE_SPACING_M, total_length / 4.0)
    s_tab, n_tab, e_tab, _ = sample_path(path, total_length, ds)
    return (np.ascontiguousarray(s_tab), np.ascontiguousarray(n_tab),
            np.ascontiguousarray(e_tab), float(ds))


def project_track(path, total_length: float, north: np.ndarray, east: np.ndarray,
                  s_start: float = 0.0, window_back_m: float = 2.0,
                  window_ahead_m: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """Arc length of the nearest path point and signed cross-track distance for a time series
    of positions, each searched in a window around the previous one's arc length (so that a
    crossing, a neighbouring lane or the next lap is not taken for the nearest point).

    Cross-track distance is positive to starboard of the path (the path tangent's right).

    Examples
    --------
    >>> p = LinePath((0.0, 0.0), 0.0, 20.0)
    >>> s, e = project_track(p, 20.0, np.array([0.0, 1.0, 2.0]), np.array([0.5, 0.5, -0.5]))
    >>> np.round(s, 9).tolist(), np.round(e, 9).tolist()
    ([0.0, 1.0, 2.0], [0.5, 0.5, -0.5])
    """
    s_tab, n_tab, e_tab, ds = projection_table(path, total_length)
    north = np.ascontiguousarray(north, dtype=float)
    east = np.ascontiguousarray(east, dtype=float)
    s_out = np.empty(north.shape[0])
    e_out = np.empty(north.shape[0])
    bad = track_kernel(s_tab, n_tab, e_tab, ds, north, east, float(s_start),
                         float(window_back_m), float(window_ahead_m), s_out, e_out)
    if bad == 0:
        raise ValueError(f"project_track: s_start={s_start!r}, window_back_m={window_back_m!r} "
                         f"and window_ahead_m={window_ahead_m!r} must be finite")
    if bad > 0:
        raise ValueError(f"project_track: north/east[{bad - 1}] = ({north[bad - 1]!r}, "
                         f"{east[bad - 1]!r}) is not finite")
    return s_out, e_out
