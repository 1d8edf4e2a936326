"""Sensors: what the controller sees of the plant.

Measurement vector (``MEASUREMENT_LABELS``): position x_n, y_e [m] (navigation fix), heading psi
[rad] (compass), water-relative surge and sway u, v [m/s] (DVL water track), yaw rate r [rad/s]
(gyro), ground velocity in NED vel_north, vel_east [m/s] (DVL bottom track / INS), shaft speed
[rad/s] and rudder angle [rad] (actuator feedback).  By default the sensors are noiseless; each
signal may have white Gaussian noise and a constant bias, drawn from the run's generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from auvtrack._jit import jit

# the layout lives with the vehicle (below the scenario schema, which checks signal names)
from auvtrack.vehicles.measurements import (  # noqa: F401
    MEAS,
    MEAS6,
    MEASUREMENT6_LABELS,
    MEASUREMENT_LABELS,
    MEASUREMENT_UNITS,
    N_MEAS,
    N_MEAS6,
)
from auvtrack.vehicles.remus100 import STATE
from auvtrack.vehicles.sixdof import STATE as STATE6


def _check_signals(name: str, d: dict[str, float]) -> dict[str, float]:
    out = {}
    for k, v in dict(d).items():
        if k not in MEASUREMENT6_LABELS:
            raise ValueError(f"{name} has unknown signal {k!r}; expected one of "
                             f"{MEASUREMENT_LABELS} (and, of a 6-DOF vehicle, "
                             f"{MEASUREMENT6_LABELS[N_MEAS:]})")
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            raise ValueError(f"{name}.{k} must be a finite number, got {v!r}")
        out[k] = float(v)
    return out


@dataclass(frozen=True)
class SensorParams:
    """White-noise standard deviations and biases per measured signal (SI units, radians).

    Examples
    --------
    >>> SensorParams(noise_std={"psi": 0.01}).noise_std["psi"]
    0.01
    """

    noise_std: dict[str, float] = field(default_factory=dict)
    bias: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        ns = _check_signals("noise_std", self.noise_std)
        for k, v in ns.items():
            if v < 0:
                raise ValueError(f"noise_std.{k} must be >= 0, got {v}")
        object.__setattr__(self, "noise_std", ns)
        object.__setattr__(self, "bias", _check_signals("bias", self.bias))

    def vectors(self, labels: tuple[str, ...] = MEASUREMENT_LABELS
                ) -> tuple[np.ndarray, np.ndarray]:
        """The noise standard deviations and biases in the order of ``labels`` (the
        horizontal plant's measurement, or ``MEASUREMENT6_LABELS`` of a 6-DOF plant); a
        signal set that ``labels`` does not hold is an error."""
        extra = [k for k in (*self.noise_std, *self.bias) if k not in labels]
        if extra:
            raise ValueError(f"sensor signal {extra[0]!r} is measured only on a 6-DOF vehicle")
        std = np.array([self.noise_std.get(k, 0.0) for k in labels])
        bias = np.array([self.bias.get(k, 0.0) for k in labels])
        return std, bias


@jit
def measure_kernel(x, cn, ce, bias, std, noisy, noise_row, y):
    """The measurement of state ``x`` (``STATE``) into ``y`` (``MEAS``): position, heading,
    water-relative velocities and yaw rate, ground velocity (with the current (cn, ce)), shaft
    speed, rudder angle; plus ``bias`` and, if ``noisy``, ``std`` times the standard normal
    ``noise_row`` (all three in the ``MEAS`` layout)."""
    psi, u, v = x[STATE.psi], x[STATE.u], x[STATE.v]
    c, s = math.cos(psi), math.sin(psi)
    y[MEAS.x_n] = x[STATE.x_n]
    y[MEAS.y_e] = x[STATE.y_e]
    y[MEAS.psi] = psi
    y[MEAS.u] = u
    y[MEAS.v] = v
    y[MEAS.r] = x[STATE.r]
    y[MEAS.vel_north] = c * u - s * v + cn
    y[MEAS.vel_east] = s * u + c * v + ce
    y[MEAS.shaft_speed] = x[STATE.shaft_speed]
    y[MEAS.rudder_angle] = x[STATE.rudder_angle]
    for q in range(N_MEAS):
        y[q] += bias[q]
    if noisy:
        for q in range(N_MEAS):
            y[q] += std[q] * noise_row[q]


@jit
def measure6_kernel(x, cn, ce, bias, std, noisy, noise_row, y):
    """The measurement of 6-DOF state ``x`` (``sixdof.STATE``) into ``y`` (``MEAS6``): the
    horizontal plant's signals (the ground velocity through the full rotation, with the
    current (cn, ce) at the vehicle), then depth, heel, pitch, heave speed, roll and pitch rates
    and the stern-plane angle; plus ``bias`` and, if ``noisy``, ``std`` times ``noise_row``."""
    phi, theta, psi = x[STATE6.phi], x[STATE6.theta], x[STATE6.psi]
    u, v, w = x[STATE6.u], x[STATE6.v], x[STATE6.w]
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    c, s = math.cos(psi), math.sin(psi)
    y[MEAS6.x_n] = x[STATE6.x_n]
    y[MEAS6.y_e] = x[STATE6.y_e]
    y[MEAS6.psi] = psi
    y[MEAS6.u] = u
    y[MEAS6.v] = v
    y[MEAS6.r] = x[STATE6.r]
    y[MEAS6.vel_north] = c * ct * u + (c * st * sf - s * cf) * v + (s * sf + c * cf * st) * w + cn
    y[MEAS6.vel_east] = s * ct * u + (c * cf + sf * st * s) * v + (st * s * cf - c * sf) * w + ce
    y[MEAS6.shaft_speed] = x[STATE6.shaft_speed]
    y[MEAS6.rudder_angle] = x[STATE6.rudder_angle]
    y[MEAS6.z_d] = x[STATE6.z_d]
    y[MEAS6.phi] = phi
    y[MEAS6.theta] = theta
    y[MEAS6.w] = w
    y[MEAS6.p] = x[STATE6.p]
    y[MEAS6.q] = x[STATE6.q]
    y[MEAS6.stern_plane_angle] = x[STATE6.stern_plane_angle]
    for q in range(N_MEAS6):
        y[q] += bias[q]
    if noisy:
        for q in range(N_MEAS6):
            y[q] += std[q] * noise_row[q]


def measure(t: float, x: np.ndarray, current_ned: tuple[float, float], params: SensorParams,
            rng: np.random.Generator | None, std: np.ndarray | None = None,
            bias: np.ndarray | None = None) -> np.ndarray:
    """Measurement of plant state ``x`` at time ``t`` (:func:`measure_kernel`).

    Noise is drawn from ``rng`` (``standard_normal(N_MEAS)``) only if some standard deviation is
    non-zero, so a noiseless run consumes no random numbers.

    Examples
    --------
    >>> y = measure(0.0, np.array([1.0, 2.0, 0.0, 1.5, 0.0, 0.0, 100.0, 0.0]), (0.1, 0.0),
    ...             SensorParams(), None)
    >>> y[MEAS.vel_north], y[MEAS.shaft_speed]
    (np.float64(1.6), np.float64(100.0))
    """
    if std is None or bias is None:
        std, bias = params.vectors()
    noisy = bool(rng is not None and np.any(std > 0))
    row = rng.standard_normal(N_MEAS) if noisy else np.zeros(N_MEAS)
    y = np.empty(N_MEAS)
    measure_kernel(np.asarray(x, dtype=np.float64), float(current_ned[0]), float(current_ned[1]),
                   bias, std, noisy, row, y)
    return y
