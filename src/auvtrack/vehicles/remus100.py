"""REMUS 100 horizontal-plane model (surge, sway, yaw) from Prestero (2001).

The coefficients are those of T. Prestero, *Verification of a six-degree of freedom simulation
model for the REMUS autonomous underwater vehicle*, MIT/WHOI S.M. thesis, 2001 (Tables 4.x and
C.x; restated in ``docs/theory.md``, sec. 2).  The body frame is at the centre of buoyancy,
x forward, y to starboard; the earth frame is NED (x north, y east, heading clockwise from north).

The model is written on the velocity relative to the water, nu_r = nu - nu_c (Fossen 2021,
Sec. 10.3): for an irrotational current and a neutrally buoyant hull the relative-velocity
equations

    (M_RB + M_A) nu_r' + C_RB(nu_r) nu_r + C_A(nu_r) nu_r + D(nu_r) nu_r + L(nu_r, delta) = tau

hold, and the current enters the kinematics only, eta' = R(psi) nu_r + V_c.  The published
"combined" coefficients (e.g. N_uv = -24.0) already contain the added-mass Coriolis and Munk
terms; :class:`Remus100Params` splits them into the part that follows from the added-mass matrix
(energy conserving) and the residual lift/damping, so the inviscid rigid body can be checked for
energy conservation.

Plant state (8,)  ``STATE_LABELS``: x_n [m], y_e [m], psi [rad], u [m/s], v [m/s], r [rad/s]
(u, v relative to the water), shaft_speed [rad/s], rudder_angle [rad].
Plant input (2,)  ``INPUT_LABELS``: shaft-speed command [rad/s], rudder-angle command [rad].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np

G = 9.81  # [m/s^2]

STATE_LABELS = ("x_n", "y_e", "psi", "u", "v", "r", "shaft_speed", "rudder_angle")
STATE_UNITS = ("m", "m", "rad", "m/s", "m/s", "rad/s", "rad/s", "rad")
INPUT_LABELS = ("shaft_speed_cmd", "rudder_angle_cmd")
INPUT_UNITS = ("rad/s", "rad")

# Index constants, so that code reads as the equations do.
X_N, Y_E, PSI, U, V, R, SHAFT, RUDDER = range(8)


def _require(name: str, value: float, *, positive: bool = False, nonneg: bool = False) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonneg and value < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")


@dataclass(frozen=True)
class Remus100Params:
    """Parameters of the REMUS 100 horizontal-plane model, SI units.

    Hydrodynamic coefficients are Prestero's (2001) combined values; see the module docstring.
    ``fin_lift_scale`` multiplies the rudder's control derivatives Y_uudr and N_uudr (a larger or
    more effective fin); ``rudder_limit_deg`` is the servo's mechanical limit.

    Examples
    --------
    >>> p = Remus100Params()
    >>> round(p.mass, 2)
    30.48
    >>> Remus100Params.paper_fins().rudder_limit_deg
    25.0
    """

    # rigid body (Prestero Table 4.1 / 4.2)
    weight_n: float = 299.0  # W [N]
    buoyancy_n: float = 306.0  # B [N]
    izz: float = 3.45  # [kg m^2]
    length_m: float = 1.33
    diameter_m: float = 0.191
    rho: float = 1025.0  # sea water [kg/m^3]
    # added mass (Prestero Table 4.x)
    x_udot: float = -0.93  # [kg]
    y_vdot: float = -35.5  # [kg]
    y_rdot: float = 1.93  # [kg m/rad]
    n_vdot: float = 1.93  # [kg m]
    n_rdot: float = -4.88  # [kg m^2/rad]
    # combined hydrodynamic coefficients (Prestero Table C.x)
    x_uu: float = -1.62  # X_u|u| [kg/m]
    x_vr: float = 35.5  # [kg/rad]
    x_rr: float = -1.93  # [kg m/rad]
    y_vv: float = -1.31e3  # Y_v|v| [kg/m]
    y_rr: float = 0.632  # Y_r|r| [kg m/rad^2]
    y_uv: float = -28.6  # [kg/m]
    y_ur: float = 5.22  # [kg/rad]
    y_uudr: float = 9.64  # [kg/(m rad)]
    n_vv: float = -3.18  # N_v|v| [kg]
    n_rr: float = -94.0  # N_r|r| [kg m^2/rad^2]
    n_uv: float = -24.0  # [kg]
    n_ur: float = -2.00  # [kg m/rad]
    n_uudr: float = -6.15  # [kg/rad]
    # propeller: T = k_T n|n|, fitted to X_prop = 3.86 N at 1500 rpm (Prestero Table C.9)
    thrust_coefficient: float = 3.86 / (1500.0 * 2.0 * math.pi / 60.0) ** 2  # [N/(rad/s)^2]
    shaft_time_constant_s: float = 0.3  # first-order lag of the shaft speed [s]
    top_speed_m_s: float = 2.6  # vehicle spec, sets the maximum shaft speed
    # rudder servo
    rudder_time_constant_s: float = 0.1  # [s]
    rudder_rate_limit_deg_s: float = 40.0  # [deg/s] (assumed; Prestero gives none)
    rudder_limit_deg: float = 13.6  # stock fin limit [deg]
    fin_lift_scale: float = 1.0  # multiplies Y_uudr, N_uudr
    name: str = field(default="remus100-stock")

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name == "name":
                if not isinstance(self.name, str) or not self.name:
                    raise ValueError(f"name must be a non-empty string, got {self.name!r}")
                continue
            _require(f.name, getattr(self, f.name))
        for name in ("weight_n", "buoyancy_n", "izz", "length_m", "diameter_m", "rho",
                     "thrust_coefficient", "shaft_time_constant_s", "top_speed_m_s",
                     "rudder_time_constant_s", "rudder_rate_limit_deg_s", "rudder_limit_deg",
                     "fin_lift_scale"):
            _require(name, getattr(self, name), positive=True)
        if self.rudder_limit_deg >= 60.0:
            raise ValueError(f"rudder_limit_deg must be < 60 (fins stall), got {self.rudder_limit_deg}")
        if self.x_uu >= 0:
            raise ValueError(f"x_uu (surge drag) must be < 0, got {self.x_uu}")
        m = self.mass_matrix
        if np.any(np.linalg.eigvalsh(0.5 * (m + m.T)) <= 0):
            raise ValueError("mass matrix M_RB + M_A is not positive definite; check izz and added masses")

    # ----- derived quantities --------------------------------------------------------------
    @property
    def mass(self) -> float:
        """Rigid-body mass m = W/g [kg]."""
        return self.weight_n / G

    @property
    def mass_matrix(self) -> np.ndarray:
        """M = M_RB + M_A (3x3) for (u, v, r), x_g = 0 (Fossen 2021 eq. 6.x)."""
        m = self.mass
        return np.array(
            [
                [m - self.x_udot, 0.0, 0.0],
                [0.0, m - self.y_vdot, -self.y_rdot],
                [0.0, -self.n_vdot, self.izz - self.n_rdot],
            ]
        )

    @property
    def max_shaft_speed(self) -> float:
        """Shaft speed [rad/s] whose thrust balances the drag at the top speed."""
        return math.sqrt(-self.x_uu * self.top_speed_m_s**2 / self.thrust_coefficient)

    @property
    def rudder_limit(self) -> float:
        """Rudder angle limit [rad]."""
        return math.radians(self.rudder_limit_deg)

    @property
    def rudder_rate_limit(self) -> float:
        """Rudder rate limit [rad/s]."""
        return math.radians(self.rudder_rate_limit_deg_s)

    @property
    def added_mass_coriolis(self) -> dict[str, float]:
        """The part of the combined coefficients that follows from M_A (C_A of Fossen 2021).

        -C_A(nu) nu = [-(Y_vdot v + Y_rdot r) r,  X_udot u r,  (Y_vdot - X_udot) u v + Y_rdot u r],
        i.e. X_vr = -Y_vdot, X_rr = -Y_rdot, Y_ur = X_udot, N_uv = Y_vdot - X_udot (Munk moment),
        N_ur = Y_rdot.
        """
        return {
            "x_vr": -self.y_vdot,
            "x_rr": -self.y_rdot,
            "y_ur": self.x_udot,
            "n_uv": self.y_vdot - self.x_udot,
            "n_ur": self.y_rdot,
        }

    # ----- variants ------------------------------------------------------------------------
    @classmethod
    def stock(cls) -> Remus100Params:
        """The stock vehicle: fin limit 13.6 deg, fin-lift scale 1."""
        return cls()

    @classmethod
    def paper_fins(cls) -> Remus100Params:
        """The declared fin change that makes the paper's 4.8 m circle feasible.

        Fin-lift scale 2 and rudder limit +/-25 deg: the stock fins cannot fly a 4.8 m circle at
        1.4 m/s (see :func:`auvtrack.vehicles.envelope.steady_turn`).
        """
        return cls(fin_lift_scale=2.0, rudder_limit_deg=25.0, name="remus100-paper-fins")

    def with_fins(self, fin_lift_scale: float, rudder_limit_deg: float) -> Remus100Params:
        """A copy with a declared fin change."""
        return replace(self, fin_lift_scale=fin_lift_scale, rudder_limit_deg=rudder_limit_deg,
                       name=f"{self.name.split('+')[0]}+fins(x{fin_lift_scale:g},{rudder_limit_deg:g}deg)")

    def inviscid(self) -> Remus100Params:
        """A copy without lift and damping: only rigid-body and added-mass inertia remain.

        Used to check energy conservation of the unforced, undamped body.
        """
        am = self.added_mass_coriolis
        return replace(self, x_uu=-1e-300, y_vv=0.0, y_rr=0.0, y_uv=0.0, n_vv=0.0, n_rr=0.0,
                       x_vr=am["x_vr"], x_rr=am["x_rr"], y_ur=am["y_ur"], n_uv=am["n_uv"],
                       n_ur=am["n_ur"], name=self.name + "-inviscid")

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


VEHICLES = {
    "remus100": Remus100Params.stock,
    "remus100-stock": Remus100Params.stock,
    "remus100-paper-fins": Remus100Params.paper_fins,
}


def get_vehicle(name: str, fin_lift_scale: float | None = None,
                rudder_limit_deg: float | None = None) -> Remus100Params:
    """Look up a vehicle by name, optionally with a declared fin change.

    Examples
    --------
    >>> get_vehicle("remus100", fin_lift_scale=2, rudder_limit_deg=25).fin_lift_scale
    2.0
    """
    if name not in VEHICLES:
        raise ValueError(f"vehicle must be one of {sorted(VEHICLES)}, got {name!r}")
    p = VEHICLES[name]()
    if fin_lift_scale is not None or rudder_limit_deg is not None:
        p = p.with_fins(float(fin_lift_scale if fin_lift_scale is not None else p.fin_lift_scale),
                        float(rudder_limit_deg if rudder_limit_deg is not None else p.rudder_limit_deg))
    return p


# ----- hull geometry ---------------------------------------------------------------------------
@dataclass(frozen=True)
class HullStrips:
    """Strips of the hull for strip-wise wave loads.

    ``x`` are the strips' centres in the body frame [m] (from the centre of buoyancy, positive
    forward) and ``volume`` their volumes A(x)·dx [m^3].
    """

    x: np.ndarray
    volume: np.ndarray


def myring_radius(xi: np.ndarray) -> np.ndarray:
    """REMUS 100 Myring hull radius [m] at distance ``xi`` [m] from the nose tip.

    Prestero (2001) Table 2.1: a = 0.191, b = 0.654, c = 0.541 m, n = 2, theta = 0.436 rad,
    d = 0.191 m, with nose and tail offsets 0.0165 and 0.0368 m (total length 1.33 m).
    """
    a, b, c, n, theta, d = 0.191, 0.654, 0.541, 2.0, 0.436, 0.191
    a_off = 0.0165
    s = np.asarray(xi, dtype=float) + a_off  # position along the full (un-truncated) Myring body
    r = np.full_like(s, d / 2)
    nose = s < a
    r[nose] = 0.5 * d * np.clip(1.0 - ((s[nose] - a) / a) ** 2, 0.0, None) ** (1.0 / n)
    tail = s > a + b
    q = s[tail] - a - b
    r[tail] = (0.5 * d - (3 * d / (2 * c**2) - math.tan(theta) / c) * q**2
               + (d / c**3 - math.tan(theta) / c**2) * q**3)
    return np.clip(r, 0.0, None)


def hull_strips(params: Remus100Params, n_strips: int = 12) -> HullStrips:
    """Split the Myring hull into ``n_strips`` equal-length strips about the centre of buoyancy.

    The centre of buoyancy is the volume centroid of the profile, computed here.
    """
    if n_strips < 2:
        raise ValueError(f"n_strips must be >= 2, got {n_strips}")
    length = params.length_m
    fine = np.linspace(0.0, length, 4001)
    area = math.pi * myring_radius(fine) ** 2
    vol = np.trapezoid(area, fine)
    x_cb_from_nose = np.trapezoid(area * fine, fine) / vol
    edges = np.linspace(0.0, length, n_strips + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    volume = np.array([np.trapezoid(math.pi * myring_radius(np.linspace(lo, hi, 201)) ** 2,
                                    np.linspace(lo, hi, 201)) for lo, hi in zip(edges[:-1], edges[1:],
                                                                               strict=True)])
    # body x is positive forward, the nose is forward of the centre of buoyancy
    return HullStrips(x=x_cb_from_nose - centres, volume=volume)


# ----- dynamics --------------------------------------------------------------------------------
def actuator_rates(x: np.ndarray, cmd: np.ndarray, p: Remus100Params) -> tuple[float, float]:
    """Shaft acceleration [rad/s^2] and rudder rate [rad/s] of the actuator models.

    Shaft: first-order lag toward the command clipped to +/- the maximum shaft speed.
    Rudder: first-order servo toward the command clipped to the angle limit, rate-limited.
    """
    n_max = p.max_shaft_speed
    n_cmd = min(max(cmd[0], -n_max), n_max)
    n_dot = (n_cmd - x[SHAFT]) / p.shaft_time_constant_s
    lim = p.rudder_limit
    d_cmd = min(max(cmd[1], -lim), lim)
    rate = p.rudder_rate_limit
    d_dot = min(max((d_cmd - x[RUDDER]) / p.rudder_time_constant_s, -rate), rate)
    return n_dot, d_dot


def hydrodynamic_forces(u: float, v: float, r: float, delta: float, p: Remus100Params
                        ) -> tuple[float, float, float]:
    """Rigid-body Coriolis plus hydrodynamic forces [N, N, N m] on the relative velocity.

    Prestero (2001) eq. 3.x, horizontal plane, x_g = y_g = 0:
    X = m v r + X_u|u| u|u| + X_vr v r + X_rr r^2
    Y = -m u r + Y_v|v| v|v| + Y_r|r| r|r| + Y_uv u v + Y_ur u r + s Y_uudr u^2 delta
    N = N_v|v| v|v| + N_r|r| r|r| + N_uv u v + N_ur u r + s N_uudr u^2 delta
    (s the fin-lift scale; the Munk moment is inside N_uv).
    """
    m = p.mass
    s = p.fin_lift_scale
    fx = m * v * r + p.x_uu * u * abs(u) + p.x_vr * v * r + p.x_rr * r * r
    fy = (-m * u * r + p.y_vv * v * abs(v) + p.y_rr * r * abs(r) + p.y_uv * u * v
          + p.y_ur * u * r + s * p.y_uudr * u * u * delta)
    fn = (p.n_vv * v * abs(v) + p.n_rr * r * abs(r) + p.n_uv * u * v + p.n_ur * u * r
          + s * p.n_uudr * u * u * delta)
    return fx, fy, fn


def thrust(shaft_speed: float, p: Remus100Params) -> float:
    """Propeller thrust T = k_T n|n| [N] for shaft speed n [rad/s]."""
    return p.thrust_coefficient * shaft_speed * abs(shaft_speed)


def dynamics(t: float, x: np.ndarray, cmd: np.ndarray, p: Remus100Params,
             current_ned: tuple[float, float] = (0.0, 0.0),
             tau_ext: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """State derivative of the REMUS 100 horizontal-plane plant, ``f(t, x, u, params)``.

    Parameters
    ----------
    t : float
        Time [s] (the vehicle itself is time-invariant).
    x : ndarray, shape (8,)
        Plant state, see ``STATE_LABELS``.
    cmd : ndarray, shape (2,)
        Shaft-speed command [rad/s] and rudder-angle command [rad].
    p : Remus100Params
    current_ned : (float, float)
        Current velocity (north, east) [m/s] at time t.
    tau_ext : (float, float, float)
        External body-frame load (X [N], Y [N], N [N m]), e.g. wave loads.

    Returns
    -------
    ndarray, shape (8,)

    Examples
    --------
    >>> import numpy as np
    >>> p = Remus100Params()
    >>> xdot = dynamics(0.0, np.zeros(8), np.zeros(2), p, current_ned=(0.2, 0.0))
    >>> float(xdot[0])  # a vehicle at rest in the water drifts with the current
    0.2
    """
    psi, u, v, r = x[PSI], x[U], x[V], x[R]
    cpsi, spsi = math.cos(psi), math.sin(psi)
    fx, fy, fn = hydrodynamic_forces(u, v, r, x[RUDDER], p)
    fx += thrust(x[SHAFT], p) + tau_ext[0]
    fy += tau_ext[1]
    fn += tau_ext[2]
    # Solve M nu_r' = f: surge is decoupled; sway-yaw is a 2x2 block.
    m = p.mass
    m11 = m - p.x_udot
    m22, m23 = m - p.y_vdot, -p.y_rdot
    m32, m33 = -p.n_vdot, p.izz - p.n_rdot
    det = m22 * m33 - m23 * m32
    out = np.empty(8)
    out[X_N] = cpsi * u - spsi * v + current_ned[0]
    out[Y_E] = spsi * u + cpsi * v + current_ned[1]
    out[PSI] = r
    out[U] = fx / m11
    out[V] = (m33 * fy - m23 * fn) / det
    out[R] = (m22 * fn - m32 * fy) / det
    out[SHAFT], out[RUDDER] = actuator_rates(x, cmd, p)
    return out


def kinetic_energy(x: np.ndarray, p: Remus100Params) -> float:
    """Kinetic energy 1/2 nu_r^T M nu_r of rigid body plus added mass [J]."""
    nu = np.array([x[U], x[V], x[R]])
    m = p.mass_matrix
    return 0.5 * float(nu @ (0.5 * (m + m.T)) @ nu)
