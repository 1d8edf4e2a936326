"""A user controller for auvtrack: sliding-mode heading control and a PI speed loop.

Fly it from any folder (this file need not be inside the package):

    auvtrack run paper --set 'controller.name="examples/sliding_mode_heading.py:SlidingModeHeading"'
    auvtrack compare paper --controllers di-pd,pid,examples/sliding_mode_heading.py:SlidingModeHeading

or name it in a scenario, ``controller.name = "sliding_mode_heading.py:SlidingModeHeading"``
(relative to the scenario file) and run that with ``auvtrack run my.toml --allow-code`` (a
scenario that names code is flown only when you allow it; see docs/trust.md). Settings (keys
of ``DEFAULTS``) go in the options of a labelled entry, one per variant, so that it flies
twice with two settings beside other plug-ins (``two_sliding_modes.toml`` beside this file)::

    [controller.plugins.smc-soft]
    class = "sliding_mode_heading.py:SlidingModeHeading"
    options = {k = 1.0, phi = 0.6}

    auvtrack compare examples/two_sliding_modes.toml --controllers di-pd,smc-soft,smc-stiff --allow-code

Named directly (``file.py:Class``), it reads the scenario's shared ``[controller.options]``
table, which every plug-in named so shares: an unknown key there is refused.

Heading channel: the sliding surface s = e' + lambda e, e = psi - psi_ref, with the reaching law
s' = -k sat(s / phi) (a boundary layer of width phi against chattering; Slotine & Li 1991,
ch. 7) asks for the yaw acceleration

    psi'' = psi_ref'' - lambda e' - k sat(s / phi),

which the scenario's nominal model inverts into a rudder angle
(``NominalModel.invert_heading``). With the inversion error bounded by D < k the surface is
reached in finite time and e then decays as exp(-lambda t). Speed channel: the surge speed
through the water follows the guidance's reference (with an along-track correction) by a PI law
on the nominal surge model (``NominalModel.invert_speed``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auvtrack.simulation.user_controller import ControllerParts

DEFAULTS = {
    "lambda": 1.5,  # sliding-surface slope [1/s]
    "k": 2.0,  # reaching gain [rad/s^2]
    "phi": 0.3,  # boundary-layer width [rad/s]
    "kp_u": 3.0,  # speed PI: proportional [1/s]
    "ki_u": 0.5,  # speed PI: integral [1/s^2]
    "k_along": 0.5,  # along-track correction of the speed reference [1/s]
}


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class _State:
    guidance: object  # the guidance's estimator state (current, drift)
    psi: float  # unwrapped heading [rad]
    int_u: float  # integral of the speed error [m]
    samples: int = 0  # samples flown
    reaching: int = 0  # samples outside the boundary layer (|s| > phi: the reaching law saturated)


class SlidingModeHeading:
    """Sliding-mode heading control + PI speed control, built from ``ControllerParts``.

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> from auvtrack.simulation.scenario import controller_parts
    >>> ctrl = SlidingModeHeading(controller_parts(load_scenario("paper")))
    >>> ctrl.output_labels[0]
    's_heading'
    """

    output_labels = ("s_heading", "e_psi", "heading_ref", "u_ref", "e_along", "e_cross")
    output_units = ("rad/s", "rad", "rad", "m/s", "m", "m")

    def __init__(self, parts: ControllerParts):
        unknown = set(parts.options) - set(DEFAULTS)
        if unknown:
            raise ValueError(f"unknown options {sorted(unknown)}; expected {sorted(DEFAULTS)}")
        self.parts = parts
        self.gains = {**DEFAULTS, **parts.options}
        for key, value in self.gains.items():
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and value > 0):
                raise ValueError(f"options.{key} must be a number > 0, got {value!r}")

    def initial_state(self, t0, y0):
        d = self.parts.trajectory.at(t0)
        return _State(self.parts.new_guidance_state(), d.heading + _wrap(y0[2] - d.heading), 0.0)

    def update(self, t, y, st: _State):
        g, nominal, dt = self.gains, self.parts.nominal, self.parts.period_s
        ref = self.parts.references(t, y, st.guidance)
        u, v, r = y[3], y[4], y[5]
        # heading: sliding surface and reaching law, inverted by the nominal model
        psi = st.psi + _wrap(y[2] - st.psi)
        e, ed = psi - ref.heading_ref, r - ref.heading_rate_ff
        s = ed + g["lambda"] * e
        sat = min(max(s / g["phi"], -1.0), 1.0)
        rudder, _ = nominal.invert_heading(u, v, r, ref.heading_accel_ff - g["lambda"] * ed
                                           - g["k"] * sat)
        # speed: PI on the surge speed through the water
        u_ref = max(0.0, ref.water_speed_ref - g["k_along"] * ref.e_along)
        eu = u_ref - u
        int_u = min(max(st.int_u + eu * dt, -1.0), 1.0)
        shaft, _ = nominal.invert_speed(u, ref.s_accel_ref + g["kp_u"] * eu + g["ki_u"] * int_u)
        out = np.array([s, e, ref.heading_ref, u_ref, ref.e_along, ref.e_cross])
        new = _State(st.guidance, psi, int_u, st.samples + 1, st.reaching + (abs(s) > g["phi"]))
        return np.array([shaft, rudder]), new, out

    def run_statistics(self, st: _State) -> dict:
        """Run-level numbers for metrics.json: the fraction of the run spent reaching (outside
        the boundary layer), and the samples flown."""
        return {"smc_reaching_fraction": st.reaching / max(st.samples, 1),
                "smc_samples": st.samples}
