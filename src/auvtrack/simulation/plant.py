"""The plant as the loop sees it: vehicle + actuators + the environment acting on it.

Its numerics are two kernels on the plant's typed record (:attr:`Plant.record`): the state
derivative with current and waves evaluated at the stage (:func:`plant_derivative`) and the
fixed RK4 substeps of one controller period with the command held (:func:`plant_steps`), which
the compiled closed loop, the Python loop and the Gymnasium environment all step.

:class:`Plant6` is the six-degree-of-freedom vehicle's plant (:mod:`auvtrack.vehicles.sixdof`)
with its own record and RK4 steps (:func:`plant6_steps`); the loop steps either.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np

from auvtrack._jit import jit
from auvtrack.environment.current import (
    CURRENT,
    CurrentRecord,
    current_kernel,
    current_record,
    depth_factor,
)
from auvtrack.environment.waves import (
    WaveRecord,
    WaveScratch,
    make_wave_scratch,
    wave_kernel,
    wave_kernel6,
    wave_record,
)
from auvtrack.vehicles.remus100 import (
    LOAD,
    N_STATE,
    STATE,
    HullStrips,
    Remus100Params,
    VehicleRecord,
    dynamics_kernel,
    hull_strips,
)
from auvtrack.vehicles.sixdof import CURRENT as CURRENT6
from auvtrack.vehicles.sixdof import LOAD as LOAD6
from auvtrack.vehicles.sixdof import STATE as STATE6
from auvtrack.vehicles.sixdof import (
    SixDofParams,
    SixDofRecord,
    SixDofScratch,
    make_sixdof_scratch,
    rk4_stage,
    sixdof_inline_derivative,
)


class PlantRecord(NamedTuple):
    """The plant as the kernels read it: the vehicle, the changed vehicle from ``t_change``
    [s] on (``inf``: no change), the current and the waves on the hull."""

    vehicle: VehicleRecord
    changed: VehicleRecord
    t_change: float
    current: CurrentRecord
    waves: WaveRecord


class PlantScratch(NamedTuple):
    """Scratch of the plant's kernels (:func:`make_plant_scratch`): RK4's stage state ``xs``
    and slopes ``k1``..``k4`` (``STATE``), the current at a stage (``CURRENT``), the wave load
    (``LOAD``) and the wave kernel's scratch."""

    xs: np.ndarray
    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    cur: np.ndarray
    tau: np.ndarray
    waves: WaveScratch


def make_plant_scratch(record: PlantRecord) -> PlantScratch:
    """Scratch for :func:`plant_steps` and :func:`plant_derivative` on plant record ``record``.

    Examples
    --------
    >>> from auvtrack.vehicles import Remus100Params
    >>> ps = make_plant_scratch(Plant(Remus100Params()).record)
    >>> ps.k1.shape, ps.tau.shape
    ((8,), (3,))
    """
    return PlantScratch(xs=np.empty(N_STATE), k1=np.empty(N_STATE), k2=np.empty(N_STATE),
                        k3=np.empty(N_STATE), k4=np.empty(N_STATE), cur=np.empty(len(CURRENT)),
                        tau=np.empty(len(LOAD)), waves=make_wave_scratch(record.waves))


@jit
def plant_derivative(t, x, cmd, p, v, anchor, ps, ex, ey, en, out):
    """x' into ``out`` (``STATE``) with vehicle record ``v``, the current and waves of plant
    record ``p`` at ``t``, and an extra body-frame load (ex, ey, en). ``anchor``: evaluate the
    wave phases afresh (an RK4 step's first stage; see ``waves.wave_kernel``); ``ps`` scratch
    (:class:`PlantScratch`: its ``cur``, ``tau`` and ``waves``)."""
    cur = ps.cur
    tau = ps.tau
    if p.waves.has:
        wave_kernel(t, x[STATE.x_n], x[STATE.y_e], x[STATE.psi], p.waves, anchor, ps.waves, tau)
    else:
        tau[LOAD.X] = 0.0
        tau[LOAD.Y] = 0.0
        tau[LOAD.N] = 0.0
    current_kernel(t, p.current, cur)
    dynamics_kernel(x, cmd, v, cur[CURRENT.north], cur[CURRENT.east], tau[LOAD.X] + ex,
                    tau[LOAD.Y] + ey, tau[LOAD.N] + en, out)


