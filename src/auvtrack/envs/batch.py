"""The compiled core of the tracking environments: N sub-environments stepped in one call.

:class:`TrackingEnv <auvtrack.envs.tracking.TrackingEnv>` is the N = 1 case and
:class:`TrackingVectorEnv <auvtrack.envs.vector.TrackingVectorEnv>` the general one; both hold
a :class:`Batch`. A sub-environment is one run of the scenario (:class:`SubEnv`: its plant
record with its own realisation of current and waves, its sensor and fault draws, its state
and, in residual mode, the DI + PD controller's state), and one compiled call (:meth:`Batch.step`)
advances every sub-environment by one controller period with the kernels of the closed loop,
written once: the action or the DI + PD controller (:func:`~auvtrack.control.controllers
.di_update`), the command faults (:func:`~auvtrack.simulation.faults.command_faults`), the
plant's RK4 substeps (:func:`~auvtrack.simulation.plant.plant_steps`), the sensors and the
measurement faults (:func:`~auvtrack.simulation.loop.sense`). Sub-environments share nothing
but the scenario's constants (:class:`EnvRecord`), so the loop over them runs on every core
(``numba.prange``; :data:`PARALLEL_FROM` sub-environments up) and each one's numbers are the
same whether it is stepped alone or among others.

A run's random draws (current, waves, sensor noise, the faults' noise bursts) are made in
Python when the sub-environment is reset, exactly as ``auvtrack run`` makes them for the same
seed (:func:`auvtrack.simulation.scenario.rngs`, ``make_plant``,
:func:`~auvtrack.simulation.loop.run_draws`), so an episode is the evaluation run of that seed.

A 6-DOF scenario's batch holds 6-DOF sub-environments (a
:class:`~auvtrack.simulation.plant.Plant6Record`, its measurement ``MEAS6`` and command
``sixdof.INPUT``), and the same kernels are compiled for them: the plant's steps, the sensors
and the broach check are chosen by the record's type (``loop.steps_plant``,
``loop.sense_plant``, ``loop.broached``), and in residual mode the depth autopilot's kernel
(:func:`~auvtrack.control.depth.depth_update_residual`) takes the third action.
"""

from __future__ import annotations

import math
import time
from typing import Any, NamedTuple

import numpy as np

from auvtrack._jit import inline, jit, overload_by_type, prange, record_class
from auvtrack._layout import extend, layout
from auvtrack.control.controllers import (
    DI_OUT,
    ControllerRecord,
    ControllerScratch,
    ControllerState,
    di_update,
    make_controller_scratch,
    make_controller_state,
    wrap_pi,
)
from auvtrack.control.depth import (
    DEPTH_OUT,
    DEPTH_STATE,
    DepthRecord,
    depth_record,
    depth_update,
    depth_update_residual,
)
from auvtrack.environment.current import CURRENT
from auvtrack.guidance.trajectory import TRAJ
from auvtrack.simulation.faults import command_faults
from auvtrack.simulation.loop import (
    LOG,
    LOG6,
    NO_PATH_END,
    PROGRESS,
    PathEnd,
    broached,
    path_progress,
    run_draws,
    sense_plant,
    steps_plant,
)
from auvtrack.simulation.plant import (
    Plant6Record,
    Plant6Scratch,
    PlantRecord,
    PlantScratch,
    make_plant6_scratch,
    make_plant_scratch,
)
from auvtrack.vehicles.measurements import (
    MEAS,
    MEAS6,
    MEASUREMENT6_LABELS,
    MEASUREMENT_LABELS,
    N_MEAS,
    N_MEAS6,
)
from auvtrack.vehicles.remus100 import INPUT, N_INPUT, STATE
from auvtrack.vehicles.sixdof import INPUT as INPUT6
from auvtrack.vehicles.sixdof import N_INPUT as N_INPUT6
from auvtrack.vehicles.sixdof import STATE as STATE6

try:  # the typed list of sub-environments (without Numba the kernels take a Python list)
    from numba import get_num_threads as _num_threads
    from numba import typed as _typed
except ImportError:  # pragma: no cover
    _typed = None

    def _num_threads() -> int:
        return 1

__all__ = ["ACTION", "ACTION6", "DIRECT", "DONE", "MODES", "OBS_DIRECT", "OBS_DIRECT6",
           "OBS_RESIDUAL", "OBS_RESIDUAL6", "PARALLEL_FROM", "PLANE_RESIDUAL_RAD", "RESIDUAL",
           "SHARED", "STATUS", "WEIGHT", "Batch", "EnvRecord", "SubEnv"]

MODES = ("direct", "residual")
DIRECT, RESIDUAL = 0, 1
#: a step's status code -> name (``info["status"]``); "incomplete": path following that had not
#: reached the path's end by the time limit, "broached": a 6-DOF vehicle above its broach depth
#: (``auvtrack run``'s statuses of those runs)
STATUS = ("ok", "nonfinite", "diverged", "incomplete", "broached")
ST_OK, ST_NONFINITE, ST_DIVERGED, ST_INCOMPLETE, ST_BROACHED = 0, 1, 2, 3, 4
#: a step's end code: running, terminated (divergence, a non-finite state, or the path's end
#: reached in path following), truncated (the horizon: the run's duration or time limit)
DONE = ("running", "terminated", "truncated")
RUNNING, TERMINATED, TRUNCATED = 0, 1, 2
#: below this many sub-environments :meth:`Batch.step` always runs the serial loop; from it
#: on, with ``parallel=None``, it times both loops and keeps the faster (:data:`AUTO_TRIALS`)
PARALLEL_FROM = 8
#: calls timed per loop when choosing (after one warm-up call each), and the calls between two
#: choices (the machine's load changes; the two loops give the same numbers bit for bit)
AUTO_TRIALS, AUTO_EVERY = 12, 4000
#: between two choices the kept loop's calls stay timed (a moving average, weight
#: :data:`AUTO_WEIGHT`); once it is :data:`AUTO_WORSE` times the other loop's time at the last
#: choice, the two are timed again at once (a second core that the machine's other work takes
#: makes every parallel call wait for it: tens of times slower, not a few per cent)
AUTO_WEIGHT, AUTO_WORSE = 0.05, 2.0

