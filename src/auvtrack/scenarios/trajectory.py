"""The path kinds of a scenario's ``[trajectory]`` table, each one declaration, and the
:class:`~auvtrack.guidance.trajectory.Trajectory` each builds.

A kind (:class:`TrajectoryConfig`'s subclasses: ``circle``, ``line``, ``waypoints``,
``lawnmower``, ``figure-eight``, ``csv``) carries its own keys (lengths [m], angles [deg]
clockwise from north) with their defaults, which come from the path class it builds where that
class declares them; whether it is ``closed`` (laps apply); the turn radii its parameters
declare (checked against the vehicle); and its builder. A key of another kind is an error
(:mod:`auvtrack.scenarios.kinds`). :data:`PathConfig` is their union, on ``kind`` (default
``circle``).

Paths are built once per distinct table (and, for a ``csv`` path, per version of its file):
the tabulated paths sample their geometry at construction.
"""

from __future__ import annotations

import csv
import math
import os
import stat
from functools import lru_cache
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

from pydantic import Field, field_validator, model_validator

from auvtrack.guidance.paths import (
    FigureEightPath,
    LawnmowerPath,
    LinePath,
    PointsPath,
    SpiralPath,
    WaypointPath,
    max_abs_curvature,
)
from auvtrack.guidance.trajectory import CirclePath, Trajectory
from auvtrack.scenarios.kinds import Kind, default_of, kinds, union

_TIME_NAMES = ("t", "t_s", "time", "time_s")
_NORTH_NAMES = ("north", "north_m", "x_n")
_EAST_NAMES = ("east", "east_m", "y_e")
MAX_CSV_ROWS = 100_000
MAX_CSV_BYTES = 16 * 1024 * 1024  # 100 000 rows of three long numbers fit well below

Coordinate = Annotated[float, Field(ge=-1e6, le=1e6, allow_inf_nan=False)]  # [m]
Heading = Annotated[float, Field(ge=-360, le=360, allow_inf_nan=False)]  # [deg]
Length = Annotated[float, Field(gt=0, le=1e5, allow_inf_nan=False)]  # [m]
Radius = Annotated[float, Field(gt=0, le=1e4, allow_inf_nan=False)]  # [m]
Side = Literal["starboard", "port"]


def read_path_csv(path: str | Path) -> tuple[list[float] | None, list[tuple[float, float]]]:
    """Read a path file: a header line naming the columns ``t,north,east`` or ``north,east``
    (also ``t_s``/``time_s``, ``north_m``, ``east_m``), then one row per point [s, m, m].

    Returns (times or None, points); a bad file raises ValueError naming the file, the row and
    the value.

    Examples
    --------
    >>> import tempfile, os
    >>> f = os.path.join(tempfile.mkdtemp(), "p.csv")
    >>> _ = open(f, "w").write("north,east\\n0,0\\n10,0\\n20,5\\n")
    >>> read_path_csv(f)
    (None, [(0.0, 0.0), (10.0, 0.0), (20.0, 5.0)])
    """
    label = str(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"trajectory.file {label!r}: cannot read it ({exc})") from None
    if not rows:
        raise ValueError(f"trajectory.file {label!r} is empty")
    head = [c.strip().lower() for c in rows[0]]
    if len(head) == 3 and head[0] in _TIME_NAMES and head[1] in _NORTH_NAMES \
            and head[2] in _EAST_NAMES:
        timed = True
    elif len(head) == 2 and head[0] in _NORTH_NAMES and head[1] in _EAST_NAMES:
        timed = False
    else:
        raise ValueError(f"trajectory.file {label!r}: the header {','.join(rows[0])!r} must be "
                         "t,north,east or north,east")
    data = rows[1:]
    if len(data) < 2 or len(data) > MAX_CSV_ROWS:
        raise ValueError(f"trajectory.file {label!r} has {len(data)} points; expected 2 to "
                         f"{MAX_CSV_ROWS}")
    times, points = [], []
    for i, row in enumerate(data, start=2):
        if len(row) != len(head):
            raise ValueError(f"trajectory.file {label!r} line {i}: expected {len(head)} values, "
                             f"got {len(row)}")
        try:
            vals = [float(c) for c in row]
        except ValueError:
            raise ValueError(f"trajectory.file {label!r} line {i}: {','.join(row)!r} is not "
                             "numbers") from None
        if not all(math.isfinite(v) for v in vals):
            raise ValueError(f"trajectory.file {label!r} line {i}: {','.join(row)!r} is not "
                             "finite")
        if timed:
            if times and vals[0] <= times[-1]:
                raise ValueError(f"trajectory.file {label!r} line {i}: t={vals[0]:g} does not "
                                 f"increase (previous {times[-1]:g})")
            times.append(vals[0])
            vals = vals[1:]
        points.append((vals[0], vals[1]))
    return (times if timed else None), points


