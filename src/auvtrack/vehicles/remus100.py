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
import os
from dataclasses import dataclass, field, fields, replace
from functools import cached_property, lru_cache
from typing import NamedTuple

import numpy as np

from auvtrack._jit import jit
from auvtrack._layout import layout, units
from auvtrack.vehicles.hull import MyringHull, TableHull
from auvtrack.vehicles.vehicle_file import (
    OVERRIDE_KEYS,
    VehicleFileError,
    _number,
    field_to_key,
    read_vehicle_file,
)

G = 9.81  # [m/s^2]

# the plant state and the actuator commands (named layouts: ``STATE.psi`` is psi's index)
STATE = layout("PlantState", "x_n y_e psi u v r shaft_speed rudder_angle",
               units="m m rad m/s m/s rad/s rad/s rad")
STATE_LABELS, STATE_UNITS = STATE._fields, units(STATE)
INPUT = layout("PlantInput", "shaft_speed_cmd rudder_angle_cmd", units="rad/s rad")
INPUT_LABELS, INPUT_UNITS = INPUT._fields, units(INPUT)
N_STATE, N_INPUT = len(STATE), len(INPUT)
# a load on the hull in the body frame: surge force, sway force, yaw moment
LOAD = layout("BodyLoad", "X Y N", units=("N", "N", "N m"))

# Index constants, so that code reads as the equations do (the STATE layout's slots).
X_N, Y_E, PSI, U, V, R, SHAFT, RUDDER = STATE

# The vehicle file's keys: (table, key) -> (Remus100Params field, unit), table "" the top level;
# the one list of the model's parameters (a parameter is its line here, its field below and,
# if the kernels read it, its VehicleRecord field). A key of OPTIONAL_KEYS may be left out of a
# file and then has that value.
FILE_KEYS: dict[tuple[str, str], tuple[str, str]] = {
    ("", "water_density_kg_m3"): ("rho", "kg/m^3"),
    ("rigid_body", "weight_n"): ("weight_n", "N"),
    ("rigid_body", "buoyancy_n"): ("buoyancy_n", "N"),
    ("rigid_body", "izz_kg_m2"): ("izz", "kg m^2"),
    ("rigid_body", "length_m"): ("length_m", "m"),
    ("rigid_body", "diameter_m"): ("diameter_m", "m"),
    ("hydrodynamics", "X_uu"): ("x_uu", "kg/m"),
    ("hydrodynamics", "X_udot"): ("x_udot", "kg"),
    ("hydrodynamics", "X_vr"): ("x_vr", "kg/rad"),
    ("hydrodynamics", "X_rr"): ("x_rr", "kg m/rad"),
    ("hydrodynamics", "Y_vv"): ("y_vv", "kg/m"),
    ("hydrodynamics", "Y_rr"): ("y_rr", "kg m/rad^2"),
    ("hydrodynamics", "Y_uv"): ("y_uv", "kg/m"),
    ("hydrodynamics", "Y_ur"): ("y_ur", "kg/rad"),
    ("hydrodynamics", "Y_vdot"): ("y_vdot", "kg"),
    ("hydrodynamics", "Y_rdot"): ("y_rdot", "kg m/rad"),
    ("hydrodynamics", "Y_uudr"): ("y_uudr", "kg/(m rad)"),
    ("hydrodynamics", "N_vv"): ("n_vv", "kg"),
    ("hydrodynamics", "N_rr"): ("n_rr", "kg m^2/rad^2"),
    ("hydrodynamics", "N_uv"): ("n_uv", "kg"),
    ("hydrodynamics", "N_ur"): ("n_ur", "kg m/rad"),
    ("hydrodynamics", "N_vdot"): ("n_vdot", "kg m"),
    ("hydrodynamics", "N_rdot"): ("n_rdot", "kg m^2/rad"),
    ("hydrodynamics", "N_uudr"): ("n_uudr", "kg/rad"),
    ("propulsion", "thrust_coefficient"): ("thrust_coefficient", "N/(rad/s)^2"),
    ("propulsion", "top_speed_m_s"): ("top_speed_m_s", "m/s"),
    ("propulsion", "shaft_time_constant_s"): ("shaft_time_constant_s", "s"),
    ("actuators", "rudder_limit_deg"): ("rudder_limit_deg", "deg"),
    ("actuators", "rudder_rate_limit_deg_s"): ("rudder_rate_limit_deg_s", "deg/s"),
    ("actuators", "rudder_rate_limit_low_speed_deg_s"): ("rudder_rate_limit_low_speed_deg_s",
                                                         "deg/s"),
    ("actuators", "low_speed_m_s"): ("low_speed_m_s", "m/s"),
    ("actuators", "rudder_time_constant_s"): ("rudder_time_constant_s", "s"),
    ("actuators", "fin_lift_scale"): ("fin_lift_scale", "-"),
}
OPTIONAL_KEYS = {("actuators", "fin_lift_scale"): 1.0,  # a low_speed_m_s of 0: no low-speed limit
                 ("actuators", "rudder_rate_limit_low_speed_deg_s"): 40.0,
                 ("actuators", "low_speed_m_s"): 0.0}