# the action: two fractions in [-1, 1]; direct: of the maximum shaft speed and of the rudder
# limit; residual: of the two channels' compensation scales (speed [m/s^2], heading [rad/s^2])
ACTION = layout("TrackingAction", "a_speed a_heading")
# a 6-DOF vehicle's: a third, of the stern-plane limit (direct) or of the depth channel's
# compensation scale (residual: a stern-plane angle [rad] added to the depth autopilot's)
ACTION6 = extend("TrackingAction6", ACTION, "a_depth")
#: the residual mode's default depth compensation at a_depth = 1: a stern-plane angle [rad]
PLANE_RESIDUAL_RAD = 0.1

# the observations: name, scale (observation = value / scale, then clipped to the bound)
OBS_DIRECT_SPEC = (
    ("ref_ahead", "m", 5.0), ("ref_starboard", "m", 5.0), ("heading_error", "rad", math.pi),
    ("u", "m/s", 2.0), ("v", "m/s", 1.0), ("r", "rad/s", 1.0),
    ("ref_velocity_ahead", "m/s", 2.0), ("ref_velocity_starboard", "m/s", 2.0),
    ("ref_yaw_rate", "rad/s", 1.0), ("shaft_fraction", "-", 1.0),
    ("rudder_fraction", "-", 1.0), ("time_fraction", "-", 1.0),
)
OBS_RESIDUAL_SPEC = (
    ("e_s", "m", 0.1), ("ed_s", "m/s", 0.1), ("vbar_s", "m/s^2", 1.0),
    ("s_rate", "m/s", 2.0), ("e_psi", "rad", 0.05), ("ed_psi", "rad/s", 0.05),
    ("vbar_psi", "rad/s^2", 1.0), ("r", "rad/s", 1.0), ("cos_psi", "-", 1.0),
    ("sin_psi", "-", 1.0), ("e_along", "m", 0.5), ("e_cross", "m", 0.5), ("u", "m/s", 2.0),
    ("v", "m/s", 1.0), ("shaft_fraction", "-", 1.0), ("rudder_fraction", "-", 1.0),
    ("time_fraction", "-", 1.0),
)
# a 6-DOF vehicle's observations: the 3-DOF ones (the same slots), then its depth channel
OBS_DIRECT6_SPEC = OBS_DIRECT_SPEC + (
    ("depth_error", "m", 0.25), ("theta", "rad", 0.1), ("q", "rad/s", 0.1), ("w", "m/s", 0.1),
    ("phi", "rad", 0.25), ("p", "rad/s", 0.5), ("stern_plane_fraction", "-", 1.0),
)
OBS_RESIDUAL6_SPEC = OBS_RESIDUAL_SPEC + (
    ("depth_error", "m", 0.25), ("depth_ref_error", "m", 0.25), ("pitch_ref", "rad", 0.1),
    ("theta", "rad", 0.1), ("q", "rad/s", 0.1), ("w", "m/s", 0.1), ("phi", "rad", 0.25),
    ("p", "rad/s", 0.5), ("plane_cmd_fraction", "-", 1.0), ("stern_plane_fraction", "-", 1.0),
)
OBS_DIRECT = layout("DirectObservation", [n for n, _, _ in OBS_DIRECT_SPEC],
                    units=[u for _, u, _ in OBS_DIRECT_SPEC])
OBS_RESIDUAL = layout("ResidualObservation", [n for n, _, _ in OBS_RESIDUAL_SPEC],
                      units=[u for _, u, _ in OBS_RESIDUAL_SPEC])
OBS_DIRECT6 = extend("DirectObservation6", OBS_DIRECT,
                     [n for n, _, _ in OBS_DIRECT6_SPEC[len(OBS_DIRECT):]],
                     [u for _, u, _ in OBS_DIRECT6_SPEC[len(OBS_DIRECT):]])
OBS_RESIDUAL6 = extend("ResidualObservation6", OBS_RESIDUAL,
                       [n for n, _, _ in OBS_RESIDUAL6_SPEC[len(OBS_RESIDUAL):]],
                       [u for _, u, _ in OBS_RESIDUAL6_SPEC[len(OBS_RESIDUAL):]])
#: every scaled observation is clipped to [-OBS_BOUND, OBS_BOUND] (the time to [0, 1])
OBS_BOUND = 10.0

# per sub-environment counters: the sample index k, the fault-noise pointer and, in path
# following, the sample at which the run ends (-1 until the path's end is reached)
IV = layout("EnvCounters", "k ptr end_k")
#: the residual mode's compensator is a bias-only element: its one weight (regressor [1])
WEIGHT = layout("CompensatorWeight", "bias")
#: the kernels take the EnvRecord out of a one-item typed list
SHARED = layout("SharedRecord", "record")


class EnvRecord(NamedTuple):
    """The scenario's constants as the kernels read them (one per batch): the mode
    (``DIRECT``, ``RESIDUAL``), the samples ``n`` of a run and the step ``horizon`` that
    truncates an episode, the timing, the plan at every sample ``ref`` (n + 1, ``TRAJ``), the
    fault rows, the sensors' bias and noise, the action's and the observation's scales and
    bounds, the reward's parameters, the divergence bound [m] (inf: none), the actuator
    limits, the residual mode's controller record, whether the sub-environments log their
    samples, and whether the scenario follows its path (guidance ``los``/``ilos``) with its
    :class:`~auvtrack.simulation.loop.PathEnd` (``NO_PATH_END`` when tracking). A 6-DOF
    vehicle (``six``): the depth autopilot's record ``depth`` (residual mode; off in direct
    mode), the commanded depth at every sample ``depth_cmd`` [m] (n + 1), the reward's depth
    scale [m] and the stern-plane limit [rad]. The log row's layout: the command from column
    ``o_cmd``, the measurement from ``o_meas``, the controller's ``n_out`` outputs from
    ``o_out``, then the depth autopilot's ``n_dout``. The kernels take it apart from the
    sub-environments, in a one-item typed list (typing a record this deep at every call costs
    more than a sub-environment's step)."""

    mode: int
    n: int
    horizon: int
    period: float
    h: float
    substeps: int
    ref: np.ndarray
    faults: np.ndarray
    bias: np.ndarray
    std: np.ndarray
    noisy: bool
    act_scale: np.ndarray
    obs_scale: np.ndarray
    obs_low: np.ndarray
    obs_high: np.ndarray
    err_scale: float
    reward_clip: float
    act_penalty: float
    div_bound: float
    duration: float
    max_shaft: float
    rudder_limit: float
    ctrl: ControllerRecord
    record: bool
    follow: bool
    pe: PathEnd
    six: bool
    depth: DepthRecord
    depth_cmd: np.ndarray
    depth_scale: float
    plane_limit: float
    o_cmd: int
    o_meas: int
    o_out: int
    n_out: int
    n_dout: int