class TrajectoryConfig(Kind):
    """The path and its speed profile: the family of the path kinds (its subclasses; see
    :mod:`auvtrack.guidance.paths`). Every kind takes ``cruise_speed_m_s``, ``accel_m_s2``,
    ``time_limit_factor`` (path following's time limit, in planned times) and, if closed,
    ``laps``.

    Examples
    --------
    >>> tc = TrajectoryConfig.of(kind="line", length_m=30.0)
    >>> type(tc).__name__, tc.closed, round(tc.build().path.length, 6)
    ('LineConfig', False, 30.0)
    """

    family = "trajectory"
    default = "circle"
    closed: ClassVar[bool] = False  # a closed path: laps apply

    kind: str
    cruise_speed_m_s: float = Field(1.4, gt=0, le=2.6, allow_inf_nan=False)
    accel_m_s2: float = Field(0.2, gt=0, le=5, allow_inf_nan=False)
    laps: int = Field(1, ge=1, le=1000)
    # path following (guidance los/ilos): a run ends at the path's end, or at this many times
    # the planned time (plus simulation.settle_s) as "incomplete"
    time_limit_factor: float = Field(1.5, ge=1, le=100, allow_inf_nan=False)

    @classmethod
    def foreign_message(cls, key: str) -> str:
        return (f"trajectory.{key} does not apply to kind {cls.tag()!r} (its keys: "
                f"{', '.join(cls.own_keys())})")

    @classmethod
    def needs_message(cls, key: str) -> str:
        return f"trajectory kind {cls.tag()!r} needs trajectory.{key}"

    @model_validator(mode="after")
    def _laps_of_a_closed_path(self):
        if self.laps > 1 and not self.closed:
            closed = ", ".join(k for k, c in kinds(TrajectoryConfig).items() if c.closed)
            raise ValueError(f"trajectory.laps={self.laps}: only closed paths ({closed}) take "
                             "laps")
        return self

    def path(self):
        """The path object (:mod:`auvtrack.guidance.paths`)."""
        raise NotImplementedError

    def build(self) -> Trajectory:
        """The trajectory: the path flown from rest to rest with the trapezoidal profile
        (``laps`` times if closed)."""
        return Trajectory.along(self.path(), self.cruise_speed_m_s, self.accel_m_s2, self.laps)

    def declared_turns(self) -> tuple[tuple[str, float], ...]:
        """The turns the kind's own parameters declare, as (what to name in a message,
        radius [m]) pairs; the scenario refuses one tighter than the vehicle turns. None by
        default."""
        return ()

    def envelope_speed(self, traj: Trajectory) -> float:
        """The speed [m/s] the envelope check flies the worst turn at: the cruise speed."""
        return self.cruise_speed_m_s

    def worst_turn(self, traj: Trajectory) -> tuple[float, dict[str, float]]:
        """(signed radius [m] of the tightest turn, the point: ``s_m``, ``north_m``,
        ``east_m``, ``curvature_1_m``), from the path's curvature; a straight path's radius
        is the envelope's 10 km."""
        k, s_worst = max_abs_curvature(traj.path)
        k_signed = traj.path.curvature(s_worst)
        radius = math.copysign(min(1.0 / k, 1.0e4), k_signed or 1.0) if k > 0 else 1.0e4
        n, e, _ = traj.path.point(s_worst)
        return radius, {"s_m": s_worst, "north_m": n, "east_m": e, "curvature_1_m": k_signed}

    def stamp(self) -> Any:
        """What, besides the table, the built trajectory depends on (a file's version);
        None."""
        return None


