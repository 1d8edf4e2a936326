"""Your own controller in auvtrack's loop: what it receives and what it must return.

Name it in a scenario, ``controller.name = "my_pkg.ctrl:MyController"`` or
``controller.name = "path/to/file.py:MyController"`` (a relative path is relative to the
scenario file), in ``auvtrack compare --controllers`` (relative to the working directory) or in
a campaign's ``controllers`` list (relative to the campaign file). It flies in the same loop as
the built-in controllers (:func:`auvtrack.simulation.loop.simulate`), with the scenario's
sensors, faults, metrics and figures.

The class is built as ``MyController(parts)`` with one :class:`ControllerParts` and must follow
the :class:`auvtrack.simulation.loop.Controller` protocol:

``output_labels``, ``output_units``
    Tuples of equal length naming the extra signals the controller logs (may be empty).
``initial_state(t0, y0) -> state``
    The controller's state at the first sample (any object; the loop owns it and hands it back).
``update(t, y, state) -> (command, new_state, outputs)``
    Called every ``parts.period_s`` seconds with the measurement ``y`` (the
    :data:`auvtrack.simulation.sensors.MEASUREMENT_LABELS` order: x_n, y_e [m], psi [rad],
    u, v [m/s] through the water, r [rad/s], vel_north, vel_east [m/s] over ground,
    shaft_speed [rad/s], rudder_angle [rad]). ``command`` is (shaft-speed command [rad/s],
    rudder-angle command [rad]); the actuators clip it to their limits. ``outputs`` has
    ``len(output_labels)`` values.

Do not mutate ``self`` in ``update``: keep everything that changes in ``state`` (one controller
object serves a whole comparison).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvtrack.control.nominal import NominalModel
from auvtrack.control.reference_model import ChannelGains
from auvtrack.control.user import load_controller_class
from auvtrack.guidance.outer_loop import (
    ChannelReferences,
    GuidanceParams,
    GuidanceState,
    guidance_references,
)
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.scenarios.config import Scenario


@dataclass(frozen=True)
class ControllerParts:
    """What a controller may know of a scenario: the reference, the nominal model, the gains.

    Attributes
    ----------
    name : str
        The controller's name as the scenario or command line spells it.
    trajectory : Trajectory
        The reference: ``trajectory.at(t)`` is the planned north, east [m], path heading [rad],
        arc length [m], speed [m/s], acceleration [m/s^2], yaw rate [rad/s] and yaw
        acceleration [rad/s^2] at time t.
    nominal : NominalModel
        The scenario's nominal model (the true coefficients with ``controller.model_errors``):
        ``speed_accel``/``invert_speed``, ``yaw_accel``/``invert_heading``, ``rudder_limit``
        [rad], ``max_shaft_speed`` [rad/s].
    guidance : GuidanceParams
        The outer loop's settings (``controller.guidance``), for :meth:`references`.
    speed_gains, heading_gains : ChannelGains
        The scenario's channel gains (``controller.*_natural_frequency``, ``damping_ratio``).
    period_s : float
        Controller period [s] (``simulation.controller_period_s``).
    options : dict
        The scenario's ``[controller.options]`` table, free for your controller's settings.
    scenario : Scenario
        The whole validated scenario, read-only.

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> from auvtrack.simulation.scenario import controller_parts
    >>> parts = controller_parts(load_scenario("paper"))
    >>> round(parts.period_s, 3), round(parts.trajectory.at(0.0).north, 6)
    (0.05, 0.0)
    """

    name: str
    trajectory: Trajectory
    nominal: NominalModel
    guidance: GuidanceParams
    speed_gains: ChannelGains
    heading_gains: ChannelGains
    period_s: float
    options: dict[str, Any] = field(default_factory=dict)
    scenario: Scenario | None = None

    def new_guidance_state(self) -> GuidanceState:
        """A fresh estimator state for :meth:`references` (keep it in your controller's state)."""
        return GuidanceState()

    def references(self, t: float, y: np.ndarray, state: GuidanceState) -> ChannelReferences:
        """The built-in controllers' guidance at time ``t`` from measurement ``y``.

        Returns the arc-length and heading references the DI and PID controllers fly (with
        the current estimate, crab angle and along/cross-track errors); updates ``state``.
        """
        return guidance_references(t, y, self.trajectory, self.guidance, state, self.period_s)


class _Checked:
    """A user controller with its interface checked, so that a mistake in user code gives one
    clear line naming the class instead of a broadcasting error deep in the loop."""

    def __init__(self, inner, name: str):
        self.inner, self.name = inner, name
        labels = getattr(inner, "output_labels", ())
        units = getattr(inner, "output_units", ())
        for attr in ("initial_state", "update"):
            if not callable(getattr(inner, attr, None)):
                raise ValueError(f"controller {name!r}: {type(inner).__name__} has no method {attr}()")
        labels, units = tuple(labels), tuple(units)
        if len(labels) != len(units) or not all(isinstance(x, str) for x in labels + units):
            raise ValueError(f"controller {name!r}: output_labels and output_units must be "
                             f"string tuples of one length, got {labels!r} and {units!r}")
        self.output_labels, self.output_units = labels, units

    def initial_state(self, t0, y0):
        return self.inner.initial_state(t0, y0)

    def update(self, t, y, state):
        got = self.inner.update(t, y, state)
        if not (isinstance(got, tuple) and len(got) == 3):
            raise ValueError(f"controller {self.name!r}: update() must return (command, state, "
                             f"outputs), got {type(got).__name__}")
        cmd, state, out = got
        cmd = np.asarray(cmd, dtype=float)
        out = np.asarray(out, dtype=float).reshape(-1)
        if cmd.shape != (2,):
            raise ValueError(f"controller {self.name!r}: the command must be (shaft speed "
                             f"[rad/s], rudder angle [rad]), got shape {cmd.shape}")
        if out.shape != (len(self.output_labels),):
            raise ValueError(f"controller {self.name!r}: {len(self.output_labels)} outputs "
                             f"declared, update() returned {out.size}")
        return cmd, state, out


def build_user_controller(parts: ControllerParts, name: str):
    """Load the class ``name`` names and build it from ``parts``
    (:func:`auvtrack.simulation.scenario.controller_parts` of the scenario).

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> from auvtrack.simulation.scenario import controller_parts
    >>> spec = "auvtrack.simulation.loop:OpenLoop"
    >>> build_user_controller(controller_parts(load_scenario("paper"), spec), spec).name
    'auvtrack.simulation.loop:OpenLoop'
    """
    cls = load_controller_class(name)
    try:
        inner = cls(parts)
    except Exception as exc:  # user code: report it in one line, whatever it raised
        raise ValueError(f"controller {name!r}: {cls.__name__}(parts) failed: "
                         f"{type(exc).__name__}: {exc}") from None
    return _Checked(inner, name)
