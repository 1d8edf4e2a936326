"""The metrics of a run, each declared once: :data:`METRICS`, a registry of :class:`MetricSpec`.

A spec holds a metric's name (its key in ``metrics.json``), label, unit and description, how it
is computed (a function of the run's :class:`~auvtrack.analysis.signals.RunSignals`, or, for a
metric another layer records, where it comes from), and where it is shown. Everything that
lists metrics is derived from it:

- ``metrics.json``: :func:`compute_metrics`, :func:`path_metrics` and
  :func:`auvtrack.analysis.learning.learning_metrics` evaluate the specs of their groups, in
  registry order (``GROUPS`` gives the order of the groups in a metrics record);
- the columns of a campaign's ``results.csv``: the specs with ``column=True``, in registry
  order (new columns go at the end of the registry: an older ``results.csv`` has a prefix of
  them and still resumes);
- the campaign summary, its paired comparisons and its figures: ``metrics_in("summary")``;
- the comparison table (``auvtrack run``/``compare``, the HTML report):
  ``metrics_in("table", mode)``; the bar charts of ``compare_metrics.png``:
  ``metrics_in("compare", mode)``.

Each view depends on the guidance mode (:data:`MODES`): ``"tracking"`` judges a run against the
timed reference point p_d(t); ``"following"`` (guidance ``los``/``ilos``) against the path
itself, which has no time along it, so the metrics of the timed reference (``modes =
("tracking",)``) are left out of its views and the cross-track error leads them. A run's
*headline error* (:data:`HEADLINES`, recorded as ``headline_metric``) is the cruise RMS
position error when tracking and the cruise RMS cross-track error when following; the
campaign's ``failure_bound_m`` applies to its maximum (the max position error, the max
|cross-track error|).

Adding a metric is one :class:`MetricSpec` in :func:`_registry` (and its test).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvtrack.analysis.signals import (  # noqa: F401  (desired_positions, ...: re-exported)
    COMPLETION_TOLERANCE_M,
    RunSignals,
    desired_positions,
    n_laps,
    per_lap_cruise_rms,
    planned_arc_length,
)
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.simulation.result import SimulationResult

__all__ = ["COMPLETION_TOLERANCE_M", "GROUPS", "HEADLINES", "MACHINE_DEPENDENT", "METRICS",
           "MODES", "MetricSpec", "VIEWS", "column_names", "compute_metrics", "desired_positions", "evaluate",
           "failure_metric", "headline", "metric", "metrics_in", "mode_of", "path_metrics",
           "planned_arc_length"]

#: Groups, in the order their metrics appear in a metrics record: ``outcome`` (status, duration),
#: ``tracking`` (position errors), ``actuation`` (rudder and shaft), ``path`` (projection onto the
#: path), ``adaptation`` (the adaptive element's logged state) — these five from
#: :func:`compute_metrics` —, ``learning`` (from ``learning_metrics``, after the fault metrics),
#: ``run`` (recorded by another layer, one value per scenario run).
GROUPS = ("outcome", "tracking", "actuation", "path", "adaptation", "learning", "run")
#: The groups :func:`compute_metrics` reports.
COMPUTED_GROUPS = GROUPS[:5]
#: Where a metric can be shown, each view in the order of its ranks.
VIEWS = ("summary", "table", "compare")
#: How a run is judged: against the timed reference (guidance ``tracking``) or against the path
#: (``los``/``ilos``: path following).
MODES = ("tracking", "following")
#: Per mode, the headline error and its maximum (what a campaign's ``failure_bound_m`` bounds).
HEADLINES = {"tracking": ("rms_position_error_cruise_m", "max_position_error_m"),
             "following": ("rms_cross_track_error_cruise_m", "max_cross_track_error_m")}
#: What leads every view in path following: the headline error, its maximum and the time the
#: path was completed (a run in path following has no time along the path: when it ends counts).
FOLLOWING_LEAD = (*HEADLINES["following"], "completion_time_s")

_NAME = re.compile(r"[a-z][a-z0-9_]*\Z")


@dataclass(frozen=True)
class MetricSpec:
    """One metric: what it is, how it is computed, where it is shown.

    Parameters
    ----------
    name : str
        Its key in ``metrics.json`` (and column of ``results.csv``), unit-suffixed by custom.
    label : str
        Short text for tables and axes, without the unit.
    unit : str
        Its unit (``"-"`` for a number without one).
    description : str
        What exactly it is: the signal, the samples, the integration rule, the conventions.
    group : str
        One of :data:`GROUPS`: which function reports it and where it sits in the record.
    compute : callable, optional
        ``compute(signals) -> value`` from the run's :class:`RunSignals`; None for a metric of
        group ``run`` that another layer records.
    source : str
        For a metric without ``compute``: who records it.
    read : callable, optional
        For a metric without ``compute``: ``read(record) -> value`` from the controller's
        metrics record (default: the record's own key ``name``).
    requires : tuple of str
        Logged signals the metric needs: it is left out of a run that did not log them.
    per_controller : bool
        Computed from each controller's own run (False: one value per scenario run, the same
        for every controller of a comparison).
    column : bool
        A column of a campaign's ``results.csv`` (otherwise in its ``extra_metrics``).
    summary, table, compare : int
        Rank in the campaign summary (its statistics and figures), the comparison table and
        the comparison bar charts; 0: not shown there.
    modes : tuple of str
        The guidance modes (:data:`MODES`) whose views show it: ``("tracking",)`` for a metric
        of the timed reference, which path following does not have.
    nan_ok : bool
        NaN is one of its values ("never"): a campaign run with it is not ``"nonfinite"``.
    machine_dependent : bool
        A wall-clock measurement (the NMPC's solve times): a rerun on another machine, or
        under another load, does not reproduce it, so a replay does not compare it.

    Examples
    --------
    >>> m = metric("rms_position_error_cruise_m")
    >>> m.axis_label, m.column, m.summary > 0
    ('cruise RMS position error [m]', True, True)
    """

    name: str
    label: str
    unit: str
    description: str
    group: str
    compute: Callable[[RunSignals], Any] | None = None
    source: str = ""
    read: Callable[[Mapping[str, Any]], Any] | None = None
    requires: tuple[str, ...] = ()
    per_controller: bool = True
    column: bool = False
    summary: int = 0
    table: int = 0
    compare: int = 0
    modes: tuple[str, ...] = MODES
    nan_ok: bool = False
    machine_dependent: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ValueError(f"metric name must be lower_snake_case, got {self.name!r}")
        if self.group not in GROUPS:
            raise ValueError(f"metric {self.name}: group must be one of {GROUPS}, got "
                             f"{self.group!r}")
        if (self.compute is None) != (self.group == "run"):
            raise ValueError(f"metric {self.name}: compute must be given for group "
                             f"{self.group!r}" if self.compute is None else
                             f"metric {self.name}: a metric of group 'run' is recorded by "
                             "another layer (give source, not compute)")
        if self.compute is None and not self.source:
            raise ValueError(f"metric {self.name}: source must name who records it")
        if not self.modes or any(m not in MODES for m in self.modes):
            raise ValueError(f"metric {self.name}: modes must be a non-empty subset of {MODES}, "
                             f"got {self.modes!r}")
        for view in VIEWS:
            rank = getattr(self, view)
            if isinstance(rank, bool) or not isinstance(rank, int) or rank < 0:
                raise ValueError(f"metric {self.name}: {view} must be an int >= 0, got "
                                 f"{rank!r}")
            if rank and not self.per_controller:
                raise ValueError(f"metric {self.name}: {view} compares controllers, so the "
                                 "metric must be per_controller")

    @property
    def axis_label(self) -> str:
        """``"label [unit]"``."""
        return f"{self.label} [{self.unit}]"

    @property
    def summary_line(self) -> str:
        """The description's first sentence (for a one-line legend in a table).

        Examples
        --------
        >>> metric("completion_time_s").summary_line
        "First time the projection comes within 0.1 m of the path's end (None if never)."
        """
        text = self.description
        cut = re.search(r"\.(\s|$)", text)
        first = text[:cut.start() + 1] if cut else text
        return first if first.count("(") == first.count(")") else text

    def value_of(self, record: Mapping[str, Any]) -> Any:
        """Its value in a controller's metrics record (``read`` or the key ``name``)."""
        return self.read(record) if self.read is not None else record.get(self.name)


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(v * v))) if v.size else float("nan")


