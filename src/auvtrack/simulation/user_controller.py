"""Your own controller in auvtrack's loop: what it receives and what it must return.

Name it in a scenario, ``controller.name = "my_pkg.ctrl:MyController"`` or
``controller.name = "path/to/file.py:MyController"`` (a relative path is relative to the
scenario file), in ``auvtrack compare --controllers`` (relative to the working directory) or in
a campaign's ``controllers`` list (relative to the campaign file). It flies in the same loop as
the built-in controllers (:func:`auvtrack.simulation.loop.simulate`), with the scenario's
sensors, faults, metrics and figures. Named so, it gets the shared ``[controller.options]``
table and its class name as its key in the results.

Or declare labelled entries, each with its own options (the same class may be listed twice)::

    [controller.plugins.smc-soft]
    class = "sliding_mode_heading.py:SlidingModeHeading"
    options = {k = 1.0, phi = 0.5}

    [controller.plugins.smc-stiff]
    class = "sliding_mode_heading.py:SlidingModeHeading"
    options = {k = 4.0}

and name the labels: ``controller.name = "smc-soft"``, ``auvtrack compare my.toml
--controllers di-pd,smc-soft,smc-stiff --allow-code``, a campaign's ``controllers``. The label
is the controller's key everywhere (tables, metrics.json, results.csv, figures); the resolved
class is kept in metrics.json (``controller_class``, ``controller_options``).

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

``setup()`` (optional, a ``classmethod`` or ``staticmethod``)
    Called once per process, before the class is first built: the place for a one-time
    set-up every run shares (compiling a solver whose coefficients are its parameters, say;
    keep it on the class). A campaign's local workers and Dask workers are processes of their
    own: each calls it once.
``run_statistics(state) -> dict`` (optional)
    Called once at the end of a run with the last state: run-level numbers the controller
    reports (``{"name": number}``; names 1 to 64 characters of ``a-z``, ``0-9`` and ``_``,
    starting with a letter, none a metric auvtrack computes). They go into ``metrics.json``
    beside the run's metrics and into a campaign's rows (``extra_metrics``).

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

from auvtrack.control.nominal import NominalModel, NominalPlant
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
        The controller's key: its label (``[controller.plugins.LABEL]``), or for a plug-in
        named directly (``file.py:Class``) its class name
        (:func:`auvtrack.scenarios.config.controller_keys`).
    trajectory : Trajectory
        The reference: ``trajectory.at(t)`` is the planned north, east [m], path heading [rad],
        arc length [m], speed [m/s], acceleration [m/s^2], yaw rate [rad/s] and yaw
        acceleration [rad/s^2] at time t.
    nominal : NominalModel
        The scenario's nominal model (the true coefficients with ``controller.model_errors``)
        as the DI controllers' two decoupled channels: ``speed_accel``/``invert_speed``,
        ``yaw_accel``/``invert_heading``, ``rudder_limit`` [rad], ``max_shaft_speed`` [rad/s].
    guidance : GuidanceParams
        The outer loop's settings (``controller.guidance``), for :meth:`references`.
    speed_gains, heading_gains : ChannelGains
        The scenario's channel gains (``controller.*_natural_frequency``, ``damping_ratio``).
    period_s : float
        Controller period [s] (``simulation.controller_period_s``).
    options : dict
        Your controller's settings: the ``options`` of its entry
        ``[controller.plugins.LABEL]`` (each label its own), or, for a plug-in named directly
        (``controller.name = "file.py:Class"``), the shared ``[controller.options]`` table.
    scenario : Scenario
        The whole validated scenario, read-only.
    plant : NominalPlant
        The same nominal model as the whole horizontal-plane plant, for a predictive
        controller: ``plant.derivative(x, cmd, current_ned)`` is the right-hand side of the
        plant's own equations (sway, the sway-yaw coupling, the shaft's and the rudder's lags
        and the rudder's rate limit) on ``plant.vehicle``, the scenario's vehicle with the
        declared model errors (:class:`~auvtrack.control.nominal.NominalPlant`).

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> from auvtrack.simulation.scenario import controller_parts
    >>> parts = controller_parts(load_scenario("paper"))
    >>> round(parts.period_s, 3), round(parts.trajectory.at(0.0).north, 6)
    (0.05, 0.0)
    >>> times, rows = parts.plan(10.0, 3.0, 0.5)  # the reference over a 3 s horizon
    >>> times.shape, rows.shape
    ((7,), (7, 8))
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
    plant: NominalPlant | None = None

    def plan(self, t: float, horizon_s: float, step_s: float) -> tuple[np.ndarray, np.ndarray]:
        """The reference over a horizon: the times ``t, t + step_s, ..., t + horizon_s`` [s]
        and the planned motion at each (rows of ``guidance.trajectory.TRAJ``: north, east [m],
        path heading [rad], arc length [m], speed [m/s], acceleration [m/s^2], yaw rate
        [rad/s], yaw acceleration [rad/s^2]); past the plan's end the end is held."""
        for name, v in (("horizon_s", horizon_s), ("step_s", step_s)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        n = int(math.floor(horizon_s / step_s + 1e-9))
        times = float(t) + step_s * np.arange(n + 1)
        return times, self.trajectory.sample(times)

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


_STAT_NAME = re.compile(r"[a-z][a-z0-9_]{0,63}")


class _Checked:
    """A user controller with its interface checked, so that a mistake in user code gives one
    clear line naming the class instead of a broadcasting error deep in the loop, and with a
    wall-clock budget per run (``controller.plugin_timeout_s``).

    Every call into user code is timed from the run's ``initial_state``: past the budget, the
    run stops with :class:`~auvtrack.control.user.PluginError`. In the main thread of a process
    (the command line, the local executor's workers) :func:`flight` also arms a ``SIGALRM``
    timer, so a call that never returns (a sleep, an endless loop) is interrupted; elsewhere
    (a Dask worker thread) the budget is checked when each call returns."""

    def __init__(self, inner, name: str, budget_s: float = DEFAULT_PLUGIN_TIMEOUT_S,
                 key: str | None = None):
        self.inner, self.name = inner, name if key is None else key
        self.label = name.rsplit("/", 1)[-1] if key is None else key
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
        self._state, self._t = None, 0.0  # the run's last state, for run_statistics()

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
        self._state = self._call("initial_state()", t0, self.inner.initial_state, t0, y0)
        self._t = t0
        return self._state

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
        self._state, self._t = state, t
        return cmd, state, out

    def run_statistics(self, taken: set | frozenset = frozenset()) -> dict[str, float]:
        """The run-level numbers the controller reports for the run just flown (its optional
        ``run_statistics(state)``, called with the last state), checked: one
        :class:`~auvtrack.control.user.PluginError` line for a malformed answer or a name in
        ``taken`` (the run's own metrics). ``{}`` for a controller without the method."""
        fn = getattr(self.inner, "run_statistics", None)
        if not callable(fn):
            return {}
        got = self._call("run_statistics()", self._t, fn, self._state)
        if not isinstance(got, dict):
            raise PluginError(f"controller {self.label!r}: run_statistics() must return a dict "
                              f"of numbers, got {type(got).__name__}", self._t)
        out = {}
        for key, value in got.items():
            if not (isinstance(key, str) and _STAT_NAME.fullmatch(key)):
                raise PluginError(f"controller {self.label!r}: run_statistics() key {key!r}: "
                                  "expected 1 to 64 characters of a-z, 0-9 and _, starting "
                                  "with a letter", self._t)
            if key in taken:
                raise PluginError(f"controller {self.label!r}: run_statistics() key {key!r} is "
                                  "a metric auvtrack computes; name it otherwise", self._t)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer,
                                                                 np.floating)):
                raise PluginError(f"controller {self.label!r}: run_statistics()[{key!r}] must "
                                  f"be a number, got {type(value).__name__}", self._t)
            out[key] = int(value) if isinstance(value, (int, np.integer)) else float(value)
        return out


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


