"""Figures of a run: the paper's figures 3-9, actuators, adaptation, offline fit
comparisons.

Every figure has labelled axes with units and is written as PNG.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from auvtrack.analysis.metrics import (  # noqa: E402
    desired_positions,
    metrics_in,
    n_laps,
    planned_arc_length,
)
from auvtrack.guidance.trajectory import Trajectory  # noqa: E402
from auvtrack.simulation.result import SimulationResult  # noqa: E402


def panel_grid(n: int) -> tuple[int, int]:
    """(rows, columns) of a grid of ``n`` panels: 2 x 2 for four, three columns beyond.

    Examples
    --------
    >>> panel_grid(4), panel_grid(10), panel_grid(1)
    ((2, 2), (4, 3), (1, 1))
    """
    cols = 1 if n <= 1 else 2 if n <= 4 else 3
    return -(-max(n, 1) // cols), cols


def _bound_room(ax, err) -> None:
    """y limits with both +/-1 m bound lines inside the axes and room above the upper one for
    a one-row legend, so that neither the legend nor the axis edge hides a bound."""
    finite = np.asarray(err)[np.isfinite(err)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 0.0)
    ax.set_ylim(min(-1.15, 1.05 * lo), max(1.7, 1.05 * hi + 0.55))


def _save(fig, path: Path) -> Path:
    import io

    from auvtrack.simulation.io import atomic_write_bytes

    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def _ground_speed(res: SimulationResult) -> np.ndarray:
    dt = res.time[1] - res.time[0]
    return np.hypot(np.gradient(res["x_n"], dt), np.gradient(res["y_e"], dt))


def _travelled(res: SimulationResult) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(res["x_n"]), np.diff(res["y_e"])))])


def planned_path(traj: Trajectory, n: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """North and east [m] of the whole planned path (every lap), sampled by arc length.

    Examples
    --------
    >>> pn, pe = planned_path(Trajectory.circle(5.0, (0.0, 5.0), 1.0, 0.2, laps=2), n=8)
    >>> len(pn), round(float(pe.max()), 6)
    (9, 10.0)
    """
    from auvtrack.guidance.paths import sample_path

    total = traj.profile.length
    _, pn, pe, _ = sample_path(traj.path, total, max(total / n, 1e-3))
    return pn, pe


def wrap_deg(x: np.ndarray, angle_deg: np.ndarray, centre: float = 180.0
             ) -> tuple[np.ndarray, np.ndarray]:
    """(x, angle) for a line plot of an angle [deg] wrapped into [centre - 180, centre + 180):
    a NaN inserted in both where consecutive samples wrap, so the line does not cross the
    axis at the jump.

    Examples
    --------
    >>> x, a = wrap_deg(np.array([0.0, 1.0, 2.0]), np.array([350.0, 370.0, 380.0]))
    >>> x.tolist(), a.tolist()
    ([0.0, nan, 1.0, 2.0], [350.0, nan, 10.0, 20.0])
    """
    a = (np.asarray(angle_deg, dtype=float) - centre + 180.0) % 360.0 + centre - 180.0
    x = np.asarray(x, dtype=float)
    if a.size < 2:
        return x, a
    jumps = np.flatnonzero(np.abs(np.diff(a)) > 180.0) + 1
    return np.insert(x, jumps, np.nan), np.insert(a, jumps, np.nan)


def heading_axis(*angles_deg: np.ndarray) -> float:
    """The centre (0 or 180 deg) of the heading axis that wraps the given headings least often:
    [-180, 180) for headings about north, [0, 360) otherwise.

    Examples
    --------
    >>> heading_axis(np.array([-5.0, 5.0, -3.0])), heading_axis(np.array([170.0, 190.0]))
    (0.0, 180.0)
    """
    def jumps(centre: float) -> int:
        n = 0
        for a in angles_deg:
            w = (np.asarray(a, dtype=float) - centre + 180.0) % 360.0
            n += int(np.sum(np.abs(np.diff(w)) > 180.0))
        return n

    return 0.0 if jumps(0.0) < jumps(180.0) else 180.0


def _heading_ylim(ax, centre: float) -> None:
    ax.set_ylim(centre - 180.0, centre + 180.0)
    ax.set_yticks(np.arange(centre - 180.0, centre + 181.0, 90.0))


def _angle_error_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a - b [rad] as degrees in [-180, 180)."""
    return (np.degrees(np.asarray(a) - np.asarray(b)) + 180.0) % 360.0 - 180.0


