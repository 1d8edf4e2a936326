"""The closed loop: the one place that owns state, time and logging.

Timing (fixed and documented): the controller is a zero-order hold at its own period T_c. At
each sample t_k = k T_c the sensors measure the plant, the controller computes a command, and the
plant is integrated with ``substeps`` fixed RK4 steps to t_{k+1} with the command held; current
and waves are evaluated at every RK4 stage.  Logs are preallocated, one row per sample.

One implementation, two drivers. Every block's numerics are kernels of its own module; a
built-in controller (one with a ``record``, :class:`~auvtrack.control.controllers.DIController`
or :class:`~auvtrack.control.controllers.PIDController`) runs the whole loop in one compiled
function (:func:`closed_loop`). A controller written in Python (a user's, the ideal
compensator) is called from a Python loop that measures, injects faults and steps the plant
with the same kernels (``engine`` ``"python"``); so does a plant with a Python ``extra_load``.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple, Protocol

import numpy as np

from auvtrack._jit import engine_name, jit, overload_by_type, record_class
from auvtrack._layout import field_slice, layout, units
from auvtrack.control.controllers import (
    ControllerRecord,
    controller_update,
    make_controller_scratch,
    make_controller_state,
)
from auvtrack.control.depth import (
    DEPTH_OUT,
    DEPTH_OUT_LABELS,
    DEPTH_OUT_UNITS,
    DEPTH_STATE,
    DepthAutopilot,
    depth_record,
    depth_update,
)
from auvtrack.control.user import PluginError
from auvtrack.environment.current import CURRENT, current_kernel, depth_factor
from auvtrack.guidance.paths import COMPLETION_TOLERANCE_M, projection_table, track_kernel
from auvtrack.guidance.trajectory import TRAJ, Trajectory
from auvtrack.simulation.faults import NO_FAULT_ROWS, FaultHooks, command_faults, measurement_faults
from auvtrack.simulation.integrators import rk4_step
from auvtrack.simulation.plant import (
    Plant,
    Plant6,
    Plant6Record,
    Plant6Stepper,
    PlantStepper,
    make_plant6_scratch,
    make_plant_scratch,
    plant6_steps,
    plant_steps,
)
from auvtrack.simulation.result import SimulationResult
from auvtrack.simulation.sensors import (
    MEAS,
    MEASUREMENT6_LABELS,
    MEASUREMENT_LABELS,
    MEASUREMENT_UNITS,
    N_MEAS,
    SensorParams,
    measure6_kernel,
    measure_kernel,
)
from auvtrack.vehicles.measurements import MEASUREMENT6_UNITS
from auvtrack.vehicles.remus100 import (
    INPUT,
    INPUT_LABELS,
    INPUT_UNITS,
    N_INPUT,
    N_STATE,
    STATE,
    STATE_LABELS,
    STATE_UNITS,
)
from auvtrack.vehicles.sixdof import INPUT as INPUT6
from auvtrack.vehicles.sixdof import N_INPUT as N_INPUT6
from auvtrack.vehicles.sixdof import N_STATE as N_STATE6
from auvtrack.vehicles.sixdof import STATE as STATE6

# a log row: the plant state, the command and the measurement (prefixed meas_), then the
# controller's outputs (from column N_LOG on)
LOG = layout("LogColumns", STATE._fields + INPUT._fields + tuple("meas_" + m for m in MEAS._fields),
             units=STATE_UNITS + INPUT_UNITS + MEASUREMENT_UNITS)
N_LOG = len(LOG)
LOG_STATE = field_slice(LOG, "x_n", "rudder_angle")
LOG_INPUT = field_slice(LOG, "shaft_speed_cmd", "rudder_angle_cmd")
LOG_MEAS = field_slice(LOG, "meas_x_n", "meas_rudder_angle")
# the reference positions of the divergence check, one row per sample
REF_POSITION = layout("ReferencePosition", "north east", units="m m")
# a 6-DOF plant's log row: its state, command and measurement, then the controller's outputs
# and the depth autopilot's (DEPTH_OUT); the horizontal signals keep their names
LOG6 = layout("LogColumns6", STATE6._fields + INPUT6._fields
              + tuple("meas_" + m for m in MEASUREMENT6_LABELS),
              units=units(STATE6) + units(INPUT6) + MEASUREMENT6_UNITS)
# the loop reads the position of either plant's state at the same slots, and the horizontal
# controllers write the first slots of either command
assert (STATE6.x_n, STATE6.y_e) == (STATE.x_n, STATE.y_e)
assert INPUT6._fields[:N_INPUT] == INPUT._fields
# the end of a run (closed_loop's status codes)
STATUS = ("ok", "nonfinite", "diverged", "broached")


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


def run_draws(n: int, period: float, std: np.ndarray, rng, hooks, n_meas: int = N_MEAS):
    """The run's random draws, made before the loop in the loop's order: (noisy, the sensor
    noise rows (``MEAS``, one ``standard_normal(N_MEAS)`` per sample; ``n_meas`` of a 6-DOF
    plant's ``MEAS6``), the fault rows, the noise bursts' draws (sample by sample, fault by
    fault)). ``hooks`` a FaultHooks, other hooks or None."""
    noisy = bool(rng is not None and np.any(std > 0))
    noise = np.zeros((1, n_meas))
    if noisy:
        noise = np.empty((n + 1, n_meas))
        for k in range(n + 1):  # one call per sample, in order
            noise[k] = rng.standard_normal(n_meas)
    faults, fnoise = NO_FAULT_ROWS, np.zeros(1)
    if isinstance(hooks, FaultHooks):
        faults = hooks.rows
        fnoise = np.array([v for k in range(n + 1) for v in hooks.draws(k * period)] + [0.0])
    return noisy, noise, faults, fnoise


@jit
def sense(t, x, current, bias, std, noisy, noise_row, faults, fstate, fnoise, ptr, cur, y):
    """One sample's measurement into ``y`` (``MEAS``): the current record at ``t`` (``cur``
    scratch, ``CURRENT``), the sensors, then the measurement faults; returns the faults' new
    draw pointer."""
    current_kernel(t, current, cur)
    measure_kernel(x, cur[CURRENT.north], cur[CURRENT.east], bias, std, noisy, noise_row, y)
    if faults.shape[0] > 0:
        ptr = measurement_faults(t, y, faults, fstate, fnoise, ptr)
    return ptr


class PathEnd(NamedTuple):
    """Path following's end (:func:`path_end`): the run ends ``settle`` samples after the
    projection of the true position onto the path first reaches ``end_s`` [m] (the path's
    length less ``COMPLETION_TOLERANCE_M``), found sample by sample as the metrics find it
    (:func:`~auvtrack.guidance.paths.track_kernel` on the table of
    :func:`~auvtrack.guidance.paths.projection_table`, a window of ``back``/``ahead`` [m]
    around the previous sample's arc length); a run that has not by its last sample (the time
    limit) ends ``"incomplete"``. ``active`` False: tracking, no such end."""

    active: bool
    s_tab: np.ndarray
    n_tab: np.ndarray
    e_tab: np.ndarray
    ds: float
    back: float
    ahead: float
    end_s: float
    settle: int


NO_PATH_END = PathEnd(active=False, s_tab=np.zeros(2), n_tab=np.zeros(2), e_tab=np.zeros(2),
                      ds=1.0, back=2.0, ahead=5.0, end_s=0.0, settle=0)
#: the scratch of :func:`path_progress`: the position, its projection's arc length and the
#: cross-track error, each a one-sample array for ``track_kernel``
PROGRESS = layout("PathProgress", "north east s cross", units="m m m m")


def path_end(traj: Trajectory, settle_s: float, period: float) -> PathEnd:
    """The :class:`PathEnd` of following ``traj``'s path: its end reached, ``settle_s`` [s]
    more at controller period ``period`` [s].

    Examples
    --------
    >>> from auvtrack.guidance.paths import LinePath
    >>> pe = path_end(Trajectory.along(LinePath((0.0, 0.0), 0.0, 20.0), 1.0, 0.5), 1.0, 0.05)
    >>> pe.active, round(pe.end_s, 9), pe.settle
    (True, 19.9, 20)
    """
    total = float(traj.profile.length)
    s_tab, n_tab, e_tab, ds = projection_table(traj.path, total)
    return PathEnd(active=True, s_tab=s_tab, n_tab=n_tab, e_tab=e_tab, ds=ds, back=2.0,
                   ahead=5.0, end_s=total - COMPLETION_TOLERANCE_M,
                   settle=int(round(settle_s / period)))


@jit
def path_progress(pe, x, s_prev, buf):
    """The arc length of the true position's projection onto the path (``buf`` scratch in the
    ``PROGRESS`` layout); returns it, ``buf[PROGRESS.cross]`` the signed cross-track error
    [m]."""
    buf[PROGRESS.north] = x[STATE.x_n]
    buf[PROGRESS.east] = x[STATE.y_e]
    track_kernel(pe.s_tab, pe.n_tab, pe.e_tab, pe.ds,
                 buf[PROGRESS.north:PROGRESS.north + 1], buf[PROGRESS.east:PROGRESS.east + 1],
                 s_prev, pe.back, pe.ahead, buf[PROGRESS.s:PROGRESS.s + 1],
                 buf[PROGRESS.cross:PROGRESS.cross + 1])
    return buf[PROGRESS.s]


@jit
def sense6(t, x, p, bias, std, noisy, noise_row, faults, fstate, fnoise, ptr, cur, y):
    """:func:`sense` of a 6-DOF plant record ``p`` (:class:`Plant6Record`) into ``y``
    (``MEAS6``): the current at the vehicle's depth, the sensors, the measurement faults."""
    current_kernel(t, p.current, cur)
    f = depth_factor(x[STATE6.z_d], p.ref_depth, p.seabed, p.profile_exponent)
    measure6_kernel(x, f * cur[CURRENT.north], f * cur[CURRENT.east], bias, std, noisy,
                    noise_row, y)
    if faults.shape[0] > 0:
        ptr = measurement_faults(t, y, faults, fstate, fnoise, ptr)
    return ptr


