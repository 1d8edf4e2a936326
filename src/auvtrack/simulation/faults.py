"""Fault injection: actuator, sensor and environment faults with a start time and a duration.

Kinds (``FAULT_KINDS``), each active for ``start_s <= t < start_s + duration_s``:

* ``rudder-jam`` (``angle_deg``): the rudder *command* is replaced by the jam angle, so the servo
  drives the fin to it with its usual lag and rate limit and holds it there; the controller is
  not told.
* ``thrust-loss`` (``fraction`` in [0, 1]): thrust falls to (1 - fraction) of what the command
  would give. Implemented in the command path: the shaft command is scaled by
  sqrt(1 - fraction), since propeller thrust ~ n|n|. The shaft speed the vehicle reports is
  therefore the reduced one (a fouled propeller would instead show the commanded speed).
* ``sensor-dropout`` (``signal``): the measurement holds its last value from before the fault.
* ``noise-burst`` (``signal``, ``std``): white Gaussian noise of ``std`` (SI units) added to the
  measurement, drawn from the generator handed in.
* ``current-step`` (``delta_speed_m_s``, ``delta_direction_deg``): the water current's speed and
  direction (toward, clockwise from north) change by these amounts; a wrapper around the current
  realisation (:class:`SteppedCurrent`), since it acts on the plant, not on the signals.

:class:`FaultHooks` implements the loop's ``hooks`` protocol (``measurement(t, y)`` and
``command(t, cmd, x)``). It holds the dropout memory, so build one per run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from auvtrack._jit import jit
from auvtrack.environment.current import CurrentRecord, current_record, current_velocity
from auvtrack.simulation.sensors import MEASUREMENT_LABELS

FAULT_KINDS = ("rudder-jam", "thrust-loss", "sensor-dropout", "noise-burst", "current-step")
_PARAMS = {"rudder-jam": ("angle_deg",), "thrust-loss": ("fraction",),
           "sensor-dropout": ("signal",), "noise-burst": ("signal", "std"),
           "current-step": ("delta_speed_m_s", "delta_direction_deg")}


def _finite(name: str, v) -> float:
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
        raise ValueError(f"fault {name} must be a finite number, got {v!r}")
    return float(v)


@dataclass(frozen=True)
class Fault:
    """One fault. Angles in degrees at this edge, radians inside (``angle_rad``).

    Examples
    --------
    >>> f = Fault("thrust-loss", start_s=10.0, duration_s=5.0, fraction=0.5)
    >>> f.active(12.0), f.active(15.0)
    (True, False)
    """

    kind: str
    start_s: float
    duration_s: float
    angle_deg: float = 0.0
    fraction: float = 0.0
    signal: str = ""
    std: float = 0.0
    delta_speed_m_s: float = 0.0
    delta_direction_deg: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise ValueError(f"fault kind must be one of {FAULT_KINDS}, got {self.kind!r}")
        if _finite("start_s", self.start_s) < 0:
            raise ValueError(f"fault start_s must be >= 0, got {self.start_s!r}")
        if _finite("duration_s", self.duration_s) <= 0:
            raise ValueError(f"fault duration_s must be > 0, got {self.duration_s!r}")
        _finite("angle_deg", self.angle_deg)
        if not 0.0 <= _finite("fraction", self.fraction) <= 1.0:
            raise ValueError(f"fault fraction must be in [0, 1], got {self.fraction!r}")
        if _finite("std", self.std) < 0:
            raise ValueError(f"fault std must be >= 0, got {self.std!r}")
        _finite("delta_speed_m_s", self.delta_speed_m_s)
        _finite("delta_direction_deg", self.delta_direction_deg)
        if self.kind in ("sensor-dropout", "noise-burst") and self.signal not in MEASUREMENT_LABELS:
            raise ValueError(f"fault {self.kind} signal must be one of {MEASUREMENT_LABELS}, got "
                             f"{self.signal!r}")

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s

    @property
    def angle_rad(self) -> float:
        return math.radians(self.angle_deg)

    def active(self, t: float) -> bool:
        return self.start_s <= t < self.end_s


# fault kinds in the ``faults`` rows (kind, start, end, value, signal index): FaultHooks
F_JAM, F_THRUST, F_DROPOUT, F_NOISE = 1.0, 2.0, 3.0, 4.0


@jit
def measurement_faults(t, y, faults, fstate, fnoise, ptr):
    """Dropouts and noise bursts in place on ``y``; returns the advanced pointer into
    ``fnoise``.

    ``fstate`` rows: 0 the raw measurement of the previous sample (``_last``), 1 the held
    values per fault, 2 whether a value is held, 3[0] whether there is a previous sample, 4 a
    copy of this sample's raw measurement. ``fnoise``: the noise bursts' standard normal draws,
    in the order the reference draws them (sample by sample, fault by fault).
    """
    raw = fstate[4]
    for q in range(10):
        raw[q] = y[q]
    for i in range(faults.shape[0]):
        kind = faults[i, 0]
        if kind != F_DROPOUT and kind != F_NOISE:
            continue
        j = int(faults[i, 4])
        if not (faults[i, 1] <= t < faults[i, 2]):
            fstate[2, i] = 0.0
            continue
        if kind == F_DROPOUT:
            if fstate[2, i] == 0.0:  # the last good value, from the previous sample
                fstate[1, i] = fstate[0, j] if fstate[3, 0] != 0.0 else raw[j]
                fstate[2, i] = 1.0
            y[j] = fstate[1, i]
        elif faults[i, 3] > 0.0:
            y[j] += faults[i, 3] * fnoise[ptr]
            ptr += 1
    for q in range(10):
        fstate[0, q] = raw[q]
    fstate[3, 0] = 1.0
    return ptr


@jit
def command_faults(t, cmd, faults):
    """Command faults in place: a jam replaces the rudder command, a thrust loss scales the
    shaft command by sqrt(1 - fraction) (``value``)."""
    for i in range(faults.shape[0]):
        if not (faults[i, 1] <= t < faults[i, 2]):
            continue
        if faults[i, 0] == F_JAM:
            cmd[1] = faults[i, 3]
        elif faults[i, 0] == F_THRUST:
            cmd[0] *= faults[i, 3]



FAULT_CODES = {"rudder-jam": F_JAM, "thrust-loss": F_THRUST, "sensor-dropout": F_DROPOUT,
               "noise-burst": F_NOISE}


@dataclass
class FaultHooks:
    """The loop's fault hooks for one run (stateful: the dropout hold values).

    Parameters
    ----------
    faults : sequence of Fault
    rng : numpy.random.Generator, optional
        Draws the noise bursts; required if there is one.

    Examples
    --------
    >>> import numpy as np
    >>> h = FaultHooks([Fault("rudder-jam", 1.0, 2.0, angle_deg=10.0)])
    >>> float(h.command(1.5, np.array([100.0, 0.0]), None)[1]) == math.radians(10.0)
    True
    """

    faults: tuple[Fault, ...]
    rng: np.random.Generator | None = None
    _state: np.ndarray | None = field(default=None, repr=False)  # measurement_faults' state

    def __post_init__(self) -> None:
        self.faults = tuple(self.faults)
        for f in self.faults:
            if not isinstance(f, Fault):
                raise ValueError(f"faults must be Fault objects, got {type(f).__name__}")
        if self.rng is None and any(f.kind == "noise-burst" and f.std > 0 for f in self.faults):
            raise ValueError("a noise-burst fault needs a random generator (rng)")

    @property
    def rows(self) -> np.ndarray:
        """The faults as the kernels read them: rows (kind code, start, end, value, signal
        index); value the jam angle [rad], sqrt(1 - thrust fraction) or the burst's std."""
        rows = []
        for f in self.faults:
            j = MEASUREMENT_LABELS.index(f.signal) if f.kind in ("sensor-dropout",
                                                                  "noise-burst") else 0
            value = {"rudder-jam": f.angle_rad, "thrust-loss": math.sqrt(1.0 - f.fraction),
                     "sensor-dropout": 0.0, "noise-burst": f.std}.get(f.kind, 0.0)
            if f.kind in FAULT_CODES:
                rows.append([FAULT_CODES[f.kind], f.start_s, f.end_s, value, j])
        return np.array(rows, dtype=float).reshape(-1, 5)

    def draws(self, t: float) -> list[float]:
        """The noise bursts' standard normal draws of one sample at ``t``, fault by fault."""
        return [float(self.rng.standard_normal()) for f in self.faults
                if f.kind == "noise-burst" and f.std > 0 and f.active(t)]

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
    steps: tuple[Fault, ...]
    direction_to_deg: float = 0.0

    @cached_property
    def record(self) -> CurrentRecord:
        """The base current's record with the steps as its step rows."""
        base = current_record(self.base)
        rows = [[f.start_s, f.end_s, f.delta_speed_m_s, math.radians(f.delta_direction_deg),
                 math.radians(self.direction_to_deg)]
                for f in self.steps if f.kind == "current-step"]
        return base._replace(steps=np.array(rows, dtype=float).reshape(-1, 5))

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
    else:  # issue 13: any path, by projection onto it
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
