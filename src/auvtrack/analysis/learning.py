"""What the adaptive element learned: per-lap errors, weight change, its own contribution.

The figure of merit of a learning element is not the weight norm ||W|| (the offline alpha sum to
zero, so an update is almost orthogonal to W and ||W|| hardly moves) but how far adaptation
moved the weights, ||W - W0||, what that change adds to the compensation now, (W - W0)^T beta,
and whether the error falls lap after lap on a path that repeats. The metrics are the
``learning`` group of :data:`auvtrack.analysis.metrics.METRICS`.
"""

from __future__ import annotations

from typing import Any

from auvtrack.analysis.metrics import evaluate
from auvtrack.analysis.signals import (  # noqa: F401  (re-exported)
    RunSignals,
    lap_of_samples,
    n_laps,
    per_lap_cruise_rms,
)
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.simulation.result import SimulationResult

__all__ = ["lap_of_samples", "per_lap_cruise_rms", "learning_metrics"]


def learning_metrics(res: SimulationResult, traj: Trajectory, scenario=None) -> dict[str, Any]:
    """The adaptation issue's metrics of one run (the ``learning`` group of the registry).

    ``per_lap_cruise_rms_m`` (the RMS position error over each lap's constant-speed part, from
    the true position and the time-parametrised plan; null for an open path),
    ``w_change_norm_speed``/``_heading`` (final ||W - W0||), ``rms_adaptive_contribution_speed``
    /``_heading`` (RMS of (W - W0)^T beta), ``rudder_saturated_fraction_cruise``,
    ``rms_shaft_accel_rad_s2`` (whole run, from the shaft-speed state). Channels without an
    adaptive element report 0 for the weight metrics.
    """
    return evaluate(RunSignals(res, traj, scenario), ("learning",))