class SubEnv(NamedTuple):
    """One sub-environment as the kernels hold it (:class:`Batch` builds it): its plant
    record and scratch, the controller's state (residual mode; ``pst`` the probe's copy), the
    controller's scratch, the run's sensor noise rows, fault noise draws and fault state, the
    true state ``x``, the last measurement ``y``, the command, the current scratch, the
    controller's outputs (``out``; the probe's ``pout``, ``pcmd``), the counters (``IV``), the
    path progress (``PROGRESS``: the last projection's arc length and cross-track error, path
    following), the log (``LOG`` or ``LOG6`` rows, then the controller's and the depth
    autopilot's outputs; one row when not logging) and, of a 6-DOF vehicle in residual mode,
    the depth autopilot's state ``ds`` (``DEPTH_STATE``; ``pds`` the probe's copy) and outputs
    ``dout`` (``DEPTH_OUT``; ``pdout`` the probe's). The plant is a
    :class:`~auvtrack.simulation.plant.PlantRecord` (3-DOF) or a
    :class:`~auvtrack.simulation.plant.Plant6Record`; the kernels are compiled for each."""

    plant: PlantRecord | Plant6Record
    ps: PlantScratch | Plant6Scratch
    st: ControllerState
    pst: ControllerState
    csc: ControllerScratch
    noise: np.ndarray
    fnoise: np.ndarray
    fstate: np.ndarray
    x: np.ndarray
    y: np.ndarray
    cmd: np.ndarray
    cur: np.ndarray
    out: np.ndarray
    pout: np.ndarray
    pcmd: np.ndarray
    iv: np.ndarray
    prog: np.ndarray
    log: np.ndarray
    ds: np.ndarray
    pds: np.ndarray
    dout: np.ndarray
    pdout: np.ndarray


def six_dof(p) -> bool:
    """Whether plant record ``p`` is a 6-DOF plant's (a
    :class:`~auvtrack.simulation.plant.Plant6Record`). In compiled code a constant of the
    record's type, so that the 3-DOF kernels carry none of the 6-DOF branches.

    Examples
    --------
    >>> from auvtrack.simulation.plant import Plant
    >>> from auvtrack.vehicles import Remus100Params
    >>> six_dof(Plant(Remus100Params()).record)
    False
    """
    return isinstance(p, Plant6Record)


@overload_by_type(six_dof, inline=True)
def _six_dof(p):
    if record_class(p) is Plant6Record:
        return lambda p: True
    return lambda p: False


@inline
def _clip1(a):
    return min(max(a, -1.0), 1.0)


@inline
def _probe(sh, sub, t):
    """The DI + PD controller's outputs at sample time ``t`` with zero compensation, on a copy
    of its state (the real update of the step is left as it was) into ``sub.pout``."""
    st, pst = sub.st, sub.pst
    for q in range(st.cs.shape[0]):
        pst.cs[q] = st.cs[q]
    for q in range(st.gs.shape[0]):
        pst.gs[q] = st.gs[q]
    for q in range(st.yf.shape[0]):
        pst.yf[q] = st.yf[q]
    pst.w_s[WEIGHT.bias] = 0.0
    pst.w_p[WEIGHT.bias] = 0.0
    di_update(t, sub.y, sh.ctrl, pst, sub.csc, sub.pcmd, sub.pout)
    if six_dof(sub.plant):  # the depth autopilot without compensation, on a copy of its state
        for q in range(sub.ds.shape[0]):
            sub.pds[q] = sub.ds[q]
        depth_update(t, sub.y, sh.depth, sub.pds, sub.pcmd, sub.pdout)


