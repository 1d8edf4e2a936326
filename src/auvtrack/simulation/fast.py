"""A compiled fast path of the closed loop, equal to :func:`auvtrack.simulation.loop.simulate`.

:func:`simulate_fast` takes the same arguments and returns the same
:class:`~auvtrack.simulation.result.SimulationResult` (labels, units, config, status, message) as
the reference loop. It unpacks the frozen descriptions (vehicle, current realisation, wave field,
trajectory, guidance, controller) into float64 arrays once per run, pre-draws the sensor noise
with the same generator calls in the same order, and runs the whole loop (sensors, guidance,
reference models, inversion, LSSVM element, adaptation, RK4 plant with waves and current,
logging into a preallocated array) in one Numba-compiled function with no allocation per step
(:mod:`auvtrack.simulation.fast_kernels`).

Why Numba and not a NumPy batch dimension: one run of ``paper`` is ~600 controller samples of a
few hundred scalar operations each plus a 300-centre kernel vector and 60x12 wave strips; in
NumPy each of these is a handful of tiny-array calls at ~1 us of interpreter overhead apiece, so
only batches of hundreds of runs amortise it, and a single run (tuning, the CLI) would not get
faster at all. A compiled scalar loop is fast for one run and stays simple to check against the
reference operation by operation.

Supported: :class:`~auvtrack.control.controllers.DIController` (no element, frozen element,
:class:`~auvtrack.control.adaptive.PaperLaw` or any
:class:`~auvtrack.control.robust_laws.RobustLaw` with a ball projection on either channel, any
wave filter / hedging) and :class:`~auvtrack.control.controllers.PIDController`; a
:class:`~auvtrack.environment.current.CurrentRealisation`, no current, or either wrapped in a
:class:`~auvtrack.simulation.faults.SteppedCurrent`; a
:class:`~auvtrack.environment.waves.WaveField` or no waves; no ``extra_load``; no hooks or
:class:`~auvtrack.simulation.faults.FaultHooks` (every fault kind; noise bursts are pre-drawn
from the hooks' generator in the reference's order). Anything else (an ellipsoidal projection,
the ``SmoothDeadZone`` wrapper, other hooks, a custom controller) runs the reference loop
instead, and :func:`unsupported_reason` / the ``notice`` callback say
why. The two paths agree to 1e-9 on every logged signal (``tests/simulation/test_fast_path.py``).
"""

from __future__ import annotations

import logging
import math

import numpy as np

from auvtrack.control.adaptive import LSSVMElement, PaperLaw
from auvtrack.control.controllers import DIController, PIDController
from auvtrack.control.robust_laws import RobustLaw
from auvtrack.environment.current import CurrentRealisation
from auvtrack.environment.waves import REMUS_AXIAL_ADDED_MASS_COEFFICIENT, WATER_DENSITY, WaveField
from auvtrack.guidance.outer_loop import GUIDANCE_MODES
from auvtrack.guidance.paths import _TablePath
from auvtrack.guidance.trajectory import CirclePath, TimedProfile, Trajectory, TrapezoidalSpeedProfile
from auvtrack.simulation import fast_kernels as K
from auvtrack.simulation.faults import FaultHooks, SteppedCurrent
from auvtrack.simulation.loop import (
    _first_nonfinite,
    check_run_inputs,
    divergence_message,
    make_result,
    simulate,
)
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.result import SimulationResult
from auvtrack.simulation.sensors import MEASUREMENT_LABELS, SensorParams

__all__ = ["simulate_fast", "unsupported_reason", "jit_mode"]

_log = logging.getLogger(__name__)


def jit_mode() -> str:
    """How the kernels run: ``"numba"`` (cached), ``"numba-nocache"`` or ``"python"``."""
    return K.JIT_MODE