def _max_abs(v: np.ndarray) -> float:
    return float(np.max(np.abs(v))) if v.size else float("nan")


def _rms_sq(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x ** 2))) if x.size else float("nan")


def _cruise_rms(s: RunSignals) -> float:
    return float(np.sqrt(np.mean(s.e[s.cruise] ** 2))) if np.any(s.cruise) else float("nan")


def _cruise_max(s: RunSignals) -> float:
    return float(np.max(s.e[s.cruise])) if np.any(s.cruise) else float("nan")


def _reached(s: RunSignals, of: np.ndarray) -> float:
    hit = s.speed_reached
    return float(of[hit[0]]) if hit.size else float("nan")


def _heading_change(s: RunSignals) -> float | None:
    if not getattr(s.traj.path, "closed", True):
        return None
    psi = s.res["psi"]
    return float(math.degrees(psi[s.in_lap][-1] - psi[0]))


def _saturated(rudder: np.ndarray, lim: float) -> float:
    return float(np.mean(np.abs(rudder) >= lim - math.radians(0.05)))


def _rudder_saturated(s: RunSignals) -> float:
    lim = s.rudder_limit
    return _saturated(s.res["rudder_angle"], lim) if lim else float("nan")


def _rudder_saturated_cruise(s: RunSignals) -> float:
    c = s.cruise_in_lap
    if s.rudder_limit is None or not np.any(c):
        return float("nan")
    return _saturated(s.res["rudder_angle"][c], s.rudder_limit)