@inline
def observe(sh, sub, k, obs):
    """The observation of sample ``k`` (from the last measurement ``sub.y``) into ``obs``
    (float32, ``OBS_DIRECT`` or ``OBS_RESIDUAL``; of a 6-DOF vehicle ``OBS_DIRECT6`` or
    ``OBS_RESIDUAL6``): each value over its scale, clipped."""
    y = sub.y
    t = k * sh.period
    d = sh.ref[k]
    psi = y[MEAS.psi]
    c, s = math.cos(psi), math.sin(psi)
    n_obs = obs.shape[0]
    vals = np.empty(n_obs)
    if sh.mode == DIRECT:
        dn, de = d[TRAJ.north] - y[MEAS.x_n], d[TRAJ.east] - y[MEAS.y_e]
        vn = d[TRAJ.speed] * math.cos(d[TRAJ.heading])
        ve = d[TRAJ.speed] * math.sin(d[TRAJ.heading])
        vals[OBS_DIRECT.ref_ahead] = c * dn + s * de
        vals[OBS_DIRECT.ref_starboard] = -s * dn + c * de
        vals[OBS_DIRECT.heading_error] = wrap_pi(d[TRAJ.heading] - psi)
        vals[OBS_DIRECT.u] = y[MEAS.u]
        vals[OBS_DIRECT.v] = y[MEAS.v]
        vals[OBS_DIRECT.r] = y[MEAS.r]
        vals[OBS_DIRECT.ref_velocity_ahead] = c * vn + s * ve
        vals[OBS_DIRECT.ref_velocity_starboard] = -s * vn + c * ve
        vals[OBS_DIRECT.ref_yaw_rate] = d[TRAJ.yaw_rate]
        vals[OBS_DIRECT.shaft_fraction] = y[MEAS.shaft_speed] / sh.max_shaft
        vals[OBS_DIRECT.rudder_fraction] = y[MEAS.rudder_angle] / sh.rudder_limit
        vals[OBS_DIRECT.time_fraction] = t / sh.duration
    else:
        _probe(sh, sub, t)
        po = sub.pout
        vals[OBS_RESIDUAL.e_s] = po[DI_OUT.e_s]
        vals[OBS_RESIDUAL.ed_s] = po[DI_OUT.ed_s]
        vals[OBS_RESIDUAL.vbar_s] = po[DI_OUT.vbar_s]
        vals[OBS_RESIDUAL.s_rate] = po[DI_OUT.s_rate_vehicle]
        vals[OBS_RESIDUAL.e_psi] = po[DI_OUT.e_psi]
        vals[OBS_RESIDUAL.ed_psi] = po[DI_OUT.ed_psi]
        vals[OBS_RESIDUAL.vbar_psi] = po[DI_OUT.vbar_psi]
        vals[OBS_RESIDUAL.r] = y[MEAS.r]
        vals[OBS_RESIDUAL.cos_psi] = c
        vals[OBS_RESIDUAL.sin_psi] = s
        vals[OBS_RESIDUAL.e_along] = po[DI_OUT.e_along]
        vals[OBS_RESIDUAL.e_cross] = po[DI_OUT.e_cross]
        vals[OBS_RESIDUAL.u] = y[MEAS.u]
        vals[OBS_RESIDUAL.v] = y[MEAS.v]
        vals[OBS_RESIDUAL.shaft_fraction] = y[MEAS.shaft_speed] / sh.max_shaft
        vals[OBS_RESIDUAL.rudder_fraction] = y[MEAS.rudder_angle] / sh.rudder_limit
        vals[OBS_RESIDUAL.time_fraction] = t / sh.duration
    if six_dof(sub.plant):
        dz = y[MEAS6.z_d] - sh.depth_cmd[k]
        if sh.mode == DIRECT:
            vals[OBS_DIRECT6.depth_error] = dz
            vals[OBS_DIRECT6.theta] = y[MEAS6.theta]
            vals[OBS_DIRECT6.q] = y[MEAS6.q]
            vals[OBS_DIRECT6.w] = y[MEAS6.w]
            vals[OBS_DIRECT6.phi] = y[MEAS6.phi]
            vals[OBS_DIRECT6.p] = y[MEAS6.p]
            vals[OBS_DIRECT6.stern_plane_fraction] = y[MEAS6.stern_plane_angle] / sh.plane_limit
        else:
            vals[OBS_RESIDUAL6.depth_error] = dz
            vals[OBS_RESIDUAL6.depth_ref_error] = y[MEAS6.z_d] - sub.pdout[DEPTH_OUT.depth_ref]
            vals[OBS_RESIDUAL6.pitch_ref] = sub.pdout[DEPTH_OUT.pitch_ref]
            vals[OBS_RESIDUAL6.theta] = y[MEAS6.theta]
            vals[OBS_RESIDUAL6.q] = y[MEAS6.q]
            vals[OBS_RESIDUAL6.w] = y[MEAS6.w]
            vals[OBS_RESIDUAL6.phi] = y[MEAS6.phi]
            vals[OBS_RESIDUAL6.p] = y[MEAS6.p]
            vals[OBS_RESIDUAL6.plane_cmd_fraction] = (sub.pcmd[INPUT6.stern_plane_cmd]
                                                      / sh.plane_limit)
            vals[OBS_RESIDUAL6.stern_plane_fraction] = (y[MEAS6.stern_plane_angle]
                                                        / sh.plane_limit)
    for q in range(n_obs):
        v = vals[q] / sh.obs_scale[q]
        obs[q] = min(max(v, sh.obs_low[q]), sh.obs_high[q])


@inline
def _log_row(sh, sub, k):
    log = sub.log
    if not sh.record or k >= log.shape[0]:
        return
    row = log[k]
    for q in range(sub.x.shape[0]):
        row[LOG.x_n + q] = sub.x[q]
    for q in range(sub.cmd.shape[0]):
        row[sh.o_cmd + q] = sub.cmd[q]
    for q in range(sub.y.shape[0]):
        row[sh.o_meas + q] = sub.y[q]
    for q in range(sh.n_out):
        row[sh.o_out + q] = sub.out[q]
    for q in range(sh.n_dout):
        row[sh.o_out + sh.n_out + q] = sub.dout[q]


@inline
def _error(sh, sub, k):
    d = sh.ref[k]
    return math.hypot(sub.x[STATE.x_n] - d[TRAJ.north], sub.x[STATE.y_e] - d[TRAJ.east])


@inline
def _depth_error(sh, sub, k):
    """The true depth less the commanded depth at sample ``k`` [m] (6-DOF; else 0)."""
    return sub.x[STATE6.z_d] - sh.depth_cmd[k] if six_dof(sub.plant) else 0.0


@inline
def _sense(sh, sub, k):
    row = sub.noise[k if sh.noisy else 0]
    sub.iv[IV.ptr] = sense_plant(k * sh.period, sub.x, sub.plant, sh.bias, sh.std, sh.noisy,
                                 row, sh.faults, sub.fstate, sub.fnoise, sub.iv[IV.ptr],
                                 sub.cur, sub.y)


@inline
def _progress(sh, sub, k):
    """Path following at sample ``k``, as the closed loop judges it
    (:func:`~auvtrack.simulation.loop.path_progress` from the last sample's arc length): notes
    the sample at which the run ends once the projection reaches the path's end, and returns
    the distance from the path [m]."""
    buf = sub.prog
    s = path_progress(sh.pe, sub.x, buf[PROGRESS.s], buf)
    if sub.iv[IV.end_k] < 0 and s >= sh.pe.end_s:
        sub.iv[IV.end_k] = k + sh.pe.settle
    return abs(buf[PROGRESS.cross])