def unsupported_reason(plant, controller, hooks=None) -> str:
    """Why the fast path cannot run this configuration ("" if it can).

    Examples
    --------
    >>> from auvtrack.simulation.loop import OpenLoop
    >>> from auvtrack.vehicles import Remus100Params
    >>> unsupported_reason(Plant(Remus100Params()), OpenLoop(lambda t: (0.0, 0.0)))
    'controller OpenLoop is not supported'
    """
    if hooks is not None and type(hooks) is not FaultHooks:
        return f"hooks ({type(hooks).__name__}) are not supported"
    if hooks is not None and any(f.kind not in _FAULT_CODES for f in hooks.faults):
        return "fault kinds other than " + ", ".join(_FAULT_CODES) + " in hooks are not supported"
    if type(plant) is not Plant:
        return f"plant {type(plant).__name__} is not supported"
    if plant.extra_load is not None:
        return "plant.extra_load is not supported"
    cur = plant.current
    if type(cur) is SteppedCurrent:
        if any(f.kind != "current-step" for f in cur.steps):
            return "SteppedCurrent with faults other than current-step is not supported"
        cur = cur.base
    if cur is not None and type(cur) is not CurrentRealisation:
        return f"current {type(cur).__name__} is not supported"
    if plant.waves is not None and type(plant.waves) is not WaveField:
        return f"waves {type(plant.waves).__name__} is not supported"
    if type(controller) is PIDController:
        return _trajectory_reason(controller.trajectory)
    if type(controller) is not DIController:
        return f"controller {type(controller).__name__} is not supported"
    for name, ch in (("speed", controller.speed), ("heading", controller.heading)):
        if ch.element is not None and type(ch.element) is not LSSVMElement:
            return f"{name} element {type(ch.element).__name__} is not supported"
        law = ch.law
        if law is not None and not (type(law) is PaperLaw or (
                isinstance(law, RobustLaw) and law.projection_scale is None)):
            what = type(law).__name__ + (" with an ellipsoidal projection"
                                         if isinstance(law, RobustLaw) else "")
            return f"{name} adaptation law {what} is not supported"
    return _trajectory_reason(controller.trajectory)


def _trajectory_reason(traj) -> str:
    if type(traj) is not Trajectory:
        return f"trajectory {type(traj).__name__} is not supported"
    path, prof = traj.path, traj.profile
    if type(path) is not CirclePath and not isinstance(path, _TablePath):
        return f"path {type(path).__name__} is not supported"
    if type(prof) not in (TrapezoidalSpeedProfile, TimedProfile):
        return f"speed profile {type(prof).__name__} is not supported"
    return ""


# ----- packing ---------------------------------------------------------------------------------
def _vehicle_vector(p) -> np.ndarray:
    v = np.empty(K.N_VEHICLE)
    m = p.mass
    v[K.V_M] = m
    v[K.V_XUU], v[K.V_XVR], v[K.V_XRR] = p.x_uu, p.x_vr, p.x_rr
    v[K.V_YVV], v[K.V_YRR], v[K.V_YUV], v[K.V_YUR], v[K.V_YUUDR] = (
        p.y_vv, p.y_rr, p.y_uv, p.y_ur, p.y_uudr)
    v[K.V_NVV], v[K.V_NRR], v[K.V_NUV], v[K.V_NUR], v[K.V_NUUDR] = (
        p.n_vv, p.n_rr, p.n_uv, p.n_ur, p.n_uudr)
    v[K.V_S] = p.fin_lift_scale
    v[K.V_KT] = p.thrust_coefficient
    v[K.V_M11] = m - p.x_udot
    m22, m23 = m - p.y_vdot, -p.y_rdot
    m32, m33 = -p.n_vdot, p.izz - p.n_rdot
    v[K.V_M22], v[K.V_M23], v[K.V_M32], v[K.V_M33] = m22, m23, m32, m33
    v[K.V_DET] = m22 * m33 - m23 * m32
    v[K.V_NMAX] = p.max_shaft_speed
    v[K.V_TSHAFT] = p.shaft_time_constant_s
    v[K.V_RLIM] = p.rudder_limit
    v[K.V_TRUDDER] = p.rudder_time_constant_s
    v[K.V_RATE] = p.rudder_rate_limit
    return v