def _rms_rudder_rate(s: RunSignals) -> float:
    if s.t.shape[0] <= 1:
        return 0.0
    return float(np.degrees(np.sqrt(np.mean(np.diff(s.res["rudder_angle"]) ** 2))) / s.dt)


def _completion_time(s: RunSignals) -> float | None:
    done = s.completed_at
    return float(s.t[done[0]]) if done.size else None


def _vertical_error(s) -> float:
    z = s.res["z_d"]
    if "depth_autopilot_depth_cmd" in s.res:
        want = s.res["depth_autopilot_depth_cmd"]
    elif s.scenario is not None:
        want = s.scenario.environment.depth_m
    else:
        return math.nan
    return _max_abs(z - want)


def _distance_flown(s: RunSignals) -> float:
    done = s.completed_at
    end = int(done[0]) if done.size else s.t.shape[0] - 1
    return float(s.travelled[end])


def _per_lap(s: RunSignals) -> list[float | None] | None:
    if s.lap is None:
        return None
    return per_lap_cruise_rms(s.e, s.lap, s.cruise_in_lap, n_laps(s.traj))


_CHANNELS = (("speed", "s", "m/s²"), ("heading", "psi", "rad/s²"))  # name, log suffix, unit
_FIT = "auvtrack.simulation.scenario.run_scenario (the offline LSSVM fit's test report)"


#: the NMPC's solve statistics (``auvtrack.control.mpc.solve_statistics``): key, label, unit,
#: description, whether it is a wall-clock measurement
_MPC_STATISTICS = (
    ("mpc_solve_median_ms", "median NMPC solve time", "ms",
     "Median wall-clock time of the NMPC's solve per sample (machine-dependent: the one "
     "metric a rerun does not reproduce).", True),
    ("mpc_solve_p95_ms", "95th percentile NMPC solve time", "ms",
     "95th percentile of the NMPC's wall-clock solve time per sample (machine-dependent).",
     True),
    ("mpc_solve_max_ms", "longest NMPC solve", "ms",
     "Largest wall-clock solve time of the NMPC over the run (machine-dependent).", True),
    ("mpc_solve_failures", "NMPC solves failed", "-",
     "Samples whose solve failed (non-finite or infeasible): the previous plan, shifted, was "
     "flown.", False),
    ("mpc_unconverged", "NMPC plans used unconverged", "-",
     "Samples whose plan was used without the solver's convergence (a real-time iteration "
     "every sample; the iteration limit with the dynamics satisfied).", False),
    ("mpc_overruns", "NMPC solves over the period", "-",
     "Samples whose wall-clock solve took longer than the controller period "
     "(machine-dependent).", True),
)


def _solve_statistics(s: RunSignals) -> dict[str, Any]:
    from auvtrack.control.mpc import solve_statistics

    period = s.scenario.simulation.controller_period_s if s.scenario is not None else s.dt
    return solve_statistics(s.res["mpc_solve_ms"], s.res["mpc_status"], period)


