"""The plant as the loop sees it: vehicle + actuators + the environment acting on it."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvtrack.vehicles.remus100 import HullStrips, Remus100Params, dynamics, hull_strips


@dataclass(frozen=True)
class Plant:
    """Vehicle, one realisation of current and waves, and the depth it runs at.

    ``current`` needs ``velocity_ned(t) -> (north, east)``; ``waves`` needs
    ``loads(t, x_n, y_e, psi, depth, strip_x, strip_volume, ...) -> (3,)``. Either may be None.
    ``extra_load`` (optional) is a callable ``(t, x) -> (X, Y, N)`` for test disturbances.
    ``changed`` (optional) is the vehicle after a change (``Remus100Params.changed``) that
    applies from ``change_start_s`` on (:meth:`vehicle_at`); the hull strips stay the original
    vehicle's (the change leaves the hull's shape alone).

    Examples
    --------
    >>> from auvtrack.vehicles import Remus100Params
    >>> p = Remus100Params()
    >>> plant = Plant(p, changed=p.changed(mass_factor=1.5), change_start_s=10.0)
    >>> plant.vehicle_at(9.9) is p, round(plant.vehicle_at(10.0).izz / p.izz, 12)
    (True, 1.5)
    """

    vehicle: Remus100Params
    current: Any = None
    waves: Any = None
    depth_m: float = 2.0
    strips: HullStrips = field(default=None)  # type: ignore[assignment]
    extra_load: Any = None
    changed: Remus100Params | None = None
    change_start_s: float = 0.0

    def __post_init__(self) -> None:
        if not np.isfinite(self.depth_m) or self.depth_m < 0:
            raise ValueError(f"depth_m must be >= 0, got {self.depth_m!r}")
        if not (np.isfinite(self.change_start_s) and self.change_start_s >= 0):
            raise ValueError(f"plant_change.start_s must be >= 0, got {self.change_start_s!r}")
        if self.strips is None:
            object.__setattr__(self, "strips", hull_strips(self.vehicle))

    def current_ned(self, t: float) -> tuple[float, float]:
        if self.current is None:
            return (0.0, 0.0)
        vn, ve = self.current.velocity_ned(t)
        return (float(vn), float(ve))

    def wave_load(self, t: float, x: np.ndarray) -> tuple[float, float, float]:
        if self.waves is None:
            return (0.0, 0.0, 0.0)
        tau = self.waves.loads(t, x[0], x[1], x[2], self.depth_m, self.strips.x, self.strips.volume)
        return (float(tau[0]), float(tau[1]), float(tau[2]))

    def derivative(self, t: float, x: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """x' = f(t, x, u) with the environment evaluated at this stage."""
        tau = self.wave_load(t, x)
        if self.extra_load is not None:
            e = self.extra_load(t, x)
            tau = (tau[0] + e[0], tau[1] + e[1], tau[2] + e[2])
        return dynamics(t, x, cmd, self.vehicle_at(t), self.current_ned(t), tau)

    def vehicle_at(self, t: float) -> Remus100Params:
        """The vehicle's parameters at time ``t`` [s]."""
        if self.changed is not None and t >= self.change_start_s:
            return self.changed
        return self.vehicle