def _trajectory_vector(traj: Trajectory) -> np.ndarray:
    """The trajectory as the kernels' ``tp``: header slots, then a path table (any path but
    the circle), then a timed profile's table."""
    pr, path = traj.profile, traj.path
    circle = type(path) is CirclePath
    n_path = 0 if circle else path.table.shape[0]
    timed = type(pr) is TimedProfile
    n_prof = pr.table.shape[0] if timed else 0
    t = np.zeros(K.N_TRAJ + 4 * n_path + 3 * n_prof)
    if timed:
        t[K.T_PMODE], t[K.T_PDT], t[K.T_PNROW] = 1.0, pr.dt, n_prof
        t[K.T_POFF] = K.N_TRAJ + 4 * n_path
        t[K.N_TRAJ + 4 * n_path:] = pr.table.ravel()
        t[K.T_VP], t[K.T_TA], t[K.T_TC] = pr.peak_speed, pr.accel_time, pr.cruise_time
        t[K.T_DUR], t[K.T_LEN] = pr.duration, pr.length
    else:
        t[K.T_A], t[K.T_D], t[K.T_VP] = pr.accel, pr._dec, pr.peak_speed
        t[K.T_TA], t[K.T_TC], t[K.T_DUR] = pr.accel_time, pr.cruise_time, pr.duration
        t[K.T_ACCD], t[K.T_LEN] = pr.accel_distance, pr.length
    if circle:
        t[K.T_PHI0] = math.radians(path.start_angle_deg)
        t[K.T_SIGN] = 1.0 if path.clockwise else -1.0
        t[K.T_R], t[K.T_CN], t[K.T_CE] = path.radius, path.centre[0], path.centre[1]
        t[K.T_K] = path.curvature(0.0)
    else:
        t[K.T_KIND], t[K.T_PLEN], t[K.T_CLOSED] = 1.0, path.length, float(path.closed)
        t[K.T_DH], t[K.T_DS], t[K.T_NROW] = path.lap_heading, path.ds, n_path
        t[K.N_TRAJ:K.N_TRAJ + 4 * n_path] = path.table.ravel()
    return t


def _guidance_vector(g, period: float) -> np.ndarray:
    v = np.empty(K.N_GUID)
    v[K.G_LOOK] = g.lookahead_m
    v[K.G_SMAX] = math.sin(math.radians(g.max_crab_deg))
    v[K.G_FSTART], v[K.G_FSPEED] = g.fade_start_m_s, g.fade_speed_m_s
    v[K.G_ACUR] = min(1.0, period / g.current_filter_s)
    v[K.G_ADRIFT] = min(1.0, period / g.drift_filter_s)
    v[K.G_CURCOMP] = float(bool(g.current_compensation))
    v[K.G_DRIFTCOMP] = float(bool(g.drift_compensation))
    v[K.G_MODE] = float(GUIDANCE_MODES.index(g.mode))
    v[K.G_KAPPA] = g.ilos_kappa
    return v


_DUMMY_CENTRES = np.zeros((6, 1))  # transposed (dim, n), as the kernels take the centres


def _no_element():
    """(centres, feature mean, feature scale, W0) of a channel without an element."""
    return _DUMMY_CENTRES, np.zeros(6), np.ones(6), np.zeros(1)


