"""Plant models: the REMUS 100 horizontal-plane vehicle, its actuators and hull geometry."""

from auvtrack.vehicles.remus100 import (
    INPUT_LABELS,
    INPUT_UNITS,
    STATE_LABELS,
    STATE_UNITS,
    VEHICLES,
    HullStrips,
    Remus100Params,
    dynamics,
    get_vehicle,
    hull_strips,
    hydrodynamic_forces,
    kinetic_energy,
)

__all__ = [
    "INPUT_LABELS", "INPUT_UNITS", "STATE_LABELS", "STATE_UNITS", "VEHICLES", "HullStrips",
    "Remus100Params", "dynamics", "get_vehicle", "hull_strips", "hydrodynamic_forces",
    "kinetic_energy",
]

from auvtrack.vehicles.envelope import EnvelopeResult, envelope, steady_turn  # noqa: E402

# the manoeuvres (turning circle, zig-zag) run the closed loop: auvtrack.simulation.maneuvers
__all__ += ["EnvelopeResult", "envelope", "steady_turn"]

from auvtrack.vehicles.hull import MyringHull, TableHull  # noqa: E402
from auvtrack.vehicles.remus100 import load_vehicle  # noqa: E402
from auvtrack.vehicles.vehicle_file import VehicleFileError, shipped_vehicles  # noqa: E402

__all__ += ["MyringHull", "TableHull", "VehicleFileError", "load_vehicle", "shipped_vehicles"]
