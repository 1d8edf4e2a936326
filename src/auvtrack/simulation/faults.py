"""Fault injection: the loop's fault kernels, its fault hooks and the stepped current.

The faults are the declarations of :mod:`auvtrack.scenarios.faults` (one per kind:
``rudder-jam``, ``thrust-loss``, ``sensor-dropout``, ``noise-burst``, ``current-step``, ...),
each active for ``start_s <= t < start_s + duration_s``. The faults that act in the loop are
rows of the named layout ``FAULT_ROW`` (a fault's ``to_row()``), which the two kernels here
read: :func:`measurement_faults` (on the measurement, after the sensors) and
:func:`command_faults` (on the command, before the actuators), switching on the row's
:class:`~auvtrack.scenarios.faults.FaultCode`. A ``current-step`` acts on the plant instead:
:class:`SteppedCurrent` wraps the current realisation.

:class:`FaultHooks` implements the loop's ``hooks`` protocol (``measurement(t, y)`` and
``command(t, cmd, x)``). It holds the dropout memory, so build one per run.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from auvtrack._jit import jit
from auvtrack.environment.current import NO_STEPS, CurrentRecord, current_record, current_velocity
from auvtrack.scenarios.faults import FAULT_ROW, FaultCode, FaultKind, fault
from auvtrack.vehicles.measurements import MEAS
from auvtrack.vehicles.remus100 import INPUT

#: no faults, as the kernels read them
NO_FAULT_ROWS = np.zeros((0, len(FAULT_ROW)))


def Fault(kind: str, start_s: float, duration_s: float | None = None, **params) -> FaultKind:
    """One fault: the declaration of ``kind`` (:func:`auvtrack.scenarios.faults.fault`).

    Examples
    --------
    >>> f = Fault("thrust-loss", start_s=10.0, duration_s=5.0, fraction=0.5)
    >>> f.active(12.0), f.active(15.0)
    (True, False)
    """
    return fault(kind, start_s, duration_s, **params)


@jit
def measurement_faults(t, y, faults, fstate, fnoise, ptr):
    """The measurement faults of ``faults`` (rows of ``FAULT_ROW``) in place on ``y``;
    returns the advanced pointer into ``fnoise``.

    ``fstate`` rows: 0 the raw measurement of the previous sample (``_last``), 1 the held
    values per fault, 2 whether a value is held, 3[0] whether there is a previous sample, 4 a
    copy of this sample's raw measurement. ``fnoise``: the noise bursts' standard normal draws,
    in the order the reference draws them (sample by sample, fault by fault).
    """
    raw = fstate[4]
    for q in range(len(MEAS)):
        raw[q] = y[q]
    for i in range(faults.shape[0]):
        code = int(faults[i, FAULT_ROW.kind])
        j = int(faults[i, FAULT_ROW.signal])
        active = faults[i, FAULT_ROW.start] <= t < faults[i, FAULT_ROW.end]
        if code == FaultCode.SENSOR_DROPOUT:
            if not active:
                fstate[2, i] = 0.0
            else:
                if fstate[2, i] == 0.0:  # the last good value, from the previous sample
                    fstate[1, i] = fstate[0, j] if fstate[3, 0] != 0.0 else raw[j]
                    fstate[2, i] = 1.0
                y[j] = fstate[1, i]
        elif code == FaultCode.NOISE_BURST:
            if active and faults[i, FAULT_ROW.value] > 0.0:
                y[j] += faults[i, FAULT_ROW.value] * fnoise[ptr]
                ptr += 1
        elif code == FaultCode.HEADING_DRIFT:
            if active:
                y[j] += faults[i, FAULT_ROW.value] * (t - faults[i, FAULT_ROW.start])
    for q in range(len(MEAS)):
        fstate[0, q] = raw[q]
    fstate[3, 0] = 1.0
    return ptr


@jit
def command_faults(t, cmd, faults):
    """The command faults of ``faults`` (rows of ``FAULT_ROW``) in place on ``cmd``: a jam
    replaces the rudder command, a thrust loss scales the shaft command by sqrt(1 - fraction)
    (the row's value)."""
    for i in range(faults.shape[0]):
        if not (faults[i, FAULT_ROW.start] <= t < faults[i, FAULT_ROW.end]):
            continue
        code = int(faults[i, FAULT_ROW.kind])
        if code == FaultCode.RUDDER_JAM:
            cmd[INPUT.rudder_angle_cmd] = faults[i, FAULT_ROW.value]
        elif code == FaultCode.THRUST_LOSS:
            cmd[INPUT.shaft_speed_cmd] *= faults[i, FAULT_ROW.value]


@dataclass
class FaultHooks:
    """The loop's fault hooks for one run (stateful: the dropout hold values).

    Parameters
    ----------
    faults : sequence of faults (:mod:`auvtrack.scenarios.faults`)
        Those applied in the loop (with a ``to_row()``); a ``current-step`` is ignored here.
    rng : numpy.random.Generator, optional
        Draws the noise bursts; required if there is one.

    Examples
    --------
    >>> import math
    >>> h = FaultHooks([Fault("rudder-jam", 1.0, 2.0, angle_deg=10.0)])
    >>> float(h.command(1.5, np.array([100.0, 0.0]), None)[1]) == math.radians(10.0)
    True
    """

    faults: tuple[FaultKind, ...]
    rng: np.random.Generator | None = None
    _state: np.ndarray | None = field(default=None, repr=False)  # measurement_faults' state

    def __post_init__(self) -> None:
        self.faults = tuple(self.faults)
        for f in self.faults:
            if not isinstance(f, FaultKind):
                raise ValueError(f"faults must be faults (auvtrack.scenarios.faults), got "
                                 f"{type(f).__name__}")
        if self.rng is None and any(f.draws_noise for f in self.faults):
            raise ValueError("a noise-burst fault needs a random generator (rng)")

    @property
    def rows(self) -> np.ndarray:
        """The faults as the kernels read them: their ``to_row()``, rows of ``FAULT_ROW``."""
        rows = [r for r in (f.to_row() for f in self.faults) if r is not None]
        return np.array(rows, dtype=float).reshape(-1, len(FAULT_ROW))

    def draws(self, t: float) -> list[float]:
        """The noise bursts' standard normal draws of one sample at ``t``, fault by fault."""
        return [float(self.rng.standard_normal()) for f in self.faults
                if f.draws_noise and f.active(t)]

    def measurement(self, t: float, y: np.ndarray) -> np.ndarray:
        """The measurement with this sample's dropouts and noise bursts (a new array)."""
        if self._state is None:
            self._state = np.zeros((5, max(10, len(self.faults))))
        out = np.array(y, dtype=np.float64)
        measurement_faults(float(t), out, self.rows, self._state,
                           np.array(self.draws(t) + [0.0]), 0)
        return out

    def command(self, t: float, cmd: np.ndarray, x: Any) -> np.ndarray:
        """The command with this sample's rudder jam or thrust loss (a new array)."""
        out = np.array(cmd, dtype=np.float64)
        command_faults(float(t), out, self.rows)
        return out


@dataclass(frozen=True)
class SteppedCurrent:
    """A current realisation with ``current-step`` faults applied (``velocity_ned(t)``).

    During a step the speed is max(0, speed + delta_speed_m_s) and the direction (toward) is
    rotated by delta_direction_deg. Where the base current is zero its direction is
    ``direction_to_deg``.

    Examples
    --------
    >>> c = SteppedCurrent(None, (Fault("current-step", 0.0, 1.0, delta_speed_m_s=0.2),), 90.0)
    >>> [round(v, 12) for v in c.velocity_ned(0.5)]
    [0.0, 0.2]
    """

    base: Any
    steps: tuple[FaultKind, ...]
    direction_to_deg: float = 0.0

    @cached_property
    def record(self) -> CurrentRecord:
        """The base current's record with the steps as its step rows (``STEP_ROW``)."""
        base = current_record(self.base)
        rows = [r for r in (f.current_step_row(self.direction_to_deg) for f in self.steps)
                if r is not None]
        return base._replace(steps=np.array(rows, dtype=float).reshape(-1, NO_STEPS.shape[1]))

    def velocity_ned(self, t: float) -> tuple[float, float]:
        return current_velocity(t, self.record)


def fault_metrics(result, trajectory, faults) -> dict[str, Any]:
    """How the run coped: position errors during the faults and after the last one ended.

    Position error is the distance to the reference point at the same time; the path distance is
    the distance to the circle, | ||p - centre|| - R | (to any other path, by projection).
    Windows with no samples give NaN.
    """
    faults = tuple(faults)
    if not faults:
        return {}
    t = np.asarray(result.time)
    pn, pe = result["x_n"], result["y_e"]
    ref = trajectory.sample(t)[:, :2]
    err = np.hypot(pn - ref[:, 0], pe - ref[:, 1])
    path = trajectory.path
    if hasattr(path, "radius"):
        c = path.centre
        dist = np.abs(np.hypot(pn - c[0], pe - c[1]) - path.radius)
    else:  # any path, by projection onto it
        from auvtrack.guidance.paths import project_track

        dist = np.abs(project_track(path, trajectory.profile.length, pn, pe)[1])
    during = np.zeros(t.size, dtype=bool)
    for f in faults:
        during |= (t >= f.start_s) & (t < f.end_s)
    after = t >= max(f.end_s for f in faults)

    def stats(mask, a, how):
        if not np.any(mask):
            return float("nan")
        v = a[mask]
        return float(np.max(v)) if how == "max" else float(np.sqrt(np.mean(v * v)))

    out: dict[str, Any] = {
        "max_position_error_during_fault_m": stats(during, err, "max"),
        "rms_position_error_during_fault_m": stats(during, err, "rms"),
        "max_position_error_after_fault_m": stats(after, err, "max"),
        "rms_position_error_after_fault_m": stats(after, err, "rms"),
        "max_path_distance_during_fault_m": stats(during, dist, "max"),
        "max_path_distance_after_fault_m": stats(after, dist, "max"),
        "faults": [{"kind": f.kind, "start_s": f.start_s, "end_s": f.end_s,
                    "max_position_error_m": stats((t >= f.start_s) & (t < f.end_s), err, "max")}
                   for f in faults],
    }
    return out
