"""Vehicle files: a vehicle's every parameter in one TOML file, in Prestero's (2001) form.

A vehicle file has a top-level ``name`` and ``water_density_kg_m3`` and the tables
``[rigid_body]``, ``[hydrodynamics]``, ``[propulsion]``, ``[actuators]``, ``[hull]`` and
``[provenance]``; :data:`FILE_KEYS` lists every key with its unit. A file with ``dof = 6``
describes the six-degree-of-freedom plant (:mod:`auvtrack.vehicles.sixdof`) and holds the keys
of :data:`FILE_KEYS_6DOF`; without ``dof`` (or ``dof = 3``) it is the horizontal-plane plant.
The shipped REMUS 100 (``auvtrack/vehicles/remus100.toml``) is the model to copy, and the single source of
:class:`~auvtrack.vehicles.remus100.Remus100Params`' defaults. Every value is checked; a bad one
raises :class:`VehicleFileError` (a ``ValueError``) in one line naming the file, the key and the
value.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any

from auvtrack._toml import read_named_toml
from auvtrack.vehicles.hull import MyringHull, TableHull


class VehicleFileError(ValueError):
    """A vehicle file (or a vehicle override) that does not validate."""


# (table, key) -> (Remus100Params field, unit); table "" is the top level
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
    ("actuators", "rudder_time_constant_s"): ("rudder_time_constant_s", "s"),
    ("actuators", "fin_lift_scale"): ("fin_lift_scale", "-"),
}
OPTIONAL_KEYS = {("actuators", "fin_lift_scale"): 1.0}
# the six-degree-of-freedom plant's further keys (``dof = 6``): Prestero's (2001) vertical-plane,
# roll and cross-coupling terms, the stern plane, the propeller torque; the linear damping and
# the thrust's speed term (Fossen's REMUS has them, Prestero's has none) are optional
FILE_KEYS_6DOF: dict[tuple[str, str], tuple[str, str]] = {
    **FILE_KEYS,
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
OPTIONAL_KEYS_6DOF = {
    **OPTIONAL_KEYS,
    **{("hydrodynamics", k): 0.0 for k in ("X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r",
                                           "linear_damping_decay_s_m")},
    ("propulsion", "thrust_speed_coefficient"): 0.0,
}
DOFS = (3, 6)
MYRING_KEYS = ("nose_length_m", "midbody_length_m", "tail_length_m", "nose_shape_exponent",
               "tail_semi_angle_rad", "max_diameter_m", "nose_offset_m", "tail_offset_m")
TABLES = ("rigid_body", "hydrodynamics", "propulsion", "actuators", "hull", "provenance")
# the scenario's [vehicle] keys that override a file's value, spelled as in the file
OVERRIDE_KEYS = ("fin_lift_scale", "rudder_limit_deg", "rudder_rate_limit_deg_s", "top_speed_m_s")
_FIELD_TO_KEY = {f: (f"{t}.{k}" if t else k) for (t, k), (f, _) in FILE_KEYS_6DOF.items()}
_ROOT = "auvtrack.vehicles"


def shipped_vehicles() -> list[str]:
    """Names of the vehicle files shipped in the package.

    Examples
    --------
    >>> "remus100" in shipped_vehicles()
    True
    """
    return sorted(p.name[:-5] for p in resources.files(_ROOT).iterdir() if p.name.endswith(".toml"))


def _number(label: str, key: str, value: Any) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise VehicleFileError(f"vehicle file {label}: {key}={value!r}: expected a finite number")
    return float(value)


def _hull(label: str, table: Any):
    if not isinstance(table, dict):
        raise VehicleFileError(f"vehicle file {label}: hull must be a table, got {table!r}")
    kind = table.get("profile")
    if kind == "myring":
        keys = MYRING_KEYS
    elif kind == "table":
        keys = ("x_m", "radius_m")
    else:
        raise VehicleFileError(f"vehicle file {label}: hull.profile={kind!r}: expected 'myring' "
                               "or 'table'")
    for k in table:
        if k != "profile" and k not in keys:
            raise VehicleFileError(f"vehicle file {label}: unknown key 'hull.{k}' for profile "
                                   f"{kind!r} (expected {', '.join(keys)})")
    missing = [k for k in keys if k not in table]
    if missing:
        raise VehicleFileError(f"vehicle file {label}: missing key 'hull.{missing[0]}'")
    try:
        if kind == "myring":
            return MyringHull(**{k: _number(label, f"hull.{k}", table[k]) for k in keys})
        vals = {}
        for k in keys:
            v = table[k]
            if not isinstance(v, list):
                raise VehicleFileError(f"vehicle file {label}: hull.{k}={v!r}: expected a list "
                                       "of numbers")
            vals[k] = tuple(_number(label, f"hull.{k}[{i}]", x) for i, x in enumerate(v))
        return TableHull(**vals)
    except VehicleFileError:
        raise
    except ValueError as exc:
        raise VehicleFileError(f"vehicle file {label}: hull.{exc}") from None


def file_dof(data: dict[str, Any], label: str = "") -> int:
    """The degrees of freedom a parsed vehicle file declares (``dof``: 3 if absent, or 6).

    Examples
    --------
    >>> file_dof({"dof": 6}), file_dof({})
    (6, 3)
    """
    dof = data.get("dof", 3) if isinstance(data, dict) else 3
    if isinstance(dof, bool) or dof not in DOFS:
        raise VehicleFileError(f"vehicle file {repr(label) if label else '(unnamed)'}: "
                               f"dof={dof!r}: expected 3 (horizontal plane) or 6")
    return int(dof)


def vehicle_fields(data: dict[str, Any], label: str = "") -> dict[str, Any]:
    """The parameter fields of a parsed vehicle file, every key checked: those of
    ``Remus100Params`` (``dof`` 3) or of ``SixDofParams`` (``dof = 6``).

    Examples
    --------
    >>> import tomllib
    >>> from importlib import resources
    >>> text = resources.files("auvtrack.vehicles").joinpath("remus100.toml").read_text()
    >>> vehicle_fields(tomllib.loads(text))["y_uudr"]
    9.64
    """
    dof = file_dof(data, label)
    keys, optional = (FILE_KEYS, OPTIONAL_KEYS) if dof == 3 else (FILE_KEYS_6DOF,
                                                                  OPTIONAL_KEYS_6DOF)
    label = repr(label) if label else "(unnamed)"
    if not isinstance(data, dict):
        raise VehicleFileError(f"vehicle file {label}: expected a TOML table")
    top = {"name", "water_density_kg_m3", *TABLES} | ({"dof"} if "dof" in data else set())
    for k in data:
        if k not in top:
            raise VehicleFileError(f"vehicle file {label}: unknown key {k!r} (expected "
                                   f"{', '.join(sorted(top))})")
    for t in TABLES:
        if t not in data:
            raise VehicleFileError(f"vehicle file {label}: missing table [{t}]")
        if not isinstance(data[t], dict):
            raise VehicleFileError(f"vehicle file {label}: {t} must be a table, got {data[t]!r}")
    out: dict[str, Any] = {}
    name = data.get("name")
    if not isinstance(name, str) or not name.strip():
        raise VehicleFileError(f"vehicle file {label}: name={name!r}: expected a non-empty string")
    out["name"] = name
    for t in ("rigid_body", "hydrodynamics", "propulsion", "actuators"):
        known = {k for (tt, k) in keys if tt == t}
        for k in data[t]:
            if k not in known:
                raise VehicleFileError(f"vehicle file {label}: unknown key '{t}.{k}' (expected "
                                       f"{', '.join(sorted(known))})")
    for (t, k), (fname, _) in keys.items():
        table = data if t == "" else data[t]
        key = f"{t}.{k}" if t else k
        if k not in table:
            if (t, k) in optional:
                out[fname] = optional[(t, k)]
                continue
            raise VehicleFileError(f"vehicle file {label}: missing key {key!r}")
        out[fname] = _number(label, key, table[k])
    out["hull"] = _hull(label, data["hull"])
    prov = data["provenance"]
    for k, v in prov.items():
        if k not in ("source", "notes"):
            raise VehicleFileError(f"vehicle file {label}: unknown key 'provenance.{k}' (expected "
                                   "source, notes)")
        if not isinstance(v, str):
            raise VehicleFileError(f"vehicle file {label}: provenance.{k}={v!r}: expected a string")
    if not prov.get("source", "").strip():
        raise VehicleFileError(f"vehicle file {label}: provenance.source: say where the numbers "
                               "come from (a non-empty string)")
    out["provenance"] = tuple((k, prov[k]) for k in ("source", "notes") if k in prov)
    length = out["length_m"]
    if abs(out["hull"].length_m - length) > 0.02 * length:
        raise VehicleFileError(f"vehicle file {label}: the hull profile is "
                               f"{out['hull'].length_m:.4g} m long, rigid_body.length_m={length!r}"
                               " (expected within 2 %)")
    return out


def read_any_vehicle_file(name_or_path: str | Path) -> tuple[int, dict[str, Any], str]:
    """The degrees of freedom, the checked fields and a label of a shipped vehicle name or a
    vehicle file, whichever plant it describes.

    Examples
    --------
    >>> dof, fields, label = read_any_vehicle_file("remus100-6dof")
    >>> dof, fields["z_uuds"]
    (6, -9.64)
    """
    data, label, _ = read_named_toml(str(name_or_path), resources.files(_ROOT),
                                     shipped_vehicles(), "vehicle", VehicleFileError)
    return file_dof(data, label), vehicle_fields(data, label), label


def vehicle_dof(name_or_path: str | Path) -> int:
    """The degrees of freedom (3 or 6) of a shipped vehicle name or a vehicle file.

    Examples
    --------
    >>> vehicle_dof("remus100"), vehicle_dof("remus100-fossen")
    (3, 6)
    """
    data, label, _ = read_named_toml(str(name_or_path), resources.files(_ROOT),
                                     shipped_vehicles(), "vehicle", VehicleFileError)
    return file_dof(data, label)


def read_vehicle_file(name_or_path: str | Path, dof: int = 3) -> tuple[dict[str, Any], str]:
    """The checked fields of a shipped vehicle name or a vehicle file of ``dof`` degrees of
    freedom, and a label; a file of the other kind is refused in one line.

    Examples
    --------
    >>> fields, label = read_vehicle_file("remus100")
    >>> label, fields["n_uudr"]
    ('remus100', -6.15)
    """
    got, fields, label = read_any_vehicle_file(name_or_path)
    if got != dof:
        what = {3: "a horizontal-plane (3-DOF) vehicle", 6: "a six-degree-of-freedom vehicle"}
        hint = (" (the closed loop flies 3-DOF vehicles; a 6-DOF vehicle runs in `auvtrack trim`"
                " and `auvtrack maneuver`)" if got == 6 else "")
        raise VehicleFileError(f"vehicle file {label!r} is {what[got]} (dof = {got}), expected "
                               f"{what[dof]}{hint}")
    return fields, label


def shipped_defaults(name: str = "remus100", dof: int = 3) -> dict[str, Any]:
    """The fields of a shipped vehicle file (``Remus100Params``' defaults come from
    ``remus100``, ``SixDofParams``' from ``remus100-6dof``).

    Examples
    --------
    >>> shipped_defaults()["rudder_limit_deg"]
    13.6
    """
    return read_vehicle_file(name, dof)[0]
