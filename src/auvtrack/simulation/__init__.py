"""The simulation loop, integrators, sensors and the result object."""

from auvtrack.simulation.integrators import integrate_zoh, rk4_step
from auvtrack.simulation.loop import Controller, OpenLoop, check_timing, simulate
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.result import SimulationResult
from auvtrack.simulation.sensors import MEASUREMENT_LABELS, MEASUREMENT_UNITS, SensorParams, measure

__all__ = [
    "Controller", "OpenLoop", "Plant", "SimulationResult", "SensorParams", "MEASUREMENT_LABELS",
    "MEASUREMENT_UNITS", "check_timing", "integrate_zoh", "measure", "rk4_step", "simulate",
]