def sense_plant(t, x, p, bias, std, noisy, noise_row, faults, fstate, fnoise, ptr, cur, y):
    """:func:`sense` (plant record ``p`` a :class:`PlantRecord`) or :func:`sense6` (a
    :class:`Plant6Record`), chosen by the record's type (in compiled code too)."""
    if isinstance(p, Plant6Record):
        return sense6(t, x, p, bias, std, noisy, noise_row, faults, fstate, fnoise, ptr, cur, y)
    return sense(t, x, p.current, bias, std, noisy, noise_row, faults, fstate, fnoise, ptr, cur,
                 y)


@overload_by_type(sense_plant, inline=True)
def _sense_plant(t, x, p, bias, std, noisy, noise_row, faults, fstate, fnoise, ptr, cur, y):
    if record_class(p) is Plant6Record:
        return (lambda t, x, p, bias, std, noisy, noise_row, faults, fstate, fnoise, ptr, cur, y:
                sense6(t, x, p, bias, std, noisy, noise_row, faults, fstate, fnoise, ptr, cur, y))
    return (lambda t, x, p, bias, std, noisy, noise_row, faults, fstate, fnoise, ptr, cur, y:
            sense(t, x, p.current, bias, std, noisy, noise_row, faults, fstate, fnoise, ptr, cur,
                  y))


