"""Writing a run's outputs: metrics.json, time series, the fitted LSSVM, figures, summary."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack.simulation.io import atomic_write_bytes, atomic_write_json

SUMMARY_KEYS = (
    ("max_abs_error_x_m", "max |e_x| over the lap [m]"),
    ("max_abs_error_y_m", "max |e_y| over the lap [m]"),
    ("rms_position_error_cruise_m", "cruise RMS position error [m]"),
    ("rms_cross_track_error_cruise_m", "cruise RMS cross-track error [m]"),
    ("distance_to_reach_speed_m", "distance to reach cruise speed [m]"),
    ("heading_change_deg", "heading change over the lap [deg]"),
    ("max_abs_rudder_deg", "max |rudder| [deg]"),
    ("rudder_saturated_fraction", "fraction of time rudder saturated"),
)


def save_lssvm(path: Path, outcome) -> Path:
    """The fitted LSSVM elements (centres, scaling, offline and final weights) as .npz."""
    arrays: dict[str, Any] = {}
    meta = {}
    final = {}
    for name, res in outcome.results.items():
        final[name] = res
    for ch, rep in outcome.training.items():
        model = outcome.models[ch]
        arrays[f"{ch}_centres_scaled"] = np.asarray(model.support_vectors_)
        arrays[f"{ch}_weights_offline"] = np.asarray(model.weights_)
        arrays[f"{ch}_feature_mean"] = rep.X_train.mean(axis=0)
        meta[ch] = rep.summary()
    buf = io.BytesIO()
    np.savez(buf, meta=np.array(json.dumps(meta)), **arrays)
    return atomic_write_bytes(path, buf.getvalue())


def write_run(outcome, out: Path, figures: bool = True) -> list[Path]:
    from auvtrack.simulation.scenario import trajectory_of

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    traj = trajectory_of(outcome.scenario)
    if len(outcome.results) == 1:
        (name, res), = outcome.results.items()
        m = dict(outcome.metrics[name])
        m["vehicle_note"] = outcome.scenario.vehicle.note
        written.append(atomic_write_json(out / "metrics.json", m))
        written.append(res.write_csv(out / "timeseries.csv"))
        written.append(res.save(out / "result.npz"))
        if outcome.training:
            written.append(save_lssvm(out / "lssvm.npz", outcome))
        if figures:
            from auvtrack.analysis.figures import run_figures

            written += run_figures(res, traj, out, outcome.training, title=name,
                                   paper_bound=outcome.scenario.name == "paper")
    else:
        m = {"seed": outcome.seed, "envelope": outcome.envelope,
             "vehicle_note": outcome.scenario.vehicle.note,
             "controllers": outcome.metrics}
        written.append(atomic_write_json(out / "metrics.json", m))
        for name, res in outcome.results.items():
            written.append(res.write_csv(out / f"timeseries_{name}.csv"))
        if outcome.training:
            written.append(save_lssvm(out / "lssvm.npz", outcome))
        if figures:
            from auvtrack.analysis.figures import compare_figures, run_figures

            written += compare_figures(outcome.results, traj, out)
            if "adaptive-lssvm" in outcome.results:
                written += run_figures(outcome.results["adaptive-lssvm"], traj,
                                       out / "adaptive-lssvm", outcome.training,
                                       title="adaptive-lssvm",
                                       paper_bound=outcome.scenario.name == "paper")
    return written


def summary_table(metrics: dict[str, dict[str, Any]]) -> str:
    names = list(metrics)
    width = max(len(lab) for _, lab in SUMMARY_KEYS) + 2
    lines = [" " * width + "".join(f"{n:>20}" for n in names)]
    for key, lab in SUMMARY_KEYS:
        row = f"{lab:<{width}}"
        for n in names:
            v = metrics[n].get(key, float("nan"))
            row += f"{v:>20.3f}" if isinstance(v, float) else f"{v!s:>20}"
        lines.append(row)
    lines.append(f"{'status':<{width}}" + "".join(f"{metrics[n]['status']:>20}" for n in names))
    return "\n".join(lines)