@jit
def plant_steps(t, x, cmd, h, substeps, p, ps):
    """``substeps`` RK4 steps of ``h`` [s] from ``t`` with ``cmd`` held, ``x`` in place; every
    stage uses the vehicle of its own time. ``ps`` scratch (:class:`PlantScratch`)."""
    xs, k1, k2, k3, k4 = ps.xs, ps.k1, ps.k2, ps.k3, ps.k4
    for i in range(substeps):
        ti = t + i * h
        hh = 0.5 * h
        v0 = p.vehicle if ti < p.t_change else p.changed
        vm = p.vehicle if ti + hh < p.t_change else p.changed
        v1 = p.vehicle if ti + h < p.t_change else p.changed
        plant_derivative(ti, x, cmd, p, v0, True, ps, 0.0, 0.0, 0.0, k1)
        for q in range(N_STATE):
            xs[q] = x[q] + hh * k1[q]
        plant_derivative(ti + hh, xs, cmd, p, vm, False, ps, 0.0, 0.0, 0.0, k2)
        for q in range(N_STATE):
            xs[q] = x[q] + hh * k2[q]
        plant_derivative(ti + hh, xs, cmd, p, vm, False, ps, 0.0, 0.0, 0.0, k3)
        for q in range(N_STATE):
            xs[q] = x[q] + h * k3[q]
        plant_derivative(ti + h, xs, cmd, p, v1, False, ps, 0.0, 0.0, 0.0, k4)
        h6 = h / 6.0
        for q in range(N_STATE):
            x[q] = x[q] + h6 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])


class PlantStepper:
    """Preallocated scratch for stepping a plant record from Python (:meth:`step`).

    Examples
    --------
    >>> from auvtrack.vehicles import Remus100Params
    >>> st = PlantStepper(Plant(Remus100Params()).record)
    >>> x = np.zeros(N_STATE)
    >>> st.step(0.0, x, np.array([100.0, 0.0]), 0.025, 2)
    >>> bool(x[STATE.shaft_speed] > 0)
    True
    """

    def __init__(self, record: PlantRecord) -> None:
        self.record = record
        self.scratch = make_plant_scratch(record)

    def step(self, t: float, x: np.ndarray, cmd: np.ndarray, h: float, substeps: int) -> None:
        """Advance ``x`` (float64 ``STATE``, in place) by ``substeps`` RK4 steps of ``h``."""
        plant_steps(float(t), x, cmd, float(h), int(substeps), self.record, self.scratch)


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
        return PlantRecord(vehicle=self.vehicle.record, changed=changed.record,
                           t_change=t_change, current=current_record(self.current),
                           waves=wave_record(self.waves, float(self.depth_m), self.strips.x,
                                             self.strips.volume))

    def derivative(self, t: float, x: np.ndarray, cmd: np.ndarray) -> np.ndarray:
        """x' = f(t, x, u) with the environment evaluated at this stage."""
        e = (0.0, 0.0, 0.0) if self.extra_load is None else self.extra_load(t, x)
        p = self.record
        out = np.empty(N_STATE)
        plant_derivative(float(t), np.asarray(x, dtype=np.float64),
                         np.asarray(cmd, dtype=np.float64), p,
                         p.vehicle if t < p.t_change else p.changed, True, make_plant_scratch(p),
                         float(e[LOAD.X]), float(e[LOAD.Y]), float(e[LOAD.N]), out)
        return out

    def vehicle_at(self, t: float) -> Remus100Params:
        """The vehicle's parameters at time ``t`` [s]."""
        if self.changed is not None and t >= self.change_start_s:
            return self.changed
        return self.vehicle


