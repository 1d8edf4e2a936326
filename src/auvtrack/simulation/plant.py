"""The plant as the loop sees it: vehicle + actuators + the environment acting on it.

Its numerics are two kernels on the plant's typed record (:attr:`Plant.record`): the state
derivative with current and waves evaluated at the stage (:func:`plant_derivative`) and the
fixed RK4 substeps of one controller period with the command held (:func:`plant_steps`), which
the compiled closed loop, the Python loop and the Gymnasium environment all step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np

from auvtrack._jit import jit
from auvtrack.environment.current import CurrentRecord, current_kernel, current_record
from auvtrack.environment.waves import WaveRecord, wave_kernel, wave_record
from auvtrack.vehicles.remus100 import (
    HullStrips,
    Remus100Params,
    VehicleRecord,
    dynamics_kernel,
    hull_strips,
)


class PlantRecord(NamedTuple):
    """The plant as the kernels read it: the vehicle, the changed vehicle from ``t_change``
    [s] on (``inf``: no change), the current and the waves on the hull."""

    vehicle: VehicleRecord
    changed: VehicleRecord
    t_change: float
    current: CurrentRecord
    waves: WaveRecord


@jit
def plant_derivative(t, x, cmd, p, v, anchor, wbuf, wa, work, ex, ey, en, out):
    """x' into ``out`` (8,) with vehicle record ``v``, the current and waves of plant record
    ``p`` at ``t``, and an extra body-frame load (ex, ey, en). ``anchor``: evaluate the wave
    phases afresh (an RK4 step's first stage; see ``waves.wave_kernel``); ``wbuf`` (9, N) and
    ``wa`` (3,) the wave kernel's scratch, ``work`` (>= 5) scratch."""
    cur = work[0:2]
    tau = work[2:5]
    if p.waves.has:
        wave_kernel(t, x[0], x[1], x[2], p.waves, anchor, wbuf, wa, tau)
    else:
        tau[0] = 0.0
        tau[1] = 0.0
        tau[2] = 0.0
    current_kernel(t, p.current, cur)
    dynamics_kernel(x, cmd, v, cur[0], cur[1], tau[0] + ex, tau[1] + ey, tau[2] + en, out)


@jit
def plant_steps(t, x, cmd, h, substeps, p, wbuf, wa, work):
    """``substeps`` RK4 steps of ``h`` [s] from ``t`` with ``cmd`` held, ``x`` in place; every
    stage uses the vehicle of its own time. ``work`` (>= 45) scratch."""
    xs = work[0:8]
    k1 = work[8:16]
    k2 = work[16:24]
    k3 = work[24:32]
    k4 = work[32:40]
    sc = work[40:45]
    for i in range(substeps):
        ti = t + i * h
        hh = 0.5 * h
        v0 = p.vehicle if ti < p.t_change else p.changed
        vm = p.vehicle if ti + hh < p.t_change else p.changed
        v1 = p.vehicle if ti + h < p.t_change else p.changed
        plant_derivative(ti, x, cmd, p, v0, True, wbuf, wa, sc, 0.0, 0.0, 0.0, k1)
        for q in range(8):
            xs[q] = x[q] + hh * k1[q]
        plant_derivative(ti + hh, xs, cmd, p, vm, False, wbuf, wa, sc, 0.0, 0.0, 0.0, k2)
        for q in range(8):
            xs[q] = x[q] + hh * k2[q]
        plant_derivative(ti + hh, xs, cmd, p, vm, False, wbuf, wa, sc, 0.0, 0.0, 0.0, k3)
        for q in range(8):
            xs[q] = x[q] + h * k3[q]
        plant_derivative(ti + h, xs, cmd, p, v1, False, wbuf, wa, sc, 0.0, 0.0, 0.0, k4)
        h6 = h / 6.0
        for q in range(8):
            x[q] = x[q] + h6 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])


class PlantStepper:
    """Preallocated scratch for stepping a plant record from Python (:meth:`step`).

    Examples
    --------
    >>> from auvtrack.vehicles import Remus100Params
    >>> st = PlantStepper(Plant(Remus100Params()).record)
    >>> x = np.zeros(8)
    >>> st.step(0.0, x, np.array([100.0, 0.0]), 0.025, 2)
    >>> bool(x[6] > 0)
    True
    """

    def __init__(self, record: PlantRecord) -> None:
        self.record = record
        self.wbuf = np.empty((9, max(record.waves.wv.shape[1], 1)))
        self.wa = np.zeros(3)
        self.work = np.empty(45)

    def step(self, t: float, x: np.ndarray, cmd: np.ndarray, h: float, substeps: int) -> None:
        """Advance ``x`` (float64 (8,), in place) by ``substeps`` RK4 steps of ``h``."""
        plant_steps(float(t), x, cmd, float(h), int(substeps), self.record, self.wbuf, self.wa,
                    self.work)


@dataclass(frozen=True)
class Plant:
    """Vehicle, one realisation of current and waves, and the depth it runs at.

    ``current`` is None, a :class:`~auvtrack.environment.current.CurrentRealisation` or any
    object with ``velocity_ned(t)`` and a ``record`` (:class:`CurrentRecord`); ``waves`` None
    or a :class:`~auvtrack.environment.waves.WaveField`.
    ``extra_load`` (optional) is a callable ``(t, x) -> (X, Y, N)`` for test disturbances; a
    Python callable, so a plant with one is stepped by the Python loop.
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

    @cached_property
    def record(self) -> PlantRecord:
        """The kernels' typed record of this plant (:class:`PlantRecord`)."""
        changed = self.vehicle if self.changed is None else self.changed
        t_change = math.inf if self.changed is None else float(self.change_start_s)
        return PlantRecord(self.vehicle.record, changed.record, t_change,
                           current_record(self.current),
                           wave_record(self.waves, float(self.depth_m), self.strips.x,
                                       self.strips.volume))

    def derivative(self, t: float, x: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """x' = f(t, x, u) with the environment evaluated at this stage."""
        e = (0.0, 0.0, 0.0) if self.extra_load is None else self.extra_load(t, x)
        p = self.record
        out = np.empty(8)
        plant_derivative(float(t), np.asarray(x, dtype=np.float64),
                         np.asarray(cmd, dtype=np.float64), p,
                         p.vehicle if t < p.t_change else p.changed, True,
                         np.empty((9, max(p.waves.wv.shape[1], 1))), np.zeros(3), np.empty(5),
                         float(e[0]), float(e[1]), float(e[2]), out)
        return out

    def vehicle_at(self, t: float) -> Remus100Params:
        """The vehicle's parameters at time ``t`` [s]."""
        if self.changed is not None and t >= self.change_start_s:
            return self.changed
        return self.vehicle
