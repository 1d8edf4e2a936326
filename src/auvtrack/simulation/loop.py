"""The closed loop: the one place that owns state, time and logging.

Timing (fixed and documented): the controller is a zero-order hold at its own period T_c. At
each sample t_k = k T_c the sensors measure the plant, the controller computes a command, and the
plant is integrated with ``substeps`` fixed RK4 steps to t_{k+1} with the command held; current
and waves are evaluated at every RK4 stage.  Logs are preallocated, one row per sample.
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from auvtrack.simulation.integrators import rk4_step
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.result import SimulationResult
from auvtrack.simulation.sensors import MEASUREMENT_LABELS, MEASUREMENT_UNITS, SensorParams, measure
from auvtrack.vehicles.remus100 import INPUT_LABELS, INPUT_UNITS, STATE_LABELS, STATE_UNITS


class Controller(Protocol):
    """What the loop needs of a controller: an explicit state and one update per sample.

    ``y`` is the measurement (``auvtrack.simulation.sensors.MEASUREMENT_LABELS`` order), the
    command is (shaft-speed command [rad/s], rudder-angle command [rad]), and the outputs are
    logged under ``output_labels`` with ``output_units``. The loop owns the state: ``update``
    returns the new one and must not mutate the controller. Your own controllers follow this
    protocol and are built from ``auvtrack.simulation.user_controller.ControllerParts``.

    Examples
    --------
    >>> isinstance(OpenLoop(lambda t: (0.0, 0.0)).output_labels, tuple)
    True
    """

    output_labels: tuple[str, ...]
    output_units: tuple[str, ...]

    def initial_state(self, t0: float, y0: np.ndarray) -> Any: ...

    def update(self, t: float, y: np.ndarray, state: Any) -> tuple[np.ndarray, Any, np.ndarray]:
        """Return (command (2,), new state, outputs (len(output_labels),))."""
        ...


class OpenLoop:
    """A controller that plays a command schedule ``command(t) -> (shaft, rudder)``."""

    output_labels: tuple[str, ...] = ()
    output_units: tuple[str, ...] = ()

    def __init__(self, command):
        self.command = command

    def initial_state(self, t0, y0):
        return None

    def update(self, t, y, state):
        return np.asarray(self.command(t), dtype=float), None, np.empty(0)


def check_timing(duration_s: float, controller_period_s: float, substeps: int) -> int:
    """Validate the timing and return the number of controller samples."""
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"duration_s must be a finite number > 0, got {duration_s!r}")
    if not (isinstance(controller_period_s, (int, float)) and math.isfinite(controller_period_s)
            and controller_period_s > 0):
        raise ValueError(f"controller_period_s must be > 0, got {controller_period_s!r}")
    if not isinstance(substeps, int) or isinstance(substeps, bool) or substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps!r}")
    n = round(duration_s / controller_period_s)
    if n < 1:
        raise ValueError(f"duration_s={duration_s} is shorter than one controller period "
                         f"{controller_period_s}")
    return n


def simulate(plant: Plant, controller: Controller, x0: np.ndarray, duration_s: float,
             controller_period_s: float = 0.05, substeps: int = 2,
             sensors: SensorParams | None = None, rng: np.random.Generator | None = None,
             divergence_bound_m: float | None = None, reference=None,
             config: dict | None = None, seed: int | None = None,
             hooks: Any = None) -> SimulationResult:
    """Run the closed loop and return the labelled logs.

    Parameters
    ----------
    plant : Plant
    controller : Controller
    x0 : ndarray (8,)
        Initial plant state (see ``auvtrack.vehicles.STATE_LABELS``).
    duration_s, controller_period_s : float
        Simulated time and controller period [s]; the plant step is controller_period_s/substeps.
    sensors : SensorParams, optional
        Noise and bias; noiseless by default.
    rng : numpy.random.Generator, optional
        The run's generator (sensor noise). Required if the sensors are noisy.
    divergence_bound_m : float, optional
        With ``reference(t) -> (x_n, y_e)``, end the run as ``"diverged"`` when the position
        error exceeds this bound.
    hooks : object, optional
        Fault injection with ``measurement(t, y)``, ``command(t, cmd, x)`` methods.

    Returns
    -------
    SimulationResult
        Signals: plant state, commands, measurements (prefixed ``meas_``) and controller outputs.
        A run that meets a NaN/inf or diverges keeps every sample up to that point, with
        ``status`` and ``message`` saying which signal and when.

    Examples
    --------
    >>> import numpy as np
    >>> from auvtrack.vehicles import Remus100Params
    >>> res = simulate(Plant(Remus100Params()), OpenLoop(lambda t: (150.0, 0.0)), np.zeros(8), 1.0)
    >>> float(res.time[-1]), res.status
    (1.0, 'ok')
    """
    n, sensors, std, bias, x = check_run_inputs(duration_s, controller_period_s, substeps, x0,
                                                sensors, rng)
    n_out = len(controller.output_labels)
    n_x, n_u, n_y = len(STATE_LABELS), len(INPUT_LABELS), len(MEASUREMENT_LABELS)
    width = n_x + n_u + n_y + n_out
    log = np.full((n + 1, width), np.nan)
    time = np.arange(n + 1) * controller_period_s
    h = controller_period_s / substeps
    f = plant.derivative
    status, message = "ok", ""
    y = measure(0.0, x, plant.current_ned(0.0), sensors, rng, std, bias)
    if hooks is not None:
        y = hooks.measurement(0.0, y)
    cstate = controller.initial_state(0.0, y)
    last = n
    for k in range(n + 1):
        t = time[k]
        if k > 0:
            y = measure(t, x, plant.current_ned(t), sensors, rng, std, bias)
            if hooks is not None:
                y = hooks.measurement(t, y)
        cmd, cstate, out = controller.update(t, y, cstate)
        if hooks is not None:
            cmd = hooks.command(t, cmd, x)
        row = log[k]
        row[:n_x] = x
        row[n_x:n_x + n_u] = cmd
        row[n_x + n_u:n_x + n_u + n_y] = y
        row[n_x + n_u + n_y:] = out
        bad = _first_nonfinite(row, x, cmd, y, out, controller.output_labels)
        if bad:
            status, message, last = "nonfinite", f"non-finite {bad} at t = {t:.3f} s", k
            break
        if divergence_bound_m is not None and reference is not None:
            xr, yr = reference(t)
            err = math.hypot(x[0] - xr, x[1] - yr)
            if err > divergence_bound_m:
                status = "diverged"
                message = divergence_message(err, divergence_bound_m, t)
                last = k
                break
        if k == n:
            break
        for i in range(substeps):
            x = rk4_step(f, t + i * h, x, cmd, h)
    weights = None
    if hasattr(cstate, "w_s") and hasattr(cstate, "w_psi"):
        weights = {"speed": cstate.w_s, "heading": cstate.w_psi}
    return make_result(time, log, last, controller, config, controller_period_s, substeps,
                       duration_s, seed, status, message, "python", final_weights=weights)


def check_run_inputs(duration_s, controller_period_s, substeps, x0, sensors, rng):
    """The checks both engines make at the edge: (samples n, sensors, noise std, bias, x0 copy)."""
    n = check_timing(duration_s, controller_period_s, substeps)
    sensors = sensors if sensors is not None else SensorParams()
    std, bias = sensors.vectors()
    if np.any(std > 0) and rng is None:
        raise ValueError("rng is required when sensor noise is set")
    x = np.array(x0, dtype=float)
    if x.shape != (len(STATE_LABELS),):
        raise ValueError(f"x0 must have shape ({len(STATE_LABELS)},), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be finite, got {x}")
    return n, sensors, std, bias, x


def divergence_message(err: float, bound: float, t: float) -> str:
    return f"position error {err:.2f} m exceeds the divergence bound {bound} m at t = {t:.3f} s"


def make_result(time, log, last: int, controller, config, controller_period_s: float,
                substeps: int, duration_s: float, seed, status: str, message: str,
                engine: str = "python", final_weights: dict | None = None) -> SimulationResult:
    """The labelled result of a loop's log up to sample ``last`` (shared by both engines);
    ``engine`` names the loop that ran (``"python"`` or ``"compiled"``), ``final_weights`` the
    DI controller's element weights W at the end, per channel."""
    labels = (STATE_LABELS + INPUT_LABELS + tuple("meas_" + s for s in MEASUREMENT_LABELS)
              + tuple(controller.output_labels))
    units = (STATE_UNITS + INPUT_UNITS + MEASUREMENT_UNITS + tuple(controller.output_units))
    cfg = dict(config or {})
    cfg.setdefault("controller_period_s", controller_period_s)
    cfg.setdefault("substeps", substeps)
    cfg.setdefault("duration_s", duration_s)
    return SimulationResult(time=time[:last + 1], data=log[:last + 1], labels=labels,
                            units=units, config=cfg, seed=seed, status=status, message=message,
                            engine=engine, final_weights=final_weights)


def _first_nonfinite(row, x, cmd, y, out, out_labels) -> str:
    if np.all(np.isfinite(row)):
        return ""
    # measurement before command: a NaN measured spreads to the command in the same sample, and
    # the message should name where it entered (issue 7)
    for name, arr, labels in (("state", x, STATE_LABELS), ("measurement", y, MEASUREMENT_LABELS),
                              ("command", cmd, INPUT_LABELS),
                              ("controller output", out, out_labels)):
        bad = ~np.isfinite(np.asarray(arr, dtype=float))
        if np.any(bad):
            return f"{name} {labels[int(np.argmax(bad))]!r}"
    return "value"