def _registry() -> tuple[MetricSpec, ...]:
    """Every metric, in the order of the columns of ``results.csv`` (append new ones)."""
    M = MetricSpec
    specs = [
        M("status", "status", "-", "The run's end: ok, or why it stopped (diverged, ...).",
          "outcome", lambda s: s.res.status),
        M("message", "message", "-", "The stop reason in words ('' for ok).", "outcome",
          lambda s: s.res.message),
        M("max_abs_error_x_m", "max |e_x| over the path", "m",
          "Largest |north error| of the true position against the plan at the same time, "
          "over the lap (t <= end of the plan).", "tracking",
          lambda s: float(np.max(np.abs(s.ex[s.in_lap]))), column=True, summary=1, table=1,
          compare=1,
          modes=("tracking",)),
        M("max_abs_error_y_m", "max |e_y| over the path", "m",
          "Largest |east error| over the lap.", "tracking",
          lambda s: float(np.max(np.abs(s.ey[s.in_lap]))), column=True, summary=2, table=2,
          compare=2,
          modes=("tracking",)),
        M("max_position_error_m", "max position error", "m",
          "Largest position error norm over the lap.", "tracking",
          lambda s: float(np.max(s.e[s.in_lap])), column=True, summary=4, compare=3,
          modes=("tracking",)),
        M("rms_position_error_lap_m", "RMS position error over the lap", "m",
          "RMS of the position error norm over the lap's samples.", "tracking",
          lambda s: float(np.sqrt(np.mean(s.e[s.in_lap] ** 2))), column=True),
        M("rms_position_error_cruise_m", "cruise RMS position error", "m",
          "RMS of the position error norm over the samples of the profile's cruise phase "
          "(NaN without any).", "tracking", _cruise_rms, column=True, summary=3, table=3,
          compare=4,
          modes=("tracking",)),
        M("max_position_error_cruise_m", "cruise max position error", "m",
          "Largest position error norm in the cruise phase (NaN without any).", "tracking",
          _cruise_max, column=True),
        M("final_position_error_m", "position error at the end of the lap", "m",
          "Position error norm at the last sample of the lap.", "tracking",
          lambda s: float(s.e[s.in_lap][-1]), column=True),
        M("distance_to_reach_speed_m", "distance to reach cruise speed", "m",
          "Ground distance flown until the ground speed (central differences of the true "
          "position) first comes within the tolerance (0.02 m/s) of the profile's peak speed "
          "(NaN if never).", "tracking", lambda s: _reached(s, s.travelled), column=True,
          table=5, nan_ok=True),
        M("time_to_reach_speed_s", "time to reach cruise speed", "s",
          "Time of that first sample (NaN if never).", "tracking",
          lambda s: _reached(s, s.t), column=True, nan_ok=True),
        M("heading_change_deg", "heading change over the path", "deg",
          "Unwrapped heading at the end of the lap minus at the start (closed paths; None "
          "for an open one).", "tracking", _heading_change, column=True, table=6),
        M("duration_s", "run duration", "s", "Time of the last sample.", "outcome",
          lambda s: float(s.t[-1]), column=True),
        M("completed", "run completed", "-", "Whether the status is ok.", "outcome",
          lambda s: bool(s.res.status == "ok"), column=True),
        M("max_abs_rudder_deg", "max |rudder|", "deg",
          "Largest |true rudder angle| over the run.", "actuation",
          lambda s: float(np.degrees(np.max(np.abs(s.res["rudder_angle"])))), column=True,
          table=7),
        M("rudder_saturated_fraction", "fraction of time rudder saturated", "-",
          "Fraction of the samples whose |rudder angle| is within 0.05 deg of the vehicle's "
          "limit (NaN without a scenario).", "actuation", _rudder_saturated, column=True,
          table=8),
        M("rms_rudder_rate_deg_s", "RMS rudder rate", "deg/s",
          "RMS of the rudder angle's sample-to-sample change divided by the sample period.",
          "actuation", _rms_rudder_rate, column=True),
        M("max_shaft_speed_rpm", "max |shaft speed|", "rpm",
          "Largest |true shaft speed| over the run.", "actuation",
          lambda s: float(np.max(np.abs(s.res["shaft_speed"])) * 60 / (2 * math.pi)),
          column=True),
    ]
    for ch, suf, _ in _CHANNELS:  # the adaptive element's weight norm, when logged
        key = f"w_norm_{suf}"
        specs += [
            M(f"w_norm_initial_{ch}", f"initial ||W|| ({ch})", "-",
              f"Weight norm of the {ch} channel's adaptive element at the first sample.",
              "adaptation", lambda s, k=key: float(s.res[k][0]), requires=(key,), column=True),
            M(f"w_norm_final_{ch}", f"final ||W|| ({ch})", "-",
              "Weight norm at the last sample.", "adaptation",
              lambda s, k=key: float(s.res[k][-1]), requires=(key,), column=True),
            M(f"w_norm_max_{ch}", f"max ||W|| ({ch})", "-", "Largest weight norm.",
              "adaptation", lambda s, k=key: float(np.max(s.res[k])), requires=(key,),
              column=True),
        ]
    for ch, suf, _ in _CHANNELS:
        key = f"adapt_{suf}"
        specs.append(M(f"adaptation_active_fraction_{ch}", f"fraction of time adapting ({ch})",
                       "-", f"Fraction of the samples at which the {ch} channel's weights "
                       "were being updated.", "adaptation",
                       lambda s, k=key: float(np.mean(s.res[k] > 0)), requires=(key,),
                       column=True))
    for ch, _, unit in _CHANNELS:
        for part in ("train", "test"):
            specs.append(M(f"lssvm_{part}_rmse_{ch}", f"offline LSSVM {part} RMSE ({ch})", unit,
                           f"RMSE of the offline {ch} LSSVM on its {part}ing samples.", "run",
                           source=_FIT, per_controller=False, column=True))
    specs += [
        M("envelope_feasible", "path inside the steady-turn envelope", "-",
          "Whether the planned turn is inside the vehicle's steady-turn envelope "
          "(the run's envelope check).", "run",
          source="auvtrack.simulation.scenario.run_scenario (the envelope check)",
          read=lambda m: (m.get("envelope") or {}).get("feasible"), per_controller=False,
          column=True),
        M("envelope_required_rudder_deg", "rudder the planned turn needs", "deg",
          "Steady-turn rudder angle of the planned turn (the envelope check).", "run",
          source="auvtrack.simulation.scenario.run_scenario (the envelope check)",
          read=lambda m: (m.get("envelope") or {}).get("required_rudder_deg"),
          per_controller=False, column=True),
        # learning_metrics: what the adaptive element learned
        M("per_lap_cruise_rms_m", "cruise RMS position error per lap", "m",
          "RMS of the position error norm over each lap's cruise samples (lap of the planned "
          "position; None for a lap without any, null for an open path).", "learning",
          _per_lap),
    ]
    for ch, suf, unit in _CHANNELS:
        wk, vk = f"w_change_{suf}", f"vad_learned_{suf}"
        specs += [
            M(f"w_change_norm_{ch}", f"final ||W - W0|| ({ch})", "-",
              "How far adaptation moved the weights by the end (0 without an adaptive element).",
              "learning", lambda s, k=wk: float(s.res[k][-1]) if k in s.res else 0.0),
            M(f"rms_adaptive_contribution_{ch}", f"RMS of (W - W0)^T beta ({ch})", unit,
              "RMS of what the weight change adds to the compensation (0 without an adaptive "
              "element).", "learning",
              lambda s, k=vk: _rms_sq(s.res[k]) if k in s.res else 0.0),
        ]
    specs += [
        M("rudder_saturated_fraction_cruise", "fraction of cruise time rudder saturated", "-",
          "As rudder_saturated_fraction, over the cruise samples of the lap (NaN without a "
          "scenario or cruise samples).", "learning", _rudder_saturated_cruise),
        M("rms_shaft_accel_rad_s2", "RMS shaft acceleration", "rad/s²",
          "RMS of the shaft speed's sample-to-sample change divided by the sample period.",
          "learning", lambda s: _rms_sq(np.diff(s.res["shaft_speed"]) / s.dt)),
        M("iae_position_m_s", "cruise IAE of the position error", "m·s",
          "Integral of the absolute position error over the cruise phase, the integral of |e| "
          "dt: the trapezoid rule on the logged cruise samples (NaN without any).", "tracking",
          lambda s: s.integrate(s.e, s.cruise), column=True, summary=5,
          modes=("tracking",)),
        M("ise_position_m2_s", "cruise ISE of the position error", "m²·s",
          "Integral of the squared position error over the cruise phase, the integral of e^2 "
          "dt: the trapezoid rule on the logged cruise samples (NaN without any).", "tracking",
          lambda s: s.integrate(s.e ** 2, s.cruise), column=True, summary=6,
          modes=("tracking",)),
        M("itae_position_m_s2", "cruise ITAE of the position error", "m·s²",
          "Time-weighted integral of the absolute position error over the cruise phase, the "
          "integral of tau |e| dt with tau = t - (start of the cruise phase, the profile's "
          "acceleration time): the trapezoid rule on the logged cruise samples (NaN without "
          "any).", "tracking",
          lambda s: s.integrate((s.t - s.cruise_start_s) * s.e, s.cruise), column=True,
          summary=7,
          modes=("tracking",)),
        M("rudder_total_variation_deg", "rudder total variation", "deg",
          "Sum of |delta_k+1 - delta_k| of the true rudder angle over the run's samples.",
          "actuation",
          lambda s: float(np.degrees(np.sum(np.abs(np.diff(s.res["rudder_angle"]))))),
          column=True, summary=8),
        M("shaft_total_variation_rpm", "shaft speed total variation", "rpm",
          "Sum of |n_k+1 - n_k| of the true shaft speed over the run's samples.", "actuation",
          lambda s: float(np.sum(np.abs(np.diff(s.res["shaft_speed"]))) * 60 / (2 * math.pi)),
          column=True, summary=9),
        M("propulsion_energy_j", "propulsion energy", "J",
          "Integral of thrust times surge speed over the run, the integral of T(n) u dt: the "
          "plant's thrust law on the logged shaft speed (propeller_thrust) times the logged "
          "surge speed relative to the water, by the trapezoid rule on the logged samples "
          "(NaN without a scenario: the vehicle gives the thrust).", "actuation",
          lambda s: s.integrate(s.thrust * s.res["u"]), requires=("shaft_speed", "u"),
          column=True, summary=10),
        # the nmpc controller's solver, from its logged solve times and status codes
        *(M(key, label, unit, desc, "actuation",
            lambda s, k=key: _solve_statistics(s)[k], requires=("mpc_solve_ms", "mpc_status"),
            column=True, machine_dependent=timed)
          for key, label, unit, desc, timed in _MPC_STATISTICS),
        M("mpc_element_w_change", "final ||W - W0|| (NMPC element)", "-",
          "How far the online identifier moved the NMPC's model-error element from its offline "
          "weights by the end (lssvm-mpc; 0 when frozen or without the element).", "learning",
          lambda s: float(s.res["element_w_change"][-1]) if "element_w_change" in s.res
          else 0.0),
        # the path metrics: the true position projected onto the path
        M("max_cross_track_error_m", "max |cross-track error|", "m",
          "Largest |signed distance| of the true position's projection onto the path "
          "(nearest point, searched near the previous one's arc length) over the run: the "
          "failure bound's metric in path following.", "path",
          lambda s: _max_abs(s.e_cross), column=True, summary=12, table=9, compare=6),
        M("rms_cross_track_error_m", "RMS cross-track error", "m",
          "RMS of the cross-track error over the run.", "path", lambda s: _rms(s.e_cross),
          column=True),
        M("max_cross_track_error_cruise_m", "cruise max |cross-track error|", "m",
          "Largest |cross-track error| at constant speed: the cruise phase in time when "
          "tracking, the cruise span of arc length when following the path.", "path",
          lambda s: _max_abs(s.e_cross[s.path_cruise]), column=True),
        M("rms_cross_track_error_cruise_m", "cruise RMS cross-track error", "m",
          "RMS of the cross-track error at constant speed: the cruise phase in time when "
          "tracking, the cruise span of arc length when following the path.", "path",
          lambda s: _rms(s.e_cross[s.path_cruise]), column=True, summary=11, table=4,
          compare=5),
        M("max_along_track_error_m", "max |along-track error|", "m",
          "Largest |s_proj - s_d(t)| (> 0 ahead of the plan); None in path following.",
          "path", lambda s: None if s.along is None else _max_abs(s.along), column=True,
          modes=("tracking",)),
        M("rms_along_track_error_m", "RMS along-track error", "m",
          "RMS of s_proj - s_d(t); None in path following.", "path",
          lambda s: None if s.along is None else _rms(s.along), column=True,
          modes=("tracking",)),
        M("path_length_m", "path length", "m", "Arc length of the whole plan.", "path",
          lambda s: float(s.traj.profile.length), column=True),
        M("distance_flown_m", "distance flown to completion", "m",
          "Ground distance until the projection first comes within 0.1 m of the path's end "
          "(the whole run if never).", "path", _distance_flown, column=True),
        M("completion_time_s", "time to complete the path", "s",
          "First time the projection comes within 0.1 m of the path's end (None if never).",
          "path", _completion_time, column=True, summary=13, table=10, compare=7,
          modes=("following",)),
        M("headline_metric", "headline error", "-",
          "The key of this record's headline error, by guidance mode: the cruise RMS position "
          "error against the timed reference when tracking, the cruise RMS cross-track error "
          "when following the path (the timed reference does not apply there).", "outcome",
          lambda s: HEADLINES[s.mode][0]),
        # a six-degree-of-freedom run's vertical plane and roll (left out of a horizontal one;
        # last: results.csv columns are appended, so older campaign folders resume)
        M("max_vertical_error_m", "max |depth error|", "m",
          "Largest |z - z_cmd| over the run: the true depth of the centre of buoyancy against "
          "the depth the run is to hold, the depth autopilot's commanded depth (its schedule, "
          "before the reference filter) or, without an autopilot, the scenario's "
          "environment.depth_m (NaN without a scenario).", "actuation", _vertical_error,
          requires=("z_d",), column=True),
        M("max_abs_pitch_deg", "max |pitch|", "deg",
          "Largest |theta| of the true pitch angle over the run.", "actuation",
          lambda s: float(np.degrees(_max_abs(s.res["theta"]))), requires=("theta",),
          column=True),
        M("max_abs_heel_deg", "max |heel|", "deg",
          "Largest |phi| of the true roll (heel) angle over the run.", "actuation",
          lambda s: float(np.degrees(_max_abs(s.res["phi"]))), requires=("phi",),
          column=True),
    ]
    return tuple(specs)