class CircleConfig(TrajectoryConfig):
    """``kind = "circle"``: a circle of ``radius_m`` about (``centre_north_m``,
    ``centre_east_m``), starting at the bearing ``start_angle_deg`` from the centre,
    ``clockwise`` (a starboard turn) or not (:class:`~auvtrack.guidance.trajectory.CirclePath`).
    The paper's path, and the default.

    Examples
    --------
    >>> tc = CircleConfig()
    >>> tc.radius_m, tc.centre_east_m, round(tc.build().duration, 2)
    (4.8, 4.8, 28.54)
    """

    closed: ClassVar[bool] = True
    builds = CirclePath
    kind: Literal["circle"] = "circle"
    radius_m: Radius = 4.8
    centre_north_m: Coordinate = 0.0
    centre_east_m: Coordinate = 4.8
    start_angle_deg: float = Field(default_of(CirclePath, "start_angle_deg"), allow_inf_nan=False)
    clockwise: bool = default_of(CirclePath, "clockwise")

    def build(self) -> Trajectory:
        return Trajectory.circle(self.radius_m, (self.centre_north_m, self.centre_east_m),
                                 self.cruise_speed_m_s, self.accel_m_s2, self.start_angle_deg,
                                 self.clockwise, self.laps)

    def worst_turn(self, traj: Trajectory) -> tuple[float, dict[str, float]]:
        """The circle's own radius (signed: > 0 clockwise), everywhere on it."""
        radius = self.radius_m if self.clockwise else -self.radius_m
        return radius, {"s_m": 0.0, "curvature_1_m": 1.0 / radius}


class LineConfig(TrajectoryConfig):
    """``kind = "line"``: a straight line from (``start_north_m``, ``start_east_m``) on
    ``heading_deg`` for ``length_m`` (:class:`~auvtrack.guidance.paths.LinePath`).

    Examples
    --------
    >>> LineConfig(length_m=30.0).path().point(30.0)[:2]
    (30.0, 0.0)
    """

    builds = LinePath
    kind: Literal["line"] = "line"
    start_north_m: Coordinate = 0.0
    start_east_m: Coordinate = 0.0
    heading_deg: Heading = default_of(LinePath, "heading_deg")
    length_m: Length = Field(examples=[50.0])

    def path(self) -> LinePath:
        return LinePath((self.start_north_m, self.start_east_m), self.heading_deg, self.length_m)


class WaypointsConfig(TrajectoryConfig):
    """``kind = "waypoints"``: ``waypoints`` ([[north, east], ...]) joined by straight legs and
    circular fillets of ``fillet_radius_m`` (:class:`~auvtrack.guidance.paths.WaypointPath`);
    a fillet tighter than the vehicle turns is refused.

    Examples
    --------
    >>> tc = WaypointsConfig(waypoints=[[0, 0], [9, 0], [9, 9]], fillet_radius_m=4.0)
    >>> tc.declared_turns()
    (('trajectory.fillet_radius_m=4', 4.0),)
    """

    builds = WaypointPath
    kind: Literal["waypoints"] = "waypoints"
    waypoints: tuple[tuple[float, float], ...] = Field(
        min_length=2, max_length=10000, examples=[((0.0, 0.0), (50.0, 0.0), (50.0, 50.0))])
    fillet_radius_m: Radius = Field(examples=[5.0])

    @field_validator("waypoints")
    @classmethod
    def _finite_points(cls, v):
        if not all(math.isfinite(c) for p in v for c in p):
            raise ValueError("waypoints must be finite [north, east] pairs")
        return v

    def path(self) -> WaypointPath:
        return WaypointPath(tuple(tuple(p) for p in self.waypoints), self.fillet_radius_m)

    def declared_turns(self) -> tuple[tuple[str, float], ...]:
        return ((f"trajectory.fillet_radius_m={self.fillet_radius_m:g}", self.fillet_radius_m),)


