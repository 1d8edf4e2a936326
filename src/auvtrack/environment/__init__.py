"""Environment block: ocean current and irregular waves acting on the vehicle.

Current (:mod:`~auvtrack.environment.current`): constant or first-order Gauss-Markov in speed and
direction, realised once per run on a grid. Waves (:mod:`~auvtrack.environment.waves`,
:mod:`~auvtrack.environment.sea_states`): ITTC/Pierson-Moskowitz and JONSWAP spectra, WMO
presets, seeded components and the first-order strip-theory loads on a submerged hull.
Directions are the direction the water flows / waves travel *toward*, clockwise from north.
"""

from auvtrack.environment.current import (
    CurrentParams,
    CurrentRealisation,
    CurrentSample,
    body_current,
    body_current_derivative,
    realise_current,
)
from auvtrack.environment.sea_states import WMO_SEA_STATES, SeaState, sea_state
from auvtrack.environment.waves import (
    GRAVITY,
    REMUS_AXIAL_ADDED_MASS_COEFFICIENT,
    WATER_DENSITY,
    JonswapValidityWarning,
    WaveField,
    WaveParams,
    cylinder_strips,
    encounter_frequency,
    jonswap,
    jonswap_validity_ratio,
    pierson_moskowitz,
    realise_waves,
)

__all__ = [
    "GRAVITY",
    "REMUS_AXIAL_ADDED_MASS_COEFFICIENT",
    "WATER_DENSITY",
    "WMO_SEA_STATES",
    "CurrentParams",
    "CurrentRealisation",
    "CurrentSample",
    "JonswapValidityWarning",
    "SeaState",
    "WaveField",
    "WaveParams",
    "body_current",
    "body_current_derivative",
    "cylinder_strips",
    "encounter_frequency",
    "jonswap",
    "jonswap_validity_ratio",
    "pierson_moskowitz",
    "realise_current",
    "realise_waves",
    "sea_state",
]