# ----- the six-degree-of-freedom plant -----------------------------------------------------------
class Plant6Record(NamedTuple):
    """The 6-DOF plant as the kernels read it: the vehicle, the current (its horizontal part
    ``current``, scaled with depth by the profile's factor
    ``environment.current.depth_factor(z, ref_depth, seabed, profile_exponent)``, and a
    vertical speed ``current_down``), the waves on the hull (surge, sway, heave, pitch and yaw
    loads at the hull's depth, ``waves.wave_kernel6``) and the depth above which the vehicle
    has broached (``broach_depth``)."""

    vehicle: SixDofRecord
    current: CurrentRecord
    current_down: float
    profile_exponent: float
    seabed: float
    ref_depth: float
    waves: WaveRecord
    broach_depth: float


class Plant6Scratch(NamedTuple):
    """Scratch of the 6-DOF plant's kernels (:func:`make_plant6_scratch`): the RK4 scratch
    (:class:`~auvtrack.vehicles.sixdof.SixDofScratch`), the horizontal current (``CURRENT``),
    the 3-D current (``sixdof.CURRENT``), the wave load (``sixdof.LOAD``) and the wave kernel's
    scratch."""

    rk: SixDofScratch
    cur: np.ndarray
    cur3: np.ndarray
    tau6: np.ndarray
    waves: WaveScratch


def make_plant6_scratch(record: Plant6Record) -> Plant6Scratch:
    """Scratch for :func:`plant6_steps` on plant record ``record``."""
    return Plant6Scratch(rk=make_sixdof_scratch(), cur=np.empty(len(CURRENT)),
                         cur3=np.empty(len(CURRENT6)), tau6=np.zeros(len(LOAD6)),
                         waves=make_wave_scratch(record.waves))


@jit
def current6_kernel(t, z, p, cur, out):
    """The current at time ``t`` [s] and depth ``z`` [m] of plant record ``p`` into ``out``
    (``sixdof.CURRENT``, NED) [m/s]; ``cur`` (``CURRENT``) scratch."""
    current_kernel(t, p.current, cur)
    f = depth_factor(z, p.ref_depth, p.seabed, p.profile_exponent)
    out[CURRENT6.north] = f * cur[CURRENT.north]
    out[CURRENT6.east] = f * cur[CURRENT.east]
    out[CURRENT6.down] = p.current_down


@jit
def plant6_environment(t, x, p, anchor, ps):
    """The current (into ``ps.cur3``) and the wave load (into ``ps.tau6``) at ``t`` on state
    ``x`` (``sixdof.STATE``) of plant record ``p``; ``anchor`` as in ``waves.wave_kernel``."""
    current6_kernel(t, x[STATE6.z_d], p, ps.cur, ps.cur3)
    if p.waves.has:
        wave_kernel6(t, x[STATE6.x_n], x[STATE6.y_e], x[STATE6.z_d], x[STATE6.psi], p.waves,
                     anchor, ps.waves, ps.tau6)


@jit
def plant6_steps(t, x, cmd, h, substeps, p, ps):
    """``substeps`` RK4 steps of ``h`` [s] of the 6-DOF plant from ``t`` with ``cmd`` held,
    ``x`` in place, the current and the waves evaluated at every stage (the wave phases
    anchored at each step's first stage); ``ps`` scratch (:class:`Plant6Scratch`)."""
    rk = ps.rk
    xs, k, acc = rk.xs, rk.k, rk.acc
    hh = 0.5 * h
    for i in range(substeps):
        ti = t + i * h
        for stage in range(4):
            ts = ti if stage == 0 else (ti + h if stage == 3 else ti + hh)
            xin = x if stage == 0 else xs
            plant6_environment(ts, xin, p, stage == 0, ps)
            sixdof_inline_derivative(xin, cmd, p.vehicle, ps.cur3, ps.tau6, k)
            rk4_stage(stage, x, xs, k, acc, h)