def _channel_into(cp, o, design, ref_model, period):
    g = design.gains
    cp[o + K.CH_KP], cp[o + K.CH_KD] = g.k_p, g.k_d
    phi, gam = ref_model._phi, ref_model._gam
    cp[o + K.CH_P00], cp[o + K.CH_P01] = phi[0, 0], phi[0, 1]
    cp[o + K.CH_P10], cp[o + K.CH_P11] = phi[1, 0], phi[1, 1]
    cp[o + K.CH_G0], cp[o + K.CH_G1] = gam[0], gam[1]
    cp[o + K.CH_VSAT] = design.v_saturation
    el, law = design.element, design.law
    cp[o + K.CH_HAS_EL] = float(el is not None)
    cp[o + K.CH_INV2S2] = el._inv2s2 if el is not None else 0.0
    cp[o + K.CH_HAS_LAW] = float(law is not None)
    if el is not None:
        cp[o + K.CH_INPUTS] = {"paper": 0.0, "stationary": 1.0}[el.inputs]
    if law is not None:
        cp[o + K.CH_FREEZE] = float(law.freeze_when_saturated)
        cp[o + K.CH_NORM] = float(law.normalise)
        cp[o + K.CH_RAMP_HOLD] = float(not law.adapt_during_ramp)
        p12, p22 = law.pb()
        cp[o + K.CH_GAMMA_DT] = law.gamma * period
        cp[o + K.CH_DEADZONE] = law.dead_zone
        cp[o + K.CH_P12], cp[o + K.CH_P22] = p12, p22
        # PaperLaw = RobustLaw with every option off
        cp[o + K.CH_PROJ_R], cp[o + K.CH_DZ_DELTA] = math.inf, -1.0
        if isinstance(law, RobustLaw):
            cp[o + K.CH_BASE] = {"none": 0.0, "sigma": 1.0, "emod": 2.0}[law.base]
            cp[o + K.CH_SIGMA], cp[o + K.CH_KAPPA] = law.sigma, law.kappa
            cp[o + K.CH_PROJ_R] = law.projection_radius
            cp[o + K.CH_PROJ_EPS] = law.projection_epsilon
            if law.smooth_dead_zone_delta is not None:
                cp[o + K.CH_DZ_DELTA] = law.smooth_dead_zone_delta
    if el is None:
        return _no_element()
    return (np.ascontiguousarray(np.asarray(el.centres, dtype=np.float64).T),
            np.ascontiguousarray(el.feature_mean, dtype=np.float64),
            np.ascontiguousarray(el.feature_scale, dtype=np.float64),
            np.ascontiguousarray(el.weights0, dtype=np.float64))


def _controller_vectors(controller):
    """Parameters (cp), the element arrays, and the kernel's controller kind."""
    cp = np.zeros(K.N_CTRL)
    nom = controller.nominal
    period = float(controller.period)
    cp[K.C_M11], cp[K.C_XUU], cp[K.C_KT], cp[K.C_NMAX] = (
        nom.m11, nom.x_uu, nom.thrust_coefficient, nom.max_shaft_speed)
    cp[K.C_IZZ], cp[K.C_NRR], cp[K.C_NUR], cp[K.C_NUV] = nom.i_zz, nom.n_rr, nom.n_ur, nom.n_uv
    cp[K.C_RGAIN], cp[K.C_RLIM], cp[K.C_MINU] = (
        nom.rudder_gain, nom.rudder_limit, nom.min_inversion_speed)
    cp[K.C_PERIOD] = period
    if type(controller) is PIDController:
        g = controller.gains
        cp[K.C_PID_KP], cp[K.C_PID_KI], cp[K.C_PID_KD] = g.kp, g.ki, g.kd
        cp[K.C_PID_KPU], cp[K.C_PID_KIU], cp[K.C_PID_KALONG] = g.kp_u, g.ki_u, g.k_along
        cp[K.C_PID_LIM] = g.integral_limit / g.ki if g.ki > 0 else 0.0
        cp[K.C_PID_ULIM] = 100.0 / g.ki_u if g.ki_u > 0 else 0.0
        return cp, _no_element(), _no_element(), 2
    cp[K.C_HEDGE] = float(bool(controller.hedging))
    cp[K.C_TC_MARGIN] = controller.loop.thrust_critical_margin
    cp[K.C_TC_LEAD] = controller.loop.thrust_critical_lead_m
    cp[K.C_VPEAK] = controller.trajectory.profile.peak_speed
    pr = controller.trajectory.profile
    cp[K.C_TRAMP], cp[K.C_TSTOP] = pr.accel_time, pr.accel_time + pr.cruise_time
    cp[K.C_WFILT] = controller.wave_filter_s
    if controller.wave_filter_s > 0:
        cp[K.C_WFA] = min(1.0, controller.period / controller.wave_filter_s)
    el_s = _channel_into(cp, 0, controller.speed, controller._ref_s, period)
    el_p = _channel_into(cp, K.C_HEAD, controller.heading, controller._ref_psi, period)
    return cp, el_s, el_p, 1