@inline
def _sub_step_inline(sh, sub, a0, a1, a2, fresh, obs):
    """One sub-environment: a reset's first observation (``fresh``) or one step with the
    action (a0, a1; a2 of a 6-DOF vehicle, else unused). Writes ``obs``; returns (reward, true
    error [m] (to the reference point, or from the path in path following), true depth error
    [m] (6-DOF: the depth less the commanded depth; else 0), status code, sample index after
    the step, end code ``DONE``); ``sh`` the batch's :class:`EnvRecord`."""
    if fresh:
        sub.iv[IV.k] = 0
        sub.iv[IV.ptr] = 0
        sub.iv[IV.end_k] = -1
        sub.prog[PROGRESS.s] = 0.0
        _sense(sh, sub, 0)
        observe(sh, sub, 0, obs)
        e0 = _progress(sh, sub, 0) if sh.follow else _error(sh, sub, 0)
        return 0.0, e0, _depth_error(sh, sub, 0), ST_OK, 0, RUNNING
    k = sub.iv[IV.k]
    t = k * sh.period
    a0 = _clip1(a0)
    a1 = _clip1(a1)
    a2 = _clip1(a2)
    cmd = sub.cmd
    if sh.mode == RESIDUAL:  # the compensation v_ad of the two channels, then DI + PD
        sub.st.w_s[WEIGHT.bias] = a0 * sh.act_scale[ACTION.a_speed]
        sub.st.w_p[WEIGHT.bias] = a1 * sh.act_scale[ACTION.a_heading]
        di_update(t, sub.y, sh.ctrl, sub.st, sub.csc, cmd, sub.out)
        if six_dof(sub.plant):  # the depth autopilot, the depth channel's compensation
            depth_update_residual(t, sub.y, sh.depth, sub.ds, cmd, sub.dout,
                                  a2 * sh.act_scale[ACTION6.a_depth])
    else:
        cmd[INPUT.shaft_speed_cmd] = a0 * sh.act_scale[ACTION.a_speed]
        cmd[INPUT.rudder_angle_cmd] = a1 * sh.act_scale[ACTION.a_heading]
        if six_dof(sub.plant):
            cmd[INPUT6.stern_plane_cmd] = a2 * sh.act_scale[ACTION6.a_depth]
    if sh.faults.shape[0] > 0:
        command_faults(t, cmd, sh.faults)
    _log_row(sh, sub, k)
    steps_plant(t, sub.x, cmd, sh.h, sh.substeps, sub.plant, sub.ps)
    k += 1
    sub.iv[IV.k] = k
    finite = True
    for q in range(sub.x.shape[0]):
        if not math.isfinite(sub.x[q]):
            finite = False
    status = ST_OK
    err = math.inf
    dz = math.inf
    if finite:
        err = _progress(sh, sub, k) if sh.follow else _error(sh, sub, k)
        dz = _depth_error(sh, sub, k)
        _sense(sh, sub, k)
        for q in range(sub.y.shape[0]):
            if not math.isfinite(sub.y[q]):
                finite = False
    if not finite:
        status = ST_NONFINITE
        for q in range(obs.shape[0]):
            obs[q] = 0.0
    else:
        observe(sh, sub, k, obs)
        if err > sh.div_bound:
            status = ST_DIVERGED
        elif broached(sub.x, sub.plant):  # in the closed loop's order: after the divergence
            status = ST_BROACHED
    # the end as the closed loop has it: divergence, a non-finite state or a broach, then
    # (path following) the path's end reached and its settle time passed, then the run's last
    # sample (path following: the time limit, "incomplete" if the path's end was not reached)
    done = RUNNING
    if status != ST_OK:
        done = TERMINATED
    elif sh.follow and k == sub.iv[IV.end_k]:
        done = TERMINATED
    elif k >= sh.horizon:
        done = TRUNCATED
        if sh.follow and k >= sh.n and sub.iv[IV.end_k] < 0:
            status = ST_INCOMPLETE
    if done != RUNNING:
        _log_row(sh, sub, k)
    # -(e / e_ref)^2 clipped, minus the action penalty (6-DOF: and -(dz / dz_ref)^2 clipped);
    # an episode that ends early is charged the largest error cost of a step (the clip, twice
    # with the depth term) for every step it leaves out (so ending it never pays)
    q_err = (err / sh.err_scale) ** 2 if finite else math.inf
    if six_dof(sub.plant):
        q_dz = (dz / sh.depth_scale) ** 2 if finite else math.inf
        reward = (-min(q_err, sh.reward_clip) - min(q_dz, sh.reward_clip)
                  - sh.act_penalty * (a0 * a0 + a1 * a1 + a2 * a2))
        if status == ST_NONFINITE or status == ST_DIVERGED or status == ST_BROACHED:
            reward -= 2.0 * sh.reward_clip * (sh.horizon - k)
    else:
        reward = -min(q_err, sh.reward_clip) - sh.act_penalty * (a0 * a0 + a1 * a1)
        if status == ST_NONFINITE or status == ST_DIVERGED:
            reward -= sh.reward_clip * (sh.horizon - k)
    return reward, err, dz, status, k, done


# the step of one sub-environment twice: inlined into the serial loop (no call, so none of the
# records' arrays is counted in and out: about a third of a calm step's cost), and as its own
# function for the parallel loop, where inlined its scratch (``observe``'s values) would be
# hoisted out of the ``prange`` loop and shared between the threads
sub_step = jit(getattr(_sub_step_inline, "py_func", _sub_step_inline))


@inline
def _third(actions, i):
    """Row i's third action (a 6-DOF vehicle's depth channel), 0 if the rows have two."""
    return actions[i, ACTION6.a_depth] if actions.shape[1] > ACTION6.a_depth else 0.0


@inline
def _step_one(sh, sub, actions, what, obs, reward, err, derr, status, k_out, done, i):
    if what[i] == 2:  # left as it is
        return
    r, e, z, c, k, d = _sub_step_inline(sh, sub, actions[i, ACTION.a_speed],
                                        actions[i, ACTION.a_heading], _third(actions, i),
                                        what[i] == 1, obs[i])
    reward[i] = r
    err[i] = e
    derr[i] = z
    status[i] = c
    k_out[i] = k
    done[i] = d


@jit
def _step_one_call(sh, sub, actions, what, obs, reward, err, derr, status, k_out, done, i):
    """:func:`_step_one` calling :func:`sub_step` (the parallel loop's)."""
    if what[i] == 2:
        return
    r, e, z, c, k, d = sub_step(sh, sub, actions[i, ACTION.a_speed],
                                actions[i, ACTION.a_heading], _third(actions, i),
                                what[i] == 1, obs[i])
    reward[i] = r
    err[i] = e
    derr[i] = z
    status[i] = c
    k_out[i] = k
    done[i] = d


@jit
def _steps_serial(shl, subs, actions, what, obs, reward, err, derr, status, k_out, done):
    """Every sub-environment of ``subs`` (:class:`SubEnv`) once, in turn
    (``shl[SHARED.record]`` the batch's :class:`EnvRecord`): ``what[i]`` 0 a step with row
    i of ``actions`` (float64 (N, 2), of a 6-DOF vehicle (N, 3)), 1 a reset's first
    observation, 2 nothing; writes row i of ``obs`` (float32), ``reward``, ``err`` (the true
    error [m]), ``derr`` (the true depth error [m], 6-DOF), ``status`` (``STATUS`` codes),
    ``k_out`` (the sample index) and ``done`` (``DONE`` codes)."""
    sh = shl[SHARED.record]
    n = np.int64(len(subs))
    for i in range(n):
        _step_one(sh, subs[i], actions, what, obs, reward, err, derr, status, k_out, done, i)


