"""Figures of a run: the paper's figures 3-9, actuators, adaptation, offline fit
comparisons.

Every figure has labelled axes with units and is written as PNG.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auvtrack.analysis.metrics import desired_positions  # noqa: E402
from auvtrack.guidance.trajectory import Trajectory  # noqa: E402
from auvtrack.simulation.result import SimulationResult  # noqa: E402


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
    s_plan = np.array([traj.profile.evaluate(float(tk))[0] for tk in t])
    v_plan = np.array([traj.profile.evaluate(float(tk))[1] for tk in t])
    psi_plan = np.array([traj.at(float(tk)).heading for tk in t])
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
        ax.set_xlabel("time [s]")
        ax.set_ylabel(f"tracking error in {lab} [m]")
        ax.set_title(f"Fig. {7 + k}: tracking error in {lab}" + sub)
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(True)
        paths.append(_save(fig, out / name))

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

    fig, axs = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True)
    axs[0].plot(t, np.degrees(res["rudder_angle_cmd"]), "c-", lw=0.8, label="command")
    axs[0].plot(t, np.degrees(res["rudder_angle"]), "r-", label="actual")
    axs[0].set_ylabel("rudder angle [deg]")
    axs[0].legend(fontsize=8)
    axs[0].grid(True)
    rpm = 60.0 / (2 * math.pi)
    axs[1].plot(t, res["shaft_speed_cmd"] * rpm, "c-", lw=0.8, label="command")
    axs[1].plot(t, res["shaft_speed"] * rpm, "r-", label="actual")
    axs[1].set_ylabel("propeller shaft speed [rpm]")
    axs[1].set_xlabel("time [s]")
    axs[1].legend(fontsize=8)
    axs[1].grid(True)
    axs[0].set_title("Actuators" + sub)
    paths.append(_save(fig, out / "actuators.png"))

    if "w_norm_s" in res:
        fig, axs = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True)
        axs[0].plot(t, res["w_norm_s"], label="speed channel")
        axs[0].plot(t, res["w_norm_psi"], label="heading channel")
        axs[0].set_ylabel("‖W‖ [-]")
        axs[0].legend(fontsize=8)
        axs[0].grid(True)
        axs[1].step(t, res["adapt_s"], where="post", label="speed: adapting")
        axs[1].step(t, res["adapt_psi"] + 1.5, where="post", label="heading: adapting (+1.5)")
        axs[1].set_ylabel("outside dead zone [0/1]")
        axs[1].set_xlabel("time [s]")
        axs[1].legend(fontsize=8)
        axs[1].grid(True)
        axs[0].set_title("Adaptive element: weight norm and dead-zone activity" + sub)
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


def compare_figures(results: dict[str, SimulationResult], traj: Trajectory, out: Path
                    ) -> list[Path]:
    """Overlay figures of several controllers on the same seed."""
    out = Path(out)
    paths = []
    fig, ax = plt.subplots(figsize=(6, 6))
    pn, pe = planned_path(traj)
    ax.plot(pe, pn, "k-", lw=2, label="planned path")
    for name, res in results.items():
        ax.plot(res["y_e"], res["x_n"], lw=1, label=name)
    ax.set_xlabel("y, east [m]")
    ax.set_ylabel("x, north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True)
    ax.legend(fontsize=8)
    ax.set_title("Paths of all controllers (same seed)")
    paths.append(_save(fig, out / "compare_path.png"))
    fig, axs = plt.subplots(3, 1, figsize=(7, 7.5), sharex=True)
    for name, res in results.items():
        xd, yd = desired_positions(traj, res.time)
        axs[0].plot(res.time, np.hypot(res["x_n"] - xd, res["y_e"] - yd), lw=1, label=name)
        axs[1].plot(res.time, np.degrees(res["rudder_angle"]), lw=0.8, label=name)
        axs[2].plot(res.time, res["shaft_speed"] * 60 / (2 * math.pi), lw=0.8, label=name)
    axs[0].set_ylabel("position error [m]")
    axs[0].legend(fontsize=8)
    axs[1].set_ylabel("rudder [deg]")
    axs[2].set_ylabel("shaft speed [rpm]")
    axs[2].set_xlabel("time [s]")
    for ax in axs:
        ax.grid(True)
    axs[0].set_title("Tracking error and actuators of all controllers (same seed)")
    paths.append(_save(fig, out / "compare_errors.png"))
    return paths