def _controller_state(controller, cstate):
    """The reference controller's initial state as the kernel's arrays (cs, yf, w_s, w_p)."""
    cs = np.zeros(K.N_CSTATE)
    gs = cstate.guidance
    cs[K.S_CN], cs[K.S_CE], cs[K.S_DRIFT] = gs.current_north, gs.current_east, gs.drift
    cs[K.S_INIT] = float(bool(gs.initialised))
    cs[K.S_SPATH], cs[K.S_YINT] = gs.s_path, gs.y_int
    cs[K.S_PSI] = cstate.psi
    if type(controller) is PIDController:
        cs[K.S_INTPSI], cs[K.S_INTU] = cstate.int_psi, cstate.int_u
        return cs, np.zeros(10), np.zeros(1), np.zeros(1)
    cs[K.S_XMS0], cs[K.S_XMS1] = cstate.xm_s
    cs[K.S_XMP0], cs[K.S_XMP1] = cstate.xm_psi
    yf = np.zeros(10) if cstate.y_filtered is None else np.array(cstate.y_filtered, dtype=float)
    w_s = np.zeros(1) if cstate.w_s is None else np.array(cstate.w_s, dtype=float)
    w_p = np.zeros(1) if cstate.w_psi is None else np.array(cstate.w_psi, dtype=float)
    return cs, yf, w_s, w_p


def _wave_arrays(plant: Plant):
    strips = plant.strips
    sx = np.ascontiguousarray(strips.x, dtype=np.float64)
    sv = np.ascontiguousarray(strips.volume, dtype=np.float64)
    svx = sv * sx
    dx = float(sx[1] - sx[0]) if sx.size > 1 else 0.0
    # the rotation recurrence needs equal spacing; hull_strips makes it so
    uniform = bool(sx.size > 1 and np.allclose(np.diff(sx), dx, rtol=1e-12, atol=0.0))
    w = plant.waves
    if w is None or w.n_components == 0:
        return False, np.zeros((7, 0)), sx, sv, svx, uniform, dx, 0.0, 0.0
    wv = np.empty((7, w.n_components))
    wv[0] = w.omega
    wv[1] = -w._acc_amplitude * np.exp(-w.wavenumber * float(plant.depth_m))
    wv[2], wv[3], wv[4] = w._kx, w._ky, w.phase
    wv[5], wv[6] = w.cos_direction, w.sin_direction
    # Plant.wave_load uses the defaults of WaveField.loads
    coef_axial = WATER_DENSITY * (1.0 + REMUS_AXIAL_ADDED_MASS_COEFFICIENT)
    coef_lateral = WATER_DENSITY * (1.0 + 1.0)
    return True, wv, sx, sv, svx, uniform, dx, coef_axial, coef_lateral


def _current_arrays(plant: Plant):
    """(has base current, speed, direction, dt, steps) with SteppedCurrent unwrapped."""
    c = plant.current
    steps = np.zeros((0, 5))
    if type(c) is SteppedCurrent:
        steps = np.array([[f.start_s, f.end_s, f.delta_speed_m_s,
                           math.radians(f.delta_direction_deg), math.radians(c.direction_to_deg)]
                          for f in c.steps if f.kind == "current-step"]).reshape(-1, 5)
        c = c.base
    if c is None:
        return False, np.zeros(2), np.zeros(2), 1.0, steps
    return (True, np.ascontiguousarray(c.speed), np.ascontiguousarray(c.direction_to_rad),
            float(c.dt_s), steps)


_FAULT_CODES = {"rudder-jam": K.F_JAM, "thrust-loss": K.F_THRUST, "sensor-dropout": K.F_DROPOUT,
                "noise-burst": K.F_NOISE}


