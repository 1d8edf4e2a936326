"""The controller's nominal model f_bar and its approximate dynamic inversion (paper eq. 4-7).

The nominal model is deliberately not the plant: ``ModelErrors`` declares how far its
coefficients are off (nominal = true x (1 + error)), and the sway-yaw coupling is neglected
unless asked for.  Speed channel: s'' ~ u' = (X_u|u| u|u| + k_T n|n|) / (m - X_udot).
Heading channel: psi'' = r' = (N_r|r| r|r| + N_ur u r + b u^2 delta) / (I_zz - N_rdot), with
b = fin_lift_scale * N_uudr.

Where the inversion does not exist (no rudder authority as u -> 0) it is modified to stay
finite: the speed in the denominator is floored at ``min_inversion_speed`` and the command is
clipped to the actuator limit.  The inversion returns the pseudo-control the modified command
actually achieves in the nominal model, v_ach, so that the adaptive element can be told the
difference (hedging) instead of learning it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import NamedTuple

from auvtrack._jit import jit
from auvtrack.vehicles.remus100 import Remus100Params


@dataclass(frozen=True)
class ModelErrors:
    """Relative errors of the nominal model's coefficients: nominal = true x (1 + error).

    Defaults: damping and added mass 30 % low, rudder effectiveness 30 % high, sway-yaw
    coupling neglected.
    """

    damping: float = -0.3
    added_mass: float = -0.3
    rudder: float = 0.3
    sway_yaw_coupling: bool = False

    def __post_init__(self) -> None:
        for name in ("damping", "added_mass", "rudder"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) \
                    or v <= -1.0:
                raise ValueError(f"model_errors.{name} must be a number > -1, got {v!r}")
        if not isinstance(self.sway_yaw_coupling, bool):
            raise ValueError("model_errors.sway_yaw_coupling must be true or false, got "
                             f"{self.sway_yaw_coupling!r}")


@dataclass(frozen=True)
class NominalModel:
    """Coefficients the controller believes in, SI units."""

    m11: float  # m - X_udot [kg]
    x_uu: float  # [kg/m]
    thrust_coefficient: float  # [N/(rad/s)^2]
    max_shaft_speed: float  # [rad/s]
    i_zz: float  # I_zz - N_rdot [kg m^2]
    n_rr: float
    n_ur: float
    n_uv: float  # used only with sway_yaw_coupling
    rudder_gain: float  # b = scale * N_uudr [kg/rad]
    rudder_limit: float  # [rad]
    min_inversion_speed: float = 0.3  # [m/s]

    @classmethod
    def from_vehicle(cls, p: Remus100Params, errors: ModelErrors | None = None,
                     min_inversion_speed: float = 0.3) -> NominalModel:
        e = errors or ModelErrors()
        kd, ka, kr = 1 + e.damping, 1 + e.added_mass, 1 + e.rudder
        return cls(
            m11=p.mass - ka * p.x_udot, x_uu=kd * p.x_uu,
            thrust_coefficient=p.thrust_coefficient, max_shaft_speed=p.max_shaft_speed,
            i_zz=p.izz - ka * p.n_rdot, n_rr=kd * p.n_rr, n_ur=kd * p.n_ur,
            n_uv=p.n_uv if e.sway_yaw_coupling else 0.0,
            rudder_gain=kr * p.fin_lift_scale * p.n_uudr, rudder_limit=p.rudder_limit,
            min_inversion_speed=min_inversion_speed)

    @cached_property
    def record(self) -> NominalRecord:
        """The kernels' typed record of this model."""
        return NominalRecord(**{f: float(getattr(self, f)) for f in NominalRecord._fields})

    # speed channel ------------------------------------------------------------------------
    def speed_accel(self, u: float, shaft: float) -> float:
        return float(speed_accel(self.record, float(u), float(shaft)))

    def invert_speed(self, u: float, v_pseudo: float) -> tuple[float, float]:
        """Shaft-speed command [rad/s] for pseudo-control v [m/s^2], and the v it achieves."""
        n, a = invert_speed(self.record, float(u), float(v_pseudo))
        return float(n), float(a)

    # heading channel ----------------------------------------------------------------------
    def yaw_accel(self, u: float, v: float, r: float, delta: float) -> float:
        return float(yaw_accel(self.record, float(u), float(v), float(r), float(delta)))

    def invert_heading(self, u: float, v: float, r: float, v_pseudo: float
                       ) -> tuple[float, float]:
        """Rudder command [rad] for pseudo-control v [rad/s^2], and the v it achieves."""
        d, a = invert_heading(self.record, float(u), float(v), float(r), float(v_pseudo))
        return float(d), float(a)


class NominalRecord(NamedTuple):
    """The nominal model as the kernels read it (the fields of :class:`NominalModel`)."""

    m11: float
    x_uu: float
    thrust_coefficient: float
    max_shaft_speed: float
    i_zz: float
    n_rr: float
    n_ur: float
    n_uv: float
    rudder_gain: float
    rudder_limit: float
    min_inversion_speed: float


@jit
def speed_accel(nm, u, n):
    """Surge acceleration f_bar + b n|n| of the nominal model at shaft speed ``n``."""
    return (nm.x_uu * u * abs(u) + nm.thrust_coefficient * n * abs(n)) / nm.m11


@jit
def invert_speed(nm, u, v):
    """(shaft command, the acceleration it achieves) for pseudo-control ``v``."""
    thrust = nm.m11 * v - nm.x_uu * u * abs(u)
    n = math.copysign(math.sqrt(abs(thrust) / nm.thrust_coefficient), thrust)
    n = min(max(n, -nm.max_shaft_speed), nm.max_shaft_speed)
    return n, speed_accel(nm, u, n)


@jit
def yaw_accel(nm, u, v, r, delta):
    """Yaw acceleration of the nominal model at rudder angle ``delta``."""
    return (nm.n_rr * r * abs(r) + nm.n_ur * u * r + nm.n_uv * u * v
            + nm.rudder_gain * u * u * delta) / nm.i_zz


@jit
def invert_heading(nm, u, v, r, vp):
    """(rudder command, the yaw acceleration it achieves) for pseudo-control ``vp``."""
    u_eff = max(abs(u), nm.min_inversion_speed)
    need = nm.i_zz * vp - nm.n_rr * r * abs(r) - nm.n_ur * u * r - nm.n_uv * u * v
    delta = need / (nm.rudder_gain * u_eff * u_eff)
    delta = min(max(delta, -nm.rudder_limit), nm.rudder_limit)
    return delta, yaw_accel(nm, u, v, r, delta)