def steps_plant(t, x, cmd, h, substeps, p, ps):
    """:func:`~auvtrack.simulation.plant.plant_steps` or ``plant6_steps`` by the plant
    record's type (in compiled code too)."""
    if isinstance(p, Plant6Record):
        plant6_steps(t, x, cmd, h, substeps, p, ps)
    else:
        plant_steps(t, x, cmd, h, substeps, p, ps)


@overload_by_type(steps_plant, inline=True)
def _steps_plant(t, x, cmd, h, substeps, p, ps):
    if record_class(p) is Plant6Record:
        return lambda t, x, cmd, h, substeps, p, ps: plant6_steps(t, x, cmd, h, substeps, p, ps)
    return lambda t, x, cmd, h, substeps, p, ps: plant_steps(t, x, cmd, h, substeps, p, ps)


def broached(x, p):
    """Whether the vehicle of state ``x`` has broached (a 6-DOF plant record ``p``: the depth
    is above ``p.broach_depth``; a horizontal plant holds its depth: never)."""
    if isinstance(p, Plant6Record):
        return x[STATE6.z_d] < p.broach_depth
    return False


@overload_by_type(broached, inline=True)
def _broached(x, p):
    if record_class(p) is Plant6Record:
        return lambda x, p: x[STATE6.z_d] < p.broach_depth
    return lambda x, p: False


@jit
def delay_command(cmd, pending):
    """The computation delay: ``cmd`` (just computed) and ``pending`` (computed a period ago)
    swapped in place, so ``cmd`` is what the actuators get now and ``pending`` what they get
    next.

    Examples
    --------
    >>> cmd, pending = np.array([1.0, 2.0]), np.array([3.0, 4.0])
    >>> delay_command(cmd, pending)
    >>> cmd.tolist(), pending.tolist()
    ([3.0, 4.0], [1.0, 2.0])
    """
    for q in range(cmd.shape[0]):
        now = pending[q]
        pending[q] = cmd[q]
        cmd[q] = now