def _fault_arrays(hooks, n: int, period: float):
    """FaultHooks as kernel rows (kind, start, end, value, signal index) and the noise bursts'
    draws, taken from ``hooks.rng`` in the reference's order (sample by sample, fault by
    fault), before the loop."""
    if hooks is None:
        return np.zeros((0, 5)), np.zeros(1)
    rows = []
    for f in hooks.faults:
        j = MEASUREMENT_LABELS.index(f.signal) if f.kind in ("sensor-dropout", "noise-burst") \
            else 0
        value = {"rudder-jam": f.angle_rad, "thrust-loss": math.sqrt(1.0 - f.fraction),
                 "sensor-dropout": 0.0, "noise-burst": f.std}[f.kind]
        rows.append([_FAULT_CODES[f.kind], f.start_s, f.end_s, value, j])
    faults = np.array(rows, dtype=float).reshape(-1, 5)
    bursts = [f for f in hooks.faults if f.kind == "noise-burst" and f.std > 0]
    draws = []
    if bursts:
        time = np.arange(n + 1) * period
        for t in time:
            for f in bursts:
                if f.active(float(t)):
                    draws.append(hooks.rng.standard_normal())
    return faults, np.array(draws + [0.0])


def _reference_mode(reference, divergence_bound_m, n, period):
    """Divergence reference: 0 none, 1 a Trajectory's ``position`` (in the kernel), 2 sampled."""
    if divergence_bound_m is None or reference is None:
        return 0, 0.0, np.zeros(K.N_TRAJ), np.zeros((1, 2))
    owner = getattr(reference, "__self__", None)
    if type(owner) is Trajectory and getattr(reference, "__func__", None) is Trajectory.position:
        return 1, float(divergence_bound_m), _trajectory_vector(owner), np.zeros((1, 2))
    times = np.arange(n + 1) * period
    ref = np.array([reference(t) for t in times], dtype=float).reshape(n + 1, 2)
    return 2, float(divergence_bound_m), np.zeros(K.N_TRAJ), ref


def _measure0(x, current, std, bias, noise_row, noisy):
    """sensors.measure at t = 0 with the pre-drawn noise row."""
    psi, u, v = x[2], x[3], x[4]
    c, s = math.cos(psi), math.sin(psi)
    y = np.array([x[0], x[1], psi, u, v, x[5], c * u - s * v + current[0],
                  s * u + c * v + current[1], x[6], x[7]])
    y += bias
    if noisy:
        y += std * noise_row
    return y


