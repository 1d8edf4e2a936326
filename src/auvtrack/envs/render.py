"""The environments' frames: a plan view of the path, the reference point and the vehicle.

Matplotlib's Agg canvas draws into memory (no display needed); east is to the right and north
up, as on a chart. A 6-DOF vehicle's frame adds an inset of its depth over time beside the
commanded depth (depth down, as on a dive profile).
"""

from __future__ import annotations

import math

import numpy as np

from auvtrack.guidance.trajectory import TRAJ
from auvtrack.simulation.loop import LOG, LOG6

__all__ = ["FRAME_SIZE", "plan_view"]

FRAME_SIZE = 480  # pixels, both sides


def plan_view(ref: np.ndarray, log: np.ndarray | None, k: int, title: str = "",
              size: int = FRAME_SIZE, six: bool = False, depth_cmd: np.ndarray | None = None,
              period: float = 1.0) -> np.ndarray:
    """An RGB frame (``(size, size, 3)`` uint8) of the plan ``ref`` (rows ``TRAJ``, one per
    sample) with the reference point of sample ``k``, and of the vehicle's track ``log``
    (``LOG`` rows 0..k; None before the first reset) with the hull at its last position.
    ``six``: the log is a 6-DOF vehicle's (``LOG6`` rows), drawn with an inset of its depth
    over time (samples ``period`` [s] apart) and the commanded depth ``depth_cmd`` (one per
    sample).

    Examples
    --------
    >>> ref = np.zeros((3, len(TRAJ)))
    >>> ref[:, TRAJ.north] = [0.0, 1.0, 2.0]
    >>> plan_view(ref, None, 0).shape
    (480, 480, 3)
    >>> log = np.zeros((2, len(LOG6)))
    >>> log[:, LOG6.z_d] = [5.0, 5.1]
    >>> plan_view(ref, log, 1, six=True, depth_cmd=np.full(3, 5.0), period=0.05).shape
    (480, 480, 3)
    """
    lay = LOG6 if six else LOG
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 100
    fig = Figure(figsize=(size / dpi, size / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.12, 0.1, 0.84, 0.82))
    ax.plot(ref[:, TRAJ.east], ref[:, TRAJ.north], color="0.6", lw=1.0, label="plan")
    k = int(min(max(k, 0), ref.shape[0] - 1))
    ax.plot(ref[k, TRAJ.east], ref[k, TRAJ.north], "o", color="tab:green", ms=6,
            label="reference")
    east_all, north_all = [ref[:, TRAJ.east]], [ref[:, TRAJ.north]]
    if log is not None and log.shape[0] > 0:
        e, n = log[:, lay.y_e], log[:, lay.x_n]
        ok = np.isfinite(e) & np.isfinite(n)
        ax.plot(e[ok], n[ok], color="tab:blue", lw=1.2, label="vehicle")
        if np.any(ok):
            last = np.flatnonzero(ok)[-1]
            psi = float(log[last, lay.psi])
            length = 1.6  # the hull's length [m], drawn as a triangle pointing along psi
            c, s = math.cos(psi), math.sin(psi)
            pts = [(length / 2, 0.0), (-length / 2, 0.25), (-length / 2, -0.25)]
            tri_e = [e[last] + px * s + py * c for px, py in pts]
            tri_n = [n[last] + px * c - py * s for px, py in pts]
            ax.fill(tri_e, tri_n, color="tab:blue")
            east_all.append(e[ok])
            north_all.append(n[ok])
    ea, na = np.concatenate(east_all), np.concatenate(north_all)
    span = max(float(np.ptp(ea)), float(np.ptp(na)), 2.0) / 2 + 1.0
    ce, cn = (float(ea.max()) + float(ea.min())) / 2, (float(na.max()) + float(na.min())) / 2
    ax.set_xlim(ce - span, ce + span)
    ax.set_ylim(cn - span, cn + span)
    ax.set_aspect("equal")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right", fontsize=7)
    if six and log is not None and log.shape[0] > 0:
        inset = fig.add_axes((0.2, 0.16, 0.3, 0.18))
        t = np.arange(ref.shape[0]) * period
        if depth_cmd is not None:
            inset.plot(t[:len(depth_cmd)], depth_cmd[:len(t)], color="0.6", lw=1.0)
        inset.plot(t[:log.shape[0]], log[:, lay.z_d], color="tab:blue", lw=1.0)
        inset.invert_yaxis()
        inset.set_title("depth [m]", fontsize=7)
        inset.tick_params(labelsize=6)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