def hold_indices(six: bool) -> np.ndarray:
    """The state index of each command slot's actuator (``INPUT`` order), of a 3-DOF or a 6-DOF
    plant: the commands that hold the actuators where they are, the computation delay's first
    command."""
    if six:
        return np.array([STATE6.shaft_speed, STATE6.rudder_angle, STATE6.stern_plane_angle],
                        dtype=np.int64)
    return np.array([STATE.shaft_speed, STATE.rudder_angle], dtype=np.int64)


NO_HOLD = np.zeros(0, dtype=np.int64)


@jit
def closed_loop(n, period, substeps, x0, p, ps, bias, std, noisy, noise, faults, fnoise, c, st,
                sc, div_mode, div_bound, div_ref, log, pe, n_cmd, d, ds, hold):
    """The whole loop compiled: ``n`` + 1 samples of sensors, faults, controller record ``c``
    (:func:`~auvtrack.control.controllers.controller_update`) and the plant record ``p``
    (:func:`~auvtrack.simulation.plant.plant_steps`, scratch ``ps``), one ``log`` row
    (``LOG``, then the controller's outputs) per sample.

    ``noise`` (n + 1, ``MEAS``) the sensor draws (if ``noisy``), ``faults`` / ``fnoise`` the
    fault rows and the noise bursts' draws (``faults.measurement_faults``); the controller
    state ``st`` (a ``ControllerState``) is updated in place, ``sc`` its scratch.
    ``div_mode``: 0 none, 1 the reference positions ``div_ref`` (n + 1, ``REF_POSITION``),
    2 the distance from the path (path following). ``pe``: the :class:`PathEnd` of path
    following (``NO_PATH_END`` when tracking).
    The plant is a horizontal (``PlantRecord``) or a 6-DOF one (``Plant6Record``): the state
    ``x0``, the measurement (``bias``'s length) and the command (``n_cmd`` slots) are its
    layouts, the log row (``LOG`` or ``LOG6``) holds them in that order, then the controller's
    outputs and, with the depth autopilot ``d`` on (state ``ds``), its ``DEPTH_OUT``.
    ``hold``: empty, or (the computation delay) the state index of each command slot's
    actuator: the command computed at a sample is applied at the next, and the first sample
    applies the actuators' initial states (:func:`delay_command`); the log holds the applied
    command.
    Returns (last index, status: 0 ok, 1 nonfinite, 2 diverged, 4 incomplete, 5 broached (3
    is the Python loop's failed), error; for incomplete the progress along the path [m], for
    broached the depth [m]).
    """
    x = x0.copy()
    n_x = x.shape[0]
    n_y = bias.shape[0]
    y = np.empty(n_y)
    cmd = np.zeros(n_cmd)
    cur = np.empty(len(CURRENT))
    o_cmd = n_x
    o_meas = o_cmd + n_cmd
    o_out = o_meas + n_y
    n_dout = len(DEPTH_OUT) if d.on else 0
    n_out = log.shape[1] - o_out - n_dout
    out = np.empty(n_out)
    dout = np.zeros(len(DEPTH_OUT))
    h = period / substeps
    has_faults = faults.shape[0] > 0
    fstate = np.zeros((5, max(10, faults.shape[0])))
    ptr = 0
    s_path, end_k, pbuf = 0.0, -1, np.empty(len(PROGRESS))
    pending = np.empty(n_cmd)
    for q in range(hold.shape[0]):
        pending[q] = x[hold[q]]
    for k in range(n + 1):
        t = k * period
        ptr = sense_plant(t, x, p, bias, std, noisy, noise[k if noisy else 0], faults, fstate,
                          fnoise, ptr, cur, y)
        controller_update(t, y, c, st, sc, cmd, out)
        depth_update(t, y, d, ds, cmd, dout)
        if hold.shape[0] > 0:
            delay_command(cmd, pending)
        if has_faults:
            command_faults(t, cmd, faults)
        row = log[k]
        for q in range(n_x):
            row[q] = x[q]
        for q in range(n_cmd):
            row[o_cmd + q] = cmd[q]
        for q in range(n_y):
            row[o_meas + q] = y[q]
        for q in range(n_out):
            row[o_out + q] = out[q]
        for q in range(n_dout):
            row[o_out + n_out + q] = dout[q]
        for q in range(o_out + n_out + n_dout):
            if not math.isfinite(row[q]):
                return k, 1, 0.0
        if div_mode == 1:
            xr, yr = div_ref[k, REF_POSITION.north], div_ref[k, REF_POSITION.east]
            err = math.hypot(x[STATE.x_n] - xr, x[STATE.y_e] - yr)
            if err > div_bound:
                return k, 2, err
        if broached(x, p):
            return k, 5, x[STATE6.z_d]
        if pe.active:
            s_path = path_progress(pe, x, s_path, pbuf)
            if div_mode == 2 and abs(pbuf[PROGRESS.cross]) > div_bound:
                return k, 2, abs(pbuf[PROGRESS.cross])
            if end_k < 0 and s_path >= pe.end_s:
                end_k = k + pe.settle
            if k == end_k:
                return k, 0, 0.0
        if k == n:
            break
        steps_plant(t, x, cmd, h, substeps, p, ps)
    if pe.active and end_k < 0:
        return n, 4, s_path
    return n, 0, 0.0


