"""How numbers and controller names are written for a reader: tables on the console and in the
HTML report, axis labels and legends of the figures.

Numbers get three significant digits (:func:`fmt`), a missing value is an en dash, never
Python's ``None``. A controller is named by its key: a built-in name, a plug-in's label, or the
class name of a plug-in named directly (``auvtrack.scenarios.config.controller_keys``). A
results folder written before the short keys names a plug-in by its resolved spec: it is shown
as the user gave it (:func:`controller_title`: a plug-in file under the working directory
relative to it) and, where room is short (figure labels, console columns), by its class name
(:func:`controller_label`).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

__all__ = ["MISSING", "controller_label", "controller_title", "fmt", "is_reference",
           "reference_tag"]

#: How a missing value (None: not defined for this run) is written.
MISSING = "–"


def fmt(value: Any, digits: int = 3) -> str:
    """``value`` for a reader: a float with ``digits`` significant digits (no exponent between
    1e-3 and 1e6, an integer part kept whole), None as :data:`MISSING`, booleans as yes/no.

    Examples
    --------
    >>> fmt(0.123456), fmt(1.23456), fmt(123.456), fmt(12345.6), fmt(0.000123456)
    ('0.123', '1.23', '123', '12346', '1.23e-04')
    >>> fmt(None), fmt(float("nan")), fmt(True), fmt(3), fmt("ok"), fmt(0.0)
    ('–', 'nan', 'yes', '3', 'ok', '0')
    >>> fmt([0.5, None, 2.25])
    '0.5, –, 2.25'
    """
    if value is None:
        return MISSING
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (list, tuple)):
        return ", ".join(fmt(v, digits) for v in value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        if value == 0.0:
            return "0"
        mag = abs(value)
        if 1e-3 <= mag < 1e6:
            decimals = max(0, digits - 1 - math.floor(math.log10(mag)))
            text = f"{value:.{decimals}f}"
            return text.rstrip("0").rstrip(".") if "." in text else text
        return f"{value:.{digits - 1}e}"
    return str(value)


def controller_label(name: str) -> str:
    """A controller's short name for figure labels and console columns: a built-in name as it
    is, a plug-in (``path/to/file.py:Class`` or ``package.module:Class``) by its class.

    Examples
    --------
    >>> controller_label("di-pd"), controller_label("/home/me/plugins/bs.py:Backstepping")
    ('di-pd', 'Backstepping')
    """
    return name.rsplit(":", 1)[-1] if ":" in name else name


def controller_title(name: str, cwd: str | Path | None = None, given: str | None = None
                     ) -> str:
    """A controller's name as the user gave it: ``given`` if recorded (``controller_given``
    of a comparison's metrics), else a plug-in file under the working directory ``cwd``
    (default the current one) relative to it, one elsewhere by its file's name
    (``file.py:Class``; the full path is in metrics.json), anything else as it is.

    Examples
    --------
    >>> controller_title("/work/plugins/bs.py:Backstepping", "/work")
    'plugins/bs.py:Backstepping'
    >>> controller_title("/elsewhere/bs.py:Backstepping", "/work"), controller_title("pid")
    ('bs.py:Backstepping', 'pid')
    """
    if given:
        return given
    if ":" not in name:
        return name
    where, cls = name.rsplit(":", 1)
    if not where.endswith(".py") or not os.path.isabs(where):
        return name
    base = Path(cwd if cwd is not None else os.getcwd()).resolve()
    try:
        rel = Path(where).resolve().relative_to(base)
    except ValueError:
        return f"{Path(where).name}:{cls}"
    return f"{rel.as_posix()}:{cls}"


def is_reference(record: dict[str, Any]) -> bool:
    """Whether a controller's metrics record is a reference row (the ideal compensator), not a
    controller one could build: ``is_reference``, or ``is_bound`` in a results folder written
    before the rename.

    Examples
    --------
    >>> is_reference({"is_reference": True}), is_reference({"is_bound": True}), is_reference({})
    (True, True, False)
    """
    return bool(record.get("is_reference", record.get("is_bound", False)))


def reference_tag(name: str, record: dict[str, Any], short: bool = True) -> str:
    """The name of a comparison row with " (reference)" after a reference row's.

    Examples
    --------
    >>> reference_tag("ideal-compensator", {"is_reference": True})
    'ideal-compensator (reference)'
    """
    label = controller_label(name) if short else controller_title(name)
    return f"{label} (reference)" if is_reference(record) else label