class LawnmowerConfig(TrajectoryConfig):
    """``kind = "lawnmower"``: ``lanes`` parallel lanes of ``lane_length_m``,
    ``lane_spacing_m`` apart, the first from (``start_north_m``, ``start_east_m``) on
    ``heading_deg``, joined by turns of ``turn_radius_m`` to ``first_turn`` first
    (:class:`~auvtrack.guidance.paths.LawnmowerPath`); a turn tighter than the vehicle turns is
    refused.

    Examples
    --------
    >>> tc = LawnmowerConfig(lane_spacing_m=10.0, lane_length_m=40.0, turn_radius_m=5.0)
    >>> tc.lanes, round(tc.path().length, 4) == round(4 * 40 + 3 * math.pi * 5, 4)
    (4, True)
    """

    builds = LawnmowerPath
    kind: Literal["lawnmower"] = "lawnmower"
    start_north_m: Coordinate = 0.0
    start_east_m: Coordinate = 0.0
    heading_deg: Heading = default_of(LawnmowerPath, "heading_deg")
    lanes: int = Field(default_of(LawnmowerPath, "lanes"), ge=1, le=1000)
    lane_spacing_m: Radius = Field(examples=[10.0])
    lane_length_m: Length = Field(examples=[40.0])
    turn_radius_m: Radius = Field(examples=[5.0])
    first_turn: Side = default_of(LawnmowerPath, "first_turn")

    def path(self) -> LawnmowerPath:
        return LawnmowerPath((self.start_north_m, self.start_east_m), self.heading_deg,
                             self.lanes, self.lane_spacing_m, self.lane_length_m,
                             self.turn_radius_m, self.first_turn)

    def declared_turns(self) -> tuple[tuple[str, float], ...]:
        if self.lanes == 1:
            return ()
        return ((f"trajectory.turn_radius_m={self.turn_radius_m:g}", self.turn_radius_m),)


class FigureEightConfig(TrajectoryConfig):
    """``kind = "figure-eight"``: a lemniscate of Bernoulli ``size_m`` tip to tip along
    ``heading_deg``, centred at (``centre_north_m``, ``centre_east_m``), its first lobe turning
    to ``first_turn`` (:class:`~auvtrack.guidance.paths.FigureEightPath`). Closed.

    Examples
    --------
    >>> tc = FigureEightConfig(size_m=40.0, laps=2)
    >>> tc.closed, round(tc.build().profile.length, 2)
    (True, 209.76)
    """

    closed: ClassVar[bool] = True
    builds = FigureEightPath
    kind: Literal["figure-eight"] = "figure-eight"
    centre_north_m: Coordinate = 0.0
    centre_east_m: Coordinate = 0.0
    size_m: Length = Field(examples=[40.0])
    heading_deg: Heading = default_of(FigureEightPath, "heading_deg")
    first_turn: Side = default_of(FigureEightPath, "first_turn")

    def path(self) -> FigureEightPath:
        return FigureEightPath((self.centre_north_m, self.centre_east_m), self.size_m,
                               self.heading_deg, self.first_turn)


