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

from auvtrack.analysis.metrics import desired_positions, metrics_in  # noqa: E402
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


def run_figures(res: SimulationResult, traj: Trajectory, out: Path, training=None,
                title: str = "", paper_bound: bool = False) -> list[Path]:
    """Write the figures of one run to ``out``
    returns the paths. ``paper_bound`` draws the paper's +/-1 m bound on the error figures
    (the ``paper`` scenario's claim; not a bound of any other path)."""
    out = Path(out)
    t = res.time
    xd, yd = desired_positions(traj, t)
    plan = traj.sample(t)  # north, east, heading, s, speed, ...
    psi_plan, s_plan, v_plan = plan[:, 2], plan[:, 3], plan[:, 4]
    dist = _travelled(res)
    speed = _ground_speed(res)
    heading = np.degrees(res["psi"])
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

    fig, ax = plt.subplots(figsize=(6.4, 4))
    ax.plot(s_plan, np.degrees(psi_plan), "b-", label="path heading")
    ax.plot(dist, heading, "r--", label="actual heading")
    ax.set_xlabel("displacement along the track [m]")
    ax.set_ylabel("heading [deg] (unwrapped)")
    ax.set_title("Fig. 4: heading vs displacement" + sub)
    ax.legend()
    ax.grid(True)
    paths.append(_save(fig, out / "fig4_heading_vs_displacement.png"))

    fig, ax = plt.subplots(figsize=(6.4, 4))
    ax.plot(t, v_plan, "b-", label="planned")
    ax.plot(t, speed, "r--", label="actual (ground speed)")
    ax.plot(t, res["u"], "g:", label="surge speed through water u")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("speed [m/s]")
    ax.set_title("Fig. 5: speed vs time" + sub)
    ax.legend()
    ax.grid(True)
    paths.append(_save(fig, out / "fig5_speed_vs_time.png"))

    fig, ax = plt.subplots(figsize=(6.4, 4))
    ax.plot(t, np.degrees(psi_plan), "b-", label="path heading")
    if "heading_ref" in res:
        ax.plot(t, np.degrees(res["heading_ref"]), "c-", lw=0.8, label="heading reference")
    ax.plot(t, heading, "r--", label="actual heading")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("heading [deg] (unwrapped)")
    ax.set_title("Fig. 6: heading vs time" + sub)
    ax.legend()
    ax.grid(True)
    paths.append(_save(fig, out / "fig6_heading_vs_time.png"))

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
    paths.append(track_error_figure(res, traj, out / "track_errors.png", sub, paper_bound))

    fig, ax = plt.subplots(figsize=(5.6, 5.6))
    pn, pe = planned_path(traj)
    ax.plot(pe, pn, "b-", label="planned path")
    ax.plot(res["y_e"], res["x_n"], "r--", label="flown path")
    ax.plot(res["y_e"][0], res["x_n"][0], "ko", label="start")
    ax.set_xlabel("y, east [m]")
    ax.set_ylabel("x, north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("Fig. 9: planned vs flown path" + sub)
    ax.legend()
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

    if "w_change_s" in res:
        # ||W|| is the wrong figure: the offline alpha sum to zero, so an update is almost
        # orthogonal to W; how far W moved, and what that adds to v_ad, show the learning
        fig, axs = plt.subplots(3, 1, figsize=(7.2, 7.2), sharex=True)
        axs[0].plot(t, res["w_change_s"], label="speed")
        axs[0].plot(t, res["w_change_psi"], label="heading")
        axs[0].set_ylabel("‖W − W0‖ [-]")
        axs[0].legend(fontsize=8)
        axs[1].plot(t, res["vad_learned_s"], label="speed [m/s²]")
        axs[1].plot(t, res["vad_learned_psi"], label="heading [rad/s²]")
        axs[1].set_ylabel("(W − W0)ᵀβ [m/s², rad/s²]")
        axs[1].legend(fontsize=8)
        # the dead zone's activity mu in [0, 1], one strip per channel (heading drawn 1.5 up)
        axs[2].step(t, res["adapt_s"], where="post", label="speed")
        axs[2].step(t, res["adapt_psi"] + 1.5, where="post", label="heading")
        axs[2].set_yticks([0.0, 1.0, 1.5, 2.5], ["speed 0", "speed 1", "heading 0",
                                                  "heading 1"], fontsize=8)
        axs[2].set_ylabel("law activity μ")
        axs[2].set_xlabel("time [s]")
        axs[2].legend(fontsize=8)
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
                       paper_bound: bool = False) -> Path:
    """``track_errors.png``: along-track and cross-track errors against time (with the paper's
    +/-1 m bound when ``paper_bound``)."""
    t = res.time
    along, cross = track_errors(res, traj)
    fig, axs = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True)
    for ax, e, lab in ((axs[0], along, "along-track error [m]\n(> 0: ahead)"),
                       (axs[1], cross, "cross-track error [m]\n(> 0: starboard)")):
        ax.axvspan(traj.profile.accel_time, traj.profile.accel_time + traj.profile.cruise_time,
                   color="0.92", label="cruise phase")
        ax.plot(t, e, "r-", lw=1)
        if paper_bound:
            ax.axhline(1.0, color="k", ls=":", lw=0.8)
            ax.axhline(-1.0, color="k", ls=":", lw=0.8, label="paper's bound ±1 m")
            _bound_room(ax, e)
        ax.set_ylabel(lab)
        ax.grid(True)
    axs[0].legend(loc="upper right", fontsize=8, ncol=2)
    axs[1].set_xlabel("time [s]")
    axs[0].set_title("Along- and cross-track errors" + sub)
    return _save(fig, Path(path))