def path_heading_at(traj: Trajectory, s: np.ndarray) -> np.ndarray:
    """The path's heading [rad, unwrapped] at arc lengths ``s`` [m] (one compiled call).

    Examples
    --------
    >>> from auvtrack.guidance.paths import LinePath
    >>> traj = Trajectory.along(LinePath((0.0, 0.0), 90.0, 10.0), 1.0, 0.5)
    >>> np.degrees(path_heading_at(traj, np.array([0.0, 5.0]))).round(6).tolist()
    [90.0, 90.0]
    """
    from auvtrack.guidance.paths import path_many

    s = np.ascontiguousarray(s, dtype=np.float64)
    out = np.empty((s.shape[0], 4))
    path_many(s, traj.path.record, out)
    return out[:, 2]


def _cruise_span(ax, t: np.ndarray, mask: np.ndarray, label: str = "cruise phase") -> None:
    """Shade the time span of the constant-speed samples ``mask``."""
    idx = np.flatnonzero(mask)
    if idx.size:
        ax.axvspan(t[idx[0]], t[idx[-1]], color="0.92", label=label)


def run_figures(res: SimulationResult, traj: Trajectory, out: Path, training=None,
                title: str = "", paper_bound: bool = False, following: bool = False
                ) -> list[Path]:
    """Write the figures of one run to ``out``; returns the paths. ``paper_bound`` draws the
    paper's +/-1 m bound on the error figures (the ``paper`` scenario's claim; not a bound of
    any other path). ``following``: the run followed the path (guidance ``los``/``ilos``): its
    errors are the projection's (cross-track error and progress along the path, the numbers of
    the metrics), and the errors against the timed reference (``fig7_error_x.png``,
    ``fig8_error_y.png``) are not drawn (an earlier run's are removed from ``out``)."""
    from auvtrack.analysis.signals import RunSignals

    out = Path(out)
    t = res.time
    xd, yd = desired_positions(traj, t)
    plan = traj.sample(t)  # north, east, heading, s, speed, ...
    psi_plan, s_plan, v_plan = plan[:, 2], plan[:, 3], plan[:, 4]
    sig = RunSignals(res, traj, following=following)
    dist = _travelled(res)
    speed = _ground_speed(res)
    paths = []
    sub = f" — {title}" if title else ""

    fig, ax = plt.subplots(figsize=(6.4, 4))
    ax.plot(s_plan, v_plan, "b-", label="planned")
    ax.plot(dist, speed, "r--", label="actual (ground speed)")
    ax.set_xlabel("displacement along the track [m]")
    ax.set_ylabel("speed [m/s]")
    ax.set_title("Fig. 3: speed vs displacement" + sub)
    ax.legend()
    ax.grid(True)
    paths.append(_save(fig, out / "fig3_speed_vs_displacement.png"))

    # headings wrapped (heading_axis): a multi-lap run stays on one readable axis
    fig, ax = plt.subplots(figsize=(6.4, 4))
    sp, pp = planned_path_heading(traj)
    centre = heading_axis(np.degrees(pp), np.degrees(res["psi"]))
    ax.plot(*wrap_deg(sp, np.degrees(pp), centre), "b-", label="path heading")
    ax.plot(*wrap_deg(dist, np.degrees(res["psi"]), centre), "r--", label="actual heading")
    ax.set_xlabel("displacement along the track [m]")
    ax.set_ylabel(f"heading [deg] (wrapped to {centre - 180:g}…{centre + 180:g})")
    _heading_ylim(ax, centre)
    ax.set_title("Fig. 4: heading vs displacement" + sub)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.grid(True)
    paths.append(_save(fig, out / "fig4_heading_vs_displacement.png"))

    fig, ax = plt.subplots(figsize=(6.4, 4))
    ax.plot(t, v_plan, "b-", label="planned" + (" (timing of the plan)" if following else ""))
    ax.plot(t, speed, "r--", label="actual (ground speed)")
    ax.plot(t, res["u"], "g:", label="surge speed through water u")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("speed [m/s]")
    ax.set_title("Fig. 5: speed vs time" + sub)
    ax.legend(fontsize=8)
    ax.grid(True)
    paths.append(_save(fig, out / "fig5_speed_vs_time.png"))

    # heading (wrapped) and the heading error against the guidance's reference
    psi_path = path_heading_at(traj, sig.s_proj) if following else psi_plan
    fig, axs = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True,
                            gridspec_kw={"height_ratios": [3, 2]})
    ax = axs[0]
    centre = heading_axis(np.degrees(psi_path), np.degrees(res["psi"]))
    ax.plot(*wrap_deg(t, np.degrees(psi_path), centre), "b-",
            label="path heading at the projection" if following else "path heading")
    if "heading_ref" in res:
        ax.plot(*wrap_deg(t, np.degrees(res["heading_ref"]), centre), "c-", lw=0.8,
                label="heading reference")
    ax.plot(*wrap_deg(t, np.degrees(res["psi"]), centre), "r--", label="actual heading")
    ax.set_ylabel(f"heading [deg]\n(wrapped to {centre - 180:g}…{centre + 180:g})")
    _heading_ylim(ax, centre)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.grid(True)
    ax.set_title("Fig. 6: heading vs time" + sub)
    ref = res["heading_ref"] if "heading_ref" in res else psi_path
    axs[1].plot(t, _angle_error_deg(res["psi"], ref), "r-", lw=0.9)
    axs[1].set_ylabel("heading error [deg]\n(actual − reference)" if "heading_ref" in res
                      else "heading error [deg]\n(actual − path)")
    axs[1].set_xlabel("time [s]")
    axs[1].grid(True)
    paths.append(_save(fig, out / "fig6_heading_vs_time.png"))

    if following:  # no timed reference to be in error against
        for stale in ("fig7_error_x.png", "fig8_error_y.png"):
            (out / stale).unlink(missing_ok=True)
    else:
        for k, (name, err, lab) in enumerate((("fig7_error_x.png", res["x_n"] - xd, "x (north)"),
                                              ("fig8_error_y.png", res["y_e"] - yd, "y (east)"))):
            fig, ax = plt.subplots(figsize=(6.4, 3.6))
            ax.plot(t, err, "r-")
            if paper_bound:
                ax.axhline(1.0, color="k", ls=":", lw=0.8)
                ax.axhline(-1.0, color="k", ls=":", lw=0.8, label="paper's bound ±1 m")
            ax.axvspan(traj.profile.accel_time, traj.profile.accel_time + traj.profile.cruise_time,
                       color="0.92", label="cruise phase")
            if paper_bound:
                _bound_room(ax, err)
            ax.set_xlabel("time [s]")
            ax.set_ylabel(f"tracking error in {lab} [m]")
            ax.set_title(f"Fig. {7 + k}: tracking error in {lab}" + sub)
            ax.legend(loc="upper right", fontsize=8, ncol=2)
            ax.grid(True)
            paths.append(_save(fig, out / name))
    paths.append(track_error_figure(res, traj, out / "track_errors.png", sub, paper_bound,
                                    following=following))

    fig, ax = plt.subplots(figsize=(5.6, 5.6))
    pn, pe = planned_path(traj)
    ax.plot(pe, pn, "b-", label="planned path")
    ax.plot(res["y_e"], res["x_n"], "r--", label="flown path")
    ax.plot(res["y_e"][0], res["x_n"][0], "ko", label="start")
    ax.set_xlabel("y, east [m]")
    ax.set_ylabel("x, north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Fig. 9: planned vs flown path" + sub)
    ax.legend(fontsize=8)
    ax.grid(True)
    paths.append(_save(fig, out / "fig9_path.png"))

    fig, axs = plt.subplots(2, 1, figsize=(8.0, 5.2), sharex=True)
    axs[0].plot(t, np.degrees(res["rudder_angle_cmd"]), "c-", lw=0.8, label="command")
    axs[0].plot(t, np.degrees(res["rudder_angle"]), "r-", label="actual")
    axs[0].set_ylabel("rudder angle [deg]")
    rudder_lim, shaft_lim = actuator_limits(res)
    _limit_lines(axs[0], rudder_lim, f"limit ±{rudder_lim:g} deg" if rudder_lim else "")
    axs[0].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axs[0].grid(True)
    rpm = 60.0 / (2 * math.pi)
    axs[1].plot(t, res["shaft_speed_cmd"] * rpm, "c-", lw=0.8, label="command")
    axs[1].plot(t, res["shaft_speed"] * rpm, "r-", label="actual")
    _limit_lines(axs[1], shaft_lim, f"limit ±{shaft_lim:.0f} rpm" if shaft_lim else "")
    axs[1].set_ylabel("propeller shaft speed [rpm]")
    axs[1].set_xlabel("time [s]")
    axs[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axs[1].grid(True)
    axs[0].set_title("Actuators" + sub)
    paths.append(_save(fig, out / "actuators.png"))

    if "z_d" in res:  # a six-degree-of-freedom run: the vertical plane and the heel
        paths.append(vertical_figure(res, out / "vertical.png", sub))

    if "w_change_s" in res:
        # ||W|| is the wrong figure: the offline alpha sum to zero, so an update is almost
        # orthogonal to W; how far W moved, and what that adds to v_ad, show the learning.
        # One unit per axis: the speed channel's in m/s², the heading channel's in rad/s².
        fig, axs = plt.subplots(4, 1, figsize=(7.2, 8.6), sharex=True,
                                gridspec_kw={"height_ratios": [1, 1, 1, 0.8]})
        axs[0].plot(t, res["w_change_s"], label="speed")
        axs[0].plot(t, res["w_change_psi"], label="heading")
        axs[0].set_ylabel("‖W − W0‖ [-]")
        axs[0].legend(fontsize=8)
        axs[1].plot(t, res["vad_learned_s"], color="C0")
        axs[1].set_ylabel("(W − W0)ᵀβ, speed\n[m/s²]")
        axs[2].plot(t, res["vad_learned_psi"], color="C1")
        axs[2].set_ylabel("(W − W0)ᵀβ, heading\n[rad/s²]")
        # the dead zone's activity mu in [0, 1], one strip per channel (heading drawn 1.5 up)
        axs[3].step(t, res["adapt_s"], where="post", label="speed")
        axs[3].step(t, res["adapt_psi"] + 1.5, where="post", label="heading")
        axs[3].set_yticks([0.0, 1.0, 1.5, 2.5], ["speed 0", "speed 1", "heading 0",
                                                  "heading 1"], fontsize=8)
        axs[3].set_ylabel("law activity μ [-]")
        axs[3].set_xlabel("time [s]")
        for ax in axs:
            ax.grid(True)
        axs[0].set_title("Adaptation: weight change and what it adds" + sub, fontsize=10)
        paths.append(_save(fig, out / "adaptation.png"))
        fig, axs = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True)
        axs[0].plot(t, res["vad_s"], label="v_ad speed [m/s²]")
        axs[0].set_ylabel("v_ad, speed [m/s²]")
        axs[0].grid(True)
        axs[1].plot(t, res["vad_psi"], label="v_ad heading")
        axs[1].set_ylabel("v_ad, heading [rad/s²]")
        axs[1].set_xlabel("time [s]")
        axs[1].grid(True)
        axs[0].set_title("LSSVM compensation output" + sub)
        paths.append(_save(fig, out / "compensation.png"))

    if training:
        fig, axs = plt.subplots(1, len(training), figsize=(5.2 * len(training), 4.4))
        axs = np.atleast_1d(axs)
        for ax, (ch, rep) in zip(axs, training.items(), strict=True):
            unit = "m/s²" if ch == "speed" else "rad/s²"
            lo = min(rep.y_train.min(), rep.y_test.min())
            hi = max(rep.y_train.max(), rep.y_test.max())
            ax.plot([lo, hi], [lo, hi], "k:", lw=0.8)
            ax.plot(rep.y_train, rep.pred_train, "b.", ms=3,
                    label=f"train ({rep.n_train}), RMSE {rep.train_rmse:.3g}")
            ax.plot(rep.y_test, rep.pred_test, "r.", ms=3,
                    label=f"test ({rep.n_test}), RMSE {rep.test_rmse:.3g}")
            ax.set_xlabel(f"target −Δ, {ch} [{unit}]")
            ax.set_ylabel(f"LSSVM output [{unit}]")
            ax.set_title(f"Offline LSSVM fit, {ch} (C={rep.C:.3g}, σ={rep.sigma:.3g})")
            ax.legend(fontsize=8)
            ax.grid(True)
        paths.append(_save(fig, out / "offline_fit.png"))
    return paths


