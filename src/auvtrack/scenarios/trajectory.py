"""From a scenario's ``[trajectory]`` table to a :class:`~auvtrack.guidance.trajectory.Trajectory`.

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

from auvtrack.guidance.paths import FigureEightPath, LawnmowerPath, LinePath, PointsPath, WaypointPath
from auvtrack.guidance.trajectory import Trajectory

_TIME_NAMES = ("t", "t_s", "time", "time_s")
_NORTH_NAMES = ("north", "north_m", "x_n")
_EAST_NAMES = ("east", "east_m", "y_e")
MAX_CSV_ROWS = 100_000
MAX_CSV_BYTES = 16 * 1024 * 1024  # 100 000 rows of three long numbers fit well below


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


def build_trajectory(tc) -> Trajectory:
    """The trajectory of a :class:`~auvtrack.scenarios.config.TrajectoryConfig`.

    Examples
    --------
    >>> from auvtrack.scenarios.config import TrajectoryConfig
    >>> traj = build_trajectory(TrajectoryConfig(kind="line", length_m=30.0))
    >>> round(traj.path.length, 6), traj.path.closed
    (30.0, False)
    """
    stamp = None
    if tc.kind == "csv":
        try:
            st = os.stat(tc.file)
        except OSError as exc:
            raise ValueError(f"trajectory.file {tc.file!r}: cannot read it ({exc.strerror})") \
                from None
        if not stat.S_ISREG(st.st_mode):  # a pipe or a device would hang or never end
            raise ValueError(f"trajectory.file {tc.file!r} is not a regular file")
        if st.st_size > MAX_CSV_BYTES:
            raise ValueError(f"trajectory.file {tc.file!r} is {st.st_size} bytes; expected at "
                             f"most {MAX_CSV_BYTES} ({MAX_CSV_ROWS} points)")
        stamp = (st.st_mtime_ns, st.st_size)
    return _build(tc, stamp)


@lru_cache(maxsize=32)
def _build(tc, stamp) -> Trajectory:
    k = tc.kind
    if k == "circle":
        return Trajectory.circle(tc.radius_m, (tc.centre_north_m, tc.centre_east_m),
                                 tc.cruise_speed_m_s, tc.accel_m_s2, tc.start_angle_deg,
                                 tc.clockwise, tc.laps)
    if k == "csv":
        times, points = read_path_csv(tc.file)
        if times is not None:
            return Trajectory.timed(points, times)
        path = PointsPath(tuple(points))
    elif k == "line":
        path = LinePath((tc.start_north_m, tc.start_east_m), tc.heading_deg, tc.length_m)
    elif k == "waypoints":
        path = WaypointPath(tuple(tuple(p) for p in tc.waypoints), tc.fillet_radius_m)
    elif k == "lawnmower":
        path = LawnmowerPath((tc.start_north_m, tc.start_east_m), tc.heading_deg, tc.lanes,
                             tc.lane_spacing_m, tc.lane_length_m, tc.turn_radius_m,
                             tc.first_turn)
    elif k == "figure-eight":
        path = FigureEightPath((tc.centre_north_m, tc.centre_east_m), tc.size_m, tc.heading_deg,
                               tc.first_turn)
    else:  # pragma: no cover - the schema allows no other kind
        raise ValueError(f"trajectory.kind={k!r} is not supported")
    return Trajectory.along(path, tc.cruise_speed_m_s, tc.accel_m_s2, tc.laps)


def turn_radii(tc) -> list[float]:
    """The radii [m] the path's own parameters declare as turns (waypoint fillets, lawnmower
    turns); empty for the other kinds.

    Examples
    --------
    >>> from auvtrack.scenarios.config import TrajectoryConfig
    >>> turn_radii(TrajectoryConfig(kind="waypoints", waypoints=[[0, 0], [9, 0], [9, 9]],
    ...                             fillet_radius_m=4.0))
    [4.0]
    """
    if tc.kind == "waypoints":
        return [tc.fillet_radius_m]
    if tc.kind == "lawnmower" and tc.lanes > 1:
        return [tc.turn_radius_m]
    return []