#: Metrics of the compare bar charts: (metrics key, label), the registry's ``compare`` view.
COMPARE_METRICS = tuple((m.name, m.axis_label) for m in metrics_in("compare"))


def compare_figures(results: dict[str, SimulationResult], traj: Trajectory, out: Path,
                    metrics: dict[str, dict] | None = None, paper_bound: bool = False
                    ) -> list[Path]:
    """Figures of several controllers on the same seed.

    ``compare_metrics.png`` ranks the controllers (one bar chart per error metric, best at the
    top); ``compare_errors.png`` and ``compare_actuators.png`` give each controller its own
    panel (shared axes), so near-identical runs are not drawn over each other;
    ``compare_path.png`` overlays the paths. ``metrics`` (``ScenarioOutcome.metrics``) is
    computed from the results if not given; ``paper_bound`` draws the paper's +/-1 m bound.
    """
    from auvtrack.analysis.metrics import compute_metrics

    out = Path(out)
    names = list(results)
    colors = {n: f"C{i}" for i, n in enumerate(names)}
    if metrics is None:
        metrics = {n: compute_metrics(r, traj) for n, r in results.items()}
    paths = []

    fig, ax = plt.subplots(figsize=(6, 6))
    pn, pe = planned_path(traj)
    ax.plot(pe, pn, "k-", lw=2, label="planned path")
    for name, res in results.items():
        ax.plot(res["y_e"], res["x_n"], lw=1, color=colors[name], label=name)
    ax.set_xlabel("y, east [m]")
    ax.set_ylabel("x, north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)
    ax.legend(fontsize=8)
    ax.set_title("Paths of all controllers (same seed)")
    paths.append(_save(fig, out / "compare_path.png"))

    rows, cols = panel_grid(len(COMPARE_METRICS))
    fig, axs = plt.subplots(rows, cols, figsize=(4.5 * cols, 3 * rows), squeeze=False)
    for ax in axs.flat[len(COMPARE_METRICS):]:
        ax.set_visible(False)
    for ax, (key, label) in zip(axs.flat, COMPARE_METRICS, strict=False):
        vals = {n: float(metrics[n].get(key, float("nan"))) for n in names}
        order = sorted(names, key=lambda n: (not math.isfinite(vals[n]), vals[n]))
        y = np.arange(len(order))[::-1]  # the best at the top
        v = [vals[n] for n in order]
        bars = ax.barh(y, np.nan_to_num(v), color=[colors[n] for n in order])
        # the ideal compensator bounds the cruise RMS only; elsewhere it is a reference
        tag = " (bound)" if key == "rms_position_error_cruise_m" else " (ref.)"
        for bar, n in zip(bars, order, strict=True):
            if metrics[n].get("is_bound"):
                bar.set_hatch("//")
                bar.set_edgecolor("k")
        ax.set_yticks(y, [n + tag if metrics[n].get("is_bound") else n for n in order],
                      fontsize=8)
        for yi, vi in zip(y, v, strict=True):
            ax.text(vi if math.isfinite(vi) else 0.0, yi, f" {vi:.3f}", va="center", fontsize=8)
        ax.set_xlim(0, 1.25 * max([x for x in v if math.isfinite(x)], default=1.0))
        ax.set_xlabel(label)
        ax.grid(True, axis="x", alpha=0.4)
    fig.suptitle("Controllers ranked by tracking error (same seed; best at the top)"
                 + ("\nhatched: the ideal compensator, a bound on the cruise RMS only"
                    if any(metrics[n].get("is_bound") for n in names) else ""), fontsize=10)
    paths.append(_save(fig, out / "compare_metrics.png"))

    n = len(names)
    fig, axs = plt.subplots(n, 1, figsize=(7, 1.7 * n + 1.2), sharex=True, sharey=True,
                            squeeze=False)
    for ax, name in zip(axs[:, 0], names, strict=True):
        res = results[name]
        along, cross = track_errors(res, traj)
        ax.plot(res.time, np.hypot(along, cross), "k-", lw=1, label="position error")
        ax.plot(res.time, along, color="C0", lw=0.8, label="along-track")
        ax.plot(res.time, cross, color="C3", lw=0.8, label="cross-track")
        if paper_bound:
            ax.axhline(1.0, color="0.5", ls=":", lw=0.8)
            ax.axhline(-1.0, color="0.5", ls=":", lw=0.8)
        ax.set_ylabel("error [m]")
        ax.set_title(f"{name}: max {metrics[name]['max_position_error_m']:.2f} m, cruise RMS "
                     f"{metrics[name]['rms_position_error_cruise_m']:.3f} m", fontsize=9,
                     loc="left")
        ax.grid(True)
    axs[0, 0].legend(fontsize=7, ncol=3, loc="lower right", bbox_to_anchor=(1.0, 1.0),
                     frameon=False)  # above the panel, right of its title
    axs[-1, 0].set_xlabel("time [s]")
    fig.suptitle("Tracking errors, one panel per controller (same seed)")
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
        a.set_ylabel(f"{name}\nrudder [deg]", fontsize=8)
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
    """``learning_curve.png``: per-lap cruise RMS of every controller; bounds (the ideal
    compensator) drawn dashed as a floor. None if no controller has values for two laps or
    more (one lap is no curve: the comparison table has that number)."""
    rows = {n: m.get("per_lap_cruise_rms_m") for n, m in metrics.items()}
    rows = {n: v for n, v in rows.items() if v}
    if not rows or max(len(v) for v in rows.values()) < 2:
        return None
    fig, ax = plt.subplots(figsize=(8.4, 4.4))
    for name, vals in rows.items():
        laps = np.arange(1, len(vals) + 1)
        y = np.array([np.nan if v is None else v for v in vals], dtype=float)
        bound = bool(metrics[name].get("is_bound"))
        ax.plot(laps, y, "k--s" if bound else "o-", lw=1.2 if bound else 1.5, ms=4,
                label=f"{name} (bound)" if bound else name)
    ax.set_xlabel("lap")
    ax.set_ylabel("cruise RMS position error [m]")
    ax.set_xticks(np.arange(1, max(len(v) for v in rows.values()) + 1))
    ax.set_ylim(bottom=0)
    ax.grid(True)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the curves
    ax.set_title("Learning curve: error per lap" + (f" — {title}" if title else ""), fontsize=10)
    return _save(fig, Path(out) / "learning_curve.png")