def vertical_figure(res: SimulationResult, path: Path, sub: str = "") -> Path:
    """``vertical.png`` of a six-degree-of-freedom run: the depth (true, and the depth
    autopilot's command and filtered reference if it flew one), the pitch (and its reference),
    the heel, and the stern plane (command, actual, limit)."""
    import matplotlib.pyplot as plt

    t = res.time
    fig, axs = plt.subplots(4, 1, figsize=(8.0, 8.0), sharex=True)
    axs[0].plot(t, res["z_d"], "r-", label="true")
    if "depth_autopilot_depth_cmd" in res:
        axs[0].plot(t, res["depth_autopilot_depth_cmd"], "k--", lw=0.9, label="command")
        axs[0].plot(t, res["depth_autopilot_depth_ref"], "c-", lw=0.8, label="reference")
    axs[0].invert_yaxis()  # depth down
    axs[0].set_ylabel("depth [m]")
    axs[1].plot(t, np.degrees(res["theta"]), "r-", label="true")
    if "depth_autopilot_pitch_ref" in res:
        axs[1].plot(t, np.degrees(res["depth_autopilot_pitch_ref"]), "c-", lw=0.8,
                    label="reference")
    axs[1].set_ylabel("pitch [deg]")
    axs[2].plot(t, np.degrees(res["phi"]), "r-", label="true")
    axs[2].set_ylabel("heel [deg]")
    axs[3].plot(t, np.degrees(res["stern_plane_cmd"]), "c-", lw=0.8, label="command")
    axs[3].plot(t, np.degrees(res["stern_plane_angle"]), "r-", label="actual")
    lim = (res.config or {}).get("scenario")
    if lim:
        from auvtrack.scenarios.config import scenario_from_dict
        from auvtrack.simulation.scenario import vehicle_of

        v = vehicle_of(scenario_from_dict(lim))
        deg = float(np.degrees(v.stern_plane_limit))
        _limit_lines(axs[3], deg, f"limit ±{deg:g} deg")
    axs[3].set_ylabel("stern plane [deg]")
    axs[3].set_xlabel("time [s]")
    for ax in axs:
        ax.grid(True)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axs[0].set_title("Vertical plane and heel" + sub)
    return _save(fig, path)


