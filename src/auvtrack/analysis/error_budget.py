"""What limits tracking on a scenario: an error budget over seeds.

Each row runs one controller on the same seeds (same current, waves and sensor draws) with one
thing changed, so that the rows can be compared with each other:

* the controllers as configured (``di-pd``, ``di-pd-lssvm-frozen``, ``adaptive-lssvm``);
* ``di-pd`` with a perfect nominal model (coefficient errors 0, sway-yaw coupling on);
* if the scenario does not use it, both DI controllers with the thrust-critical ramp rule
  (``controller.loop``, margin 0.2: no PD throttle-back on a ramp that needs > 80 % of the
  thrust);
* ``ideal-compensator``: DI + PD whose compensation is the inversion error itself, measured
  exactly one controller period late (:class:`IdealCompensator`). It knows what no learning
  element can (the waves' phase included), so its error bounds from below what any
  compensator of the inversion error can reach on this loop;
* calm water (no current, no waves) for ``di-pd`` and ``adaptive-lssvm``;
* more actuator authority (a larger rudder limit and a stronger propeller) for both.

If the ideal compensator leaves most of DI + PD's error, that error is not the inversion
error's: it comes from the loop (saturation, guidance, start-up), and a better learning
element cannot remove it.

Examples
--------
>>> from auvtrack.scenarios.config import load_scenario
>>> rows = error_budget(load_scenario("paper"), seeds=(1,))  # doctest: +SKIP
>>> print(format_budget(rows))  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from auvtrack.control.ideal import IdealCompensator
from auvtrack.simulation.scenario import ideal_compensator

__all__ = ["IdealCompensator", "BudgetRow", "error_budget", "format_budget", "ideal_compensator",
           "plot_budget"]


@dataclass(frozen=True)
class BudgetRow:
    """One row of the budget: a controller under one change, metrics per seed."""

    label: str
    controller: str
    overrides: tuple[str, ...]
    seeds: tuple[int, ...]
    metrics: tuple[dict[str, Any], ...]

    def values(self, key: str) -> np.ndarray:
        return np.array([float(m[key]) for m in self.metrics])

    def to_dict(self) -> dict[str, Any]:
        keep = ("rms_position_error_cruise_m", "max_abs_error_x_m", "max_abs_error_y_m",
                "distance_to_reach_speed_m", "heading_change_deg", "rudder_saturated_fraction",
                "status", "engine")
        return {"label": self.label, "controller": self.controller,
                "overrides": list(self.overrides), "seeds": list(self.seeds),
                "metrics": [{k: m.get(k) for k in keep} for m in self.metrics]}


PERFECT_MODEL = ("controller.model_errors.damping=0", "controller.model_errors.added_mass=0",
                 "controller.model_errors.rudder=0",
                 "controller.model_errors.sway_yaw_coupling=true")
CALM = ("current.speed_m_s=0", 'waves.spectrum="none"')


def _run_ideal(sc, seed: int) -> dict[str, Any]:
    """``run_scenario``'s evaluation run for the ideal compensator (the Python loop)."""
    from auvtrack.analysis.runs import evaluate_controller
    from auvtrack.simulation import scenario as S

    streams = S.rngs(seed)
    plant = S.make_plant(sc, streams["current"], streams["waves"], S.run_duration(sc),
                         S.faults_of(sc), changed=True)
    return evaluate_controller(sc, ideal_compensator(sc), seed, streams, plant)[1]


def check_authority(authority: tuple[float, float]) -> tuple[float, float]:
    """(rudder limit [deg] in (0, 60), top-speed factor in (0, 3]) or a ValueError."""
    try:
        rudder, speed_factor = (float(a) for a in authority)
    except (TypeError, ValueError):
        raise ValueError(f"authority must be (rudder limit [deg], top-speed factor), got "
                         f"{authority!r}") from None
    if not (0 < rudder < 60 and 0 < speed_factor <= 3):
        raise ValueError(f"authority: the rudder limit must be in (0, 60) deg and the top-speed "
                         f"factor in (0, 3], got {rudder:g} deg and {speed_factor:g}")
    return rudder, speed_factor