_FIELD_TO_KEY = field_to_key(FILE_KEYS)

_D = read_vehicle_file("remus100", FILE_KEYS, OPTIONAL_KEYS)[0]  # the shipped file, read once


def _require(name: str, value: float, *, positive: bool = False, nonneg: bool = False) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonneg and value < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")


#: the fields of a vehicle's parameters that are not numbers (the last ones of each class)
DESCRIPTIVE_FIELDS = ("name", "hull", "provenance")


def check_descriptive_fields(p) -> None:
    """The checks of a vehicle's :data:`DESCRIPTIVE_FIELDS` (``Remus100Params``,
    ``SixDofParams``): a non-empty name, a hull profile, (key, text) provenance pairs.

    Examples
    --------
    >>> from dataclasses import replace
    >>> replace(Remus100Params(), name="")
    Traceback (most recent call last):
    ...
    ValueError: name must be a non-empty string, got ''
    """
    if not isinstance(p.name, str) or not p.name:
        raise ValueError(f"name must be a non-empty string, got {p.name!r}")
    if not isinstance(p.hull, (MyringHull, TableHull)):
        raise ValueError(f"hull must be a MyringHull or TableHull, got {p.hull!r}")
    if not all(isinstance(kv, tuple) and len(kv) == 2 and all(isinstance(x, str) for x in kv)
               for kv in p.provenance):
        raise ValueError(f"provenance must be (key, text) string pairs, got {p.provenance!r}")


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

    # The defaults are the shipped vehicle file ``vehicles/remus100.toml`` (its single source;
    # the comments give the tables and units, see also ``docs/vehicles.md``).
    # rigid body (Prestero Table 4.1 / 4.2)
    weight_n: float = _D["weight_n"]  # W [N]
    buoyancy_n: float = _D["buoyancy_n"]  # B [N]
    izz: float = _D["izz"]  # [kg m^2]
    length_m: float = _D["length_m"]
    diameter_m: float = _D["diameter_m"]
    rho: float = _D["rho"]  # sea water [kg/m^3]
    # added mass (Prestero Table 4.x)
    x_udot: float = _D["x_udot"]  # [kg]
    y_vdot: float = _D["y_vdot"]  # [kg]
    y_rdot: float = _D["y_rdot"]  # [kg m/rad]
    n_vdot: float = _D["n_vdot"]  # [kg m]
    n_rdot: float = _D["n_rdot"]  # [kg m^2/rad]
    # combined hydrodynamic coefficients (Prestero Table C.x)
    x_uu: float = _D["x_uu"]  # X_u|u| [kg/m]
    x_vr: float = _D["x_vr"]  # [kg/rad]
    x_rr: float = _D["x_rr"]  # [kg m/rad]
    y_vv: float = _D["y_vv"]  # Y_v|v| [kg/m]
    y_rr: float = _D["y_rr"]  # Y_r|r| [kg m/rad^2]
    y_uv: float = _D["y_uv"]  # [kg/m]
    y_ur: float = _D["y_ur"]  # [kg/rad]
    y_uudr: float = _D["y_uudr"]  # [kg/(m rad)]
    n_vv: float = _D["n_vv"]  # N_v|v| [kg]
    n_rr: float = _D["n_rr"]  # N_r|r| [kg m^2/rad^2]
    n_uv: float = _D["n_uv"]  # [kg]
    n_ur: float = _D["n_ur"]  # [kg m/rad]
    n_uudr: float = _D["n_uudr"]  # [kg/rad]
    # propeller: T = k_T n|n|, fitted to X_prop = 3.86 N at 1500 rpm (Prestero Table C.9)
    thrust_coefficient: float = _D["thrust_coefficient"]  # [N/(rad/s)^2]
    shaft_time_constant_s: float = _D["shaft_time_constant_s"]  # shaft-speed lag [s] (assumed)
    top_speed_m_s: float = _D["top_speed_m_s"]  # vehicle spec, sets the maximum shaft speed
    # rudder servo
    rudder_time_constant_s: float = _D["rudder_time_constant_s"]  # [s] (assumed)
    rudder_rate_limit_deg_s: float = _D["rudder_rate_limit_deg_s"]  # [deg/s] (assumed)
    # [deg/s] the rudder rate limit while |u| < low_speed_m_s [m/s] (0: never)
    rudder_rate_limit_low_speed_deg_s: float = _D["rudder_rate_limit_low_speed_deg_s"]
    low_speed_m_s: float = _D["low_speed_m_s"]
    rudder_limit_deg: float = _D["rudder_limit_deg"]  # stock fin limit [deg]
    fin_lift_scale: float = _D["fin_lift_scale"]  # multiplies Y_uudr, N_uudr
    name: str = field(default=_D["name"])
    # the hull profile of the strip-wise wave loads, and where the numbers come from
    hull: MyringHull | TableHull = _D["hull"]
    provenance: tuple[tuple[str, str], ...] = _D["provenance"]

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name not in DESCRIPTIVE_FIELDS:
                _require(f.name, getattr(self, f.name))
        check_descriptive_fields(self)
        for name in ("weight_n", "buoyancy_n", "izz", "length_m", "diameter_m", "rho",
                     "thrust_coefficient", "shaft_time_constant_s", "top_speed_m_s",
                     "rudder_time_constant_s", "rudder_rate_limit_deg_s", "rudder_limit_deg",
                     "fin_lift_scale", "rudder_rate_limit_low_speed_deg_s"):
            _require(name, getattr(self, name), positive=True)
        _require("low_speed_m_s", self.low_speed_m_s, nonneg=True)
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

    @cached_property
    def record(self) -> VehicleRecord:
        """The kernels' typed record of this vehicle (:class:`VehicleRecord`)."""
        return vehicle_record(self)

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
        """The stock vehicle (the shipped file): fin limit 13.6 deg, fin-lift scale 1."""
        return cls(name="remus100-stock")

    @classmethod
    def paper_fins(cls) -> Remus100Params:
        """The declared fin change that makes the paper's 4.8 m circle feasible.

        Fin-lift scale 2 and rudder limit +/-25 deg: the stock fins cannot fly a 4.8 m circle at
        1.4 m/s (see :func:`auvtrack.vehicles.envelope.steady_turn`).
        """
        return cls(fin_lift_scale=2.0, rudder_limit_deg=25.0, name="remus100-paper-fins")

    def changed(self, fin_lift_factor: float = 1.0, mass_factor: float = 1.0,
                drag_factor: float = 1.0) -> Remus100Params:
        """The same vehicle after a change the controller does not know of (``[plant_change]``).

        ``fin_lift_factor`` multiplies the rudder terms Y_uudr, N_uudr (on top of
        ``fin_lift_scale``: fin damage, a fouled or stalled fin); ``mass_factor`` the rigid-body
        mass and yaw inertia (a payload; added mass unchanged); ``drag_factor`` every damping
        coefficient X_u|u|, Y_v|v|, Y_r|r|, N_v|v|, N_r|r| (a fouled hull, an appendage). The
        propeller is unchanged: its maximum shaft speed stays what it was (the top speed moves).

        Examples
        --------
        >>> p = Remus100Params()
        >>> q = p.changed(drag_factor=2.0)
        >>> round(q.x_uu / p.x_uu, 12), round(q.max_shaft_speed / p.max_shaft_speed, 12)
        (2.0, 1.0)
        """
        for key, v in (("fin_lift_factor", fin_lift_factor), ("mass_factor", mass_factor),
                       ("drag_factor", drag_factor)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v <= 0:
                raise ValueError(f"plant_change.{key} must be a finite number > 0, got {v!r}")
        if (fin_lift_factor, mass_factor, drag_factor) == (1.0, 1.0, 1.0):
            return self
        f = drag_factor
        return replace(self, fin_lift_scale=self.fin_lift_scale * fin_lift_factor,
                       weight_n=self.weight_n * mass_factor, izz=self.izz * mass_factor,
                       x_uu=self.x_uu * f, y_vv=self.y_vv * f, y_rr=self.y_rr * f,
                       n_vv=self.n_vv * f, n_rr=self.n_rr * f,
                       top_speed_m_s=self.top_speed_m_s / math.sqrt(f),
                       name=f"{self.name}+changed(fin x{fin_lift_factor:g}, mass x{mass_factor:g},"
                            f" drag x{drag_factor:g})")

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
        """The parameters as a JSON-ready dict (hull and provenance as tables)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["hull"] = self.hull.to_dict()
        out["provenance"] = dict(self.provenance)
        return out


VEHICLES = {
    "remus100": Remus100Params.stock,
    "remus100-stock": Remus100Params.stock,
    "remus100-paper-fins": Remus100Params.paper_fins,
}


def get_vehicle(name: str, fin_lift_scale: float | None = None,
                rudder_limit_deg: float | None = None) -> Remus100Params:
    """Look up a vehicle by name (a variant of ``VEHICLES``, a shipped vehicle file's name) or
    a vehicle file's path, optionally with a declared fin change.

    Examples
    --------
    >>> get_vehicle("remus100", fin_lift_scale=2, rudder_limit_deg=25).fin_lift_scale
    2.0
    """
    if name in VEHICLES:
        p = VEHICLES[name]()
    else:
        import os

        from auvtrack.vehicles.vehicle_file import shipped_vehicles

        if name in shipped_vehicles() or str(name).endswith(".toml") or os.path.isfile(name):
            p = load_vehicle(name)
        else:
            raise ValueError(f"vehicle must be one of {sorted(VEHICLES)} or a vehicle file "
                             f"(.toml), got {name!r}")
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


def myring_radius(xi: np.ndarray, hull: MyringHull | TableHull | None = None) -> np.ndarray:
    """Hull radius [m] at distance ``xi`` [m] from the nose tip, by default of REMUS 100.

    Prestero (2001) Table 2.1: a = 0.191, b = 0.654, c = 0.541 m, n = 2, theta = 0.436 rad,
    d = 0.191 m, with nose and tail offsets 0.0165 and 0.0368 m (total length 1.33 m); the
    numbers are the ``[hull]`` table of ``vehicles/remus100.toml``.
    """
    return (hull if hull is not None else _D["hull"]).radius(xi)


def hull_strips(params: Remus100Params, n_strips: int = 12) -> HullStrips:
    """Split the hull (``params.hull``) into ``n_strips`` equal-length strips about the centre of
    buoyancy.

    The centre of buoyancy is the volume centroid of the profile, computed here (once per hull,
    length and strip count: the strips' arrays are read-only and shared).
    """
    if n_strips < 2:
        raise ValueError(f"n_strips must be >= 2, got {n_strips}")
    return _hull_strips(params.hull, float(params.length_m), int(n_strips))


@lru_cache(maxsize=64)
def _hull_strips(hull, length: float, n_strips: int) -> HullStrips:
    radius = hull.radius
    fine = np.linspace(0.0, length, 4001)
    area = math.pi * radius(fine) ** 2
    vol = np.trapezoid(area, fine)
    x_cb_from_nose = np.trapezoid(area * fine, fine) / vol
    edges = np.linspace(0.0, length, n_strips + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    volume = np.array([np.trapezoid(math.pi * radius(np.linspace(lo, hi, 201)) ** 2,
                                    np.linspace(lo, hi, 201)) for lo, hi in zip(edges[:-1], edges[1:],
                                                                               strict=True)])
    # body x is positive forward, the nose is forward of the centre of buoyancy
    x = x_cb_from_nose - centres
    x.setflags(write=False)
    volume.setflags(write=False)
    return HullStrips(x=x, volume=volume)


# ----- dynamics: one compiled kernel, called here and by the compiled loop ---------------------
class VehicleRecord(NamedTuple):
    """The vehicle as the kernels read it (:attr:`Remus100Params.record`): the coefficients,
    the mass matrix's blocks and the actuator limits, all float64 in SI units."""

    m: float
    x_uu: float
    x_vr: float
    x_rr: float
    y_vv: float
    y_rr: float
    y_uv: float
    y_ur: float
    y_uudr: float
    n_vv: float
    n_rr: float
    n_uv: float
    n_ur: float
    n_uudr: float
    fin_scale: float
    kt: float
    m11: float
    m22: float
    m23: float
    m32: float
    m33: float
    det: float
    n_max: float
    t_shaft: float
    rudder_limit: float
    t_rudder: float
    rudder_rate: float
    rudder_rate_low: float
    low_speed: float


def vehicle_record(p: Remus100Params) -> VehicleRecord:
    """The kernels' record of ``p``."""
    m = p.mass
    m22, m23 = m - p.y_vdot, -p.y_rdot
    m32, m33 = -p.n_vdot, p.izz - p.n_rdot
    return VehicleRecord(
        m=float(m), x_uu=p.x_uu, x_vr=p.x_vr, x_rr=p.x_rr, y_vv=p.y_vv, y_rr=p.y_rr,
        y_uv=p.y_uv, y_ur=p.y_ur, y_uudr=p.y_uudr, n_vv=p.n_vv, n_rr=p.n_rr, n_uv=p.n_uv,
        n_ur=p.n_ur, n_uudr=p.n_uudr, fin_scale=p.fin_lift_scale, kt=p.thrust_coefficient,
        m11=m - p.x_udot, m22=m22, m23=m23, m32=m32, m33=m33, det=m22 * m33 - m23 * m32,
        n_max=p.max_shaft_speed, t_shaft=p.shaft_time_constant_s, rudder_limit=p.rudder_limit,
        t_rudder=p.rudder_time_constant_s, rudder_rate=p.rudder_rate_limit,
        rudder_rate_low=math.radians(p.rudder_rate_limit_low_speed_deg_s),
        low_speed=p.low_speed_m_s)


@jit
def forces_kernel(u, v, r, delta, p):
    """Rigid-body Coriolis plus hydrodynamic forces (X, Y, N) of record ``p``."""
    m = p.m
    sc = p.fin_scale
    fx = m * v * r + p.x_uu * u * abs(u) + p.x_vr * v * r + p.x_rr * r * r
    fy = (-m * u * r + p.y_vv * v * abs(v) + p.y_rr * r * abs(r) + p.y_uv * u * v
          + p.y_ur * u * r + sc * p.y_uudr * u * u * delta)
    fn = (p.n_vv * v * abs(v) + p.n_rr * r * abs(r) + p.n_uv * u * v
          + p.n_ur * u * r + sc * p.n_uudr * u * u * delta)
    return fx, fy, fn


@jit
def thrust_kernel(n, p):
    """The propeller thrust k_T n|n| [N] at shaft speed ``n`` [rad/s] of record ``p``.

    Examples
    --------
    >>> p = Remus100Params()
    >>> thrust_kernel(100.0, p.record) == p.thrust_coefficient * 100.0 * 100.0
    True
    """
    return p.kt * n * abs(n)


@jit
def dynamics_kernel(x, cmd, p, cn, ce, tx, ty, tn, out):
    """x' of the plant into ``out`` (``STATE``): record ``p``, current (cn, ce), external load
    (tx, ty, tn) in the body frame; ``cmd`` in the ``INPUT`` layout."""
    psi, u, v, r, delta = x[PSI], x[U], x[V], x[R], x[RUDDER]
    n = x[SHAFT]
    cpsi, spsi = math.cos(psi), math.sin(psi)
    fx, fy, fn = forces_kernel(u, v, r, delta, p)
    fx += thrust_kernel(n, p) + tx
    fy += ty
    fn += tn
    out[X_N] = cpsi * u - spsi * v + cn
    out[Y_E] = spsi * u + cpsi * v + ce
    out[PSI] = r
    out[U] = fx / p.m11
    out[V] = (p.m33 * fy - p.m23 * fn) / p.det
    out[R] = (p.m22 * fn - p.m32 * fy) / p.det
    n_cmd = min(max(cmd[INPUT.shaft_speed_cmd], -p.n_max), p.n_max)
    out[SHAFT] = (n_cmd - n) / p.t_shaft
    d_cmd = min(max(cmd[INPUT.rudder_angle_cmd], -p.rudder_limit), p.rudder_limit)
    rate = p.rudder_rate
    if abs(u) < p.low_speed:  # the servo's low-speed rate limit
        rate = p.rudder_rate_low
    out[RUDDER] = min(max((d_cmd - delta) / p.t_rudder, -rate), rate)


def hydrodynamic_forces(u: float, v: float, r: float, delta: float, p: Remus100Params
                        ) -> tuple[float, float, float]:
    """Rigid-body Coriolis plus hydrodynamic forces [N, N, N m] on the relative velocity.

    Prestero (2001) eq. 3.x, horizontal plane, x_g = y_g = 0:
    X = m v r + X_u|u| u|u| + X_vr v r + X_rr r^2
    Y = -m u r + Y_v|v| v|v| + Y_r|r| r|r| + Y_uv u v + Y_ur u r + s Y_uudr u^2 delta
    N = N_v|v| v|v| + N_r|r| r|r| + N_uv u v + N_ur u r + s N_uudr u^2 delta
    (s the fin-lift scale; the Munk moment is inside N_uv).

    Examples
    --------
    >>> p = Remus100Params()
    >>> fx, fy, fn = hydrodynamic_forces(1.0, 0.0, 0.0, 0.0, p)
    >>> fx == p.x_uu, fy == 0.0, fn == 0.0
    (True, True, True)
    """
    if all(np.ndim(a) == 0 for a in (u, v, r, delta)):
        fx, fy, fn = forces_kernel(float(u), float(v), float(r), float(delta), p.record)
        return float(fx), float(fy), float(fn)
    b = [np.ascontiguousarray(a, dtype=np.float64).ravel()
         for a in np.broadcast_arrays(u, v, r, delta)]
    out = np.empty((len(LOAD), b[0].shape[0]))
    _forces_many(b[0], b[1], b[2], b[3], p.record, out)
    shape = np.broadcast_shapes(*(np.shape(a) for a in (u, v, r, delta)))
    return tuple(out[q].reshape(shape) for q in LOAD)


@jit
def _forces_many(u, v, r, delta, p, out):
    """:func:`forces_kernel` at every (u[i], v[i], r[i], delta[i]) into column i of ``out``
    (rows ``LOAD``)."""
    for i in range(u.shape[0]):
        out[LOAD.X, i], out[LOAD.Y, i], out[LOAD.N, i] = forces_kernel(u[i], v[i], r[i],
                                                                       delta[i], p)


def dynamics(t: float, x: np.ndarray, cmd: np.ndarray, p: Remus100Params,
             current_ned: tuple[float, float] = (0.0, 0.0),
             tau_ext: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """State derivative of the REMUS 100 horizontal-plane plant, ``f(t, x, u, params)``.

    Rigid body and hydrodynamics (:func:`hydrodynamic_forces`), thrust k_T n|n|, the mass
    matrix solved (surge decoupled, a 2x2 sway-yaw block), and the actuators: a first-order
    shaft lag toward the command clipped to the maximum shaft speed, a rate-limited
    first-order rudder servo toward the command clipped to the angle limit (the rate limit
    ``rudder_rate_limit_low_speed_deg_s`` while the surge speed through the water
    |u| < ``low_speed_m_s``, else ``rudder_rate_limit_deg_s``).

    Parameters
    ----------
    t : float
        Time [s] (the vehicle itself is time-invariant).
    x : ndarray, shape (N_STATE,)
        Plant state, see ``STATE_LABELS``.
    cmd : ndarray, shape (N_INPUT,)
        Shaft-speed command [rad/s] and rudder-angle command [rad].
    p : Remus100Params
    current_ned : (float, float)
        Current velocity (north, east) [m/s] at time t.
    tau_ext : (float, float, float)
        External body-frame load (X [N], Y [N], N [N m]), e.g. wave loads.

    Returns
    -------
    ndarray, shape (N_STATE,)

    Examples
    --------
    >>> import numpy as np
    >>> p = Remus100Params()
    >>> xdot = dynamics(0.0, np.zeros(N_STATE), np.zeros(N_INPUT), p, current_ned=(0.2, 0.0))
    >>> float(xdot[0])  # a vehicle at rest in the water drifts with the current
    0.2
    """
    out = np.empty(N_STATE)
    dynamics_kernel(np.asarray(x, dtype=np.float64), np.asarray(cmd, dtype=np.float64),
                    p.record, float(current_ned[0]), float(current_ned[1]), float(tau_ext[0]),
                    float(tau_ext[1]), float(tau_ext[2]), out)
    return out


def kinetic_energy(x: np.ndarray, p: Remus100Params) -> float:
    """Kinetic energy 1/2 nu_r^T M nu_r of rigid body plus added mass [J]."""
    nu = np.array([x[U], x[V], x[R]])
    m = p.mass_matrix
    return 0.5 * float(nu @ (0.5 * (m + m.T)) @ nu)


# ----- vehicle files (auvtrack.vehicles.vehicle_file reads and checks them) ------------------
def _build(fields: dict, label: str) -> Remus100Params:
    try:
        return Remus100Params(**fields)
    except ValueError as exc:  # name the file's key, not the field
        msg = str(exc)
        head = msg.split(" ", 1)[0]
        if head in _FIELD_TO_KEY:
            msg = _FIELD_TO_KEY[head] + msg[len(head):]
        raise VehicleFileError(f"vehicle file {label!r}: {msg}") from None


def load_vehicle(name_or_path: str | os.PathLike, overrides: dict[str, float] | None = None
                 ) -> Remus100Params:
    """A vehicle from a shipped name or a vehicle file, with scenario-style overrides.

    ``overrides`` maps keys of :data:`OVERRIDE_KEYS` (spelled as in the file) to values.

    Examples
    --------
    >>> p = load_vehicle("remus100", {"fin_lift_scale": 2.0})
    >>> p.name, p.fin_lift_scale, dict(p.provenance)["source"][:11]
    ('remus100', 2.0, 'T. Prestero')
    """
    fields, label = read_vehicle_file(name_or_path, FILE_KEYS, OPTIONAL_KEYS)
    for k, v in (overrides or {}).items():
        if k not in OVERRIDE_KEYS:
            raise VehicleFileError(f"vehicle override {k!r} is not one of {', '.join(OVERRIDE_KEYS)}")
        if v is not None:
            fields[k] = _number(label, f"vehicle.{k}", v)
    return _build(fields, label)
