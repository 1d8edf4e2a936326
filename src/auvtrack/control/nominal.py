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
from dataclasses import dataclass, replace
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


def nominal_vehicle(p: Remus100Params, errors: ModelErrors | None = None,
                    coupling: bool | None = None) -> Remus100Params:
    """The vehicle the controller believes in: ``p`` with the declared model errors.

    As the DI controller's :class:`~auvtrack.control.nominal.NominalModel`, extended to sway:
    every added mass times (1 + ``added_mass``), every damping and lift coefficient
    (X_u|u|, X_vr, X_rr, Y_v|v|, Y_r|r|, Y_uv, Y_ur, N_v|v|, N_r|r|, N_uv, N_ur) times
    (1 + ``damping``), the fin lift times (1 + ``rudder``). Without sway-yaw coupling
    (``coupling``, by default ``errors.sway_yaw_coupling``) the yaw equation does not see
    the sway velocity (N_uv = N_v|v| = N_vdot = 0), as the DI's one-degree-of-freedom heading
    model does not. The actuators and the propeller are the vehicle's own.

    Examples
    --------
    >>> p = Remus100Params()
    >>> q = nominal_vehicle(p, ModelErrors(damping=-0.3, added_mass=-0.3, rudder=0.3))
    >>> round(q.x_uu / p.x_uu, 12), round(q.fin_lift_scale, 12), abs(q.n_uv)
    (0.7, 1.3, 0.0)
    >>> round(q.max_shaft_speed / p.max_shaft_speed, 12)  # the propeller is the vehicle's
    1.0
    """
    e = errors or ModelErrors()
    kd, ka, kr = 1.0 + e.damping, 1.0 + e.added_mass, 1.0 + e.rudder
    c = 1.0 if (e.sway_yaw_coupling if coupling is None else coupling) else 0.0
    return replace(
        p, x_udot=ka * p.x_udot, y_vdot=ka * p.y_vdot, y_rdot=ka * p.y_rdot,
        n_vdot=c * ka * p.n_vdot, n_rdot=ka * p.n_rdot,
        x_uu=kd * p.x_uu, x_vr=kd * p.x_vr, x_rr=kd * p.x_rr, y_vv=kd * p.y_vv,
        y_rr=kd * p.y_rr, y_uv=kd * p.y_uv, y_ur=kd * p.y_ur, n_vv=c * kd * p.n_vv,
        n_rr=kd * p.n_rr, n_uv=c * kd * p.n_uv, n_ur=kd * p.n_ur,
        fin_lift_scale=kr * p.fin_lift_scale,
        # the top speed sets the maximum shaft speed through X_u|u|: keep the propeller's
        top_speed_m_s=p.top_speed_m_s / math.sqrt(kd), name=f"{p.name}+nominal")


@dataclass(frozen=True)
class NominalPlant:
    """The horizontal-plane plant a controller believes in: the right-hand side of the plant's
    own equations (surge, sway and yaw with the sway-yaw coupling, the shaft's lag and the
    rudder servo's lag, limit and rate limit: :func:`auvtrack.vehicles.remus100.dynamics`) on
    the scenario's vehicle with its declared model errors (:func:`nominal_vehicle`).

    The state is the plant's (``remus100.STATE``: x_n, y_e [m], psi [rad], u, v [m/s] through
    the water, r [rad/s], shaft_speed [rad/s], rudder_angle [rad]) and the command the loop's
    (shaft-speed command [rad/s], rudder-angle command [rad]). The model-error convention:
    nominal coefficient = true x (1 + error); without ``controller.model_errors.
    sway_yaw_coupling`` the yaw equation does not see the sway velocity.

    Examples
    --------
    >>> import numpy as np
    >>> m = NominalPlant(nominal_vehicle(Remus100Params(), ModelErrors(damping=-0.2)))
    >>> x = np.zeros(8); x[3] = 1.4; x[6] = 150.0
    >>> d = m.derivative(x, np.array([150.0, 0.0]))
    >>> round(float(d[0]), 6), bool(d[3] > 0)  # x_n' = u; the weaker drag lets it speed up
    (1.4, True)
    """

    vehicle: Remus100Params

    def derivative(self, x, cmd, current_ned: tuple[float, float] = (0.0, 0.0)):
        """x' of the nominal plant at state ``x`` under command ``cmd`` in a uniform current
        ``current_ned`` (north, east) [m/s]."""
        from auvtrack.vehicles.remus100 import dynamics

        return dynamics(0.0, x, cmd, self.vehicle, current_ned=current_ned)
