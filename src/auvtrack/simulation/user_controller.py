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
object serves a whole comparison). An output label heads a column of ``timeseries.csv``: 1 to 64
characters, no commas, quotes, brackets or control characters, none of the loop's own signal
names, no two alike.

A controller is code: a scenario or campaign file (or a results folder) that names one is flown
by the command line only with ``--allow-code``, or when you name the controller on the command
line yourself (``docs/trust.md``). If ``initial_state``/``update`` raises, returns something
malformed, or the run takes more than ``controller.plugin_timeout_s`` seconds of wall-clock time
(default 600), the run stops there with status ``"failed"`` and a one-line message naming the
controller and the simulated time; the samples before it are kept, and the other controllers of
a comparison fly on.
"""

from __future__ import annotations

import math
import re
import signal
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvtrack.control.nominal import NominalModel
from auvtrack.control.reference_model import ChannelGains
from auvtrack.control.user import PluginError, load_controller_class
from auvtrack.guidance.outer_loop import (
    ChannelReferences,
    GuidanceParams,
    GuidanceState,
    guidance_references,
)
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.scenarios.config import Scenario
from auvtrack.vehicles.measurements import MEASUREMENT_LABELS
from auvtrack.vehicles.remus100 import INPUT_LABELS, STATE_LABELS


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


#: characters a controller's output label or unit may not hold: they would break the
#: ``label [unit]`` header of timeseries.csv (or print as terminal control sequences)
_BAD_LABEL = re.compile(r'[,"\[\]\x00-\x1f\x7f-\x9f]')
#: the loop's own signals: a controller output by one of these names would repeat a column
_LOOP_LABELS = frozenset(("time",) + STATE_LABELS + INPUT_LABELS
                         + tuple("meas_" + s for s in MEASUREMENT_LABELS))
#: wall-clock budget of one user-controller run when the scenario sets none [s]
DEFAULT_PLUGIN_TIMEOUT_S = 600.0


class _Timeout(BaseException):
    """Raised into user code by the watchdog's alarm; a BaseException, so that the plug-in's
    own ``except Exception`` does not swallow it."""


def _check_labels(name: str, labels: tuple, units: tuple) -> None:
    if len(labels) != len(units) or not all(isinstance(x, str) for x in labels + units):
        raise ValueError(f"controller {name!r}: output_labels and output_units must be "
                         f"string tuples of one length, got {labels!r} and {units!r}")
    for lab in labels:
        if not lab.strip() or lab != lab.strip() or _BAD_LABEL.search(lab) or len(lab) > 64:
            raise ValueError(f"controller {name!r}: output label {lab!r} must be 1 to 64 "
                             "characters without commas, quotes, brackets, control characters "
                             "or surrounding spaces (it heads a column of timeseries.csv)")
        if lab in _LOOP_LABELS:
            raise ValueError(f"controller {name!r}: output label {lab!r} is a signal the loop "
                             "logs itself; choose another name")
    for unit in units:
        if _BAD_LABEL.search(unit) or len(unit) > 32:
            raise ValueError(f"controller {name!r}: output unit {unit!r} must be at most 32 "
                             "characters without commas, quotes, brackets or control characters")
    if len(set(labels)) != len(labels):
        raise ValueError(f"controller {name!r}: output_labels repeat a name: {labels!r}")


class _Checked:
    """A user controller with its interface checked, so that a mistake in user code gives one
    clear line naming the class instead of a broadcasting error deep in the loop, and with a
    wall-clock budget per run (``controller.plugin_timeout_s``).

    Every call into user code is timed from the run's ``initial_state``: past the budget, the
    run stops with :class:`~auvtrack.control.user.PluginError`. In the main thread of a process
    (the command line, the local executor's workers) :func:`flight` also arms a ``SIGALRM``
    timer, so a call that never returns (a sleep, an endless loop) is interrupted; elsewhere
    (a Dask worker thread) the budget is checked when each call returns."""

    def __init__(self, inner, name: str, budget_s: float = DEFAULT_PLUGIN_TIMEOUT_S):
        self.inner, self.name = inner, name
        self.label = name.rsplit("/", 1)[-1]
        self.budget_s = float(budget_s)
        labels = getattr(inner, "output_labels", ())
        units = getattr(inner, "output_units", ())
        for attr in ("initial_state", "update"):
            if not callable(getattr(inner, attr, None)):
                raise ValueError(f"controller {name!r}: {type(inner).__name__} has no method {attr}()")
        try:
            labels, units = tuple(labels), tuple(units)
        except TypeError:
            raise ValueError(f"controller {name!r}: output_labels and output_units must be "
                             f"string tuples, got {labels!r} and {units!r}") from None
        _check_labels(name, labels, units)
        self.output_labels, self.output_units = labels, units
        self._deadline = math.inf
        self._in_call = False
        self._expired = False

    # -- the budget --------------------------------------------------------------------------
    def _timeout(self, t: float) -> PluginError:
        return PluginError(f"controller {self.label!r}: over its wall-clock budget "
                           f"controller.plugin_timeout_s = {self.budget_s:g} s at t = {t:.3f} s "
                           "of the run", t)

    def _on_alarm(self, signum, frame):
        if self._in_call:
            raise _Timeout
        self._expired = True  # between calls: the next call stops the run

    def _call(self, what: str, t: float, fn, *args):
        if self._expired or time.monotonic() > self._deadline:
            raise self._timeout(t)
        self._in_call = True
        try:
            got = fn(*args)
        except _Timeout:
            raise self._timeout(t) from None
        except Exception as exc:  # user code: one line, whatever it raised
            raise PluginError(f"controller {self.label!r}: {what} raised "
                              f"{type(exc).__name__}: {exc} at t = {t:.3f} s", t) from None
        finally:
            self._in_call = False
        if time.monotonic() > self._deadline:  # a slow call, or no alarm in this thread
            raise self._timeout(t)
        return got

    # -- the protocol ------------------------------------------------------------------------
    def initial_state(self, t0, y0):
        self._deadline = time.monotonic() + self.budget_s  # the run's clock starts here
        self._expired = False
        return self._call("initial_state()", t0, self.inner.initial_state, t0, y0)

    def update(self, t, y, state):
        got = self._call("update()", t, self.inner.update, t, y, state)
        if not (isinstance(got, tuple) and len(got) == 3):
            raise PluginError(f"controller {self.name!r}: update() must return (command, state, "
                              f"outputs), got {type(got).__name__}", t)
        cmd, state, out = got
        try:
            cmd = np.asarray(cmd, dtype=float)
            out = np.asarray(out, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise PluginError(f"controller {self.name!r}: update() must return numbers, got "
                              f"{' '.join(str(exc).split())} at t = {t:.3f} s", t) from None
        if cmd.shape != (2,):
            raise PluginError(f"controller {self.name!r}: the command must be (shaft speed "
                              f"[rad/s], rudder angle [rad]), got shape {cmd.shape}", t)
        if out.shape != (len(self.output_labels),):
            raise PluginError(f"controller {self.name!r}: {len(self.output_labels)} outputs "
                              f"declared, update() returned {out.size}", t)
        return cmd, state, out


@contextmanager
def flight(ctrl):
    """The run of ``ctrl`` under its watchdog: for a user controller in the main thread, a
    ``SIGALRM`` timer for its budget (``controller.plugin_timeout_s``) that interrupts a call
    which never returns; any other controller, or another thread, runs unchanged (the budget is
    then checked as each call returns). The previous ``SIGALRM`` handler and timer are restored.

    Examples
    --------
    >>> from auvtrack.simulation.loop import OpenLoop
    >>> with flight(OpenLoop(lambda t: (0.0, 0.0))):
    ...     pass
    """
    if not (isinstance(ctrl, _Checked) and hasattr(signal, "setitimer")
            and threading.current_thread() is threading.main_thread()):
        yield
        return
    start = time.monotonic()
    old_handler = signal.signal(signal.SIGALRM, ctrl._on_alarm)
    old_timer = (0.0, 0.0)
    try:
        # again every second after the budget: a plug-in that swallows the first is stopped
        old_timer = signal.setitimer(signal.ITIMER_REAL, ctrl.budget_s, 1.0)
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old_handler if old_handler is not None else signal.SIG_DFL)
        if old_timer[0] > 0:  # someone else's alarm (a test timeout): left as it would be
            left = old_timer[0] - (time.monotonic() - start)
            signal.setitimer(signal.ITIMER_REAL, max(left, 1e-3), old_timer[1])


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
    sc = parts.scenario
    budget = getattr(sc.controller, "plugin_timeout_s", None) if sc is not None else None
    return _Checked(inner, name, DEFAULT_PLUGIN_TIMEOUT_S if budget is None else budget)
