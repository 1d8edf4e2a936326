"""Figures of the standard manoeuvres: trajectory, heading and rudder against time; for a
six-degree-of-freedom vehicle also depth, pitch and heel (``vertical.png``), and for the dive
step and the roll release that figure alone.

Uses matplotlib's non-interactive Agg backend (set here, before pyplot is imported), so it works
without a display.  Every figure is written atomically as a PNG.
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auvtrack.simulation.io import atomic_write_bytes  # noqa: E402

_DPI = 120


def _save(fig, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def _title(m: dict) -> str:
    if m["kind"] == "dive-step":
        return (f"Stern-plane step {m['stern_plane_deg']:+g}° at {m['shaft_speed_rpm']:g} rpm "
                f"from trim, open loop — {m['vehicle']}")
    if m["kind"] == "roll-release":
        return f"Roll release from {m['heel_deg']:g}° at rest — {m['vehicle']}"
    if m["kind"] == "turning-circle":
        head = f"Turning circle, rudder {m['rudder_deg']:g}°"
    else:
        head = f"Zig-zag {m['rudder_deg']:g}°/{m['heading_deg']:g}°"
    return (f"{head} at {m['approach_speed_m_s']:g} m/s — {m['vehicle']} "
            f"(fin lift ×{m['fin_lift_scale']:g}, limit ±{m['rudder_limit_deg']:g}°)")


def _trajectory(m: dict, path: Path) -> Path:
    res = m["result"]
    fig, ax = plt.subplots(figsize=(7, 7), layout="constrained")
    # NED on a map: east to the right, north up
    ax.plot(res["y_e"], res["x_n"], color="C0", lw=1.5, label="track")
    ex_n, ex_e = m["execute_position_ne_m"] if "execute_position_ne_m" in m else (
        float(np.interp(m["execute_time_s"], res.time, res["x_n"])),
        float(np.interp(m["execute_time_s"], res.time, res["y_e"])))
    ax.plot(ex_e, ex_n, "o", color="k", ms=7, label="execute (rudder ordered)")
    ax.plot(res["y_e"][0], res["x_n"][0], "s", color="0.4", ms=6, label="start")
    if m["kind"] == "turning-circle":
        if m.get("point_90_ne_m") is not None:
            n90, e90 = m["point_90_ne_m"]
            ax.plot(e90, n90, "^", color="C1", ms=8,
                    label=f"90°: advance {m['advance_m']:.2f} m, transfer {m['transfer_m']:.2f} m")
        if m.get("point_180_ne_m") is not None:
            n180, e180 = m["point_180_ne_m"]
            ax.plot(e180, n180, "v", color="C3", ms=8,
                    label=f"180°: tactical diameter {m['tactical_diameter_m']:.2f} m")
        if m.get("steady_circle_centre_ne_m") is not None:
            cn, ce = m["steady_circle_centre_ne_m"]
            th = np.linspace(0, 2 * math.pi, 361)
            rad = m["steady_radius_m"]
            ax.plot(ce + rad * np.sin(th), cn + rad * np.cos(th), "-", color="C2", lw=5,
                    alpha=0.35, zorder=1, label=f"steady circle (fit), R = {rad:.2f} m")
            ax.plot(ce, cn, "+", color="C2", ms=10)
    else:
        for t_rev in m["reversal_times_s"]:
            ax.plot(np.interp(t_rev, res.time, res["y_e"]), np.interp(t_rev, res.time, res["x_n"]),
                    "|", color="C3", ms=10, mew=2)
        ax.plot([], [], "|", color="C3", ms=10, mew=2, label="rudder reversals")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east y_e [m]")
    ax.set_ylabel("north x_n [m]")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(_title(m), fontsize=9)
    return _save(fig, path)


def _heading(m: dict, path: Path) -> Path:
    res = m["result"]
    fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
    psi_deg = np.degrees(np.unwrap(res["psi"]))
    if m["kind"] == "zigzag":
        k0 = int(np.searchsorted(res.time, m["execute_time_s"] - 1e-9))
        sign = 1.0 if m["turn_direction"] == "starboard" else -1.0
        change = sign * (psi_deg - psi_deg[min(k0, psi_deg.size - 1)])
        ax.plot(res.time, change, color="C0", label="heading change (toward the first turn)")
        h = m["heading_deg"]
        for lvl in (h, -h):
            ax.axhline(lvl, color="0.5", ls="--", lw=1)
        ax.text(res.time[0], h, f" ±H = {h:g}°", va="bottom", fontsize=8, color="0.3")
        first = math.copysign(1.0, m["rudder_deg"])
        ax.plot(res.time, first * np.degrees(res["rudder_angle"]), color="C1", lw=1,
                label="rudder angle, + = first rudder side [deg]")
        ax.set_ylabel("heading change, + = first turn [deg]")
        fo, so = m.get("first_overshoot_deg"), m.get("second_overshoot_deg")
        if fo is not None:
            note = f"1st overshoot {fo:.2f}°" + (f", 2nd {so:.2f}°" if so is not None else "")
            ax.text(0.99, 0.02, note, transform=ax.transAxes, ha="right", va="bottom", fontsize=9)
    else:
        ax.plot(res.time, psi_deg, color="C0", label="heading ψ (unwrapped)")
        ax.set_ylabel("heading ψ [deg] (clockwise from north)")
    ax.axvline(m["execute_time_s"], color="k", ls=":", lw=1, label="execute")
    ax.set_xlabel("time [s]")
    ax.grid(True, alpha=0.4)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, fontsize=8)
    ax.set_title(_title(m), fontsize=9)
    return _save(fig, path)


def _rudder(m: dict, path: Path) -> Path:
    res = m["result"]
    fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
    ax.plot(res.time, np.degrees(res["rudder_angle"]), color="C1", lw=2, label="actual")
    ax.plot(res.time, np.degrees(res["rudder_angle_cmd"]), color="k", ls="--", lw=0.8,
            label="commanded")
    lim = m["rudder_limit_deg"]
    for lvl in (lim, -lim):
        ax.axhline(lvl, color="C3", ls=":", lw=1)
    ax.text(res.time[-1], lim, f"limit ±{lim:g}° ", ha="right", va="bottom", fontsize=8,
            color="C3")
    ax.axvline(m["execute_time_s"], color="k", ls=":", lw=1, label="execute")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("rudder angle δ [deg]")
    ax.set_ylim(-1.15 * lim, 1.15 * lim)
    ax.grid(True, alpha=0.4)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, fontsize=8)
    ax.set_title(_title(m), fontsize=9)
    return _save(fig, path)


def _vertical(m: dict, path: Path) -> Path:
    res = m["result"]
    t = res.time
    if m["kind"] == "roll-release":
        fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
        ax.plot(t, np.degrees(res["phi"]), color="C0", label="heel φ")
        ax.set_ylabel("heel φ [deg] (starboard down +)")
        if m.get("period_s") is not None:
            ax.text(0.99, 0.02, f"period {m['period_s']:.3f} s, damping ratio "
                    f"{m['damping_ratio']:.3f} (hydrostatic period "
                    f"{m['hydrostatic_period_s']:.3f} s)", transform=ax.transAxes, ha="right",
                    va="bottom", fontsize=9)
        axes = [ax]
    else:
        fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), layout="constrained", sharex=True)
        axes[0].plot(t, res["z_d"], color="C0")
        axes[0].invert_yaxis()
        axes[0].set_ylabel("depth z [m]")
        axes[1].plot(t, np.degrees(res["theta"]), color="C1", label="pitch θ")
        axes[1].plot(t, np.degrees(res["phi"]), color="C2", label="heel φ")
        axes[1].set_ylabel("angle [deg]")
        axes[1].legend(loc="best", fontsize=8)
        axes[2].plot(t, np.degrees(res["stern_plane_angle"]), color="C3", label="stern plane")
        axes[2].plot(t, np.degrees(res["rudder_angle"]), color="C4", label="rudder")
        axes[2].set_ylabel("fin angle [deg]")
        axes[2].legend(loc="best", fontsize=8)
        for ax in axes:
            ax.axvline(m["execute_time_s"], color="k", ls=":", lw=1)
    for ax in axes:
        ax.grid(True, alpha=0.4)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(_title(m), fontsize=9)
    return _save(fig, path)


def plot_maneuver(maneuver: dict, out_dir: str | os.PathLike) -> list[Path]:
    """Write ``trajectory.png``, ``heading.png`` and ``rudder.png`` for a manoeuvre result,
    with ``vertical.png`` (depth, pitch, heel, fins) for a 6-DOF vehicle; a dive step or a roll
    release writes ``vertical.png`` alone.

    Parameters
    ----------
    maneuver : dict
        As returned by :func:`auvtrack.simulation.maneuvers.turning_circle` or ``zigzag``.
    out_dir : path
        Directory, created if missing.

    Returns
    -------
    list of Path
    """
    kind = maneuver.get("kind")
    if kind not in ("turning-circle", "zigzag", "dive-step", "roll-release"):
        raise ValueError(f"unknown manoeuvre kind {kind!r}")
    out = Path(out_dir)
    if kind in ("dive-step", "roll-release"):
        return [_vertical(maneuver, out / "vertical.png")]
    files = [_trajectory(maneuver, out / "trajectory.png"),
             _heading(maneuver, out / "heading.png"), _rudder(maneuver, out / "rudder.png")]
    if "z_d" in maneuver["result"]:
        files.append(_vertical(maneuver, out / "vertical.png"))
    return files