class CsvConfig(TrajectoryConfig):
    """``kind = "csv"``: the path of a file (:func:`read_path_csv`) of ``t,north,east`` rows,
    flown as given (:meth:`~auvtrack.guidance.trajectory.Trajectory.timed`), or of
    ``north,east`` points, flown along the spline through them with the speed profile
    (:class:`~auvtrack.guidance.paths.PointsPath`). A relative ``file`` is relative to the
    scenario file.

    Examples
    --------
    >>> import tempfile, os
    >>> f = os.path.join(tempfile.mkdtemp(), "p.csv")
    >>> _ = open(f, "w").write("t,north,east\\n0,0,0\\n5,5,0\\n10,10,0\\n")
    >>> round(CsvConfig(file=f).build().duration, 6)
    10.0
    """

    builds = PointsPath
    kind: Literal["csv"] = "csv"
    file: str = Field(min_length=1, max_length=4096, examples=["path.csv"])

    def build(self) -> Trajectory:
        times, points = read_path_csv(self.file)
        if times is not None:
            return Trajectory.timed(points, times)
        return Trajectory.along(PointsPath(tuple(points)), self.cruise_speed_m_s,
                                self.accel_m_s2, self.laps)

    def envelope_speed(self, traj: Trajectory) -> float:
        """The top speed of the profile flown (a timed file's own)."""
        return traj.profile.peak_speed

    def stamp(self) -> Any:
        """The file's modification time and size (a new version is built anew)."""
        try:
            st = os.stat(self.file)
        except OSError as exc:
            raise ValueError(f"trajectory.file {self.file!r}: cannot read it ({exc.strerror})") \
                from None
        if not stat.S_ISREG(st.st_mode):  # a pipe or a device would hang or never end
            raise ValueError(f"trajectory.file {self.file!r} is not a regular file")
        if st.st_size > MAX_CSV_BYTES:
            raise ValueError(f"trajectory.file {self.file!r} is {st.st_size} bytes; expected at "
                             f"most {MAX_CSV_BYTES} ({MAX_CSV_ROWS} points)")
        return (st.st_mtime_ns, st.st_size)


class SpiralConfig(TrajectoryConfig):
    """``kind = "spiral"``: an Archimedean spiral about (``centre_north_m``,
    ``centre_east_m``), its distance from the centre changing linearly with the angle turned,
    from ``start_radius_m`` to ``end_radius_m`` over ``turns`` turns, starting at the bearing
    ``start_angle_deg`` from the centre, ``clockwise`` or not
    (:class:`~auvtrack.guidance.paths.SpiralPath`); a spiral whose inner end turns tighter than
    the vehicle does is refused.

    Examples
    --------
    >>> SpiralConfig(start_radius_m=20.0, end_radius_m=10.0, turns=2.0).declared_turns()[0][0]
    'trajectory.end_radius_m=10 (a tightest turn of 9.97 m)'
    """

    builds = SpiralPath
    kind: Literal["spiral"] = "spiral"
    centre_north_m: Coordinate = 0.0
    centre_east_m: Coordinate = 0.0
    start_radius_m: Radius = Field(examples=[20.0])
    end_radius_m: Radius = Field(examples=[10.0])
    turns: float = Field(gt=0, le=100, allow_inf_nan=False, examples=[2.0])
    start_angle_deg: float = Field(default_of(SpiralPath, "start_angle_deg"), allow_inf_nan=False)
    clockwise: bool = default_of(SpiralPath, "clockwise")

    def path(self) -> SpiralPath:
        return SpiralPath((self.centre_north_m, self.centre_east_m), self.start_radius_m,
                          self.end_radius_m, self.turns, self.start_angle_deg, self.clockwise)

    def declared_turns(self) -> tuple[tuple[str, float], ...]:
        rho = SpiralPath.tightest_radius(self.start_radius_m, self.end_radius_m, self.turns)
        key = "end_radius_m" if self.end_radius_m < self.start_radius_m else "start_radius_m"
        return ((f"trajectory.{key}={getattr(self, key):g} (a tightest turn of {rho:.3g} m)",
                 rho),)


#: the ``[trajectory]`` table: one of the path kinds, by ``kind`` (default ``circle``)
PathConfig = union(TrajectoryConfig)


def build_trajectory(tc: TrajectoryConfig) -> Trajectory:
    """The trajectory of a path kind (:meth:`TrajectoryConfig.build`), built once per distinct
    table (and file version).

    Examples
    --------
    >>> traj = build_trajectory(LineConfig(length_m=30.0))
    >>> round(traj.path.length, 6), traj.path.closed
    (30.0, False)
    """
    return _build(tc, tc.stamp())


@lru_cache(maxsize=32)
def _build(tc: TrajectoryConfig, stamp) -> Trajectory:
    return tc.build()