def error_budget(sc, seeds: Sequence[int] = tuple(range(1, 11)),
                 authority: tuple[float, float] = (40.0, 1.5),
                 progress: Callable[[str], None] | None = None,
                 on_seed: Callable[[list[BudgetRow]], None] | None = None) -> list[BudgetRow]:
    """The rows described in the module docstring, for scenario ``sc`` on ``seeds``.

    ``authority``: (rudder limit [deg], factor on the top speed, i.e. on the maximum shaft
    speed; the maximum thrust grows with its square) of the more-authority rows.
    ``on_seed`` is called with the rows so far after every seed (to save partial results).
    """
    from auvtrack.analysis.runs import run_scenario

    seeds = tuple(int(s) for s in seeds)
    if not seeds or min(seeds) < 0:
        raise ValueError(f"seeds must be a non-empty list of integers >= 0, got {seeds!r}")
    rudder, speed_factor = check_authority(authority)
    top = sc.vehicle.top_speed_m_s * speed_factor
    more = (f"vehicle.rudder_limit_deg={rudder:g}", f"vehicle.top_speed_m_s={top:g}")
    plan = [("as configured", None, ()), ("perfect nominal model", "di-pd", PERFECT_MODEL)]
    if sc.controller.loop.thrust_critical_margin == 0.0:
        plan.append(("thrust-critical ramp rule (margin 0.2)", None,
                     ("controller.loop.thrust_critical_margin=0.2",)))
    plan += [("calm water", None, CALM),
            (f"more authority (rudder {rudder:g} deg, thrust x{speed_factor ** 2:.2f})", None, more)]
    base_dump = sc.model_dump(mode="json")
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    overrides_of = {label: tuple(ov) for label, _, ov in plan}
    done: list[int] = []

    def rows() -> list[BudgetRow]:
        out = [BudgetRow(label, name, overrides_of.get(label, ()), tuple(done), tuple(ms))
               for (label, name), ms in groups.items()]
        order = ["as configured", "perfect nominal model", "ideal compensator",
                 "thrust-critical ramp rule", "calm water", "more authority"]
        return sorted(out, key=lambda r: next(i for i, o in enumerate(order)
                                              if r.label.startswith(o)))

    for seed in seeds:
        for label, only, overrides in plan:
            variant = _with(base_dump, overrides)
            names = (only,) if only else (("di-pd", "di-pd-lssvm-frozen", "adaptive-lssvm")
                                          if label == "as configured"
                                          else ("di-pd", "adaptive-lssvm"))
            out = run_scenario(variant, seed=seed, controllers=names)
            for name in names:
                groups.setdefault((label, name), []).append(out.metrics[name])
            if label == "perfect nominal model":
                groups.setdefault(("ideal compensator", "ideal-compensator"), []).append(
                    _run_ideal(sc, seed))
        done.append(seed)
        if progress:
            progress(f"error budget: seed {seed} done ({len(done)} of {len(seeds)})")
        if on_seed:
            on_seed(rows())
    return rows()


def _with(dump: dict, overrides: Sequence[str]):
    """The scenario of ``dump`` with ``--set``-style overrides (validated like a file)."""
    from auvtrack.scenarios.config import apply_overrides, scenario_from_dict

    return scenario_from_dict(apply_overrides(dump, list(overrides)), dump.get("name", ""))


def format_budget(rows: Sequence[BudgetRow]) -> str:
    """A table: cruise RMS (mean, range), its ratio to the same row group's DI + PD, reach."""
    ref = {r.label: r for r in rows if r.controller == "di-pd"}
    base = ref.get("as configured")
    w = max([24] + [len(r.label) for r in rows])
    lines = [f"{'row':{w}s} {'controller':20s} {'cruise RMS [m] mean (min-max)':>30s} "
             f"{'/ DI+PD as configured':>22s} {'reach [m] mean (max)':>21s}"]
    for r in rows:
        cr = r.values("rms_position_error_cruise_m")
        reach = r.values("distance_to_reach_speed_m")
        ratio = ""
        if base is not None:
            q = cr / base.values("rms_position_error_cruise_m")
            ratio = f"{q.mean():.2f} ({q.min():.2f}-{q.max():.2f})"
        lines.append(f"{r.label:{w}s} {r.controller:20s} "
                     f"{f'{cr.mean():.3f} ({cr.min():.3f}-{cr.max():.3f})':>30s} {ratio:>22s} "
                     f"{f'{reach.mean():.2f} ({reach.max():.2f})':>21s}")
    return "\n".join(lines)


def plot_budget(rows: Sequence[BudgetRow], path) -> Path:
    """Horizontal bars: cruise RMS per row, mean with the seeds' range as a whisker."""
    from auvtrack.analysis.figures import _save, plt

    labels = [f"{r.label}: {r.controller}" for r in rows]
    vals = [r.values("rms_position_error_cruise_m") for r in rows]
    mean = np.array([v.mean() for v in vals])
    lo = np.maximum(mean - np.array([v.min() for v in vals]), 0.0)  # >= 0 despite rounding
    hi = np.maximum(np.array([v.max() for v in vals]) - mean, 0.0)
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(rows) + 1.6))
    y = np.arange(len(rows))[::-1]
    colours = {"di-pd": "tab:gray", "di-pd-lssvm-frozen": "tab:olive",
               "adaptive-lssvm": "tab:blue", "ideal-compensator": "tab:green"}
    ax.barh(y, mean, xerr=np.vstack([lo, hi]), capsize=3,
            color=[colours.get(r.controller, "tab:purple") for r in rows])
    for yi, m, h in zip(y, mean, hi, strict=True):
        ax.text(m + h, yi, f"  {m:.3f}", va="center", ha="left", fontsize=8)
    ax.set_xlim(0, 1.15 * float(np.max(mean + hi)) if len(rows) else 1)
    ax.set_yticks(y, labels, fontsize=8)
    ax.set_xlabel("cruise-phase RMS position error [m] (bar: mean over seeds, whisker: range)")
    n = len(rows[0].seeds) if rows else 0
    ax.set_title(f"Error budget over {n} seed(s): what limits tracking")
    ax.grid(axis="x", alpha=0.3)
    return _save(fig, Path(path))
