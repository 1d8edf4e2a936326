"""The fault kinds of a scenario's ``[[faults]]`` entries, each one declaration.

Every fault has a ``kind``, a ``start_s`` and a ``duration_s`` and is active for
``start_s <= t < start_s + duration_s``; each kind (a subclass of :class:`FaultKind`) carries
its own parameters, its checks and how the loop applies it: :meth:`FaultKind.to_row`, the
fault as a row of the fault kernels (``auvtrack.simulation.faults``), in the named layout
:data:`FAULT_ROW` with the kind's :class:`FaultCode`; the ``current-step`` fault acts on the
plant's current instead (:meth:`FaultKind.current_step_row`). A parameter of another kind is an
error. The declarations are the faults the simulation flies (the loop's
``FaultHooks`` and ``SteppedCurrent`` take them). :data:`FaultConfig` is their union, on
``kind``.

Examples
--------
>>> f = FaultKind.of(kind="thrust-loss", start_s=10.0, duration_s=5.0, fraction=0.75)
>>> type(f).__name__, f.active(12.0), f.active(15.0), f.to_row().value
('ThrustLoss', True, False, 0.5)
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import Any, ClassVar, Literal

from pydantic import Field, ValidationError, model_validator

from auvtrack._layout import layout
from auvtrack.environment.current import STEP_ROW
from auvtrack.scenarios.kinds import Kind, error_parts, union
from auvtrack.vehicles.measurements import MEAS, MEASUREMENT_LABELS


class FaultCode(IntEnum):
    """The kind of a fault row (``FAULT_ROW.kind``), as the fault kernels of
    ``auvtrack.simulation.faults`` compare it (the rows are float64: 1.0, 2.0, ...).

    Examples
    --------
    >>> float(FaultCode.RUDDER_JAM)
    1.0
    """

    RUDDER_JAM = 1
    THRUST_LOSS = 2
    SENSOR_DROPOUT = 3
    NOISE_BURST = 4
    HEADING_DRIFT = 5


#: a fault as the kernels read it: its code, its window [s], its value (in the kernels' units:
#: a jam angle [rad], a shaft-command factor, a std) and the measurement it acts on (an index
#: of ``MEAS``; 0 where it acts on none)
FAULT_ROW = layout("FaultRow", "kind start end value signal", units="- s s - -")


class FaultKind(Kind):
    """One ``[[faults]]`` entry: the family of the fault kinds (its subclasses).

    Examples
    --------
    >>> f = FaultKind.of(kind="rudder-jam", start_s=1.0, duration_s=2.0, angle_deg=10.0)
    >>> f.end_s, f.active(2.9), f.to_row().kind == FaultCode.RUDDER_JAM
    (3.0, True, True)
    """

    family = "faults"
    changes_current: ClassVar[bool] = False  # acts on the plant's current, not in the loop

    kind: str
    start_s: float = Field(ge=0, le=1e6, allow_inf_nan=False, examples=[10.0])
    duration_s: float = Field(gt=0, le=1e6, allow_inf_nan=False, examples=[5.0])

    @classmethod
    def foreign_message(cls, key: str) -> str:
        return f"{key} does not apply to a {cls.tag()!r} fault"

    @classmethod
    def needs_message(cls, key: str) -> str:
        return f"a {cls.tag()!r} fault needs {key}"

    @property
    def end_s(self) -> float:
        """End of the window [s] (exclusive)."""
        return self.start_s + self.duration_s

    def active(self, t: float) -> bool:
        """Whether the fault acts at ``t`` [s]."""
        return self.start_s <= t < self.end_s

    @property
    def draws_noise(self) -> bool:
        """Whether the fault draws a standard normal number every sample it is active."""
        return False

    def to_row(self):
        """The fault as a ``FAULT_ROW`` of the loop's fault kernels; None for a fault that is
        not applied in the loop."""
        return None

    def current_step_row(self, direction_to_deg: float):
        """The fault as a ``STEP_ROW`` of the current's record (a fault with
        ``changes_current``), the base current's direction ``direction_to_deg`` [deg] standing
        for where it is zero; None for the other faults."""
        return None

    def cross_check(self, sc) -> str | None:
        """What is wrong with the fault in scenario ``sc`` (a message naming the key and
        value, without the ``faults.i.`` prefix), or None."""
        return None

    def _row(self, code: FaultCode, value: float = 0.0, signal: str | None = None):
        return type(FAULT_ROW)(kind=float(code), start=self.start_s, end=self.end_s,
                               value=value, signal=0 if signal is None else getattr(MEAS, signal))


class RudderJam(FaultKind):
    """``kind = "rudder-jam"``: the rudder *command* is replaced by ``angle_deg``, so the servo
    drives the fin to it with its usual lag and rate limit and holds it there; the controller is
    not told. An angle beyond the vehicle's rudder limit is an error.

    Examples
    --------
    >>> import math
    >>> RudderJam(start_s=1.0, duration_s=2.0, angle_deg=10.0).to_row().value == math.radians(10)
    True
    """

    kind: Literal["rudder-jam"] = "rudder-jam"
    angle_deg: float = Field(ge=-90, le=90, allow_inf_nan=False, examples=[5.0])

    def to_row(self):
        return self._row(FaultCode.RUDDER_JAM, math.radians(self.angle_deg))

    def cross_check(self, sc) -> str | None:
        limit = sc.vehicle.rudder_limit_deg  # a fin cannot jam beyond its stops
        if abs(self.angle_deg) > limit:
            return f"angle_deg={self.angle_deg}: expected within the rudder limit +/-{limit:g} deg"
        return None


class ThrustLoss(FaultKind):
    """``kind = "thrust-loss"``: thrust falls to (1 - ``fraction``) of what the command would
    give, in the command path: the shaft command is scaled by sqrt(1 - fraction), since
    propeller thrust ~ n|n|. The shaft speed the vehicle reports is therefore the reduced one (a
    fouled propeller would instead show the commanded speed).

    Examples
    --------
    >>> ThrustLoss(start_s=0.0, duration_s=1.0, fraction=0.75).to_row().value
    0.5
    """

    kind: Literal["thrust-loss"] = "thrust-loss"
    fraction: float = Field(ge=0, le=1, allow_inf_nan=False, examples=[0.5])

    def to_row(self):
        return self._row(FaultCode.THRUST_LOSS, math.sqrt(1.0 - self.fraction))


class _SignalFault(FaultKind):
    """A fault on one measured ``signal`` (one of ``MEASUREMENT_LABELS``)."""

    signal: str = Field(examples=["psi"])

    @model_validator(mode="after")
    def _a_measured_signal(self):
        if self.signal not in MEASUREMENT_LABELS:
            raise ValueError(f"signal={self.signal!r}: expected one of "
                             f"{', '.join(MEASUREMENT_LABELS)}")
        return self


class SensorDropout(_SignalFault):
    """``kind = "sensor-dropout"``: the measurement of ``signal`` holds its last value from
    before the fault.

    Examples
    --------
    >>> SensorDropout(start_s=0.0, duration_s=1.0, signal="psi").to_row().signal == MEAS.psi
    True
    """

    kind: Literal["sensor-dropout"] = "sensor-dropout"

    def to_row(self):
        return self._row(FaultCode.SENSOR_DROPOUT, 0.0, self.signal)


class NoiseBurst(_SignalFault):
    """``kind = "noise-burst"``: white Gaussian noise of ``std`` (the signal's SI units) added
    to the measurement of ``signal``, drawn from the run's fault generator.

    Examples
    --------
    >>> NoiseBurst(start_s=0.0, duration_s=1.0, signal="r", std=0.3).draws_noise
    True
    """

    kind: Literal["noise-burst"] = "noise-burst"
    std: float = Field(ge=0, le=1e3, allow_inf_nan=False, examples=[0.05])

    @property
    def draws_noise(self) -> bool:
        return self.std > 0

    def to_row(self):
        return self._row(FaultCode.NOISE_BURST, self.std, self.signal)


class CurrentStep(FaultKind):
    """``kind = "current-step"``: the water current's speed and direction (toward, clockwise
    from north) change by ``delta_speed_m_s`` and ``delta_direction_deg``; it acts on the
    plant, not on the signals (``auvtrack.simulation.faults.SteppedCurrent``). During the step
    the speed is max(0, speed + delta_speed_m_s).

    Examples
    --------
    >>> CurrentStep(start_s=5.0, duration_s=5.0, delta_speed_m_s=0.1).current_step_row(90.0)
    StepRow(start=5.0, end=10.0, delta_speed=0.1, delta_direction=0.0, direction=1.5707963267948966)
    """

    changes_current: ClassVar[bool] = True
    kind: Literal["current-step"] = "current-step"
    delta_speed_m_s: float = Field(0.0, ge=-3, le=3, allow_inf_nan=False, examples=[0.2])
    delta_direction_deg: float = Field(0.0, ge=-360, le=360, allow_inf_nan=False)

    @model_validator(mode="after")
    def _a_change(self):
        if not (self.delta_speed_m_s or self.delta_direction_deg):
            raise ValueError("a 'current-step' fault needs delta_speed_m_s or "
                             "delta_direction_deg")
        return self

    def current_step_row(self, direction_to_deg: float):
        return type(STEP_ROW)(start=self.start_s, end=self.end_s,
                              delta_speed=self.delta_speed_m_s,
                              delta_direction=math.radians(self.delta_direction_deg),
                              direction=math.radians(direction_to_deg))


class HeadingDrift(FaultKind):
    """``kind = "heading-drift"``: the compass drifts: the measured heading ``psi`` reads
    ``rate_deg_s`` x (t - start_s) off from ``start_s``, for ``duration_s`` or, without it, to
    the end of the run (after a duration it reads right again).

    Examples
    --------
    >>> f = HeadingDrift(start_s=10.0, rate_deg_s=0.5)
    >>> f.end_s, f.active(1e5), f.to_row().value == math.radians(0.5)
    (inf, True, True)
    """

    kind: Literal["heading-drift"] = "heading-drift"
    duration_s: float | None = Field(None, gt=0, le=1e6, allow_inf_nan=False)  # None: to the end
    rate_deg_s: float = Field(ge=-10, le=10, allow_inf_nan=False, examples=[0.5])

    @property
    def end_s(self) -> float:
        return math.inf if self.duration_s is None else self.start_s + self.duration_s

    def to_row(self):
        return self._row(FaultCode.HEADING_DRIFT, math.radians(self.rate_deg_s), "psi")


#: one ``[[faults]]`` entry: one of the fault kinds, by ``kind``
FaultConfig = union(FaultKind)


def fault(kind: str, start_s: float, duration_s: float | None = None, **params: Any) -> FaultKind:
    """The fault of ``kind`` from ``start_s`` [s] for ``duration_s`` [s] with its parameters,
    validated (a ``ValueError`` naming the parameter and the value otherwise).

    Examples
    --------
    >>> fault("sensor-dropout", 1.0, 1.0, signal="psi")
    SensorDropout(kind='sensor-dropout', start_s=1.0, duration_s=1.0, signal='psi')
    >>> fault("jam", 0.0, 1.0)
    Traceback (most recent call last):
    ...
    ValueError: fault kind='jam': Input should be 'rudder-jam', 'thrust-loss', ...
    """
    data = {"kind": kind, "start_s": start_s, "duration_s": duration_s, **params}
    try:
        return FaultKind.of(**data)
    except ValidationError as exc:
        part = error_parts(exc)[0]
        whole = part.removeprefix("(top level): ")  # a check of the whole fault
        raise ValueError(f"fault: {whole}" if whole != part else f"fault {part}") from None