def _check(specs: tuple[MetricSpec, ...]) -> tuple[MetricSpec, ...]:
    names = [s.name for s in specs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"metric names must be unique, got {dup[0]!r} twice")
    for view in VIEWS:
        ranks = sorted(getattr(s, view) for s in specs if getattr(s, view))
        if ranks != list(range(1, len(ranks) + 1)):
            raise ValueError(f"the {view} ranks must be 1, 2, ... without gaps, got {ranks}")
    return specs


#: Every metric (see the module docstring).
METRICS: tuple[MetricSpec, ...] = _check(_registry())
MACHINE_DEPENDENT = tuple(s.name for s in METRICS if s.machine_dependent)
_BY_NAME = {s.name: s for s in METRICS}


def metric(name: str) -> MetricSpec:
    """The spec of metric ``name``.

    Examples
    --------
    >>> metric("max_abs_error_x_m").unit
    'm'
    """
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(f"metric must be one of the registry's names, got {name!r}") from None


def mode_of(record_or_following: Any) -> str:
    """The mode (:data:`MODES`) of a metrics record (its ``headline_metric``; a record without
    one, written before it was recorded, is ``"tracking"``), of a guidance mode name or of a
    ``following`` flag.

    Examples
    --------
    >>> mode_of({"headline_metric": "rms_cross_track_error_cruise_m"}), mode_of("ilos")
    ('following', 'following')
    >>> mode_of({"max_abs_error_x_m": 0.1}), mode_of("tracking"), mode_of(False)
    ('tracking', 'tracking', 'tracking')
    """
    x = record_or_following
    if isinstance(x, Mapping):
        return "following" if x.get("headline_metric") == HEADLINES["following"][0] \
            else "tracking"
    if isinstance(x, str):
        return x if x in MODES else "following"  # guidance los, ilos
    return "following" if x else "tracking"