# ----- entry point -----------------------------------------------------------------------------
def simulate_fast(plant: Plant, controller, x0: np.ndarray, duration_s: float,
                  controller_period_s: float = 0.05, substeps: int = 2,
                  sensors: SensorParams | None = None, rng: np.random.Generator | None = None,
                  divergence_bound_m: float | None = None, reference=None,
                  config: dict | None = None, seed: int | None = None, hooks=None,
                  notice=None) -> SimulationResult:
    """Run the closed loop compiled; same arguments and result as ``loop.simulate``.

    Parameters
    ----------
    plant, controller, x0, duration_s, controller_period_s, substeps, sensors, rng,
    divergence_bound_m, reference, config, seed, hooks
        As :func:`auvtrack.simulation.loop.simulate`.
    notice : callable, optional
        Called with one line when the configuration is not supported and the reference loop
        runs instead (the line is also logged at INFO level on this module's logger).

    Returns
    -------
    SimulationResult
        Identical labels, units, config, status and message to the reference loop; the signals
        agree to rounding (1e-9 is tested). ``engine`` is ``"compiled"``, or ``"python"`` where
        the reference loop ran instead (unsupported configuration, or Numba missing).

    Notes
    -----
    With noisy sensors the generator is drawn ``standard_normal(10)`` once per sample, in
    order, before the loop, as the reference draws it during the loop; a run that stops early
    (diverged, non-finite) has then consumed the draws of the remaining samples too.

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> from auvtrack.simulation import scenario as S
    >>> sc = load_scenario("paper")
    >>> st = S.rngs(1)
    >>> plant = S.make_plant(sc, st["current"], st["waves"], 5.0)
    >>> res = simulate_fast(plant, S.make_controller(sc, "di-pd"), S.initial_state(sc), 5.0)
    >>> res.status, res.data.shape, res.engine
    ('ok', (101, 55), 'compiled')
    """
    reason = unsupported_reason(plant, controller, hooks)
    if reason:
        msg = f"fast path not used ({reason}); running the reference loop"
        _log.info(msg)
        if notice is not None:
            notice(msg)
        return simulate(plant, controller, x0, duration_s, controller_period_s, substeps,
                        sensors, rng, divergence_bound_m, reference, config, seed, hooks)
    n, sensors, std, bias, x = check_run_inputs(duration_s, controller_period_s, substeps, x0,
                                                sensors, rng)
    noisy = bool(rng is not None and np.any(std > 0))
    if noisy:
        noise = np.empty((n + 1, 10))
        for k in range(n + 1):  # the reference's calls, one per sample, in order
            noise[k] = rng.standard_normal(10)
    else:
        noise = np.zeros((1, 10))
    y0 = _measure0(x, plant.current_ned(0.0), std, bias, noise[0], noisy)
    faults, fnoise = _fault_arrays(hooks, n, float(controller_period_s))
    if faults.shape[0]:  # the kernel redoes this on sample 0 with its own fault state
        K.measurement_faults(0.0, y0, faults, np.zeros((5, max(10, faults.shape[0]))), fnoise, 0)
    cstate = controller.initial_state(0.0, y0)
    cs, yf, w_s, w_p = _controller_state(controller, cstate)
    cp, (cen_s, mean_s, scale_s, w0_s), (cen_p, mean_p, scale_p, w0_p), kind = \
        _controller_vectors(controller)
    tp = _trajectory_vector(controller.trajectory)
    gp = _guidance_vector(controller.guidance, float(controller.period))
    has_waves, wv, sx, sv, svx, uniform, dx, coef_ax, coef_lat = _wave_arrays(plant)
    has_current, cur_speed, cur_dir, cur_dt, steps = _current_arrays(plant)
    div_mode, div_bound, div_tp, div_ref = _reference_mode(reference, divergence_bound_m, n,
                                                           controller_period_s)
    n_out = len(controller.output_labels)
    log = np.full((n + 1, 20 + n_out), np.nan)
    vp = _vehicle_vector(plant.vehicle)
    if plant.changed is not None:  # Plant.vehicle_at: both sets and the time of the change
        vp = np.concatenate([vp, _vehicle_vector(plant.changed), [float(plant.change_start_s)]])
    last, status_code, err = K.closed_loop(
        n, float(controller_period_s), substeps, x, vp, cur_speed,
        cur_dir, cur_dt, has_current, steps, faults, fnoise, has_waves, wv, sx, sv, svx, uniform,
        dx, coef_ax, coef_lat,
        bias, std, noisy, noise, kind, cs, yf, cp, tp, gp, w_s, w_p, w0_s, w0_p, cen_s, mean_s,
        scale_s, cen_p, mean_p, scale_p, div_mode, div_bound, div_tp, div_ref, log)
    time = np.arange(n + 1) * controller_period_s
    status, message = "ok", ""
    if status_code == 1:
        row = log[last]
        bad = _first_nonfinite(row, row[:8], row[8:10], row[10:20], row[20:],
                               controller.output_labels)
        status, message = "nonfinite", f"non-finite {bad} at t = {time[last]:.3f} s"
    elif status_code == 2:
        status = "diverged"
        message = divergence_message(err, divergence_bound_m, time[last])
    weights = None
    if kind == 1:
        weights = {"speed": w_s if controller.speed.element is not None else None,
                   "heading": w_p if controller.heading.element is not None else None}
    # kernels interpreted (no Numba) are not the compiled loop: say which one ran
    engine = "compiled" if K.JIT_MODE.startswith("numba") else "python"
    return make_result(time, log, last, controller, config, controller_period_s, substeps,
                       duration_s, seed, status, message, engine, final_weights=weights)