class Plant6Stepper:
    """Preallocated scratch for stepping a 6-DOF plant record from Python (:meth:`step`)."""

    def __init__(self, record: Plant6Record) -> None:
        self.record = record
        self.scratch = make_plant6_scratch(record)

    def step(self, t: float, x: np.ndarray, cmd: np.ndarray, h: float, substeps: int) -> None:
        """Advance ``x`` (float64 ``sixdof.STATE``, in place) by ``substeps`` RK4 steps."""
        plant6_steps(float(t), x, cmd, float(h), int(substeps), self.record, self.scratch)


@dataclass(frozen=True)
class Plant6:
    """A six-degree-of-freedom vehicle, one realisation of current and waves, the depth it
    starts at and the 3-D parts of the sea.

    ``current`` and ``waves`` as for :class:`Plant`; the waves act on the hull at its depth
    (surge, sway, heave, pitch and yaw, :func:`~auvtrack.environment.waves.wave_kernel6`).
    ``current_down_m_s`` is the current's vertical
    speed (down positive); ``current_profile_exponent`` and ``seabed_depth_m`` the power-law
    depth profile of the horizontal current (``environment.current.CurrentParams.profile``: the
    realisation's current holds at ``depth_m``; exponent 0, the default, is a constant
    profile). The run ends ``"broached"``
    when the depth of the centre of buoyancy is below ``broach_depth_m`` (by default half the
    hull's diameter: the hull breaks the surface).

    Examples
    --------
    >>> from auvtrack.vehicles.sixdof import SixDofParams
    >>> plant = Plant6(SixDofParams(), current_down_m_s=0.05)
    >>> plant.record.current_down, round(plant.record.broach_depth, 4)
    (0.05, 0.0955)
    """

    vehicle: SixDofParams
    current: Any = None
    waves: Any = None
    depth_m: float = 2.0
    current_down_m_s: float = 0.0
    current_profile_exponent: float = 0.0
    seabed_depth_m: float = math.inf
    broach_depth_m: float | None = None
    strips: HullStrips = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if not isinstance(self.vehicle, SixDofParams):
            raise TypeError(f"vehicle must be a SixDofParams, got {type(self.vehicle).__name__}")
        for name in ("depth_m", "current_down_m_s", "current_profile_exponent"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ValueError(f"{name} must be a finite number, got {v!r}")
        if self.depth_m < 0:
            raise ValueError(f"depth_m must be >= 0, got {self.depth_m!r}")
        if not 0.0 <= self.current_profile_exponent <= 1.0:
            raise ValueError(f"current_profile_exponent must lie in [0, 1], got "
                             f"{self.current_profile_exponent!r}")
        if math.isnan(self.seabed_depth_m) or self.seabed_depth_m <= self.depth_m:
            raise ValueError(f"seabed_depth_m must be below depth_m={self.depth_m!r}, got "
                             f"{self.seabed_depth_m!r}")
        if self.broach_depth_m is not None and not math.isfinite(self.broach_depth_m):
            raise ValueError(f"broach_depth_m must be finite, got {self.broach_depth_m!r}")
        if self.strips is None:
            object.__setattr__(self, "strips", hull_strips(self.vehicle))

    extra_load = None  # the loop's check: no Python load on a 6-DOF plant

    @cached_property
    def record(self) -> Plant6Record:
        """The kernels' typed record of this plant (:class:`Plant6Record`)."""
        broach = (0.5 * self.vehicle.diameter_m if self.broach_depth_m is None
                  else float(self.broach_depth_m))
        return Plant6Record(vehicle=self.vehicle.record, current=current_record(self.current),
                            current_down=float(self.current_down_m_s),
                            profile_exponent=float(self.current_profile_exponent),
                            seabed=float(self.seabed_depth_m), ref_depth=float(self.depth_m),
                            waves=wave_record(self.waves, float(self.depth_m), self.strips.x,
                                              self.strips.volume),
                            broach_depth=broach)

    def current_at(self, t: float, z: float) -> np.ndarray:
        """The current [m/s] (``sixdof.CURRENT``, NED) at time ``t`` and depth ``z``."""
        out = np.empty(len(CURRENT6))
        current6_kernel(float(t), float(z), self.record, np.empty(len(CURRENT)), out)
        return out
