"""Hull profiles: the radius along the hull that the strip-wise wave loads integrate.

Two kinds, both frozen and hashable (they are fields of the vehicle's parameters):
:class:`MyringHull`, the nose/body/tail profile of Myring (1976) that Prestero (2001, Table 2.1)
gives for REMUS 100, and :class:`TableHull`, a radius tabulated along the hull and interpolated
linearly. Lengths in metres, measured from the nose tip, angles in radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np


def _finite(name: str, value, *, positive: bool = False, nonneg: bool = False) -> float:
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonneg and value < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class MyringHull:
    """A Myring hull profile (Myring 1976; Prestero 2001 eq. 2.1-2.2 and Table 2.1).

    The un-truncated body has a nose of length ``a``, a cylinder of length ``b`` and a tail of
    length ``c``; the real hull starts ``nose_offset_m`` behind the nose tip and ends
    ``tail_offset_m`` before the tail tip.

    Examples
    --------
    >>> h = MyringHull(0.191, 0.654, 0.541, 2.0, 0.436, 0.191, 0.0165, 0.0368)
    >>> round(h.length_m, 4)
    1.3327
    >>> float(h.radius(0.5)) == 0.191 / 2
    True
    """

    nose_length_m: float  # a [m]
    midbody_length_m: float  # b [m]
    tail_length_m: float  # c [m]
    nose_shape_exponent: float  # n [-]
    tail_semi_angle_rad: float  # theta [rad]
    max_diameter_m: float  # d [m]
    nose_offset_m: float = 0.0  # [m]
    tail_offset_m: float = 0.0  # [m]

    kind = "myring"

    def __post_init__(self) -> None:
        for f in fields(self):
            nonneg = f.name in ("nose_offset_m", "tail_offset_m")
            _finite(f.name, getattr(self, f.name), positive=not nonneg, nonneg=nonneg)
        if not self.tail_semi_angle_rad < 0.5 * math.pi:
            raise ValueError(f"tail_semi_angle_rad must be < pi/2, got {self.tail_semi_angle_rad!r}")
        if self.length_m <= 0:
            raise ValueError(f"nose_offset_m + tail_offset_m must be shorter than the body, got "
                             f"{self.nose_offset_m + self.tail_offset_m!r}")

    @property
    def length_m(self) -> float:
        """Length of the truncated hull [m]."""
        return (self.nose_length_m + self.midbody_length_m + self.tail_length_m
                - self.nose_offset_m - self.tail_offset_m)

    def radius(self, xi) -> np.ndarray:
        """Hull radius [m] at distance ``xi`` [m] behind the (truncated) nose."""
        a, b, c = self.nose_length_m, self.midbody_length_m, self.tail_length_m
        n, theta, d = self.nose_shape_exponent, self.tail_semi_angle_rad, self.max_diameter_m
        s = np.asarray(xi, dtype=float) + self.nose_offset_m  # along the un-truncated body
        r = np.full_like(s, d / 2)
        nose = s < a
        r[nose] = 0.5 * d * np.clip(1.0 - ((s[nose] - a) / a) ** 2, 0.0, None) ** (1.0 / n)
        tail = s > a + b
        q = s[tail] - a - b
        r[tail] = (0.5 * d - (3 * d / (2 * c**2) - math.tan(theta) / c) * q**2
                   + (d / c**3 - math.tan(theta) / c**2) * q**3)
        return np.clip(r, 0.0, None)

    def to_dict(self) -> dict:
        """The profile as the ``[hull]`` table of a vehicle file."""
        return {"profile": self.kind, **{f.name: getattr(self, f.name) for f in fields(self)}}


@dataclass(frozen=True)
class TableHull:
    """A hull radius tabulated at stations along the hull, linear in between.

    Examples
    --------
    >>> h = TableHull(x_m=(0.0, 0.2, 1.0, 1.2), radius_m=(0.0, 0.1, 0.1, 0.02))
    >>> float(h.radius(0.1))
    0.05
    """

    x_m: tuple[float, ...]  # stations behind the nose tip [m], increasing, first 0
    radius_m: tuple[float, ...]  # [m], >= 0

    kind = "table"

    def __post_init__(self) -> None:
        for name in ("x_m", "radius_m"):
            v = getattr(self, name)
            if not isinstance(v, tuple) or len(v) < 2:
                raise ValueError(f"{name} must be a list of at least 2 numbers, got {v!r}")
            for i, x in enumerate(v):
                _finite(f"{name}[{i}]", x, nonneg=True)
        if len(self.x_m) != len(self.radius_m):
            raise ValueError(f"x_m and radius_m must have the same length, got {len(self.x_m)} "
                             f"and {len(self.radius_m)}")
        if self.x_m[0] != 0.0 or any(b <= a for a, b in zip(self.x_m, self.x_m[1:], strict=False)):
            raise ValueError(f"x_m must start at 0 and increase strictly, got {list(self.x_m)}")

    @property
    def length_m(self) -> float:
        return float(self.x_m[-1])

    def radius(self, xi) -> np.ndarray:
        """Hull radius [m] at distance ``xi`` [m] behind the nose (0 outside the hull)."""
        return np.interp(np.asarray(xi, dtype=float), self.x_m, self.radius_m, left=0.0, right=0.0)

    def to_dict(self) -> dict:
        return {"profile": self.kind, "x_m": list(self.x_m), "radius_m": list(self.radius_m)}