def simulate(plant: Plant, controller: Controller, x0: np.ndarray, duration_s: float,
             controller_period_s: float = 0.05, substeps: int = 2,
             sensors: SensorParams | None = None, rng: np.random.Generator | None = None,
             divergence_bound_m: float | None = None, reference=None,
             config: dict | None = None, seed: int | None = None,
             hooks: FaultHooks | None = None, path_end: PathEnd | None = None,
             depth_autopilot: DepthAutopilot | None = None,
             computation_delay: bool = False) -> SimulationResult:
    """Run the closed loop and return the labelled logs.

    Parameters
    ----------
    plant : Plant or Plant6
        The horizontal-plane plant, or a six-degree-of-freedom one (:class:`Plant6`: its
        state, command and measurement are ``sixdof.STATE``, ``sixdof.INPUT``, ``MEAS6``; the
        controller flies its speed and heading from the measurement's first slots).
    controller : Controller
        A built-in controller runs compiled; any other object with the protocol runs in the
        Python loop on the same compiled plant, sensors and faults.
    x0 : ndarray (8,) or (15,)
        Initial plant state (see ``auvtrack.vehicles.STATE_LABELS``, ``sixdof.STATE``).
    duration_s, controller_period_s : float
        Simulated time and controller period [s]; the plant step is controller_period_s/substeps.
    sensors : SensorParams, optional
        Noise and bias; noiseless by default.
    rng : numpy.random.Generator, optional
        The run's generator (sensor noise). Required if the sensors are noisy; drawn
        ``standard_normal(N_MEAS)`` once per sample, in order, before the loop (a run that stops
        early has consumed the remaining samples' draws too).
    divergence_bound_m : float, optional
        With ``reference(t) -> (x_n, y_e)``, end the run as ``"diverged"`` when the position
        error exceeds this bound; with ``path_end`` and no reference, when the distance from
        the path (the cross-track error of the projection) does.
    hooks : FaultHooks or object, optional
        Fault injection: :class:`~auvtrack.simulation.faults.FaultHooks` (every fault kind runs
        compiled; the noise bursts are drawn from the hooks' generator, sample by sample, fault
        by fault, before the loop), or any object with ``measurement(t, y)`` and
        ``command(t, cmd, x)`` methods, called from the Python loop.
    path_end : PathEnd, optional
        Path following (:func:`path_end`): the run ends once the vehicle has reached the
        path's end (and its settle time has passed); ``duration_s`` is then the time limit,
        and a run that reaches it first ends ``"incomplete"``.
    depth_autopilot : DepthAutopilot, optional
        Of a 6-DOF plant: the stern plane's autopilot (:mod:`auvtrack.control.depth`), its
        outputs logged after the controller's; without one the stern plane is commanded to 0.
        A 6-DOF run that comes above the plant's broach depth ends ``"broached"``.
    computation_delay : bool
        Apply each sample's command (the controller's, the depth autopilot's) one controller
        period later, as on a vehicle whose computer needs the period to compute it; the first
        sample holds the actuators at their initial states. The log's commands are the ones
        applied. Every controller, compiled or in Python, flies with it alike.

    Returns
    -------
    SimulationResult
        Signals (``LOG``, then the controller's outputs): plant state, commands, measurements
        (prefixed ``meas_``) and controller outputs.
        A run that meets a NaN/inf or diverges keeps every sample up to that point, with
        ``status`` and ``message`` saying which signal and when; one that did not reach the
        path's end by the time limit is ``"incomplete"``, the message saying how far it got.
        ``engine`` is ``"compiled"`` or ``"python"`` (which driver ran the loop).

    Examples
    --------
    >>> import numpy as np
    >>> from auvtrack.vehicles import Remus100Params
    >>> res = simulate(Plant(Remus100Params()), OpenLoop(lambda t: (150.0, 0.0)), np.zeros(8), 1.0)
    >>> float(res.time[-1]), res.status, res.engine
    (1.0, 'ok', 'python')
    """
    six = isinstance(plant, Plant6)
    if depth_autopilot is not None and not six:
        raise ValueError("depth_autopilot needs a 6-DOF plant (Plant6)")
    n_state, n_cmd = (N_STATE6, N_INPUT6) if six else (N_STATE, N_INPUT)
    meas_labels = MEASUREMENT6_LABELS if six else MEASUREMENT_LABELS
    n, sensors, std, bias, x = check_run_inputs(duration_s, controller_period_s, substeps, x0,
                                                sensors, rng, n_state, meas_labels)
    n_y = len(meas_labels)
    n_log = len(LOG6) if six else N_LOG
    py_hooks = hooks if hooks is not None and not isinstance(hooks, FaultHooks) else None
    if six and (plant.extra_load is not None or py_hooks is not None):
        raise ValueError("a 6-DOF plant takes no Python load or hooks")
    period = float(controller_period_s)
    noisy, noise, faults, fnoise = run_draws(n, period, std, rng, hooks, n_y)
    prec = plant.record
    n_out = len(controller.output_labels)
    n_dout = len(DEPTH_OUT) if depth_autopilot is not None else 0
    log = np.full((n + 1, n_log + n_out + n_dout), np.nan)
    time = np.arange(n + 1) * period
    # sample 0, measured for initial_state (the compiled loop redoes it identically; the Python
    # loop starts from it, hooks and fault state included)
    y0 = np.empty(n_y)
    fstate = np.zeros((5, max(10, faults.shape[0])))
    ptr = sense_plant(0.0, x, prec, bias, std, noisy, noise[0], faults, fstate, fnoise, 0,
                      np.empty(len(CURRENT)), y0)
    if py_hooks is not None:
        y0 = np.array(py_hooks.measurement(0.0, y0.copy()), dtype=np.float64)
    try:
        cstate = controller.initial_state(0.0, y0)
    except PluginError as exc:  # a user controller's code failed: a run of its first sample
        log[0, :n_state], log[0, n_state + n_cmd:n_state + n_cmd + n_y] = x, y0
        return make_result(time, log, 0, controller, config, controller_period_s, substeps,
                           duration_s, seed, "failed", str(exc), "python", six=six,
                           depth_outputs=n_dout > 0)
    crec = getattr(controller, "record", None)
    compiled = (isinstance(crec, ControllerRecord) and plant.extra_load is None
                and py_hooks is None)
    drec = depth_record(depth_autopilot)
    dstate = (depth_autopilot.initial_state(float(x[STATE6.z_d])) if depth_autopilot is not None
              else np.zeros(len(DEPTH_STATE)))
    pe = NO_PATH_END if path_end is None else path_end
    hold = hold_indices(six) if computation_delay else NO_HOLD
    div_mode, div_ref = 0, np.zeros((1, len(REF_POSITION)))
    if divergence_bound_m is not None and reference is None and pe.active:
        div_mode = 2  # the distance from the path
    if divergence_bound_m is not None and reference is not None:
        owner = getattr(reference, "__self__", None)
        div_mode = 1
        if isinstance(owner, Trajectory) and getattr(reference, "__func__", None) is \
                Trajectory.position:  # the plan's positions, compiled, all at once
            div_ref = np.ascontiguousarray(owner.sample(time)[:, [TRAJ.north, TRAJ.east]])
        else:  # reference(t) -> (north, east)
            div_ref = np.array([reference(t) for t in time], dtype=float).reshape(
                n + 1, len(REF_POSITION))
    weights = None
    if compiled:
        st = make_controller_state(cstate)
        scratch = make_plant6_scratch(prec) if six else make_plant_scratch(prec)
        last, code, err = closed_loop(
            n, period, substeps, x, prec, scratch, bias, std, noisy, noise,
            faults, fnoise, crec, st, make_controller_scratch(st), div_mode,
            float(divergence_bound_m or 0.0), div_ref, log, pe, n_cmd, drec, dstate, hold)
        if crec.kind == 1:
            weights = {"speed": st.w_s if controller.speed.element is not None else None,
                       "heading": st.w_p if controller.heading.element is not None else None}
        engine = engine_name()
    else:
        last, code, err, cstate = _python_loop(plant, controller, cstate, x, y0, n, period,
                                               substeps, bias, std, noisy, noise, faults,
                                               fnoise, fstate, ptr, div_mode,
                                               divergence_bound_m, div_ref, log, py_hooks,
                                               pe, n_cmd, drec, dstate, hold)
        if hasattr(cstate, "w_s") and hasattr(cstate, "w_psi"):
            weights = {"speed": cstate.w_s, "heading": cstate.w_psi}
        engine = "python"
    status, message = "ok", ""
    if code == 1:
        row = log[last]
        o_meas = n_state + n_cmd
        bad = _first_nonfinite(row, row[:n_state], row[n_state:o_meas], row[o_meas:n_log],
                               row[n_log:n_log + n_out], controller.output_labels, six)
        status, message = "nonfinite", f"non-finite {bad} at t = {time[last]:.3f} s"
    elif code == 2:
        status = "diverged"
        message = divergence_message(err, divergence_bound_m, time[last],
                                     "cross-track error" if div_mode == 2 else "position error")
    elif code == 3:  # a user controller's code failed (err: the message)
        status, message = "failed", err
    elif code == 4:
        status = "incomplete"
        message = (f"the path's end was not reached within the time limit of "
                   f"{time[last]:.1f} s (progress {err:.1f} of "
                   f"{pe.end_s + COMPLETION_TOLERANCE_M:.1f} m)")
    elif code == 5:
        status = "broached"
        message = (f"the vehicle broached: depth {err:.3f} m, above "
                   f"{prec.broach_depth:.3f} m, at t = {time[last]:.3f} s")
    return make_result(time, log, last, controller, config, controller_period_s, substeps,
                       duration_s, seed, status, message, engine, final_weights=weights,
                       six=six, depth_outputs=n_dout > 0)


