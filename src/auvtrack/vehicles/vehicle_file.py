"""Vehicle files: a vehicle's every parameter in one TOML file, in Prestero's (2001) form.

A vehicle file has a top-level ``name`` and ``water_density_kg_m3`` and the tables
``[rigid_body]``, ``[hydrodynamics]``, ``[propulsion]``, ``[actuators]``, ``[hull]`` and
``[provenance]``; the vehicle model declares its keys, each with its unit and field
(:data:`auvtrack.vehicles.remus100.FILE_KEYS`: the one list of the model's parameters), and
this module reads and checks a file against them. A file with ``dof = 6`` describes the
six-degree-of-freedom plant (:mod:`auvtrack.vehicles.sixdof`, its keys
:data:`auvtrack.vehicles.sixdof.FILE_KEYS`); without ``dof`` (or ``dof = 3``) it is the
horizontal-plane plant, and each loader refuses the other kind in one line. The shipped REMUS 100
(``auvtrack/vehicles/remus100.toml``) is the model to copy, and the single source of
:class:`~auvtrack.vehicles.remus100.Remus100Params`' defaults. Every value is checked; a bad one
raises :class:`VehicleFileError` (a ``ValueError``) in one line naming the file, the key and the
value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from auvtrack._toml import read_named_toml
from auvtrack.vehicles.hull import MyringHull, TableHull


class VehicleFileError(ValueError):
    """A vehicle file (or a vehicle override) that does not validate."""


MYRING_KEYS = ("nose_length_m", "midbody_length_m", "tail_length_m", "nose_shape_exponent",
               "tail_semi_angle_rad", "max_diameter_m", "nose_offset_m", "tail_offset_m")
TABLES = ("rigid_body", "hydrodynamics", "propulsion", "actuators", "hull", "provenance")
# the scenario's [vehicle] keys that override a file's value, spelled as in the file
OVERRIDE_KEYS = ("fin_lift_scale", "rudder_limit_deg", "rudder_rate_limit_deg_s", "top_speed_m_s")
DOFS = (3, 6)  # the plants a vehicle file may describe (its top-level ``dof``)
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


def file_dof(data: Any, label: str = "") -> int:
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


def field_to_key(keys: Mapping[tuple[str, str], tuple[str, str]]) -> dict[str, str]:
    """The file key (``table.key``) of each field of ``keys`` (see :func:`vehicle_fields`)."""
    return {f: (f"{t}.{k}" if t else k) for (t, k), (f, _) in keys.items()}


def vehicle_fields(data: dict[str, Any], label: str, keys: Mapping[tuple[str, str], tuple[str, str]],
                   optional: Mapping[tuple[str, str], float]) -> dict[str, Any]:
    """The fields of a parsed vehicle file, every key checked: ``keys`` maps (table, key)
    (table ``""`` the top level) to the field and its unit, ``optional`` the keys a file may
    leave out to their defaults (the model's ``FILE_KEYS`` and ``OPTIONAL_KEYS``).

    Examples
    --------
    >>> import tomllib
    >>> from importlib import resources
    >>> from auvtrack.vehicles.remus100 import FILE_KEYS, OPTIONAL_KEYS
    >>> text = resources.files("auvtrack.vehicles").joinpath("remus100.toml").read_text()
    >>> vehicle_fields(tomllib.loads(text), "remus100", FILE_KEYS, OPTIONAL_KEYS)["y_uudr"]
    9.64
    """
    file_dof(data, label)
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


def _read(name_or_path: str | Path) -> tuple[dict[str, Any], str]:
    data, label, _ = read_named_toml(str(name_or_path), resources.files(_ROOT),
                                     shipped_vehicles(), "vehicle", VehicleFileError)
    return data, label


def vehicle_dof(name_or_path: str | Path) -> int:
    """The degrees of freedom (3 or 6) of a shipped vehicle name or a vehicle file.

    Examples
    --------
    >>> vehicle_dof("remus100"), vehicle_dof("remus100-fossen")
    (3, 6)
    """
    data, label = _read(name_or_path)
    return file_dof(data, label)


def read_vehicle_file(name_or_path: str | Path, keys: Mapping[tuple[str, str], tuple[str, str]],
                      optional: Mapping[tuple[str, str], float], dof: int = 3
                      ) -> tuple[dict[str, Any], str]:
    """The checked fields (:func:`vehicle_fields`) of a shipped vehicle name or a vehicle
    file of ``dof`` degrees of freedom, and a label; a file of the other kind is refused in
    one line.

    Examples
    --------
    >>> from auvtrack.vehicles.remus100 import FILE_KEYS, OPTIONAL_KEYS
    >>> fields, label = read_vehicle_file("remus100", FILE_KEYS, OPTIONAL_KEYS)
    >>> label, fields["n_uudr"]
    ('remus100', -6.15)
    """
    data, label = _read(name_or_path)
    got = file_dof(data, label)
    if got != dof:
        what = {3: "a horizontal-plane (3-DOF) vehicle", 6: "a six-degree-of-freedom vehicle"}
        hint = (" (the closed loop flies 3-DOF vehicles; a 6-DOF vehicle runs in `auvtrack trim`"
                " and `auvtrack maneuver`)" if got == 6 else "")
        raise VehicleFileError(f"vehicle file {label!r} is {what[got]} (dof = {got}), expected "
                               f"{what[dof]}{hint}")
    return vehicle_fields(data, label, keys, optional), label
