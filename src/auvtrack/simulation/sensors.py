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

# the layout lives with the vehicle (below the scenario schema, which checks signal names)
from auvtrack.vehicles.measurements import MEASUREMENT_LABELS, MEASUREMENT_UNITS  # noqa: F401


def _check_signals(name: str, d: dict[str, float]) -> dict[str, float]:
    out = {}
    for k, v in dict(d).items():
        if k not in MEASUREMENT_LABELS:
            raise ValueError(f"{name} has unknown signal {k!r}; expected one of {MEASUREMENT_LABELS}")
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

    def vectors(self) -> tuple[np.ndarray, np.ndarray]:
        std = np.array([self.noise_std.get(k, 0.0) for k in MEASUREMENT_LABELS])
        bias = np.array([self.bias.get(k, 0.0) for k in MEASUREMENT_LABELS])
        return std, bias


def measure(t: float, x: np.ndarray, current_ned: tuple[float, float], params: SensorParams,
            rng: np.random.Generator | None, std: np.ndarray | None = None,
            bias: np.ndarray | None = None) -> np.ndarray:
    """Measurement of plant state ``x`` at time ``t``.

    Noise is drawn from ``rng`` only if some standard deviation is non-zero, so a noiseless run
    consumes no random numbers.
    """
    psi, u, v = x[2], x[3], x[4]
    c, s = math.cos(psi), math.sin(psi)
    y = np.array([x[0], x[1], psi, u, v, x[5], c * u - s * v + current_ned[0],
                  s * u + c * v + current_ned[1], x[6], x[7]])
    if std is None or bias is None:
        std, bias = params.vectors()
    y += bias
    if rng is not None and np.any(std > 0):
        y += std * rng.standard_normal(y.shape[0])
    return y
