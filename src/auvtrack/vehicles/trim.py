"""Level flight of a 6-DOF vehicle (trim) and the linearisation about it.

:func:`trim` solves straight, level flight at a speed U through the water: every acceleration
of the 6-DOF plant (:mod:`auvtrack.vehicles.sixdof`) zero, no angular rate, no depth rate, for
the surge, sway and heave speeds, the heel and the pitch, the shaft speed and the two fin
angles (8 equations, 8 unknowns, :func:`scipy.optimize.root` on the compiled plant). The heel
is the propeller torque's (roll cannot be trimmed: the fins move in pairs); the buoyancy
heeled with it pushes sideways, so a little rudder and sideslip keep the path straight.

:func:`linearise` is the Jacobian of the motion states (phi, theta, u, v, w, p, q, r) by
central finite differences of the compiled plant with the actuators held at the trim; its
eigenvalues (:func:`numpy.linalg.eigvals`) say whether level flight is open-loop stable. The
position and the heading are left out: the plant does not depend on them (neutral modes).

Examples
--------
>>> from auvtrack.vehicles.sixdof import load_vehicle6
>>> t = trim(load_vehicle6("remus100-fossen"), 1.5)
>>> t.stable, round(math.degrees(t.pitch_rad), 6)  # neutrally buoyant: level at zero pitch
(True, 0.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import root

from auvtrack.vehicles.sixdof import INPUT, STATE, SixDofParams, dynamics

# the motion states of the linearisation, in this order
MOTION_STATES = ("phi", "theta", "u", "v", "w", "p", "q", "r")
_MOTION_IDX = tuple(getattr(STATE, s) for s in MOTION_STATES)
_UNKNOWNS = ("u", "v", "w", "phi", "theta", "shaft_speed", "rudder_angle", "stern_plane_angle")
_RESIDUAL_TOL = 1e-10


class NoTrimError(ValueError):
    """No level-flight trim was found (or it did not verify)."""


@dataclass(frozen=True)
class Trim:
    """Straight, level flight of a 6-DOF vehicle and its linearisation.

    Angles in radians, speeds in m/s, the shaft speed in rad/s. ``state`` (15,) and ``command``
    (3,) are the plant's state and input at the trim; ``jacobian`` (8, 8) is d(x')/dx of the
    motion states :data:`MOTION_STATES`, ``eigenvalues`` its eigenvalues (sorted, the largest
    real part first). ``within_limits`` is False when a fin angle or the shaft speed of the
    trim is beyond the vehicle's limit (``reasons`` says which); the linearisation is then of
    a trim the vehicle cannot hold.
    """

    vehicle: str
    speed_m_s: float
    surge_speed_m_s: float
    sway_speed_m_s: float
    heave_speed_m_s: float
    heel_rad: float
    pitch_rad: float
    shaft_speed_rad_s: float
    rudder_rad: float
    stern_plane_rad: float
    state: np.ndarray = field(repr=False)
    command: np.ndarray = field(repr=False)
    jacobian: np.ndarray = field(repr=False)
    eigenvalues: np.ndarray = field(repr=False)
    residual: float = 0.0
    within_limits: bool = True
    reasons: tuple[str, ...] = ()

    @property
    def stable(self) -> bool:
        """Every eigenvalue of the linearisation has a negative real part."""
        return bool(np.all(self.eigenvalues.real < 0))

    @property
    def shaft_speed_rpm(self) -> float:
        return self.shaft_speed_rad_s * 60.0 / (2.0 * math.pi)

    def modes(self) -> list[dict]:
        """Each eigenvalue with the motion state that dominates its eigenvector (components
        scaled by the state's size: 1 rad, 1 m/s, 1 rad/s)."""
        w, vecs = np.linalg.eig(self.jacobian)
        order = _order(w)
        out = []
        for k in order:
            mag = np.abs(vecs[:, k])
            out.append({"eigenvalue": [float(w[k].real), float(w[k].imag)],
                        "dominant_state": MOTION_STATES[int(np.argmax(mag))]})
        return out

    def to_dict(self) -> dict:
        """The trim as a JSON-ready dict (degrees and rpm, as ``auvtrack trim --json``)."""
        return {
            "vehicle": self.vehicle, "speed_m_s": self.speed_m_s,
            "surge_speed_m_s": self.surge_speed_m_s, "sway_speed_m_s": self.sway_speed_m_s,
            "heave_speed_m_s": self.heave_speed_m_s,
            "pitch_deg": math.degrees(self.pitch_rad),
            "stern_plane_deg": math.degrees(self.stern_plane_rad),
            "rudder_deg": math.degrees(self.rudder_rad),
            "shaft_speed_rpm": self.shaft_speed_rpm, "heel_deg": math.degrees(self.heel_rad),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "stable": self.stable, "modes": self.modes(),
            "within_limits": self.within_limits, "reasons": list(self.reasons),
            "residual": self.residual,
        }


def _order(w: np.ndarray) -> np.ndarray:
    return np.lexsort((-w.imag, -w.real))


def _state(z: np.ndarray, depth: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    u, v, w, phi, theta, n, dr, ds = z
    x = np.zeros(len(STATE))
    x[STATE.z_d] = depth
    x[STATE.u], x[STATE.v], x[STATE.w] = u, v, w
    x[STATE.phi], x[STATE.theta] = phi, theta
    x[STATE.shaft_speed], x[STATE.rudder_angle], x[STATE.stern_plane_angle] = n, dr, ds
    cmd = np.zeros(len(INPUT))
    cmd[INPUT.shaft_speed_cmd], cmd[INPUT.rudder_angle_cmd], cmd[INPUT.stern_plane_cmd] = \
        n, dr, ds
    return x, cmd


def _residual(z: np.ndarray, rec, speed: float | None, shaft: float | None) -> np.ndarray:
    x, cmd = _state(z)
    xd = dynamics(0.0, x, cmd, rec)
    u, v, w = z[0], z[1], z[2]
    last = math.sqrt(u * u + v * v + w * w) - speed if shaft is None else (z[5] - shaft) * 1e-2
    return np.concatenate([xd[STATE.u:STATE.r + 1], [xd[STATE.z_d], last]])


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
            or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def _straight_speed(params: SixDofParams, shaft: float) -> float:
    """The speed [m/s] of a straight, level run at ``shaft`` [rad/s] with no lift (the trim's
    first guess): k_T n^2 + k_Tu u n + X_u|u| u^2 + X_u exp(-c u) u = 0."""
    from scipy.optimize import brentq

    def excess(u):
        return (params.thrust_coefficient * shaft * shaft
                + params.thrust_speed_coefficient * u * shaft + params.x_uu * u * u
                + params.x_u * math.exp(-params.linear_damping_decay_s_m * u) * u)

    hi = 1.0
    while excess(hi) > 0 and hi < 1e3:
        hi *= 2.0
    return brentq(excess, 0.0, hi, xtol=1e-12) if excess(hi) <= 0 else hi


def linearise(params: SixDofParams, state: np.ndarray, command: np.ndarray) -> np.ndarray:
    """d(x')/dx (8, 8) of the motion states :data:`MOTION_STATES` at ``state`` with the
    actuators and the shaft held, by central finite differences of the compiled plant (step
    1e-6 of each state's size, at least 1e-6).

    Examples
    --------
    >>> p = SixDofParams()
    >>> x = np.zeros(15); x[STATE.z_d] = 10.0
    >>> a = linearise(p, x, np.zeros(3))
    >>> a.shape, round(float(a[0, 5]), 12)  # d(phi')/dp = 1 at rest
    ((8, 8), 1.0)
    """
    rec = params.record
    jac = np.empty((len(_MOTION_IDX), len(_MOTION_IDX)))
    for j, idx in enumerate(_MOTION_IDX):
        h = 1e-6 * max(1.0, abs(state[idx]))
        xp, xm = state.copy(), state.copy()
        xp[idx] += h
        xm[idx] -= h
        dp = dynamics(0.0, xp, command, rec)
        dm = dynamics(0.0, xm, command, rec)
        jac[:, j] = (dp[list(_MOTION_IDX)] - dm[list(_MOTION_IDX)]) / (2.0 * h)
    return jac


def trim(params: SixDofParams, speed_m_s: float | None = None, depth_m: float = 10.0, *,
         shaft_speed_rad_s: float | None = None) -> Trim:
    """Straight, level flight at ``speed_m_s`` through the water (or at the shaft speed
    ``shaft_speed_rad_s``) and its linearisation.

    Parameters
    ----------
    params : SixDofParams
    speed_m_s : float
        Speed through the water sqrt(u^2 + v^2 + w^2) [m/s], > 0, at most the top speed.
    shaft_speed_rad_s : float, optional
        Instead of the speed: the shaft speed [rad/s], > 0, at most the maximum.
    depth_m : float
        The depth of the state returned (the plant does not depend on it) [m].

    Returns
    -------
    Trim

    Examples
    --------
    >>> t = trim(SixDofParams(), 1.54)
    >>> round(math.degrees(t.pitch_rad), 2), round(math.degrees(t.heel_rad), 2), t.stable
    (-1.69, -5.57, False)
    """
    if not isinstance(params, SixDofParams):
        raise TypeError(f"params must be a SixDofParams, got {type(params).__name__}")
    rec = params.record
    if (speed_m_s is None) == (shaft_speed_rad_s is None):
        raise ValueError("give speed_m_s or shaft_speed_rad_s (one of them)")
    shaft = None
    if shaft_speed_rad_s is not None:
        shaft = _positive("shaft_speed_rad_s", shaft_speed_rad_s)
        if shaft > rec.n_max * (1 + 1e-12):
            raise ValueError(f"shaft_speed_rad_s={shaft:g} is above the maximum "
                             f"{rec.n_max:g} rad/s of vehicle {params.name!r}")
        speed = _straight_speed(params, shaft)
    else:
        speed = _positive("speed_m_s", speed_m_s)
        if speed > params.top_speed_m_s + 1e-12:
            raise ValueError(f"speed_m_s={speed:g} is above the top speed "
                             f"{params.top_speed_m_s:g} m/s of vehicle {params.name!r}")
    # first guess: straight run with the drag balanced, the propeller heel, no lift
    drag = -(params.x_uu * speed * speed + params.x_u * speed)
    n0 = shaft if shaft is not None else math.sqrt(max(drag, 1e-9) / params.thrust_coefficient)
    try:
        phi0 = params.propeller_heel_at(n0)
    except ValueError:
        phi0 = 0.0
    z0 = np.array([speed, 0.0, 0.0, phi0, 0.0, n0, 0.0, 0.0])
    args = (rec, None if shaft is not None else speed, shaft)
    sol = root(_residual, z0, args=args, method="hybr", options={"xtol": 1e-14})
    z = sol.x
    res = float(np.max(np.abs(_residual(z, *args))))
    if not np.all(np.isfinite(z)) or res > _RESIDUAL_TOL:
        sol = root(_residual, z0, args=args, method="lm", options={"xtol": 1e-15,
                                                                   "ftol": 1e-15})
        z = sol.x
        res = float(np.max(np.abs(_residual(z, *args))))
    if not np.all(np.isfinite(z)) or res > _RESIDUAL_TOL:
        what = f"{speed:g} m/s" if shaft is None else f"{shaft:g} rad/s of shaft speed"
        raise NoTrimError(f"no level-flight trim of vehicle {params.name!r} at {what} "
                          f"(residual {res:.3g})")
    u, v, w, phi, theta, n, dr, ds = (float(a) for a in z)
    speed = math.sqrt(u * u + v * v + w * w)
    x, cmd = _state(z, float(depth_m))
    jac = linearise(params, x, cmd)
    eig = np.linalg.eigvals(jac)
    eig = eig[_order(eig)]
    reasons = []
    if abs(ds) > params.stern_plane_limit + 1e-12:
        reasons.append(f"the stern plane {math.degrees(ds):.2f} deg is beyond the limit "
                       f"+/-{params.stern_plane_limit_deg:g} deg")
    if abs(dr) > params.rudder_limit + 1e-12:
        reasons.append(f"the rudder {math.degrees(dr):.2f} deg is beyond the limit "
                       f"+/-{params.rudder_limit_deg:g} deg")
    if abs(n) > rec.n_max * (1 + 1e-12):
        reasons.append(f"the shaft speed {n * 60 / (2 * math.pi):.0f} rpm is beyond the "
                       f"maximum {rec.n_max * 60 / (2 * math.pi):.0f} rpm")
    return Trim(vehicle=params.name, speed_m_s=speed, surge_speed_m_s=u, sway_speed_m_s=v,
                heave_speed_m_s=w, heel_rad=phi, pitch_rad=theta, shaft_speed_rad_s=n,
                rudder_rad=dr, stern_plane_rad=ds, state=x, command=cmd, jacobian=jac,
                eigenvalues=eig, residual=res, within_limits=not reasons,
                reasons=tuple(reasons))