def headline(mode: str = "tracking") -> MetricSpec:
    """The headline error of ``mode`` (:data:`HEADLINES`).

    Examples
    --------
    >>> headline("following").label, headline().label
    ('cruise RMS cross-track error', 'cruise RMS position error')
    """
    return metric(HEADLINES[_check_mode(mode)][0])


def failure_metric(mode: str = "tracking") -> MetricSpec:
    """The metric a campaign's ``failure_bound_m`` bounds in ``mode``: the maximum of its
    headline error over the run (:data:`HEADLINES`).

    Examples
    --------
    >>> failure_metric("following").name
    'max_cross_track_error_m'
    """
    return metric(HEADLINES[_check_mode(mode)][1])


def _check_mode(mode: str) -> str:
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    return mode


def metrics_in(view: str, mode: str | tuple[str, ...] = "tracking") -> tuple[MetricSpec, ...]:
    """The metrics shown in ``view`` (one of :data:`VIEWS`) for runs of ``mode`` (one of
    :data:`MODES`, or several: a campaign that varies the guidance mode shows the metrics of
    each), in the order of their ranks; in path following :data:`FOLLOWING_LEAD` leads
    (tracking keeps the order its views have always had: the campaign summary's bootstrap
    draws follow it).

    Examples
    --------
    >>> [m.name for m in metrics_in("summary")][:2]
    ['max_abs_error_x_m', 'max_abs_error_y_m']
    >>> [m.name for m in metrics_in("compare", "following")]
    ['rms_cross_track_error_cruise_m', 'max_cross_track_error_m', 'completion_time_s']
    """
    if view not in VIEWS:
        raise ValueError(f"view must be one of {VIEWS}, got {view!r}")
    modes = (mode,) if isinstance(mode, str) else tuple(mode)
    for m in modes:
        _check_mode(m)
    lead = FOLLOWING_LEAD if modes == ("following",) else ()
    specs = [s for s in METRICS if getattr(s, view) and any(m in s.modes for m in modes)]
    return tuple(sorted(specs, key=lambda s: (s.name not in lead,
                                              lead.index(s.name) if s.name in lead else 0,
                                              getattr(s, view))))