def planned_path_heading(traj: Trajectory, n: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """Arc length [m] and path heading [rad, unwrapped] of the whole plan, sampled by arc
    length (a multi-lap plan's heading runs on past 2 pi).

    Examples
    --------
    >>> s, h = planned_path_heading(Trajectory.circle(5.0, (0.0, 5.0), 1.0, 0.2, laps=2), n=4)
    >>> len(s), round(float(np.degrees(h[-1] - h[0])), 6)
    (5, 720.0)
    """
    from auvtrack.guidance.paths import sample_path

    total = traj.profile.length
    s, _, _, h = sample_path(traj.path, total, max(total / n, 1e-3))
    return s, h


def actuator_limits(res: SimulationResult) -> tuple[float | None, float | None]:
    """(rudder limit [deg], maximum shaft speed [rpm]) of the vehicle a run flew, read from the
    scenario in its configuration; ``(None, None)`` for a run without one.

    Examples
    --------
    >>> import numpy as np
    >>> actuator_limits(SimulationResult(np.arange(2.0), np.zeros((2, 1)), ("a",), ("-",)))
    (None, None)
    """
    sc = (res.config or {}).get("scenario")
    if not sc:
        return None, None
    from auvtrack.scenarios.config import scenario_from_dict
    from auvtrack.simulation.scenario import vehicle_of

    p = vehicle_of(scenario_from_dict(sc))
    return float(math.degrees(p.rudder_limit)), float(p.max_shaft_speed * 60.0 / (2 * math.pi))


def _limit_lines(ax, lim: float | None, label: str) -> None:
    if lim:
        ax.axhline(lim, color="k", ls="--", lw=0.9, label=label)
        ax.axhline(-lim, color="k", ls="--", lw=0.9)
        lo, hi = ax.get_ylim()
        ax.set_ylim(min(lo, -1.12 * lim), max(hi, 1.12 * lim))


def track_errors(res: SimulationResult, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Along-track and cross-track errors [m] of the true position from the reference point.

    Along: the vehicle's offset along the path tangent (> 0: ahead of the reference); cross:
    across it (> 0: to starboard of the path direction).

    Examples
    --------
    >>> from auvtrack.guidance.trajectory import Trajectory
    >>> traj = Trajectory.circle(4.8, (0.0, 4.8), 1.4, 0.2, -90.0, True, 1)
    >>> r = SimulationResult(np.array([0.0]), np.array([[0.0, 0.5]]), ("x_n", "y_e"), ("m", "m"))
    >>> [round(float(e[0]), 6) + 0.0 for e in track_errors(r, traj)]  # heading north at (0, 0)
    [0.0, 0.5]
    """
    plan = traj.sample(res.time)
    h = plan[:, 2]
    dn = res["x_n"] - plan[:, 0]
    de = res["y_e"] - plan[:, 1]
    return dn * np.cos(h) + de * np.sin(h), -dn * np.sin(h) + de * np.cos(h)


def track_error_figure(res: SimulationResult, traj: Trajectory, path: Path, sub: str = "",
                       paper_bound: bool = False, following: bool = False) -> Path:
    """``track_errors.png``: the errors of the metrics, from the true position's projection onto
    the path (:class:`~auvtrack.analysis.signals.RunSignals`): the cross-track error, and

    - tracking: the along-track error s_proj - s_d(t) (> 0: ahead of the plan), with the
      paper's +/-1 m bound when ``paper_bound``;
    - path following: the progress along the path s_proj(t) against the path's length (there
      is no along-track error: no time along the path), the plan's timing s_d(t) dotted for
      comparison only.
    """
    from auvtrack.analysis.signals import RunSignals

    t = res.time
    sig = RunSignals(res, traj, following=following)
    fig, axs = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True)
    if following:
        ax = axs[0]
        ax.plot(t, sig.s_proj, "r-", lw=1, label="progress s (projection)")
        ax.plot(t, planned_arc_length(traj, t), "k:", lw=0.8,
                label="the plan's timing s_d(t) (not a reference here)")
        ax.axhline(traj.profile.length, color="b", ls="--", lw=0.8,
                   label=f"path length {traj.profile.length:.1f} m")
        ax.set_ylabel("progress along the path [m]")
        ax.legend(loc="lower right", fontsize=7)
        ax.grid(True)
        _cruise_span(axs[1], t, sig.path_cruise, "constant-speed span")
        axs[1].plot(t, sig.e_cross, "r-", lw=1)
        axs[1].set_ylabel("cross-track error [m]\n(> 0: starboard)")
        axs[1].grid(True)
        axs[1].legend(loc="upper right", fontsize=8)
        title = "Path following: progress and cross-track error"
    else:
        for ax, e, lab in ((axs[0], sig.along, "along-track error [m]\n(> 0: ahead)"),
                           (axs[1], sig.e_cross, "cross-track error [m]\n(> 0: starboard)")):
            _cruise_span(ax, t, sig.cruise)
            ax.plot(t, e, "r-", lw=1)
            if paper_bound:
                ax.axhline(1.0, color="k", ls=":", lw=0.8)
                ax.axhline(-1.0, color="k", ls=":", lw=0.8, label="paper's bound ±1 m")
                _bound_room(ax, e)
            ax.set_ylabel(lab)
            ax.grid(True)
        axs[0].legend(loc="upper right", fontsize=8, ncol=2)
        title = "Along- and cross-track errors"
    axs[1].set_xlabel("time [s]")
    axs[0].set_title(title + sub, fontsize=10)
    return _save(fig, Path(path))


#: Metrics of the compare bar charts of a tracking comparison: (metrics key, label), the
#: registry's ``compare`` view (``metrics_in("compare", "following")`` in path following).
COMPARE_METRICS = tuple((m.name, m.axis_label) for m in metrics_in("compare"))


def _last_lap(res: SimulationResult, traj: Trajectory, sig) -> np.ndarray:
    """The samples of the last lap a run flew (by its projection's arc length; the whole run
    for an open path)."""
    laps = n_laps(traj)
    if not laps or laps < 2:
        return np.ones(res.time.shape[0], dtype=bool)
    lap = np.clip(np.floor(sig.s_proj / traj.path.length), 0, laps - 1)
    return lap == lap.max()


def compare_figures(results: dict[str, SimulationResult], traj: Trajectory, out: Path,
                    metrics: dict[str, dict] | None = None, paper_bound: bool = False,
                    following: bool = False) -> list[Path]:
    """Figures of several controllers on the same seed.

    ``compare_metrics.png`` ranks the controllers (one bar chart per metric of the registry's
    ``compare`` view of the mode, best at the top); ``compare_errors.png`` and
    ``compare_actuators.png`` give each controller its own panel (shared axes), so
    near-identical runs are not drawn over each other; ``compare_path.png`` overlays the
    paths, of a multi-lap run the last lap each flew. The errors are the metrics': when
    tracking the position error against the timed reference with its along- and cross-track
    parts, in path following (``following``) the cross-track error of the projection.
    ``metrics`` (``ScenarioOutcome.metrics``) is computed from the results if not given;
    ``paper_bound`` draws the paper's +/-1 m bound. Controllers are labelled by their short
    names; the ideal compensator is marked a reference.
    """
    from auvtrack.analysis.formatting import fmt, is_reference, reference_tag
    from auvtrack.analysis.metrics import compute_metrics, headline, mode_of
    from auvtrack.analysis.signals import RunSignals

    out = Path(out)
    names = list(results)
    colors = {n: f"C{i % 10}" for i, n in enumerate(names)}
    if metrics is None:
        metrics = {n: compute_metrics(r, traj) for n, r in results.items()}
        for m in metrics.values():
            m["headline_metric"] = headline("following" if following else "tracking").name
    mode = "following" if following else mode_of(next(iter(metrics.values()), {}))
    labels = {n: reference_tag(n, metrics.get(n, {})) for n in names}
    sigs = {n: RunSignals(r, traj, following=following) for n, r in results.items()}
    paths = []

    laps = n_laps(traj) or 1
    fig, ax = plt.subplots(figsize=(7.6, 6))
    pn, pe = planned_path(traj)
    if laps > 1:  # one lap of the plan: the laps lie on each other
        keep = np.arange(pn.size) <= pn.size // laps
        pn, pe = pn[keep], pe[keep]
    ax.plot(pe, pn, "k-", lw=2.5, alpha=0.35, label="planned path")
    for name, res in results.items():
        sel = _last_lap(res, traj, sigs[name])
        ax.plot(res["y_e"][sel], res["x_n"][sel], lw=1, color=colors[name], label=labels[name])
    ax.set_xlabel("y, east [m]")
    ax.set_ylabel("x, north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.set_title("Paths of all controllers (same seed)"
                 + (f": the last of {laps} laps each flew" if laps > 1 else ""), fontsize=10)
    paths.append(_save(fig, out / "compare_path.png"))

    specs = metrics_in("compare", mode)
    rows, cols = panel_grid(len(specs))
    fig, axs = plt.subplots(rows, cols, figsize=(4.8 * cols, 0.32 * len(names) * rows + 1.6 * rows
                                                  + 0.6), squeeze=False)
    for ax in axs.flat[len(specs):]:
        ax.set_visible(False)
    for ax, spec in zip(axs.flat, specs, strict=False):
        vals = {}
        for n in names:
            v = metrics[n].get(spec.name)
            vals[n] = float(v) if isinstance(v, (int, float)) and v is not None else float("nan")
        order = sorted(names, key=lambda n: (not math.isfinite(vals[n]), vals[n]))
        y = np.arange(len(order))[::-1]  # the best at the top
        v = [vals[n] for n in order]
        bars = ax.barh(y, np.nan_to_num(v), color=[colors[n] for n in order])
        for bar, n in zip(bars, order, strict=True):
            if is_reference(metrics[n]):
                bar.set_hatch("//")
                bar.set_edgecolor("k")
        ax.set_yticks(y, [labels[n] for n in order], fontsize=8)
        missing = " not completed" if spec.name == "completion_time_s" else " –"
        for yi, vi in zip(y, v, strict=True):
            ax.text(vi if math.isfinite(vi) else 0.0, yi,
                    " " + fmt(vi) if math.isfinite(vi) else missing, va="center", fontsize=8)
        ax.set_xlim(0, 1.3 * max([x for x in v if math.isfinite(x)], default=1.0))
        ax.xaxis.set_major_locator(MaxNLocator(nbins=5))  # small values: long tick labels
        ax.set_xlabel(spec.axis_label, fontsize=9)
        ax.grid(True, axis="x", alpha=0.4)
    head = headline(mode)
    fig.suptitle("Controllers ranked (same seed; best at the top); headline error: "
                 f"{head.label}"
                 + ("\nhatched: the ideal compensator, a reference (the inversion error one "
                    "period late), not a bound" if any(is_reference(metrics[n]) for n in names)
                    else ""), fontsize=10)
    paths.append(_save(fig, out / "compare_metrics.png"))

    n = len(names)
    fig, axs = plt.subplots(n, 1, figsize=(7, 1.7 * n + 1.2), sharex=True, sharey=True,
                            squeeze=False)
    for ax, name in zip(axs[:, 0], names, strict=True):
        res, sig, m = results[name], sigs[name], metrics[name]
        if following:
            _cruise_span(ax, res.time, sig.path_cruise, "constant-speed span")
            ax.plot(res.time, sig.e_cross, color="C3", lw=0.9, label="cross-track error")
            ax.set_title(f"{labels[name]}: max |cross-track| "
                         f"{fmt(m.get('max_cross_track_error_m'))} m, cruise RMS "
                         f"{fmt(m.get('rms_cross_track_error_cruise_m'))} m, "
                         + ("path not completed" if m.get("completion_time_s") is None else
                            f"path completed at {fmt(m['completion_time_s'])} s"),
                         fontsize=9, loc="left")
        else:
            ax.plot(res.time, sig.e, "k-", lw=1, label="position error")
            ax.plot(res.time, sig.along, color="C0", lw=0.8, label="along-track")
            ax.plot(res.time, sig.e_cross, color="C3", lw=0.8, label="cross-track")
            ax.set_title(f"{labels[name]}: max {fmt(m.get('max_position_error_m'))} m, cruise "
                         f"RMS {fmt(m.get('rms_position_error_cruise_m'))} m", fontsize=9,
                         loc="left")
        if paper_bound:
            ax.axhline(1.0, color="0.5", ls=":", lw=0.8)
            ax.axhline(-1.0, color="0.5", ls=":", lw=0.8)
        ax.set_ylabel("error [m]")
        ax.grid(True)
    axs[0, 0].legend(fontsize=7, ncol=3, loc="lower right", bbox_to_anchor=(1.0, 1.12),
                     frameon=False)  # above the first panel's title
    axs[-1, 0].set_xlabel("time [s]")
    fig.suptitle("Cross-track error of the projection onto the path, one panel per controller"
                 if following else "Tracking errors against the timed reference, one panel "
                 "per controller", fontsize=10)
    paths.append(_save(fig, out / "compare_errors.png"))

    rudder_lim, shaft_lim = actuator_limits(next(iter(results.values())))
    fig, axs = plt.subplots(n, 2, figsize=(10, 1.7 * n + 1.2), sharex=True, sharey="col",
                            squeeze=False)
    rpm = 60.0 / (2 * math.pi)
    for k, name in enumerate(names):
        res = results[name]
        a, b = axs[k, 0], axs[k, 1]
        a.plot(res.time, np.degrees(res["rudder_angle"]), color=colors[name], lw=0.8)
        b.plot(res.time, res["shaft_speed"] * rpm, color=colors[name], lw=0.8)
        _limit_lines(a, rudder_lim, "limit")
        _limit_lines(b, shaft_lim, "limit")
        a.set_ylabel(f"{labels[name]}\nrudder [deg]", fontsize=8)
        b.set_ylabel("shaft [rpm]", fontsize=8)
        a.grid(True)
        b.grid(True)
    for ax in axs[-1]:
        ax.set_xlabel("time [s]")
    axs[0, 0].set_title("rudder angle (dashed: limit)", fontsize=9)
    axs[0, 1].set_title("propeller shaft speed (dashed: limit)", fontsize=9)
    fig.suptitle("Actuators, one row per controller (same seed)")
    paths.append(_save(fig, out / "compare_actuators.png"))
    return paths


def learning_curve_figure(metrics: dict[str, dict[str, Any]], out: Path, title: str = ""
                          ) -> Path | None:
    """``learning_curve.png``: per-lap cruise RMS of every controller; the reference (the ideal
    compensator: the inversion error one period late, not a floor) drawn dashed. None if no
    controller has values for two laps or more (one lap is no curve: the comparison table has
    that number)."""
    from auvtrack.analysis.formatting import is_reference, reference_tag

    rows = {n: m.get("per_lap_cruise_rms_m") for n, m in metrics.items()}
    rows = {n: v for n, v in rows.items() if v}
    if not rows or max(len(v) for v in rows.values()) < 2:
        return None
    fig, ax = plt.subplots(figsize=(8.4, 4.4))
    for name, vals in rows.items():
        laps = np.arange(1, len(vals) + 1)
        y = np.array([np.nan if v is None else v for v in vals], dtype=float)
        ref = is_reference(metrics[name])
        ax.plot(laps, y, "k--s" if ref else "o-", lw=1.2 if ref else 1.5, ms=4,
                label=reference_tag(name, metrics[name]))
    ax.set_xlabel("lap")
    ax.set_ylabel("cruise RMS position error [m]")
    ax.set_xticks(np.arange(1, max(len(v) for v in rows.values()) + 1))
    ax.set_ylim(bottom=0)
    ax.grid(True)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the curves
    ax.set_title("Learning curve: error per lap" + (f" — {title}" if title else ""), fontsize=10)
    return _save(fig, Path(out) / "learning_curve.png")
