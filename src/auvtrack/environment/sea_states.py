"""WMO sea-state code table and representative wave parameters for each code.

The WMO code fixes only a band of significant wave height. For each code this module picks a
representative ``Hs`` (the middle of the band; 0.05 m for code 1) and a peak period for a
fetch-limited wind sea, ``Tp ~ 4.5 sqrt(Hs)`` (rounded to 0.1 s), which puts every preset inside
JONSWAP's validity band ``3.6 <= Tp/sqrt(Hs) <= 5`` (``omega_p sqrt(Hs) ~ 1.4``). Code 2 gives
``Hs = 0.3 m, Tp = 2.5 s``. Open-ocean tables with swell list much longer modal periods for the
same heights; such a sea is far less felt at depth, so state ``peak_period_s`` explicitly when it
matters (``sea_state(code, peak_period_s=...)``).
"""

from __future__ import annotations

from dataclasses import dataclass

from auvtrack.environment.waves import WaveParams

__all__ = ["SeaState", "WMO_SEA_STATES", "sea_state"]


@dataclass(frozen=True)
class SeaState:
    """One row of the WMO sea-state code table.

    Attributes
    ----------
    code : int
        WMO sea-state code.
    description : str
        WMO description.
    hs_min_m, hs_max_m : float
        Band of significant wave height [m].
    significant_height_m : float
        Representative significant wave height [m].
    peak_period_s : float
        Representative peak period [s] (0 for a glassy sea).
    """

    code: int
    description: str
    hs_min_m: float
    hs_max_m: float
    significant_height_m: float
    peak_period_s: float


WMO_SEA_STATES: tuple[SeaState, ...] = (
    SeaState(0, "calm (glassy)", 0.0, 0.0, 0.0, 0.0),
    SeaState(1, "calm (rippled)", 0.0, 0.1, 0.05, 1.0),
    SeaState(2, "smooth (wavelets)", 0.1, 0.5, 0.3, 2.5),
    SeaState(3, "slight", 0.5, 1.25, 0.875, 4.2),
    SeaState(4, "moderate", 1.25, 2.5, 1.875, 6.2),
    SeaState(5, "rough", 2.5, 4.0, 3.25, 8.1),
    SeaState(6, "very rough", 4.0, 6.0, 5.0, 10.1),
)
"""WMO sea-state codes 0-6 with representative parameters (see the module docstring)."""


def sea_state(code: int, **overrides) -> WaveParams:
    """Wave parameters of a WMO sea-state preset (JONSWAP, gamma 3.3; code 0: still water).

    Parameters
    ----------
    code : int
        WMO sea-state code, 0 to 6.
    **overrides
        Any other :class:`WaveParams` field (``direction_to_deg``, ``n_components``, ...), or a
        replacement for the preset's height or period.

    Returns
    -------
    WaveParams

    Examples
    --------
    >>> p = sea_state(2, direction_to_deg=60.0)
    >>> p.spectrum, p.significant_height_m, p.peak_period_s, p.direction_to_deg
    ('jonswap', 0.3, 2.5, 60.0)
    >>> sea_state(0).spectrum
    'none'
    """
    if isinstance(code, bool) or not isinstance(code, int) or not 0 <= code < len(WMO_SEA_STATES):
        raise ValueError(
            f"code must be a WMO sea-state code 0..{len(WMO_SEA_STATES) - 1}, got {code!r}"
        )
    row = WMO_SEA_STATES[code]
    if row.significant_height_m == 0:
        preset = {"spectrum": "none"}
    else:
        preset = {
            "spectrum": "jonswap",
            "significant_height_m": row.significant_height_m,
            "peak_period_s": row.peak_period_s,
        }
    preset.update(overrides)
    return WaveParams(**preset)