def column_names() -> tuple[str, ...]:
    """The metric columns of a campaign's ``results.csv``, in order.

    Examples
    --------
    >>> column_names()[:3]
    ('max_abs_error_x_m', 'max_abs_error_y_m', 'max_position_error_m')
    """
    return tuple(s.name for s in METRICS if s.column)


def evaluate(signals: RunSignals, groups: tuple[str, ...]) -> dict[str, Any]:
    """The metrics of ``groups`` (in that order, each in registry order) of one run; a metric
    whose ``requires`` the run did not log is left out.

    Examples
    --------
    >>> from auvtrack.guidance.paths import LinePath
    >>> traj = Trajectory.along(LinePath((0.0, 0.0), 0.0, 20.0), 1.0, 0.5)
    >>> t = np.arange(0.0, traj.duration, 0.1)
    >>> north, east = desired_positions(traj, t)
    >>> res = SimulationResult(t, np.column_stack([north, east + 0.3]), ("x_n", "y_e"),
    ...                        ("m", "m"))
    >>> round(evaluate(RunSignals(res, traj), ("path",))["rms_cross_track_error_m"], 9)
    0.3
    """
    out: dict[str, Any] = {}
    for g in groups:
        for s in METRICS:
            if s.group == g and all(k in signals.res for k in s.requires):
                out[s.name] = s.compute(signals)  # type: ignore[misc]
    return out