def _python_loop(plant, controller, cstate, x, y0, n, period, substeps, bias, std, noisy, noise,
                 faults, fnoise, fstate, ptr, div_mode, bound, div_ref, log, hooks=None,
                 pe=NO_PATH_END, n_cmd=N_INPUT, drec=None, dstate=None, hold=NO_HOLD):
    """The loop with a controller (or plant load, or hooks) in Python, on the compiled plant,
    from sample 0's measurement ``y0`` (faults and hooks applied) and the fault state after it;
    ``hooks`` other than FaultHooks have ``measurement(t, y)`` and ``command(t, cmd, x)``.
    A 6-DOF plant's command has ``n_cmd`` slots: the controller's two, then the stern plane of
    the depth autopilot ``drec`` (state ``dstate``)."""
    prec = plant.record
    six = isinstance(plant, Plant6)
    stepper = Plant6Stepper(prec) if six else PlantStepper(prec)
    drec = depth_record(None) if drec is None else drec
    dstate = np.zeros(len(DEPTH_STATE)) if dstate is None else dstate
    n_x, n_y = x.shape[0], y0.shape[0]
    o_meas, o_out = n_x + n_cmd, n_x + n_cmd + n_y
    n_dout = len(DEPTH_OUT) if drec.on else 0
    dout = np.zeros(len(DEPTH_OUT))
    y = np.empty(n_y)
    cur = np.empty(len(CURRENT))
    h = period / substeps
    f = plant.derivative if not six else None
    s_path, end_k, pbuf = 0.0, -1, np.empty(len(PROGRESS))
    pending = np.array([x[q] for q in hold], dtype=np.float64)
    for k in range(n + 1):
        t = k * period
        if k == 0:
            y[:] = y0
        else:
            ptr = sense_plant(t, x, prec, bias, std, noisy, noise[k if noisy else 0], faults,
                              fstate, fnoise, ptr, cur, y)
            if hooks is not None:
                y[:] = hooks.measurement(t, y.copy())
        try:
            cmd, cstate, out = controller.update(t, y.copy(), cstate)
        except PluginError as exc:  # the run ends here; the samples before it are kept
            log[k, :n_x], log[k, o_meas:o_out] = x, y
            return k, 3, str(exc), cstate
        cmd = np.array(cmd, dtype=np.float64)
        if six:
            full = np.zeros(n_cmd)
            full[:cmd.shape[0]] = cmd
            cmd = full
            depth_update(t, y, drec, dstate, cmd, dout)
        if hold.shape[0] > 0:
            delay_command(cmd, pending)
        if faults.shape[0]:
            command_faults(t, cmd, faults)
        if hooks is not None:
            cmd = np.array(hooks.command(t, cmd, x), dtype=np.float64)
        row = log[k]
        row[:n_x] = x
        row[n_x:o_meas] = cmd
        row[o_meas:o_out] = y
        row[o_out:o_out + len(out)] = out
        if n_dout:
            row[o_out + len(out):] = dout
        if not np.all(np.isfinite(row)):
            return k, 1, 0.0, cstate
        if div_mode == 1:
            xr, yr = div_ref[k, REF_POSITION.north], div_ref[k, REF_POSITION.east]
            err = math.hypot(x[STATE.x_n] - xr, x[STATE.y_e] - yr)
            if err > bound:
                return k, 2, err, cstate
        if broached(x, prec):
            return k, 5, float(x[STATE6.z_d]), cstate
        if pe.active:
            s_path = path_progress(pe, x, s_path, pbuf)
            if div_mode == 2 and abs(pbuf[PROGRESS.cross]) > bound:
                return k, 2, abs(pbuf[PROGRESS.cross]), cstate
            if end_k < 0 and s_path >= pe.end_s:
                end_k = k + pe.settle
            if k == end_k:
                return k, 0, 0.0, cstate
        if k == n:
            break
        if six or plant.extra_load is None:
            stepper.step(t, x, cmd, h, substeps)
        else:
            for i in range(substeps):
                x = rk4_step(f, t + i * h, x, cmd, h)
    if pe.active and end_k < 0:
        return n, 4, s_path, cstate
    return n, 0, 0.0, cstate


