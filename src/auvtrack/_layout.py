"""Named array layouts: index constants, size, labels and units from one list of names.

A *layout* is the order of the slots of a float64 array that more than one function (or
module) reads: the measurement vector, the plant state, the guidance's reference vector, a
controller's outputs, a log's columns, a fault row. :func:`layout` turns one list of names into
an immutable :func:`~collections.namedtuple` instance whose fields are the slot indices, so a
kernel writes ``ref[REF.e_cross]`` instead of ``ref[9]``. Numba freezes a module-level tuple
as a compile-time constant, so such an index costs what the literal did (the compiled code is
the same). The same object gives the array's size (``len(REF)``), its labels (``REF._fields``)
and, where given, its units (:func:`units`).

Examples
--------
>>> REF = layout("Demo", "north east heading", units="m m rad")
>>> REF.east, len(REF), REF._fields, units(REF)
(1, 3, ('north', 'east', 'heading'), ('m', 'm', 'rad'))
>>> sub = layout("Sub", REF._fields[:2])  # a layout may reuse another's names
>>> sub.north, sub._fields
(0, ('north', 'east'))
>>> layout("Bad", "a b a")
Traceback (most recent call last):
...
ValueError: layout Bad: the name 'a' appears twice
"""

from __future__ import annotations

from collections import namedtuple
from collections.abc import Sequence

__all__ = ["layout", "units", "extend", "field_slice"]

_UNITS: dict[type, tuple[str, ...]] = {}


def _names(spec: str | Sequence[str]) -> tuple[str, ...]:
    return tuple(spec.split()) if isinstance(spec, str) else tuple(spec)


def layout(name: str, fields: str | Sequence[str], units: str | Sequence[str] | None = None):
    """The layout ``name`` of slots ``fields`` (a sequence or a whitespace-separated string):
    a namedtuple instance whose field ``k`` holds the index of slot ``k``.

    ``units`` (same length), if given, is kept for :func:`units`.
    """
    names = _names(fields)
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise ValueError(f"layout {name}: the name {n!r} appears twice")
        seen.add(n)
    cls = namedtuple(name, names)  # noqa: PYI024 - the instance is the point
    cls.__doc__ = f"Slot indices of the {name} layout ({len(names)} slots)."
    if units is not None:
        us = _names(units)
        if len(us) != len(names):
            raise ValueError(f"layout {name}: {len(names)} names but {len(us)} units")
        _UNITS[cls] = us
    return cls(*range(len(names)))


def units(lay) -> tuple[str, ...]:
    """The units given to :func:`layout` for ``lay`` (a ``ValueError`` if none were)."""
    try:
        return _UNITS[type(lay)]
    except KeyError:
        raise ValueError(f"layout {type(lay).__name__} has no units") from None


def extend(name: str, base, fields: str | Sequence[str],
           units_: str | Sequence[str] | None = None):
    """A layout that starts with ``base``'s slots (same indices) and adds ``fields``.

    Examples
    --------
    >>> A = layout("A", "x y", units="m m")
    >>> B = extend("B", A, "z", "m")
    >>> B.x, B.z, units(B)
    (0, 2, ('m', 'm', 'm'))
    """
    us = None
    if units_ is not None:
        us = units(base) + _names(units_)
    return layout(name, base._fields + _names(fields), us)


def field_slice(lay, first: str, last: str) -> slice:
    """The slice of slots ``first`` .. ``last`` (both included) of ``lay``.

    Examples
    --------
    >>> field_slice(layout("C", "a b c d"), "b", "c")
    slice(1, 3, None)
    """
    return slice(getattr(lay, first), getattr(lay, last) + 1)
