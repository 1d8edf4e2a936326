"""The REMUS 100 in six degrees of freedom, in Prestero's (2001) form.

T. Prestero, *Verification of a six-degree of freedom simulation model for the REMUS autonomous
underwater vehicle*, MIT/WHOI S.M. thesis, 2001, ch. 3 and Appendix C. Body axes SNAME (x
forward, y starboard, z down), origin at the centre of buoyancy (CB), the centre of gravity at
(``cg_x``, 0, ``cg_z``) from it; earth frame NED (z positive down, the depth); Euler angles
z-y-x (roll phi starboard down positive, pitch theta bow up positive, heading psi clockwise
from north). The velocities are relative to the water, as in the horizontal-plane plant
(:mod:`auvtrack.vehicles.remus100`), which is this plant restricted to surge, sway and yaw.

Equations (Prestero 2001, eq. 3.x; Fossen 2021, eq. 3.x and 4.x):

    M nu' = f_RB(nu) + f_H(nu, delta) + g(phi, theta) + tau_prop + tau_ext
    eta'  = J(phi, theta, psi) nu + (current, 0)

* M = M_RB + M_A (6 x 6, constant, inverted once): the rigid body about the CB with the CG
  offset (entries m z_g, m x_g), and the added mass X_udot ... N_rdot with the off-diagonal
  Y_rdot, N_vdot, Z_qdot, M_wdot.
* f_RB: the rigid-body Coriolis and centripetal terms written out as Prestero does (eq. 3.x with
  y_g = 0 and no products of inertia), e.g. X: m(v r - w q + x_g(q^2 + r^2) - z_g p r).
* f_H: every term of Appendix C: the quadratic damping X_u|u| ... N_r|r|, the combined
  added-mass cross terms (X_wq, X_qq, X_vr, X_rr, Y_ur, Y_wp, Y_pq, Z_uq, Z_vp, Z_rp, M_uq,
  M_vp, M_rp, N_ur, N_wp, N_pq), the body and fin lift (Y_uv, Z_uw, M_uw with the Munk moment,
  N_uv) and the fins (Y_uudr, N_uudr per radian of rudder; Z_uuds, M_uuds per radian of stern
  plane; a positive stern plane dives, a positive rudder turns to port). Optional linear damping
  X_u ... N_r (Fossen's REMUS has it; Prestero's does not), in surge and sway multiplied by
  exp(-c U) with c = ``linear_damping_decay_s_m`` and U the speed through the water.
* g: weight W at the CG and buoyancy B at the CB: X = -(W - B) sin(theta),
  Y = (W - B) cos(theta) sin(phi), Z = (W - B) cos(theta) cos(phi), and the moment of the weight
  r_g x W (K = -z_g W cos(theta) sin(phi), M = -z_g W sin(theta) - x_g W cos(theta) cos(phi),
  N = x_g W cos(theta) sin(phi)).
* tau_prop: thrust k_T n|n| (+ k_Tu u|n| for n > 0) in X and the propeller torque k_Q n|n| in
  K, k_Q from ``propeller_torque_nm`` at ``propeller_torque_rpm`` (Prestero's K_prop = -0.543
  N m at 1500 rpm, Table C.9): roll is not controllable (the fins move in pairs), the torque
  heels the vehicle by asin(K_prop / (z_g W)).

Plant state (15,) ``STATE``: x_n, y_e, z_d [m], phi, theta, psi [rad], u, v, w [m/s],
p, q, r [rad/s], shaft_speed [rad/s], rudder_angle, stern_plane_angle [rad].
Plant input (3,) ``INPUT``: shaft-speed, rudder-angle and stern-plane-angle commands.
The actuators are first-order lags toward the command clipped to the limit, the rudder and the
stern plane also rate limited (the shaft, rudder and stern plane of the horizontal plant).

Examples
--------
>>> p = SixDofParams()
>>> xdot = dynamics(0.0, rest_state(), np.zeros(3), p)
>>> round(float(xdot[STATE.w]), 4)  # at rest, B > W: the vehicle starts to rise [m/s^2]
-0.1068
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from typing import NamedTuple

import numpy as np

from auvtrack._jit import inline, jit
from auvtrack._layout import layout, units
from auvtrack.vehicles.hull import MyringHull, TableHull
from auvtrack.vehicles.remus100 import (
    DESCRIPTIVE_FIELDS,
    G,
    Remus100Params,
    check_descriptive_fields,
    thrust_kernel,
)
from auvtrack.vehicles.remus100 import FILE_KEYS as FILE_KEYS_3DOF
from auvtrack.vehicles.remus100 import OPTIONAL_KEYS as OPTIONAL_KEYS_3DOF
from auvtrack.vehicles.vehicle_file import VehicleFileError, field_to_key, read_vehicle_file

__all__ = ["STATE", "INPUT", "NU", "LOAD", "CURRENT", "FILE_KEYS", "OPTIONAL_KEYS",
           "SixDofParams", "SixDofRecord", "SixDofScratch", "dynamics", "load_vehicle6",
           "make_sixdof_scratch", "sixdof_derivative", "sixdof_steps", "SixDofStepper",
           "rest_state"]

STATE = layout("PlantState6", "x_n y_e z_d phi theta psi u v w p q r shaft_speed rudder_angle "
               "stern_plane_angle",
               units="m m m rad rad rad m/s m/s m/s rad/s rad/s rad/s rad/s rad rad")
STATE_LABELS, STATE_UNITS = STATE._fields, units(STATE)
INPUT = layout("PlantInput6", "shaft_speed_cmd rudder_angle_cmd stern_plane_cmd",
               units="rad/s rad rad")
INPUT_LABELS, INPUT_UNITS = INPUT._fields, units(INPUT)
N_STATE, N_INPUT = len(STATE), len(INPUT)
# the body velocities in the order of the mass matrix's rows and columns
NU = layout("BodyVelocity", "u v w p q r", units="m/s m/s m/s rad/s rad/s rad/s")
DOF_NAMES = NU._fields
# a load on the hull in the body frame, and the current in NED
LOAD = layout("BodyLoad6", "X Y Z K M N", units="N N N N_m N_m N_m")
CURRENT = layout("Current3", "north east down", units="m/s m/s m/s")

# The vehicle file's keys (``dof = 6``): the horizontal plant's and Prestero's (2001)
# vertical-plane, roll and cross-coupling terms, the stern plane, the propeller torque; the
# linear damping and the thrust's speed term (Fossen's REMUS has them, Prestero's none) are
# optional. (table, key) -> (SixDofParams field, unit).
FILE_KEYS: dict[tuple[str, str], tuple[str, str]] = {
    **FILE_KEYS_3DOF,
    ("rigid_body", "ixx_kg_m2"): ("ixx", "kg m^2"),
    ("rigid_body", "iyy_kg_m2"): ("iyy", "kg m^2"),
    ("rigid_body", "cg_x_m"): ("cg_x", "m"),
    ("rigid_body", "cg_z_m"): ("cg_z", "m"),
    ("hydrodynamics", "X_wq"): ("x_wq", "kg/rad"),
    ("hydrodynamics", "X_qq"): ("x_qq", "kg m/rad^2"),
    ("hydrodynamics", "Y_wp"): ("y_wp", "kg/rad"),
    ("hydrodynamics", "Y_pq"): ("y_pq", "kg m/rad^2"),
    ("hydrodynamics", "Z_ww"): ("z_ww", "kg/m"),
    ("hydrodynamics", "Z_qq"): ("z_qq", "kg m/rad^2"),
    ("hydrodynamics", "Z_uw"): ("z_uw", "kg/m"),
    ("hydrodynamics", "Z_uq"): ("z_uq", "kg/rad"),
    ("hydrodynamics", "Z_vp"): ("z_vp", "kg/rad"),
    ("hydrodynamics", "Z_rp"): ("z_rp", "kg m/rad^2"),
    ("hydrodynamics", "Z_wdot"): ("z_wdot", "kg"),
    ("hydrodynamics", "Z_qdot"): ("z_qdot", "kg m/rad"),
    ("hydrodynamics", "Z_uuds"): ("z_uuds", "kg/(m rad)"),
    ("hydrodynamics", "K_pp"): ("k_pp", "kg m^2/rad^2"),
    ("hydrodynamics", "K_pdot"): ("k_pdot", "kg m^2/rad"),
    ("hydrodynamics", "M_ww"): ("m_ww", "kg"),
    ("hydrodynamics", "M_qq"): ("m_qq", "kg m^2/rad^2"),
    ("hydrodynamics", "M_uw"): ("m_uw", "kg"),
    ("hydrodynamics", "M_uq"): ("m_uq", "kg m/rad"),
    ("hydrodynamics", "M_vp"): ("m_vp", "kg m/rad"),
    ("hydrodynamics", "M_rp"): ("m_rp", "kg m^2/rad^2"),
    ("hydrodynamics", "M_wdot"): ("m_wdot", "kg m"),
    ("hydrodynamics", "M_qdot"): ("m_qdot", "kg m^2/rad"),
    ("hydrodynamics", "M_uuds"): ("m_uuds", "kg/rad"),
    ("hydrodynamics", "N_wp"): ("n_wp", "kg m/rad"),
    ("hydrodynamics", "N_pq"): ("n_pq", "kg m^2/rad^2"),
    ("hydrodynamics", "X_u"): ("x_u", "kg/s"),
    ("hydrodynamics", "Y_v"): ("y_v", "kg/s"),
    ("hydrodynamics", "Z_w"): ("z_w", "kg/s"),
    ("hydrodynamics", "K_p"): ("k_p", "kg m^2/(s rad)"),
    ("hydrodynamics", "M_q"): ("m_q", "kg m^2/(s rad)"),
    ("hydrodynamics", "N_r"): ("n_r", "kg m^2/(s rad)"),
    ("hydrodynamics", "linear_damping_decay_s_m"): ("linear_damping_decay_s_m", "s/m"),
    ("propulsion", "thrust_speed_coefficient"): ("thrust_speed_coefficient", "N s/(m rad)"),
    ("propulsion", "propeller_torque_nm"): ("propeller_torque_nm", "N m"),
    ("propulsion", "propeller_torque_rpm"): ("propeller_torque_rpm", "rpm"),
    ("actuators", "stern_plane_limit_deg"): ("stern_plane_limit_deg", "deg"),
    ("actuators", "stern_plane_rate_limit_deg_s"): ("stern_plane_rate_limit_deg_s", "deg/s"),
    ("actuators", "stern_plane_time_constant_s"): ("stern_plane_time_constant_s", "s"),
}
OPTIONAL_KEYS = {
    **OPTIONAL_KEYS_3DOF,
    **{("hydrodynamics", k): 0.0 for k in ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r",
                                           "linear_damping_decay_s_m")},
    ("propulsion", "thrust_speed_coefficient"): 0.0,
}
_FIELD_TO_KEY = field_to_key(FILE_KEYS)
_NO_LOAD = (0.0,) * len(LOAD)

_D = read_vehicle_file("remus100-6dof", FILE_KEYS, OPTIONAL_KEYS, dof=6)[0]  # read once
_RPM = 2.0 * math.pi / 60.0  # rad/s per rpm

# fields that must be > 0, and the damping terms that must be <= 0
_POSITIVE = ("weight_n", "buoyancy_n", "ixx", "iyy", "izz", "length_m", "diameter_m", "rho",
             "thrust_coefficient", "shaft_time_constant_s", "top_speed_m_s",
             "rudder_time_constant_s", "rudder_rate_limit_deg_s", "rudder_limit_deg",
             "fin_lift_scale", "propeller_torque_rpm", "stern_plane_limit_deg",
             "rudder_rate_limit_low_speed_deg_s",
             "stern_plane_rate_limit_deg_s", "stern_plane_time_constant_s")
_LINEAR_DAMPING = ("x_u", "y_v", "z_w", "k_p", "m_q", "n_r")


def _require(name: str, value, *, positive: bool = False) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")


@dataclass(frozen=True)
class SixDofParams:
    """Parameters of the six-degree-of-freedom plant, SI units (Prestero 2001 notation).

    The defaults are the shipped vehicle file ``vehicles/remus100-6dof.toml`` (Prestero's
    Appendix C set; every disputed choice is stated in its ``[provenance]`` and in
    ``docs/vehicles.md``). ``vehicles/remus100-fossen.toml`` is Fossen's REMUS 100 of
    PythonVehicleSimulator in the same form. ``fin_lift_scale`` multiplies the rudder's
    derivatives only (as in the horizontal plant).

    Examples
    --------
    >>> p = SixDofParams()
    >>> round(p.mass, 2), p.z_ww, p.m_uw
    (30.48, -1310.0, 24.0)
    >>> round(math.degrees(p.propeller_heel_at(1500 * 2 * math.pi / 60)), 2)
    -5.32
    """

    # rigid body (Prestero Tables 2.3, A.4): inertia about the CB, CG offset from the CB
    weight_n: float = _D["weight_n"]
    buoyancy_n: float = _D["buoyancy_n"]
    ixx: float = _D["ixx"]
    iyy: float = _D["iyy"]
    izz: float = _D["izz"]
    cg_x: float = _D["cg_x"]
    cg_z: float = _D["cg_z"]
    length_m: float = _D["length_m"]
    diameter_m: float = _D["diameter_m"]
    rho: float = _D["rho"]
    # added mass (Table C.5)
    x_udot: float = _D["x_udot"]
    y_vdot: float = _D["y_vdot"]
    y_rdot: float = _D["y_rdot"]
    z_wdot: float = _D["z_wdot"]
    z_qdot: float = _D["z_qdot"]
    k_pdot: float = _D["k_pdot"]
    m_wdot: float = _D["m_wdot"]
    m_qdot: float = _D["m_qdot"]
    n_vdot: float = _D["n_vdot"]
    n_rdot: float = _D["n_rdot"]
    # surge (Tables C.1, C.6)
    x_uu: float = _D["x_uu"]
    x_wq: float = _D["x_wq"]
    x_qq: float = _D["x_qq"]
    x_vr: float = _D["x_vr"]
    x_rr: float = _D["x_rr"]
    # sway (C.2, C.4, C.6, C.10)
    y_vv: float = _D["y_vv"]
    y_rr: float = _D["y_rr"]
    y_uv: float = _D["y_uv"]
    y_ur: float = _D["y_ur"]
    y_wp: float = _D["y_wp"]
    y_pq: float = _D["y_pq"]
    y_uudr: float = _D["y_uudr"]
    # heave
    z_ww: float = _D["z_ww"]
    z_qq: float = _D["z_qq"]
    z_uw: float = _D["z_uw"]
    z_uq: float = _D["z_uq"]
    z_vp: float = _D["z_vp"]
    z_rp: float = _D["z_rp"]
    z_uuds: float = _D["z_uuds"]
    # roll (C.3)
    k_pp: float = _D["k_pp"]
    # pitch (C.2, C.4, C.8, C.10)
    m_ww: float = _D["m_ww"]
    m_qq: float = _D["m_qq"]
    m_uw: float = _D["m_uw"]
    m_uq: float = _D["m_uq"]
    m_vp: float = _D["m_vp"]
    m_rp: float = _D["m_rp"]
    m_uuds: float = _D["m_uuds"]
    # yaw
    n_vv: float = _D["n_vv"]
    n_rr: float = _D["n_rr"]
    n_uv: float = _D["n_uv"]
    n_ur: float = _D["n_ur"]
    n_wp: float = _D["n_wp"]
    n_pq: float = _D["n_pq"]
    n_uudr: float = _D["n_uudr"]
    # linear damping (none in Prestero), exp(-c U) in surge and sway
    x_u: float = _D["x_u"]
    y_v: float = _D["y_v"]
    z_w: float = _D["z_w"]
    k_p: float = _D["k_p"]
    m_q: float = _D["m_q"]
    n_r: float = _D["n_r"]
    linear_damping_decay_s_m: float = _D["linear_damping_decay_s_m"]
    # propeller
    thrust_coefficient: float = _D["thrust_coefficient"]  # k_T [N/(rad/s)^2]
    thrust_speed_coefficient: float = _D["thrust_speed_coefficient"]  # k_Tu [N s/(m rad)]
    propeller_torque_nm: float = _D["propeller_torque_nm"]  # K_prop [N m] at ...
    propeller_torque_rpm: float = _D["propeller_torque_rpm"]  # ... this shaft speed [rpm]
    shaft_time_constant_s: float = _D["shaft_time_constant_s"]
    top_speed_m_s: float = _D["top_speed_m_s"]
    # fins
    rudder_time_constant_s: float = _D["rudder_time_constant_s"]
    rudder_rate_limit_deg_s: float = _D["rudder_rate_limit_deg_s"]
    # the rudder rate limit while |u| < low_speed_m_s [m/s] (0: never), as the horizontal plant
    rudder_rate_limit_low_speed_deg_s: float = _D["rudder_rate_limit_low_speed_deg_s"]
    low_speed_m_s: float = _D["low_speed_m_s"]
    rudder_limit_deg: float = _D["rudder_limit_deg"]
    fin_lift_scale: float = _D["fin_lift_scale"]
    stern_plane_limit_deg: float = _D["stern_plane_limit_deg"]
    stern_plane_rate_limit_deg_s: float = _D["stern_plane_rate_limit_deg_s"]
    stern_plane_time_constant_s: float = _D["stern_plane_time_constant_s"]
    name: str = field(default=_D["name"])
    hull: MyringHull | TableHull = _D["hull"]
    provenance: tuple[tuple[str, str], ...] = _D["provenance"]

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name not in DESCRIPTIVE_FIELDS:
                _require(f.name, getattr(self, f.name), positive=f.name in _POSITIVE)
        check_descriptive_fields(self)
        for lim in ("rudder_limit_deg", "stern_plane_limit_deg"):
            if getattr(self, lim) >= 60.0:
                raise ValueError(f"{lim} must be < 60 (fins stall), got {getattr(self, lim)}")
        if self.x_uu >= 0:
            raise ValueError(f"x_uu (surge drag) must be < 0, got {self.x_uu}")
        for name in _LINEAR_DAMPING:
            if getattr(self, name) > 0:
                raise ValueError(f"{name} (linear damping) must be <= 0, got "
                                 f"{getattr(self, name)}")
        if self.low_speed_m_s < 0:
            raise ValueError(f"low_speed_m_s must be >= 0, got {self.low_speed_m_s}")
        if self.linear_damping_decay_s_m < 0:
            raise ValueError("linear_damping_decay_s_m must be >= 0, got "
                             f"{self.linear_damping_decay_s_m}")
        m = self.mass_matrix
        if np.any(np.linalg.eigvalsh(0.5 * (m + m.T)) <= 0):
            raise ValueError("mass matrix M_RB + M_A is not positive definite; check the "
                             "inertias and added masses")

    # ----- derived quantities --------------------------------------------------------------
    @property
    def mass(self) -> float:
        """Rigid-body mass m = W/g [kg]."""
        return self.weight_n / G

    @property
    def mass_matrix(self) -> np.ndarray:
        """M = M_RB + M_A (6 x 6) for (u, v, w, p, q, r) about the CB (Fossen 2021 eq. 3.44
        with r_g = (x_g, 0, z_g); Prestero 2001 eq. 3.x and Table C.5).

        Examples
        --------
        >>> m = SixDofParams().mass_matrix
        >>> bool(np.allclose(m, m.T)), round(float(m[0, 4]), 4)  # m z_g couples surge, pitch
        (True, 0.5974)
        """
        m, xg, zg = self.mass, self.cg_x, self.cg_z
        return np.array([
            [m - self.x_udot, 0.0, 0.0, 0.0, m * zg, 0.0],
            [0.0, m - self.y_vdot, 0.0, -m * zg, 0.0, m * xg - self.y_rdot],
            [0.0, 0.0, m - self.z_wdot, 0.0, -m * xg - self.z_qdot, 0.0],
            [0.0, -m * zg, 0.0, self.ixx - self.k_pdot, 0.0, 0.0],
            [m * zg, 0.0, -m * xg - self.m_wdot, 0.0, self.iyy - self.m_qdot, 0.0],
            [0.0, m * xg - self.n_vdot, 0.0, 0.0, 0.0, self.izz - self.n_rdot],
        ])

    @cached_property
    def record(self) -> SixDofRecord:
        """The kernels' typed record of this vehicle (:class:`SixDofRecord`)."""
        return vehicle_record(self)

    def record_holding(self, held: str) -> SixDofRecord:
        """The record with the body velocities ``held`` (names of :data:`DOF_NAMES`, e.g.
        ``"w p q"``) held where they are: the equations of the free ones are solved with the
        free block of the mass matrix and the held ones get no acceleration (a constraint).

        With ``"w p q"`` held at zero from phi = theta = 0 the plant stays in the horizontal
        plane: the horizontal-plane plant is this restriction.

        Examples
        --------
        >>> r = SixDofParams().record_holding("w p q")
        >>> float(r.minv[2, 2]), float(r.minv[3, 1])
        (0.0, 0.0)
        """
        names = held.split()
        bad = [n for n in names if n not in DOF_NAMES]
        if bad:
            raise ValueError(f"held must name body velocities of {' '.join(DOF_NAMES)}, got "
                             f"{bad[0]!r}")
        free = [i for i, n in enumerate(DOF_NAMES) if n not in names]
        minv = np.zeros((6, 6))
        if free:
            minv[np.ix_(free, free)] = np.linalg.inv(self.mass_matrix[np.ix_(free, free)])
        return self.record._replace(minv=_check_blocks(minv))

    @property
    def max_shaft_speed(self) -> float:
        """Shaft speed [rad/s] whose thrust balances the surge drag at the top speed on a
        straight, level path (k_T n^2 + k_Tu U n = -(X_u|u| U^2 + X_u exp(-c U) U))."""
        u = self.top_speed_m_s
        drag = -(self.x_uu * u * u + self.x_u * math.exp(-self.linear_damping_decay_s_m * u) * u)
        b = self.thrust_speed_coefficient * u
        kt = self.thrust_coefficient
        return (-b + math.sqrt(b * b + 4.0 * kt * drag)) / (2.0 * kt)

    @property
    def torque_coefficient(self) -> float:
        """k_Q in the propeller torque k_Q n|n| on roll [N m/(rad/s)^2]."""
        return self.propeller_torque_nm / (self.propeller_torque_rpm * _RPM) ** 2

    def propeller_heel_at(self, shaft_speed: float) -> float:
        """The steady heel [rad] the propeller torque gives at ``shaft_speed`` [rad/s] with no
        other roll moment: sin(phi) = k_Q n|n| / (z_g W) (Prestero 2001 sec. 8.x)."""
        s = self.torque_coefficient * shaft_speed * abs(shaft_speed) / (self.cg_z * self.weight_n)
        if abs(s) >= 1.0:
            raise ValueError(f"the propeller torque at {shaft_speed:g} rad/s exceeds the "
                             "righting moment z_g W: no steady heel")
        return math.asin(s)

    @property
    def rudder_limit(self) -> float:
        """Rudder angle limit [rad]."""
        return math.radians(self.rudder_limit_deg)

    @property
    def stern_plane_limit(self) -> float:
        """Stern-plane angle limit [rad]."""
        return math.radians(self.stern_plane_limit_deg)

    # ----- variants ------------------------------------------------------------------------
    def with_fins(self, fin_lift_scale: float, rudder_limit_deg: float) -> SixDofParams:
        """A copy with a declared rudder change (the stern plane unchanged)."""
        return replace(self, fin_lift_scale=fin_lift_scale, rudder_limit_deg=rudder_limit_deg,
                       name=f"{self.name.split('+')[0]}+fins(x{fin_lift_scale:g},"
                            f"{rudder_limit_deg:g}deg)")

    def horizontal(self) -> Remus100Params:
        """The horizontal-plane vehicle this one restricts to (surge, sway, yaw), the same
        numbers; only for a vehicle whose horizontal terms have the horizontal plant's form
        (no linear damping in surge, sway, yaw, no thrust speed term, CG below the CB).

        Examples
        --------
        >>> SixDofParams().horizontal().n_uv
        -24.0
        """
        extra = [n for n in ("x_u", "y_v", "n_r", "thrust_speed_coefficient", "cg_x")
                 if getattr(self, n) != 0]
        if extra:
            raise ValueError(f"vehicle {self.name!r} has {extra[0]} = {getattr(self, extra[0])}: "
                             "the horizontal-plane plant has no such term")
        shared = {f.name for f in fields(Remus100Params)}
        return Remus100Params(**{k: getattr(self, k) for k in shared})

    @property
    def added_mass_coriolis(self) -> dict[str, float]:
        """The combined coefficients' part that follows from the added-mass matrix M_A alone
        (Fossen 2021 eq. 6.x, -C_A(nu) nu for the M_A of :attr:`mass_matrix`; Prestero's
        tables C.6 and C.8 with M_A symmetric, body of revolution or not).

        Examples
        --------
        >>> round(SixDofParams().added_mass_coriolis["m_uw"], 2)  # the Munk moment M_uwa
        34.57
        """
        xu, yv, yr = self.x_udot, self.y_vdot, self.y_rdot
        zw, zq, kp, mq, nr = self.z_wdot, self.z_qdot, self.k_pdot, self.m_qdot, self.n_rdot
        return {"x_wq": zw, "x_qq": zq, "x_vr": -yv, "x_rr": -yr,
                "y_ur": xu, "y_wp": -zw, "y_pq": -zq,
                "z_uq": -xu, "z_vp": yv, "z_rp": yr,
                "m_uw": -(zw - xu), "m_uq": -zq, "m_vp": -yr, "m_rp": kp - nr,
                "n_uv": -(xu - yv), "n_ur": yr, "n_wp": zq, "n_pq": -(kp - mq)}

    def inviscid(self) -> SixDofParams:
        """A copy without lift, damping and fins: only the rigid body, the added mass (its
        Coriolis terms, :attr:`added_mass_coriolis`) and the hydrostatics remain, so the
        kinetic plus potential energy of the unforced body is conserved (a check of the
        rigid-body and added-mass terms). Needs ``n_vdot == y_rdot`` and
        ``m_wdot == z_qdot`` (a symmetric M_A)."""
        if self.n_vdot != self.y_rdot or self.m_wdot != self.z_qdot:
            raise ValueError("inviscid needs a symmetric added-mass matrix (n_vdot == y_rdot, "
                             "m_wdot == z_qdot)")
        zero = {n: 0.0 for n in ("y_vv", "y_rr", "y_uv", "y_uudr", "z_ww", "z_qq", "z_uw",
                                 "z_uuds", "k_pp", "m_ww", "m_qq", "m_uuds", "n_vv", "n_rr",
                                 "n_uudr", *_LINEAR_DAMPING)}
        return replace(self, x_uu=-1e-300, **zero, **self.added_mass_coriolis,
                       name=self.name + "-inviscid")

    def to_dict(self) -> dict:
        """The parameters as a JSON-ready dict (hull and provenance as tables)."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["dof"] = 6
        out["hull"] = self.hull.to_dict()
        out["provenance"] = dict(self.provenance)
        return out


# ----- the record and the kernels ---------------------------------------------------------------
class PropellerRecord(NamedTuple):
    """The propeller's thrust law as :func:`thrust6_kernel` reads it: k_T [N/(rad/s)^2] and
    k_Tu [N s/(m rad)]."""

    kt: float
    ktu: float


class SixDofRecord(NamedTuple):
    """The 6-DOF vehicle as the kernels read it (:attr:`SixDofParams.record`): coefficients
    and limits as float64 in SI units, the inverse mass matrix ``minv`` (6, 6)."""

    m: float
    weight: float
    buoyancy: float
    xg: float
    zg: float
    ixx: float
    iyy: float
    izz: float
    x_uu: float
    x_wq: float
    x_qq: float
    x_vr: float
    x_rr: float
    y_vv: float
    y_rr: float
    y_uv: float
    y_ur: float
    y_wp: float
    y_pq: float
    y_uudr: float
    z_ww: float
    z_qq: float
    z_uw: float
    z_uq: float
    z_vp: float
    z_rp: float
    z_uuds: float
    k_pp: float
    m_ww: float
    m_qq: float
    m_uw: float
    m_uq: float
    m_vp: float
    m_rp: float
    m_uuds: float
    n_vv: float
    n_rr: float
    n_uv: float
    n_ur: float
    n_wp: float
    n_pq: float
    n_uudr: float
    x_u: float
    y_v: float
    z_w: float
    k_p: float
    m_q: float
    n_r: float
    decay: float
    fin_scale: float
    kt: float
    ktu: float
    kq: float
    prop: PropellerRecord
    minv: np.ndarray
    n_max: float
    t_shaft: float
    rudder_limit: float
    t_rudder: float
    rudder_rate: float
    rudder_rate_low: float
    low_speed: float
    plane_limit: float
    t_plane: float
    plane_rate: float


def _block_inverse(m: np.ndarray) -> np.ndarray:
    """The inverse of ``m`` block by block ({u, w, q} and {v, p, r}): exact zeros off the
    blocks (a full inverse leaves rounding there)."""
    out = np.zeros((6, 6))
    for block in ([NU.u, NU.w, NU.q], [NU.v, NU.p, NU.r]):
        idx = np.ix_(block, block)
        out[idx] = np.linalg.inv(m[idx])
    if not np.allclose(out @ m, np.eye(6), rtol=0, atol=1e-12):
        raise ValueError("the mass matrix couples the longitudinal and lateral motions; the "
                         "plant has no such term")
    return out


_OFF_BLOCK = np.ix_([NU.u, NU.w, NU.q], [NU.v, NU.p, NU.r])


def _check_blocks(minv: np.ndarray) -> np.ndarray:
    """``minv``, after checking that it couples only within {u, w, q} and {v, p, r} (what the
    kernel's product assumes)."""
    if np.any(minv[_OFF_BLOCK] != 0.0) or np.any(minv.T[_OFF_BLOCK] != 0.0):
        raise ValueError("the mass matrix couples the longitudinal and lateral motions; the "
                         "plant has no such term")
    return minv


def vehicle_record(p: SixDofParams) -> SixDofRecord:
    """The kernels' record of ``p``."""
    own = {f.name for f in fields(p)}
    same = {f: float(getattr(p, f)) for f in SixDofRecord._fields if f in own}
    return SixDofRecord(
        m=float(p.mass), weight=p.weight_n, buoyancy=p.buoyancy_n, xg=p.cg_x, zg=p.cg_z,
        decay=p.linear_damping_decay_s_m, fin_scale=p.fin_lift_scale, kt=p.thrust_coefficient,
        ktu=p.thrust_speed_coefficient, kq=p.torque_coefficient,
        prop=PropellerRecord(kt=p.thrust_coefficient, ktu=p.thrust_speed_coefficient),
        minv=_check_blocks(_block_inverse(p.mass_matrix)), n_max=p.max_shaft_speed,
        t_shaft=p.shaft_time_constant_s, rudder_limit=p.rudder_limit,
        t_rudder=p.rudder_time_constant_s, rudder_rate=math.radians(p.rudder_rate_limit_deg_s),
        rudder_rate_low=math.radians(p.rudder_rate_limit_low_speed_deg_s),
        low_speed=p.low_speed_m_s,
        plane_limit=p.stern_plane_limit, t_plane=p.stern_plane_time_constant_s,
        plane_rate=math.radians(p.stern_plane_rate_limit_deg_s), **same)


@inline
def thrust6_kernel(n, u, prop):
    """The propeller thrust [N] at shaft speed ``n`` [rad/s] and surge speed ``u`` [m/s] of
    propeller record ``prop`` (:class:`PropellerRecord`, a vehicle record's ``prop``): the
    horizontal plant's k_T n|n| (``remus100.thrust_kernel``) plus, for n > 0, the speed term
    k_Tu u |n| (a propeller linear in the advance ratio). The small record keeps the call
    cheap inside the derivative."""
    t = thrust_kernel(n, prop)
    if n > 0.0:
        t += prop.ktu * u * abs(n)
    return t


@inline
def _derivative(x, cmd, p, cur, tau, out):
    """The body of :func:`sixdof_derivative`, inlined where it is called (the record's many
    fields make a call cost as much as the arithmetic)."""
    phi, theta, psi = x[STATE.phi], x[STATE.theta], x[STATE.psi]
    u, v, w = x[STATE.u], x[STATE.v], x[STATE.w]
    pr, q, r = x[STATE.p], x[STATE.q], x[STATE.r]
    n, dr, ds = x[STATE.shaft_speed], x[STATE.rudder_angle], x[STATE.stern_plane_angle]
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    m, xg, zg = p.m, p.xg, p.zg
    wb = p.weight - p.buoyancy
    # linear damping, in surge and sway fading with speed (Fossen's REMUS)
    xu, yv = p.x_u, p.y_v
    if p.decay != 0.0:
        fade = math.exp(-p.decay * math.sqrt(u * u + v * v + w * w))
        xu *= fade
        yv *= fade
    uu = u * u
    fx = (m * (v * r - w * q + xg * (q * q + r * r) - zg * pr * r)
          + p.x_uu * u * abs(u) + xu * u + p.x_wq * w * q + p.x_qq * q * q + p.x_vr * v * r
          + p.x_rr * r * r - wb * sth + thrust6_kernel(n, u, p.prop) + tau[LOAD.X])
    fy = (m * (w * pr - u * r - zg * q * r - xg * q * pr)
          + p.y_vv * v * abs(v) + yv * v + p.y_rr * r * abs(r) + p.y_uv * u * v + p.y_ur * u * r
          + p.y_wp * w * pr + p.y_pq * pr * q + p.fin_scale * p.y_uudr * uu * dr
          + wb * cth * sphi + tau[LOAD.Y])
    fz = (m * (u * q - v * pr + zg * (pr * pr + q * q) - xg * r * pr)
          + p.z_ww * w * abs(w) + p.z_w * w + p.z_qq * q * abs(q) + p.z_uw * u * w
          + p.z_uq * u * q + p.z_vp * v * pr + p.z_rp * r * pr + p.z_uuds * uu * ds
          + wb * cth * cphi + tau[LOAD.Z])
    fk = (-(p.izz - p.iyy) * q * r + m * zg * (u * r - w * pr)
          + p.k_pp * pr * abs(pr) + p.k_p * pr + p.kq * n * abs(n)
          - zg * p.weight * cth * sphi + tau[LOAD.K])
    fm = (-(p.ixx - p.izz) * r * pr + m * zg * (v * r - w * q) + m * xg * (v * pr - u * q)
          + p.m_ww * w * abs(w) + p.m_q * q + p.m_qq * q * abs(q) + p.m_uw * u * w
          + p.m_uq * u * q + p.m_vp * v * pr + p.m_rp * r * pr + p.m_uuds * uu * ds
          - zg * p.weight * sth - xg * p.weight * cth * cphi + tau[LOAD.M])
    fn = (-(p.iyy - p.ixx) * pr * q - m * xg * (u * r - w * pr)
          + p.n_vv * v * abs(v) + p.n_r * r + p.n_rr * r * abs(r) + p.n_uv * u * v
          + p.n_ur * u * r + p.n_wp * w * pr + p.n_pq * pr * q
          + p.fin_scale * p.n_uudr * uu * dr + xg * p.weight * cth * sphi + tau[LOAD.N])
    # M (and so M^-1) couples only within {u, w, q} and within {v, p, r} (no y_g, no products
    # of inertia; vehicle_record checks it): 18 products instead of 36
    mi = p.minv
    out[STATE.u] = mi[NU.u, NU.u] * fx + mi[NU.u, NU.w] * fz + mi[NU.u, NU.q] * fm
    out[STATE.w] = mi[NU.w, NU.u] * fx + mi[NU.w, NU.w] * fz + mi[NU.w, NU.q] * fm
    out[STATE.q] = mi[NU.q, NU.u] * fx + mi[NU.q, NU.w] * fz + mi[NU.q, NU.q] * fm
    out[STATE.v] = mi[NU.v, NU.v] * fy + mi[NU.v, NU.p] * fk + mi[NU.v, NU.r] * fn
    out[STATE.p] = mi[NU.p, NU.v] * fy + mi[NU.p, NU.p] * fk + mi[NU.p, NU.r] * fn
    out[STATE.r] = mi[NU.r, NU.v] * fy + mi[NU.r, NU.p] * fk + mi[NU.r, NU.r] * fn
    # kinematics, z-y-x Euler angles (Fossen 2021 eq. 2.18, 2.29)
    out[STATE.x_n] = (cpsi * cth * u + (cpsi * sth * sphi - spsi * cphi) * v
                      + (spsi * sphi + cpsi * cphi * sth) * w + cur[CURRENT.north])
    out[STATE.y_e] = (spsi * cth * u + (cpsi * cphi + sphi * sth * spsi) * v
                      + (sth * spsi * cphi - cpsi * sphi) * w + cur[CURRENT.east])
    out[STATE.z_d] = -sth * u + cth * sphi * v + cth * cphi * w + cur[CURRENT.down]
    qr = (q * sphi + r * cphi) / cth
    out[STATE.phi] = pr + qr * sth
    out[STATE.theta] = q * cphi - r * sphi
    out[STATE.psi] = qr
    # actuators: shaft lag; rudder and stern plane rate-limited lags, commands clipped
    n_cmd = min(max(cmd[INPUT.shaft_speed_cmd], -p.n_max), p.n_max)
    out[STATE.shaft_speed] = (n_cmd - n) / p.t_shaft
    d_cmd = min(max(cmd[INPUT.rudder_angle_cmd], -p.rudder_limit), p.rudder_limit)
    rate = p.rudder_rate
    if abs(u) < p.low_speed:  # the servo's low-speed rate limit
        rate = p.rudder_rate_low
    out[STATE.rudder_angle] = min(max((d_cmd - dr) / p.t_rudder, -rate), rate)
    s_cmd = min(max(cmd[INPUT.stern_plane_cmd], -p.plane_limit), p.plane_limit)
    out[STATE.stern_plane_angle] = min(max((s_cmd - ds) / p.t_plane, -p.plane_rate),
                                       p.plane_rate)


sixdof_inline_derivative = _derivative  # for the plants that step it with their environment


@jit
def sixdof_derivative(x, cmd, p, cur, tau, out):
    """x' of the 6-DOF plant into ``out`` (``STATE``): record ``p``, current ``cur``
    (``CURRENT``, NED) [m/s], external load ``tau`` (``LOAD``, body frame) [N, N m]; ``cmd``
    in the ``INPUT`` layout."""
    _derivative(x, cmd, p, cur, tau, out)


class SixDofScratch(NamedTuple):
    """Scratch of :func:`sixdof_steps` (:func:`make_sixdof_scratch`): the stage state ``xs``,
    the stage slope ``k`` and the slopes' running sum ``acc`` (``STATE``)."""

    xs: np.ndarray
    k: np.ndarray
    acc: np.ndarray


def make_sixdof_scratch() -> SixDofScratch:
    """Scratch for :func:`sixdof_steps`.

    Examples
    --------
    >>> make_sixdof_scratch().k.shape
    (15,)
    """
    return SixDofScratch(xs=np.empty(N_STATE), k=np.empty(N_STATE), acc=np.empty(N_STATE))


@inline
def rk4_stage(stage, x, xs, k, acc, h):
    """Stage ``stage`` (0..3) of a classical RK4 step of ``h`` [s] on ``x`` (in place at the
    last stage), its slope ``k`` given: the next stage's state into ``xs``, the weighted sum
    k1 + 2 k2 + 2 k3 + k4 (in that order) into ``acc``. One step of every 6-DOF stepper.

    Examples
    --------
    >>> x, xs, acc = np.array([1.0]), np.empty(1), np.empty(1)
    >>> for stage in range(4):  # x' = 2: k = 2 at every stage
    ...     rk4_stage(stage, x, xs, np.array([2.0]), acc, 0.5)
    >>> float(x[0])
    2.0
    """
    n = x.shape[0]
    if stage == 0:
        for i in range(n):
            acc[i] = k[i]
            xs[i] = x[i] + 0.5 * h * k[i]
    elif stage == 1:
        for i in range(n):
            acc[i] += 2.0 * k[i]
            xs[i] = x[i] + 0.5 * h * k[i]
    elif stage == 2:
        for i in range(n):
            acc[i] += 2.0 * k[i]
            xs[i] = x[i] + h * k[i]
    else:
        for i in range(n):
            x[i] = x[i] + h / 6.0 * (acc[i] + k[i])


@jit
def sixdof_steps(x, cmd, h, substeps, p, cur, tau, ws):
    """``substeps`` classical RK4 steps of ``h`` [s] of the 6-DOF plant with ``cmd``, the
    current ``cur`` (``CURRENT``) and the load ``tau`` (``LOAD``) held, ``x`` in place; ``ws``
    scratch (:class:`SixDofScratch`). The four stages share one call of the (inlined)
    derivative; the sum k1 + 2 k2 + 2 k3 + k4 is formed in that order."""
    xs, k, acc = ws.xs, ws.k, ws.acc
    for _ in range(substeps):
        for stage in range(4):
            _derivative(x if stage == 0 else xs, cmd, p, cur, tau, k)
            rk4_stage(stage, x, xs, k, acc, h)


class SixDofStepper:
    """Preallocated scratch for stepping a 6-DOF record from Python in still water.

    Examples
    --------
    >>> st = SixDofStepper(SixDofParams().record)
    >>> x = np.zeros(15)
    >>> st.step(x, np.array([100.0, 0.0, 0.0]), 0.025, 2)
    >>> bool(x[STATE.shaft_speed] > 0), bool(x[STATE.z_d] < 0)  # spinning up, rising
    (True, True)
    """

    def __init__(self, record: SixDofRecord) -> None:
        self.record = record
        self.cur = np.zeros(len(CURRENT))
        self.tau = np.zeros(len(LOAD))
        self.scratch = make_sixdof_scratch()

    def step(self, x: np.ndarray, cmd: np.ndarray, h: float, substeps: int) -> None:
        """Advance ``x`` (float64 (15,), in place) by ``substeps`` RK4 steps of ``h`` [s]."""
        sixdof_steps(x, cmd, float(h), int(substeps), self.record, self.cur, self.tau,
                     self.scratch)


def dynamics(t: float, x: np.ndarray, cmd: np.ndarray, p: SixDofParams | SixDofRecord,
             current_ned: tuple[float, float, float] = (0.0, 0.0, 0.0),
             tau_ext=_NO_LOAD) -> np.ndarray:
    """State derivative of the 6-DOF plant, ``f(t, x, u, params)`` (see the module docstring).

    Parameters
    ----------
    t : float
        Time [s] (the vehicle is time-invariant).
    x : ndarray (15,)
        Plant state, see ``STATE``.
    cmd : ndarray (3,)
        Shaft-speed [rad/s], rudder-angle and stern-plane-angle [rad] commands.
    p : SixDofParams or SixDofRecord
    current_ned : (float, float, float)
        Current velocity (north, east, down) [m/s].
    tau_ext : sequence of 6 floats
        External body-frame load (X, Y, Z [N], K, M, N [N m]).

    Examples
    --------
    >>> x = np.zeros(15)
    >>> float(dynamics(0.0, x, np.zeros(3), SixDofParams(), (0.0, 0.0, 0.1))[STATE.z_d])
    0.1
    """
    rec = p.record if isinstance(p, SixDofParams) else p
    out = np.empty(N_STATE)
    sixdof_derivative(np.asarray(x, dtype=np.float64), np.asarray(cmd, dtype=np.float64), rec,
                      np.asarray(current_ned, dtype=np.float64),
                      np.asarray(tau_ext, dtype=np.float64), out)
    return out


def rest_state(depth_m: float = 10.0) -> np.ndarray:
    """The plant state at rest, level, at ``depth_m`` [m] (every velocity and actuator zero)."""
    x = np.zeros(N_STATE)
    x[STATE.z_d] = depth_m
    return x


# ----- vehicle files ----------------------------------------------------------------------------
def load_vehicle6(name_or_path: str | os.PathLike) -> SixDofParams:
    """A 6-DOF vehicle from a shipped name or a vehicle file with ``dof = 6``.

    Examples
    --------
    >>> p = load_vehicle6("remus100-fossen")
    >>> p.name, p.buoyancy_n == p.weight_n, p.m_uw
    ('remus100-fossen', True, 0.0)
    """
    flds, label = read_vehicle_file(name_or_path, FILE_KEYS, OPTIONAL_KEYS, dof=6)
    try:
        return SixDofParams(**flds)
    except ValueError as exc:  # name the file's key, not the field
        msg = str(exc)
        head = msg.split(" ", 1)[0]
        if head in _FIELD_TO_KEY:
            msg = _FIELD_TO_KEY[head] + msg[len(head):]
        raise VehicleFileError(f"vehicle file {label!r}: {msg}") from None