#: the classes whose ``setup()`` has run in this process
_SET_UP: set[type] = set()


def build_user_controller(parts: ControllerParts, name: str, key: str | None = None):
    """Load the class ``name`` names and build it from ``parts``
    (:func:`auvtrack.simulation.scenario.controller_parts` of the scenario); ``key``: its name
    in the results and in messages (a label, default ``name``).

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> from auvtrack.simulation.scenario import controller_parts
    >>> spec = "auvtrack.simulation.loop:OpenLoop"
    >>> build_user_controller(controller_parts(load_scenario("paper"), spec), spec).name
    'auvtrack.simulation.loop:OpenLoop'
    >>> build_user_controller(controller_parts(load_scenario("paper"), "open"), spec, "open").name
    'open'
    """
    cls = load_controller_class(name)
    who = repr(name) if key in (None, name) else f"{key!r} ({name})"
    setup = getattr(cls, "setup", None)
    if callable(setup) and cls not in _SET_UP:  # once per class and process
        try:
            setup()
        except Exception as exc:  # user code: one line
            raise ValueError(f"controller {who}: {cls.__name__}.setup() failed: "
                             f"{type(exc).__name__}: {exc}") from None
        _SET_UP.add(cls)
    try:
        inner = cls(parts)
    except Exception as exc:  # user code: report it in one line, whatever it raised
        raise ValueError(f"controller {who}: {cls.__name__}(parts) failed: "
                         f"{type(exc).__name__}: {exc}") from None
    sc = parts.scenario
    budget = getattr(sc.controller, "plugin_timeout_s", None) if sc is not None else None
    return _Checked(inner, name, DEFAULT_PLUGIN_TIMEOUT_S if budget is None else budget, key)