def path_metrics(res: SimulationResult, traj: Trajectory, path_following: bool = False
                 ) -> dict[str, Any]:
    """Cross-track and along-track errors of the TRUE position against the planned path, and
    time and distance to complete it (the ``path`` group of :data:`METRICS`).

    Each true position is projected onto the path (nearest point, searched near the previous
    one's arc length: :func:`auvtrack.guidance.paths.project_track`); the cross-track error is
    its signed distance (> 0 to starboard of the path), the along-track error s_proj - s_d(t)
    (> 0 ahead of the plan; None in path following, which has no time constraint). "cruise"
    is the constant-speed part: the profile's cruise phase in time when tracking, the cruise
    span of arc length when following the path. ``completion_time_s`` is the first time the
    projection comes within ``COMPLETION_TOLERANCE_M`` of the path's end (None if never);
    ``distance_flown_m`` the ground distance until then (the whole run if never).

    Examples
    --------
    >>> from auvtrack.guidance.paths import LinePath
    >>> traj = Trajectory.along(LinePath((0.0, 0.0), 0.0, 20.0), 1.0, 0.5)
    >>> t = np.arange(0.0, traj.duration + 1.0, 0.1)
    >>> north = np.array([traj.at(v).north for v in t])
    >>> east = np.full_like(t, 0.3)  # 0.3 m to starboard, on time
    >>> data = np.column_stack([north, east])
    >>> res = SimulationResult(t, data, ("x_n", "y_e"), ("m", "m"))
    >>> m = path_metrics(res, traj)
    >>> round(m["rms_cross_track_error_m"], 9), round(m["max_along_track_error_m"], 9)
    (0.3, 0.0)
    """
    return evaluate(RunSignals(res, traj, following=path_following), ("path",))


def compute_metrics(res: SimulationResult, traj: Trajectory, scenario=None,
                    speed_tolerance: float = 0.02) -> dict[str, Any]:
    """The metrics of groups :data:`COMPUTED_GROUPS` of one run (each described in
    :data:`METRICS`): the outcome, the position errors against the plan, the actuators, the
    path metrics (path following when the scenario's guidance mode is not tracking) and the
    adaptive element's logged state; ``speed_tolerance`` [m/s] is that of
    ``distance_to_reach_speed_m``.

    Examples
    --------
    >>> from auvtrack.guidance.paths import LinePath
    >>> traj = Trajectory.along(LinePath((0.0, 0.0), 0.0, 20.0), 1.0, 0.5)
    >>> t = np.arange(0.0, traj.duration, 0.1)
    >>> north, east = desired_positions(traj, t)
    >>> zero = np.zeros_like(t)
    >>> res = SimulationResult(t, np.column_stack([north, east + 0.3, zero, zero, zero]),
    ...                        ("x_n", "y_e", "psi", "rudder_angle", "shaft_speed"), ("-",) * 5)
    >>> round(compute_metrics(res, traj)["rms_position_error_cruise_m"], 9)
    0.3
    """
    return evaluate(RunSignals(res, traj, scenario, speed_tolerance=speed_tolerance),
                    COMPUTED_GROUPS)