def check_run_inputs(duration_s, controller_period_s, substeps, x0, sensors, rng,
                     n_state: int = N_STATE, meas_labels: tuple[str, ...] = MEASUREMENT_LABELS):
    """The checks both engines make at the edge: (samples n, sensors, noise std, bias, x0 copy)
    for a plant of ``n_state`` states measured as ``meas_labels``."""
    n = check_timing(duration_s, controller_period_s, substeps)
    sensors = sensors if sensors is not None else SensorParams()
    std, bias = sensors.vectors(meas_labels)
    if np.any(std > 0) and rng is None:
        raise ValueError("rng is required when sensor noise is set")
    x = np.array(x0, dtype=float)
    if x.shape != (n_state,):
        raise ValueError(f"x0 must have shape ({n_state},), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"x0 must be finite, got {x}")
    return n, sensors, std, bias, x


def divergence_message(err: float, bound: float, t: float, what: str = "position error") -> str:
    return f"{what} {err:.2f} m exceeds the divergence bound {bound} m at t = {t:.3f} s"


def make_result(time, log, last: int, controller, config, controller_period_s: float,
                substeps: int, duration_s: float, seed, status: str, message: str,
                engine: str = "python", final_weights: dict | None = None, six: bool = False,
                depth_outputs: bool = False) -> SimulationResult:
    """The labelled result of a loop's log up to sample ``last`` (shared by both engines);
    ``engine`` names the loop that ran (``"python"`` or ``"compiled"``), ``final_weights`` the
    DI controller's element weights W at the end, per channel; ``six``: a 6-DOF plant's log
    (``LOG6``), ``depth_outputs``: the depth autopilot's columns at the end."""
    lay = LOG6 if six else LOG
    labels = lay._fields + tuple(controller.output_labels)
    units_ = units(lay) + tuple(controller.output_units)
    if depth_outputs:
        labels += tuple("depth_autopilot_" + k for k in DEPTH_OUT_LABELS)
        units_ += DEPTH_OUT_UNITS
    cfg = dict(config or {})
    cfg.setdefault("controller_period_s", controller_period_s)
    cfg.setdefault("substeps", substeps)
    cfg.setdefault("duration_s", duration_s)
    return SimulationResult(time=time[:last + 1], data=log[:last + 1], labels=labels,
                            units=units_, config=cfg, seed=seed, status=status, message=message,
                            engine=engine, final_weights=final_weights)


def _first_nonfinite(row, x, cmd, y, out, out_labels, six: bool = False) -> str:
    if np.all(np.isfinite(row)):
        return ""
    state_labels = STATE6._fields if six else STATE_LABELS
    meas_labels = MEASUREMENT6_LABELS if six else MEASUREMENT_LABELS
    input_labels = INPUT6._fields if six else INPUT_LABELS
    # measurement before command: a NaN measured spreads to the command in the same sample, and
    # the message should name where it entered
    for name, arr, labels in (("state", x, state_labels), ("measurement", y, meas_labels),
                              ("command", cmd, input_labels),
                              ("controller output", out, out_labels)):
        bad = ~np.isfinite(np.asarray(arr, dtype=float))
        if np.any(bad):
            return f"{name} {labels[int(np.argmax(bad))]!r}"
    return "value"
