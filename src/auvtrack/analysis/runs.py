"""Scenario runs with their metrics: ``run_scenario`` of ``auvtrack.simulation.scenario`` with
each evaluation run's metrics computed here, in the analysis layer (the simulation layer does
not import analysis).

``run_metrics`` is what every evaluation run reports: ``analysis.metrics.compute_metrics``,
the fault metrics (``simulation.faults.fault_metrics``) when the scenario has faults, and
``analysis.learning.learning_metrics`` (the registry ``analysis.metrics.METRICS`` evaluated on
one :class:`~auvtrack.analysis.signals.RunSignals` of the run); ``run_scenario`` and
``evaluate_controller`` add the run's bookkeeping (seed, controller, engine, is_reference,
envelope, ``lssvm_*``) after them.
"""

from __future__ import annotations

from typing import Any

from auvtrack.simulation import scenario as _S

__all__ = ["run_metrics", "run_scenario", "evaluate_controller"]


def run_metrics(res, traj, sc) -> dict[str, Any]:
    """The metrics of one evaluation run ``res`` of scenario ``sc`` on trajectory ``traj``."""
    from auvtrack.analysis.metrics import COMPUTED_GROUPS, evaluate
    from auvtrack.analysis.signals import RunSignals

    signals = RunSignals(res, traj, sc)  # derived once for all the metrics
    m = evaluate(signals, COMPUTED_GROUPS)  # compute_metrics
    if sc.faults:  # errors during and after the faults
        from auvtrack.simulation.faults import fault_metrics

        m.update(fault_metrics(res, traj, _S.faults_of(sc)))
    m.update(evaluate(signals, ("learning",)))  # learning_metrics
    return m


def run_scenario(sc, seed: int | None = None, controllers: tuple[str, ...] | None = None,
                 progress=None) -> _S.ScenarioOutcome:
    """``auvtrack.simulation.scenario.run_scenario`` with ``run_metrics`` for every
    controller's run (``outcome.metrics[name]``)."""
    return _S.run_scenario(sc, seed, controllers, progress, metrics=run_metrics)


def evaluate_controller(sc, ctrl, seed: int, streams: dict, plant):
    """``auvtrack.simulation.scenario.evaluate_controller`` with ``run_metrics``."""
    return _S.evaluate_controller(sc, ctrl, seed, streams, plant, metrics=run_metrics)