@jit(parallel=True)
def _steps_parallel(shl, subs, actions, what, obs, reward, err, derr, status, k_out, done,
                    chunks):
    """:func:`_steps_serial` with the sub-environments spread over the cores: ``chunks``
    contiguous chunks (one per thread; each takes the record out of ``shl`` once)."""
    n = np.int64(len(subs))
    m = max(np.int64(1), min(n, np.int64(chunks)))
    for c in prange(m):
        sh = shl[SHARED.record]
        for i in range(c * n // m, (c + 1) * n // m):
            _step_one_call(sh, subs[i], actions, what, obs, reward, err, derr, status, k_out,
                           done, i)


# ----- the typed list of sub-environments, handled by compiled (cached) helpers -------------
@jit
def _new_list(item, n):
    lst = _typed.List()
    for _ in range(n):
        lst.append(item)
    return lst


@jit
def _set_item(lst, i, item):
    lst[i] = item


class Batch:
    """N sub-environments of one scenario and their compiled step (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        A loaded scenario (``auvtrack.scenarios.config.load_scenario``).
    num_envs : int
    mode : {"direct", "residual"}
    record : bool
        Log every sample of every sub-environment (``LOG`` rows, then the controller's
        outputs in residual mode): :meth:`result` and rendering read the log.
    parallel : bool or None
        The loop over the sub-environments on every core (True), in turn (False), or (None)
        whichever is faster now: from :data:`PARALLEL_FROM` sub-environments on, both are
        timed on :data:`AUTO_TRIALS` calls every :data:`AUTO_EVERY`, and again at once when
        the kept loop's calls slow to :data:`AUTO_WORSE` times the other's (on a machine whose
        cores are busy with other work, waiting for a second core costs more than it gains).
    error_scale_m, reward_clip, actuator_penalty, residual_scale, depth_error_scale_m,
    max_episode_steps
        As :class:`~auvtrack.envs.tracking.TrackingEnv`.

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> b = Batch(load_scenario("paper"), 2)
    >>> obs = b.reset([1, 2])
    >>> obs.shape, obs.dtype
    ((2, 12), dtype('float32'))
    >>> obs, reward, terminated, truncated = b.step(np.zeros((2, 2)))
    >>> bool(np.all(reward <= 0.0)), terminated.tolist(), b.k.tolist()
    (True, [False, False], [1, 1])
    """

    def __init__(self, scenario, num_envs: int, mode: str = "direct", record: bool = False,
                 parallel: bool | None = None, error_scale_m: float = 1.0,
                 reward_clip: float = 25.0, actuator_penalty: float = 0.01,
                 residual_scale: tuple[float, ...] = (1.0, 2.0),
                 max_episode_steps: int | None = None, depth_error_scale_m: float = 0.25):
        from auvtrack.simulation import scenario as S
        from auvtrack.simulation.loop import check_timing, path_end

        if mode not in MODES:
            raise ValueError(f"action_mode must be one of {MODES}, got {mode!r}")
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) \
                or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        num_envs = int(num_envs)
        self.scenario = sc = scenario
        from auvtrack.scenarios.config import vehicle_dof_of

        # both environments, single and vector, come here
        self.six = six = vehicle_dof_of(sc) == 6
        self.depth_autopilot = S.depth_autopilot_of(sc) if six else None
        scale = tuple(float(v) for v in residual_scale)
        if len(scale) == 3 and not six:
            raise ValueError(f"residual_scale: three numbers (the third the depth channel's) "
                             f"need a 6-DOF vehicle; scenario {sc.name!r}'s is a horizontal-"
                             f"plane one, got {residual_scale!r}")
        if six and len(scale) == 2:
            scale += (PLANE_RESIDUAL_RAD,)
        if six and mode == "residual" and self.depth_autopilot is None:
            raise ValueError(f"scenario {sc.name!r}: the residual mode adds its third action "
                             "to the depth autopilot's stern-plane command, and the scenario "
                             "has no controller.depth_autopilot")
        if sc.controller.loop.computation_delay:
            raise ValueError(f"scenario {sc.name!r}: controller.loop.computation_delay is not "
                             "available in the environment (the action is applied in the "
                             "step it is given)")
        self.num_envs = num_envs
        self.mode = mode
        self.record = bool(record)
        self._auto = parallel is None and num_envs >= PARALLEL_FROM
        self.parallel = False if parallel is None else bool(parallel)
        self._calls = 0
        self._times: dict[bool, list[float]] = {False: [], True: []}
        self._kept = self._other = math.inf  # the kept loop's average call, the other's [s]
        simc = sc.simulation
        self.period = float(simc.controller_period_s)
        self.substeps = int(simc.substeps)
        # tracking: the scenario's duration; path following (los/ilos): its time limit, the
        # run ending earlier at the path's end (as auvtrack run's, simulation.loop.path_end)
        self.following = S.following(sc)
        self.duration = S.run_duration(sc)
        self.n = check_timing(self.duration, self.period, self.substeps)
        if max_episode_steps is not None and int(max_episode_steps) < 1:
            raise ValueError(f"max_episode_steps must be >= 1, got {max_episode_steps!r}")
        self.horizon = self.n if max_episode_steps is None else min(self.n,
                                                                    int(max_episode_steps))
        self.trajectory = S.trajectory_of(sc)
        self.path_end = path_end(self.trajectory, float(simc.settle_s), self.period) \
            if self.following else NO_PATH_END
        self.times = np.arange(self.n + 1) * self.period
        self.ref = np.ascontiguousarray(self.trajectory.sample(self.times))
        self.vehicle = S.vehicle_of(sc)
        self._faults = S.faults_of(sc)
        self._x0 = S.initial_state(sc)
        self._std, self._bias = S.sensors_of(sc).vectors()
        # the residual mode's controller: DI + PD with a bias-only element in each channel and
        # no law, so v_ad = W[0], which the action sets every step (the ideal compensator's
        # frame, auvtrack.control.ideal); in direct mode its state is carried but not used
        self.controller = S.ideal_compensator(sc).inner
        max_shaft = float(self.vehicle.max_shaft_speed)
        rudder = float(self.vehicle.rudder_limit)
        plane = float(self.vehicle.stern_plane_limit) if six else 0.0
        if mode == "direct":
            act_scale = np.array([max_shaft, rudder] + ([plane] if six else []))
            spec = OBS_DIRECT6_SPEC if six else OBS_DIRECT_SPEC
            time_slot = OBS_DIRECT.time_fraction
        else:
            act_scale = np.array(scale)
            spec = OBS_RESIDUAL6_SPEC if six else OBS_RESIDUAL_SPEC
            time_slot = OBS_RESIDUAL.time_fraction
        self.n_act = len(ACTION6) if six else len(ACTION)
        self.obs_names = tuple(n for n, _, _ in spec)
        self.obs_scale = np.array([s for _, _, s in spec])
        low = np.full(len(spec), -OBS_BOUND)
        high = np.full(len(spec), OBS_BOUND)
        low[time_slot], high[time_slot] = 0.0, 1.0  # the time fraction
        self.obs_low, self.obs_high = low.astype(np.float32), high.astype(np.float32)
        self.act_scale = act_scale
        # 6-DOF: the depth ordered at every sample (the depth autopilot's schedule, else the
        # scenario's depth), the autopilot's record (residual mode) and the log's layout
        self.depth_cmd = np.zeros(1)
        if six:
            sched = self.depth_autopilot
            self.depth_cmd = np.array([sched.depth_at(float(t)) if sched is not None else
                                       float(sc.environment.depth_m) for t in self.times])
        flying = six and mode == "residual"  # the depth autopilot flies the stern plane
        drec = depth_record(self.depth_autopilot if flying else None)
        self._log_layout = LOG6 if six else LOG
        self._meas_labels = MEASUREMENT6_LABELS if six else MEASUREMENT_LABELS
        if six:
            self._std, self._bias = S.sensors_of(sc).vectors(self._meas_labels)
        self.n_out = len(DI_OUT) if mode == "residual" else 0
        self.n_dout = len(DEPTH_OUT) if flying else 0
        lay = self._log_layout
        bound = simc.divergence_bound_m
        first = self._realise(0)  # the fault rows and the draws' shapes: the same every seed
        self.shared = EnvRecord(
            mode=MODES.index(mode), n=self.n, horizon=self.horizon, period=self.period,
            h=self.period / self.substeps, substeps=self.substeps, ref=self.ref,
            faults=first["faults"], bias=self._bias, std=self._std, noisy=first["noisy"],
            act_scale=act_scale, obs_scale=self.obs_scale, obs_low=low, obs_high=high,
            err_scale=float(error_scale_m), reward_clip=float(reward_clip),
            act_penalty=float(actuator_penalty),
            div_bound=math.inf if bound is None else float(bound), duration=self.duration,
            max_shaft=max_shaft, rudder_limit=rudder, ctrl=self.controller.record,
            record=self.record, follow=self.following, pe=self.path_end, six=six, depth=drec,
            depth_cmd=self.depth_cmd, depth_scale=float(depth_error_scale_m),
            plane_limit=plane, o_cmd=lay.shaft_speed_cmd, o_meas=lay.meas_x_n,
            o_out=len(lay), n_out=self.n_out, n_dout=self.n_dout)
        self.n_obs = len(spec)
        self.obs = np.zeros((num_envs, self.n_obs), dtype=np.float32)
        self.reward = np.zeros(num_envs)
        self.err = np.zeros(num_envs)
        self.depth_err = np.zeros(num_envs)
        self.status = np.zeros(num_envs, dtype=np.int64)
        self.k = np.zeros(num_envs, dtype=np.int64)
        self.done = np.zeros(num_envs, dtype=np.int64)
        self.run_seed = np.zeros(num_envs, dtype=np.int64)
        sub = self._sub(first)
        self.items: list[SubEnv] = [sub] * num_envs  # the Python side of each sub-environment
        self._subs = _new_list(sub, num_envs) if _compiled() else [sub] * num_envs
        self._shl = _new_list(self.shared, 1) if _compiled() else [self.shared]
        self.started = np.zeros(num_envs, dtype=bool)  # reset at least once
        self._all_started = False
        self._what = np.zeros(num_envs, dtype=np.int64)

    # ----- one run's realisation -------------------------------------------------------------
    def _realise(self, run_seed: int) -> dict[str, Any]:
        """The run's draws for ``run_seed``, as the evaluation run of ``auvtrack run`` makes
        them: its plant (current and waves, plant change, current steps), the sensor noise
        and the faults' noise bursts."""
        from auvtrack.simulation import scenario as S

        sc = self.scenario
        streams = S.rngs(int(run_seed))
        plant = S.make_plant(sc, streams["current"], streams["waves"], self.duration,
                             self._faults, changed=True)
        hooks = S.fault_hooks(sc, streams)
        rng = np.random.default_rng(streams["sensors"].bit_generator.seed_seq)
        noisy, noise, faults, fnoise = run_draws(self.n, self.period, self._std, rng, hooks,
                                                 N_MEAS6 if self.six else N_MEAS)
        return {"plant": plant.record, "noisy": noisy, "noise": noise, "faults": faults,
                "fnoise": fnoise}

    def _sub(self, r: dict[str, Any]) -> SubEnv:
        prec = r["plant"]
        fstate = np.zeros((5, max(10, r["faults"].shape[0])))
        x = np.array(self._x0, dtype=np.float64)
        y = np.zeros(len(self._meas_labels))
        cur = np.zeros(len(CURRENT))
        # the controller's initial state from sample 0's measurement, measured here on a copy
        # of the fault state (the kernel measures sample 0 again, identically, as the loop does)
        sense_plant(0.0, x, prec, self._bias, self._std, r["noisy"], r["noise"][0],
                    r["faults"], fstate.copy(), r["fnoise"], 0, cur, y)
        cst = self.controller.initial_state(0.0, y.copy())
        st = make_controller_state(cst)
        pst = make_controller_state(cst)
        n_out = len(DI_OUT)
        width = len(self._log_layout) + self.n_out + self.n_dout
        log = np.full((self.n + 1 if self.record else 1, width), np.nan)
        n_cmd = N_INPUT6 if self.six else N_INPUT
        ds = (self.depth_autopilot.initial_state(float(x[STATE6.z_d])) if self.n_dout
              else np.zeros(len(DEPTH_STATE)))
        return SubEnv(plant=prec, ps=make_plant6_scratch(prec) if self.six
                      else make_plant_scratch(prec),
                      st=st, pst=pst, csc=make_controller_scratch(st), noise=r["noise"],
                      fnoise=r["fnoise"], fstate=fstate, x=x, y=y, cmd=np.zeros(n_cmd),
                      cur=cur, out=np.zeros(n_out), pout=np.zeros(n_out),
                      pcmd=np.zeros(n_cmd), iv=np.zeros(len(IV), dtype=np.int64),
                      prog=np.zeros(len(PROGRESS)), log=log, ds=ds, pds=ds.copy(),
                      dout=np.zeros(len(DEPTH_OUT)), pdout=np.zeros(len(DEPTH_OUT)))

    def _place(self, i: int, run_seed: int) -> None:
        sub = self._sub(self._realise(run_seed))
        self.items[i] = sub
        if _compiled():
            _set_item(self._subs, i, sub)
        else:
            self._subs[i] = sub
        self.run_seed[i] = int(run_seed)
        self.started[i] = True

    # ----- stepping --------------------------------------------------------------------------
    def reset(self, run_seeds, mask: np.ndarray | None = None) -> np.ndarray:
        """Start a new episode of run seed ``run_seeds[i]`` in every sub-environment ``i`` of
        ``mask`` (all by default; the others are left as they are); returns the observations
        (the batch's own array: copy it to keep it)."""
        mask = np.ones(self.num_envs, dtype=bool) if mask is None else np.asarray(mask, bool)
        seeds = list(run_seeds)
        if len(seeds) != self.num_envs:
            raise ValueError(f"run_seeds must have {self.num_envs} entries, got {len(seeds)}")
        for i in np.flatnonzero(mask):
            self._place(int(i), int(seeds[i]))
        self._what[:] = np.where(mask, 1, 2)
        self._run(np.zeros((self.num_envs, self.n_act)))
        return self.obs

    def step(self, actions, reset_seeds: dict[int, int] | None = None):
        """One period of every sub-environment with ``actions`` (N, 2; (N, 3) with a 6-DOF
        vehicle); a sub-environment in
        ``reset_seeds`` (index -> run seed) starts a new episode instead (its action is not
        used, its reward is 0). Returns (obs, reward, terminated, truncated), the batch's own
        arrays but the two flags."""
        a = np.ascontiguousarray(actions, dtype=np.float64).reshape(self.num_envs, self.n_act)
        self._what[:] = 0
        for i, seed in (reset_seeds or {}).items():
            self._place(int(i), int(seed))
            self._what[i] = 1
        if not self._all_started:
            self._all_started = bool(np.all(self.started))
            if not self._all_started:
                raise RuntimeError("call reset() before step()")
        self._run(a)
        return self.obs, self.reward, self.done == TERMINATED, self.done == TRUNCATED

    def _run(self, actions: np.ndarray) -> None:
        args = (self._shl, self._subs, actions, self._what, self.obs, self.reward, self.err,
                self.depth_err, self.status, self.k, self.done)
        if not _compiled():
            _steps_serial(*args)
            return
        if not self._auto:
            self._call(self.parallel, args)
            return
        phase = self._calls % AUTO_EVERY
        self._calls += 1
        trial = 2 * (AUTO_TRIALS + 1)
        if phase >= trial:
            t0 = time.perf_counter()
            self._call(self.parallel, args)
            dt = time.perf_counter() - t0
            self._kept += AUTO_WEIGHT * (dt - self._kept)
            if self._kept > AUTO_WORSE * self._other:
                self._calls = 0  # time both again from the next call
            return
        par = phase % 2 == 1  # alternate, so that both meet the same load
        t0 = time.perf_counter()
        self._call(par, args)
        if phase >= 2:  # the first call of each warms it up
            self._times[par].append(time.perf_counter() - t0)
        if phase == trial - 1:
            med = {par: float(np.median(v)) for par, v in self._times.items()}
            self.parallel = med[True] < med[False]
            self._kept, self._other = med[self.parallel], med[not self.parallel]
            self._times = {False: [], True: []}

    @staticmethod
    def _call(parallel: bool, args) -> None:
        if parallel:
            _steps_parallel(*args, _num_threads())
        else:
            _steps_serial(*args)

    # ----- what an episode left -------------------------------------------------------------
    def log(self, i: int = 0) -> np.ndarray:
        """The log of sub-environment ``i``'s episode so far (rows 0..k; ``record`` only)."""
        if not self.record:
            raise RuntimeError("the batch does not log its samples (record=False)")
        return self.items[i].log[:int(self.k[i]) + 1]

    def result(self, i: int = 0):
        """Sub-environment ``i``'s episode so far as a
        :class:`~auvtrack.simulation.result.SimulationResult` (``record`` only): the plant
        state, the command and the measurement of every sample (``LOG``, of a 6-DOF vehicle
        ``LOG6``; the last sample repeats the last command), then in residual mode the DI + PD
        controller's outputs (``DI_OUT``) and, 6-DOF, the depth autopilot's (``DEPTH_OUT``,
        labelled ``depth_autopilot_...`` as in ``auvtrack run``), with the episode's
        status."""
        from auvtrack.simulation.loop import make_result

        log = self.log(i)
        last = log.shape[0] - 1
        labels = DI_OUT._fields if self.mode == "residual" else ()
        from auvtrack.control.controllers import DI_OUTPUT_UNITS

        class _Outputs:  # what make_result reads of a controller
            output_labels = labels
            output_units = DI_OUTPUT_UNITS if labels else ()

        status = STATUS[int(self.status[i])]
        message = "" if status == "ok" else f"episode ended: {status}"
        if status == "diverged":  # auvtrack run's message
            from auvtrack.simulation.loop import divergence_message

            message = divergence_message(float(self.err[i]),
                                         self.scenario.simulation.divergence_bound_m,
                                         self.times[last], "cross-track error"
                                         if self.following else "position error")
        if status == "broached":  # auvtrack run's message
            x = self.items[i].log[last]
            message = (f"the vehicle broached: depth {x[LOG6.z_d]:.3f} m, above "
                       f"{self.items[i].plant.broach_depth:.3f} m, at t = "
                       f"{self.times[last]:.3f} s")
        if status == "incomplete":  # auvtrack run's message
            from auvtrack.guidance.paths import COMPLETION_TOLERANCE_M

            message = (f"the path's end was not reached within the time limit of "
                       f"{self.times[last]:.1f} s (progress "
                       f"{self.items[i].prog[PROGRESS.s]:.1f} of "
                       f"{self.path_end.end_s + COMPLETION_TOLERANCE_M:.1f} m)")
        return make_result(self.times, self.items[i].log, last, _Outputs, {"mode": self.mode},
                           self.period, self.substeps, self.duration, int(self.run_seed[i]),
                           status, message, "compiled" if _compiled() else "python",
                           six=self.six, depth_outputs=self.n_dout > 0)


def _compiled() -> bool:
    from auvtrack._jit import engine_name

    return engine_name() == "compiled"
