"""Controllers for the tracking loop, all sharing the same guidance (outer loop).

* ``DIController``: approximate dynamic inversion with the nominal model + PD on the
  reference-model error + the model's feedforward (paper eq. 8-9), with an optional LSSVM
  element per channel, frozen or adapted online.  The names ``di-pd``,
  ``di-pd-lssvm-frozen`` and ``adaptive-lssvm`` are three configurations of it.
* ``PIDController``: a classic PID heading autopilot with PI speed control (baseline).

Controllers are immutable descriptions; the loop owns their state (``initial_state`` /
``update``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np

from auvtrack._jit import jit
from auvtrack._layout import layout, units
from auvtrack.control.adaptive import (
    MAX_FEATURES,
    NO_ELEMENT,
    AdaptationContext,
    ElementRecord,
    LawRecord,
    LSSVMElement,
    adapt_kernel,
    element_beta,
    element_input,
    law_record,
    law_step,
)
from auvtrack.control.nominal import NominalModel, NominalRecord, invert_heading, invert_speed
from auvtrack.control.nominal import speed_accel as nominal_speed_accel
from auvtrack.control.reference_model import (
    ChannelGains,
    ReferenceModel,
    RefModelRecord,
    ref_accel,
    ref_shaped_input,
    ref_step,
)
from auvtrack.guidance.outer_loop import (
    REF,
    GuidanceMode,
    GuidanceParams,
    GuidanceRecord,
    GuidanceState,
    guidance_kernel,
    guidance_record,
    guidance_references,
)
from auvtrack.guidance.trajectory import TRAJ, Trajectory, TrajectoryRecord, trajectory_kernel
from auvtrack.vehicles.measurements import MEAS, N_MEAS
from auvtrack.vehicles.remus100 import INPUT, N_INPUT

CHANNELS = ("speed", "heading")

# the DI controller's outputs (logged every sample), name and unit
_DI_OUTPUTS = (
    ("s_vehicle", "m"), ("s_rate_vehicle", "m/s"), ("s_ref", "m"), ("xm_s", "m"),
    ("xmd_s", "m/s"), ("e_s", "m"), ("ed_s", "m/s"), ("v_s", "m/s^2"), ("vbar_s", "m/s^2"),
    ("vad_s", "m/s^2"), ("vach_s", "m/s^2"),
    ("psi_unwrapped", "rad"), ("heading_ref", "rad"), ("xm_psi", "rad"), ("xmd_psi", "rad/s"),
    ("e_psi", "rad"), ("ed_psi", "rad/s"), ("v_psi", "rad/s^2"), ("vbar_psi", "rad/s^2"),
    ("vad_psi", "rad/s^2"), ("vach_psi", "rad/s^2"),
    ("w_norm_s", "-"), ("w_norm_psi", "-"), ("adapt_s", "-"), ("adapt_psi", "-"),
    ("e_along", "m"), ("e_cross", "m"), ("north_ref", "m"), ("east_ref", "m"),
    ("current_north_est", "m/s"), ("current_east_est", "m/s"),
    ("w_change_s", "-"), ("w_change_psi", "-"), ("vad_learned_s", "m/s^2"),
    ("vad_learned_psi", "rad/s^2"),
)
DI_OUT = layout("DIOutput", [n for n, _ in _DI_OUTPUTS], units=[u for _, u in _DI_OUTPUTS])
DI_OUTPUT_LABELS, DI_OUTPUT_UNITS = DI_OUT._fields, units(DI_OUT)

# the PID baseline's outputs, name and unit
_PID_OUTPUTS = (
    ("psi_unwrapped", "rad"), ("heading_ref", "rad"), ("e_psi_pid", "rad"), ("speed_ref", "m/s"),
    ("e_u_pid", "m/s"), ("e_along", "m"), ("e_cross", "m"), ("north_ref", "m"), ("east_ref", "m"),
)
PID_OUT = layout("PIDOutput", [n for n, _ in _PID_OUTPUTS], units=[u for _, u in _PID_OUTPUTS])
PID_OUTPUT_LABELS, PID_OUTPUT_UNITS = PID_OUT._fields, units(PID_OUT)

# what channel_kernel writes: the pseudo-control v, v_bar (before v_ad), v_ad, e, e'
CHANNEL_OUT = layout("ChannelOutput", "v vbar v_ad e ed")

# the built-in controllers' own state as the kernels hold it: the two reference models
# (x_m, x_m'), the unwrapped heading, the PID's two integrals
CS = layout("ControllerState", "xm_s xmd_s xm_psi xmd_psi psi int_psi int_u",
            units=("m", "m/s", "rad", "rad/s", "rad", "rad s", "m"))
CS_XMS0, CS_XMS1, CS_XMP0, CS_XMP1, CS_PSI, CS_INTPSI, CS_INTU = CS  # the older names


@jit
def wrap_pi(a):
    """Wrap an angle to [-pi, pi) (Numba's float % has Python's semantics).

    Examples
    --------
    >>> round(wrap_pi(3.5 * math.pi), 12)
    -1.570796326795
    """
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class LoopOptions:
    """Loop-level options of the DI controller (off by default).

    ``thrust_critical_margin`` > 0 switches on the thrust-critical ramp rule of the speed
    channel. While the plan accelerates and the thrust it needs at the end of the ramp (nominal
    model: the planned acceleration at the cruise speed plus the estimated current taken as a
    head current) exceeds ``1 - margin`` of the maximum thrust, the PD correction may not
    throttle back: the command is full thrust unless the vehicle is ahead of the plan by at
    least ``thrust_critical_lead_m``, and then no less than the plan's own feedforward thrust.
    Why: on such a ramp there is no thrust left to win back ground lost to a throttle-back
    (the derivative term answering a wave-induced surge, say), so every one becomes a
    permanent along-track lag at the start of the cruise. Both DI controllers get the rule;
    it does not change what the adaptive element is told (hedging still sees v - v_ach).

    Examples
    --------
    >>> LoopOptions().thrust_critical_margin
    0.0
    """

    thrust_critical_margin: float = 0.0
    thrust_critical_lead_m: float = 0.15

    def __post_init__(self) -> None:
        m, lead = self.thrust_critical_margin, self.thrust_critical_lead_m
        for name, v in (("thrust_critical_margin", m), ("thrust_critical_lead_m", lead)):
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ValueError(f"controller.loop.{name} must be a finite number, got {v!r}")
        if not 0.0 <= m < 1.0:
            raise ValueError(f"controller.loop.thrust_critical_margin must be in [0, 1), got {m!r}")
        if lead < 0.0:
            raise ValueError(f"controller.loop.thrust_critical_lead_m must be >= 0, got {lead!r}")


@dataclass
class DIState:
    guidance: GuidanceState
    xm_s: tuple[float, float]
    xm_psi: tuple[float, float]
    psi: float  # unwrapped heading
    w_s: np.ndarray | None
    w_psi: np.ndarray | None
    y_filtered: np.ndarray | None = None


@dataclass(frozen=True)
class ChannelDesign:
    """One channel of the DI controller: gains (K_p = K_m1, K_D = K_m2), optional LSSVM
    element and adaptation law (None = frozen)."""

    gains: ChannelGains
    element: LSSVMElement | None = None
    law: Any = None
    v_saturation: float = 1.0  # |v_bar| limit used for the element's input


class ChannelRecord(NamedTuple):
    """One channel as the kernels read it: reference model, |v_bar| limit, element, law."""

    rm: RefModelRecord
    v_sat: float
    element: ElementRecord
    law: LawRecord


def channel_record(design: ChannelDesign, ref_model: ReferenceModel) -> ChannelRecord:
    el = NO_ELEMENT if design.element is None else design.element.record
    law = law_record(design.law) if design.element is not None else law_record(None)
    return ChannelRecord(rm=ref_model.record, v_sat=float(design.v_saturation), element=el,
                         law=law)


# a channel a controller does not have (the PID's record carries two: Numba needs one type)
NO_CHANNEL = channel_record(ChannelDesign(ChannelGains(1.0, 1.0)),
                            ReferenceModel(ChannelGains(1.0, 1.0), 1.0))


@jit
def channel_kernel(ch, xm0, xm1, x, xd, r_in, w, beta, xb, z, d2, kbits, res, psi):
    """The pseudo-control of one channel (paper eq. 8-9, e = x - x_m) into ``res``
    (``CHANNEL_OUT``): v, v_bar, v_ad, e, e'. v = x_m'' - K_p e - K_D e' + v_ad,
    v_ad = W^T beta(x_bar), v_bar the saturated pseudo-control before v_ad is added; ``beta``
    is written when there is an element; the rest scratch."""
    e, ed = x - xm0, xd - xm1
    kp, kd = ch.rm.kp, ch.rm.kd
    v_base = ref_accel(ch.rm, xm0, xm1, r_in, 0.0) - kp * e - kd * ed
    vbar = min(max(v_base, -ch.v_sat), ch.v_sat)
    v_ad = 0.0
    if ch.element.has:
        element_input(ch.element, x, xd, e, ed, vbar, psi, xb)
        element_beta(xb, ch.element, beta, z, d2, kbits)
        acc = 0.0
        for i in range(w.shape[0]):
            acc += w[i] * beta[i]
        v_ad = acc
    res[CHANNEL_OUT.v] = v_base + v_ad
    res[CHANNEL_OUT.vbar] = vbar
    res[CHANNEL_OUT.v_ad] = v_ad
    res[CHANNEL_OUT.e] = e
    res[CHANNEL_OUT.ed] = ed


@jit
def learned_kernel(w, w0, beta, has):
    """(||W - W0||, (W - W0)^T beta)."""
    if not has:
        return 0.0, 0.0
    n2 = 0.0
    dot = 0.0
    for i in range(w.shape[0]):
        d = w[i] - w0[i]
        n2 += d * d
        dot += d * beta[i]
    return math.sqrt(n2), dot


@jit
def _norm(w, has):
    if not has:
        return 0.0
    acc = 0.0
    for i in range(w.shape[0]):
        acc += w[i] * w[i]
    return math.sqrt(acc)


def channel_pseudo_control(design: ChannelDesign, ref_model: ReferenceModel, xm, x: float,
                           xd: float, r_in: float, w, psi: float = 0.0):
    """Pseudo-control of one channel (paper eq. 8-9 with the sign convention e = x - x_m).

    v = x_m'' - K_p e - K_D e' + v_ad, v_ad = W^T beta(x_bar), x_bar the element's input
    (``LSSVMElement.features``: [x, x', e, e', v_bar] or [cos psi, sin psi, x', e, e', v_bar])
    with v_bar the saturated pseudo-control before v_ad is added and psi the heading [rad].

    Returns (v, v_bar, v_ad, e, e', beta or None).
    """
    ch = channel_record(design, ref_model)
    if w is None:
        ch = ch._replace(element=NO_ELEMENT)
    n = 1 if not ch.element.has else ch.element.w0.shape[0]
    beta = np.empty(n)
    res = np.empty(len(CHANNEL_OUT))
    w_arr = np.zeros(1) if w is None else np.ascontiguousarray(w, dtype=np.float64)
    xm0, xm1 = xm
    channel_kernel(ch, float(xm0), float(xm1), float(x), float(xd), float(r_in), w_arr,
                   beta, np.zeros(MAX_FEATURES), np.empty(MAX_FEATURES), np.empty(n),
                   np.empty(n, dtype=np.int64), res, float(psi))
    v, vbar, v_ad, e, ed = (float(res[q]) for q in CHANNEL_OUT)
    return v, vbar, v_ad, e, ed, beta if ch.element.has else None


def adapt_channel(design: ChannelDesign, w, beta, e: float, ed: float, dt: float,
                  saturated: bool = False, ramp: bool = False):
    """One period of the channel's adaptation law; (W, activity). No law: W unchanged."""
    if design.law is None or w is None or beta is None:
        return w, 0.0
    return law_step(design.law, w, beta, e, ed,
                    AdaptationContext(dt=dt, saturated=saturated, ramp=ramp),
                    design.element.weights0)


class PIDRecord(NamedTuple):
    """The PID baseline's gains as the kernels read them (:class:`PIDGains`)."""

    kp: float
    ki: float
    kd: float
    kp_u: float
    ki_u: float
    k_along: float
    int_limit: float  # |int e| limit [rad s]
    int_u_limit: float


NO_PID = PIDRecord(kp=0.0, ki=0.0, kd=0.0, kp_u=0.0, ki_u=0.0, k_along=0.0, int_limit=0.0,
                   int_u_limit=0.0)


class ControllerRecord(NamedTuple):
    """A built-in controller as the kernels read it (``kind`` 1: DI, 2: PID). Build it by
    keyword: the fields after ``period`` default to "none" (the PID has no channels, no loop
    options and a DI controller no PID gains)."""

    kind: int
    nominal: NominalRecord
    guidance: GuidanceRecord
    trajectory: TrajectoryRecord
    period: float
    speed: ChannelRecord = NO_CHANNEL
    heading: ChannelRecord = NO_CHANNEL
    hedging: bool = False
    wave_filter_s: float = 0.0
    wave_a: float = 0.0
    tc_margin: float = 0.0
    tc_lead: float = 0.0
    v_peak: float = 0.0
    t_ramp: float = 0.0
    t_stop: float = 0.0
    pid: PIDRecord = NO_PID


class ControllerState(NamedTuple):
    """A built-in controller's state as the kernels hold it (:func:`make_controller_state`),
    updated in place: its own (``CS``), the guidance's estimator (``GS``), the wave-filtered
    measurement (``MEAS``) and the two channels' element weights W (one zero when there is
    no element)."""

    cs: np.ndarray
    gs: np.ndarray
    yf: np.ndarray
    w_s: np.ndarray
    w_p: np.ndarray


class ControllerScratch(NamedTuple):
    """Scratch of one controller sample (:func:`make_controller_scratch`): the plan at ``t``
    (``TRAJ``), the channel references (``REF``), a channel's result (``CHANNEL_OUT``), the
    element's raw and scaled inputs (``MAX_FEATURES``), the measurement the controller uses
    (``MEAS``), the two channels' beta, and the element kernels' float and int64 scratch."""

    traj: np.ndarray
    ref: np.ndarray
    res: np.ndarray
    xb: np.ndarray
    ym: np.ndarray
    z: np.ndarray
    beta_s: np.ndarray
    beta_p: np.ndarray
    ebuf: np.ndarray
    kbits: np.ndarray


def make_controller_state(st: DIState | PIDState) -> ControllerState:
    """A built-in controller's state (``DIState`` or ``PIDState``) as the kernels' arrays
    (copies).

    Examples
    --------
    >>> st = make_controller_state(PIDState(GuidanceState(), 0.5, 0.1, 0.0))
    >>> float(st.cs[CS.psi]), float(st.cs[CS.int_psi]), st.yf.shape
    (0.5, 0.1, (10,))
    """
    cs = np.zeros(len(CS))
    cs[CS.psi] = st.psi
    gs = st.guidance.to_array()
    if isinstance(st, PIDState):
        cs[CS.int_psi], cs[CS.int_u] = st.int_psi, st.int_u
        return ControllerState(cs=cs, gs=gs, yf=np.zeros(N_MEAS), w_s=np.zeros(1),
                               w_p=np.zeros(1))
    cs[CS.xm_s], cs[CS.xmd_s] = st.xm_s
    cs[CS.xm_psi], cs[CS.xmd_psi] = st.xm_psi
    yf = np.zeros(N_MEAS) if st.y_filtered is None else np.array(st.y_filtered, dtype=float)
    w_s = np.zeros(1) if st.w_s is None else np.array(st.w_s, dtype=float)
    w_p = np.zeros(1) if st.w_psi is None else np.array(st.w_psi, dtype=float)
    return ControllerState(cs=cs, gs=gs, yf=yf, w_s=w_s, w_p=w_p)


state_arrays = make_controller_state  # the older name (it unpacks as (cs, gs, yf, w_s, w_p))


def make_controller_scratch(st: ControllerState) -> ControllerScratch:
    """Scratch for :func:`controller_update` with the weights of state ``st``.

    Examples
    --------
    >>> st = make_controller_state(PIDState(GuidanceState(), 0.0, 0.0, 0.0))
    >>> sc = make_controller_scratch(st)
    >>> sc.ref.shape == (len(REF),), sc.kbits.dtype
    (True, dtype('int64'))
    """
    n = max(st.w_s.shape[0], st.w_p.shape[0])
    return ControllerScratch(traj=np.empty(len(TRAJ)), ref=np.empty(len(REF)),
                             res=np.empty(len(CHANNEL_OUT)), xb=np.empty(MAX_FEATURES),
                             ym=np.empty(N_MEAS), z=np.empty(MAX_FEATURES),
                             beta_s=np.empty(st.w_s.shape[0]), beta_p=np.empty(st.w_p.shape[0]),
                             ebuf=np.empty(n), kbits=np.empty(n, dtype=np.int64))


@jit
def di_update(t, y, c, st, sc, cmd, out):
    """One sample of :class:`DIController`: guidance, reference models, pseudo-controls,
    inversion (with the thrust-critical rule), adaptation; ``cmd`` (``INPUT``) and ``out``
    (``DI_OUT``) written, the state ``st`` (:class:`ControllerState`) updated in place; ``sc``
    scratch (:class:`ControllerScratch`)."""
    d, ref, res, xb, ym, z = sc.traj, sc.ref, sc.res, sc.xb, sc.ym, sc.z
    beta_s, beta_p, ebuf, kbits = sc.beta_s, sc.beta_p, sc.ebuf, sc.kbits
    cs, gs, yf, w_s, w_p = st.cs, st.gs, st.yf, st.w_s, st.w_p
    nm = c.nominal
    st_psi = cs[CS.psi]
    psi = st_psi + wrap_pi(y[MEAS.psi] - st_psi)
    for q in range(N_MEAS):
        ym[q] = y[q]
    if c.wave_filter_s > 0.0:
        a = c.wave_a
        for q in range(N_MEAS):
            yu = psi if q == MEAS.psi else y[q]
            yf[q] = yf[q] + a * (yu - yf[q])
            ym[q] = yf[q]
        psi = yf[MEAS.psi]
    guidance_kernel(t, ym, c.trajectory, c.guidance, c.period, gs, d, ref)
    u, v, r = ym[MEAS.u], ym[MEAS.v], ym[MEAS.r]
    sp, hd = c.speed, c.heading
    # speed channel
    rs = ref_shaped_input(sp.rm, ref[REF.s_ref], ref[REF.s_rate_ref], ref[REF.s_accel_ref])
    xms0, xms1 = cs[CS.xm_s], cs[CS.xmd_s]
    channel_kernel(sp, xms0, xms1, ref[REF.s_vehicle], ref[REF.s_rate_vehicle], rs, w_s, beta_s,
                   xb, z, ebuf, kbits, res, psi)
    vs, vbar_s, vad_s = res[CHANNEL_OUT.v], res[CHANNEL_OUT.vbar], res[CHANNEL_OUT.v_ad]
    es, eds = res[CHANNEL_OUT.e], res[CHANNEL_OUT.ed]
    n, _ = invert_speed(nm, u, vs)
    if c.tc_margin > 0.0 and ref[REF.s_accel_ref] > 0.0:  # the thrust-critical ramp rule
        m11, xuu, kt, nmax = nm.m11, nm.x_uu, nm.thrust_coefficient, nm.max_shaft_speed
        u_end = c.v_peak + math.hypot(ref[REF.current_north], ref[REF.current_east])
        need = m11 * ref[REF.s_accel_ref] - xuu * u_end * u_end
        if need > (1.0 - c.tc_margin) * (kt * nmax * nmax):
            if ref[REF.e_along] < c.tc_lead:
                n = nmax
            else:
                uw = max(0.0, ref[REF.water_speed_ref])
                t_plan = m11 * ref[REF.s_accel_ref] - xuu * uw * uw
                n = max(n, math.copysign(math.sqrt(abs(t_plan) / kt), t_plan))
    shaft_cmd = n
    vach_s = nominal_speed_accel(nm, u, n)
    # heading channel
    rp = ref_shaped_input(hd.rm, ref[REF.heading_ref], ref[REF.heading_rate_ff],
                          ref[REF.heading_accel_ff])
    xmp0, xmp1 = cs[CS.xm_psi], cs[CS.xmd_psi]
    channel_kernel(hd, xmp0, xmp1, psi, r, rp, w_p, beta_p, xb, z, ebuf, kbits, res, psi)
    vp, vbar_p, vad_p = res[CHANNEL_OUT.v], res[CHANNEL_OUT.vbar], res[CHANNEL_OUT.v_ad]
    ep, edp = res[CHANNEL_OUT.e], res[CHANNEL_OUT.ed]
    rudder_cmd, vach_p = invert_heading(nm, u, v, r, vp)
    sat_s = abs(vs - vach_s) > 1e-9
    sat_p = abs(vp - vach_p) > 1e-9
    ramp = t < c.t_ramp or t >= c.t_stop  # outside the constant-speed part
    has_s, has_p = sp.element.has, hd.element.has
    _, learned_s = learned_kernel(w_s, sp.element.w0, beta_s, has_s)
    _, learned_p = learned_kernel(w_p, hd.element.w0, beta_p, has_p)
    act_s = adapt_kernel(sp.law, w_s, sp.element.w0, beta_s, es, eds, c.period, sat_s, ramp,
                         ebuf) if has_s else 0.0
    act_p = adapt_kernel(hd.law, w_p, hd.element.w0, beta_p, ep, edp, c.period, sat_p, ramp,
                         ebuf) if has_p else 0.0
    hs = (vs - vach_s) if c.hedging else 0.0
    hp = (vp - vach_p) if c.hedging else 0.0
    cs[CS.xm_s], cs[CS.xmd_s] = ref_step(sp.rm, xms0, xms1, rs, hs)
    cs[CS.xm_psi], cs[CS.xmd_psi] = ref_step(hd.rm, xmp0, xmp1, rp, hp)
    cs[CS.psi] = psi  # the unwrapped heading (filtered with the wave filter on)
    if c.guidance.mode != GuidanceMode.TRACKING:  # in tracking the guidance left the plan in d
        trajectory_kernel(t, c.trajectory, d)
    cmd[INPUT.shaft_speed_cmd] = shaft_cmd
    cmd[INPUT.rudder_angle_cmd] = rudder_cmd
    out[DI_OUT.s_vehicle] = ref[REF.s_vehicle]
    out[DI_OUT.s_rate_vehicle] = ref[REF.s_rate_vehicle]
    out[DI_OUT.s_ref] = ref[REF.s_ref]
    out[DI_OUT.xm_s] = xms0
    out[DI_OUT.xmd_s] = xms1
    out[DI_OUT.e_s] = es
    out[DI_OUT.ed_s] = eds
    out[DI_OUT.v_s] = vs
    out[DI_OUT.vbar_s] = vbar_s
    out[DI_OUT.vad_s] = vad_s
    out[DI_OUT.vach_s] = vach_s
    out[DI_OUT.psi_unwrapped] = psi
    out[DI_OUT.heading_ref] = ref[REF.heading_ref]
    out[DI_OUT.xm_psi] = xmp0
    out[DI_OUT.xmd_psi] = xmp1
    out[DI_OUT.e_psi] = ep
    out[DI_OUT.ed_psi] = edp
    out[DI_OUT.v_psi] = vp
    out[DI_OUT.vbar_psi] = vbar_p
    out[DI_OUT.vad_psi] = vad_p
    out[DI_OUT.vach_psi] = vach_p
    out[DI_OUT.w_norm_s] = _norm(w_s, has_s)
    out[DI_OUT.w_norm_psi] = _norm(w_p, has_p)
    out[DI_OUT.adapt_s] = act_s
    out[DI_OUT.adapt_psi] = act_p
    out[DI_OUT.e_along] = ref[REF.e_along]
    out[DI_OUT.e_cross] = ref[REF.e_cross]
    out[DI_OUT.north_ref] = d[TRAJ.north]
    out[DI_OUT.east_ref] = d[TRAJ.east]
    out[DI_OUT.current_north_est] = ref[REF.current_north]
    out[DI_OUT.current_east_est] = ref[REF.current_east]
    out[DI_OUT.w_change_s], _ = learned_kernel(w_s, sp.element.w0, beta_s, has_s)
    out[DI_OUT.w_change_psi], _ = learned_kernel(w_p, hd.element.w0, beta_p, has_p)
    out[DI_OUT.vad_learned_s] = learned_s
    out[DI_OUT.vad_learned_psi] = learned_p


@jit
def pid_update(t, y, c, st, sc, cmd, out):
    """One sample of :class:`PIDController` (see there): ``cmd`` (``INPUT``) and ``out``
    (``PID_OUT``) written, the state ``st`` (its ``cs`` and ``gs``) updated in place; ``sc``
    scratch (its ``traj`` and ``ref``)."""
    d, ref = sc.traj, sc.ref
    cs, gs = st.cs, st.gs
    period = c.period
    g = c.pid
    nm = c.nominal
    guidance_kernel(t, y, c.trajectory, c.guidance, period, gs, d, ref)
    psi = cs[CS.psi] + wrap_pi(y[MEAS.psi] - cs[CS.psi])
    e = ref[REF.heading_ref] - psi
    ed = ref[REF.heading_rate_ff] - y[MEAS.r]
    lim = g.int_limit
    int_psi = min(max(cs[CS.int_psi] + e * period, -lim), lim)
    rudder = -(g.kp * e + g.ki * int_psi + g.kd * ed)
    rlim = nm.rudder_limit
    rudder = min(max(rudder, -rlim), rlim)
    u_ref = max(0.0, ref[REF.water_speed_ref] - g.k_along * ref[REF.e_along])
    eu = u_ref - y[MEAS.u]
    n_trim = math.sqrt(max(0.0, -nm.x_uu * u_ref * u_ref) / nm.thrust_coefficient)
    ulim = g.int_u_limit
    int_u = min(max(cs[CS.int_u] + eu * period, -ulim), ulim)
    shaft = n_trim + g.kp_u * eu + g.ki_u * int_u
    nmax = nm.max_shaft_speed
    shaft = min(max(shaft, -nmax), nmax)
    if c.guidance.mode != GuidanceMode.TRACKING:  # in tracking the guidance left the plan in d
        trajectory_kernel(t, c.trajectory, d)
    cmd[INPUT.shaft_speed_cmd] = shaft
    cmd[INPUT.rudder_angle_cmd] = rudder
    out[PID_OUT.psi_unwrapped] = psi
    out[PID_OUT.heading_ref] = ref[REF.heading_ref]
    out[PID_OUT.e_psi_pid] = e
    out[PID_OUT.speed_ref] = u_ref
    out[PID_OUT.e_u_pid] = eu
    out[PID_OUT.e_along] = ref[REF.e_along]
    out[PID_OUT.e_cross] = ref[REF.e_cross]
    out[PID_OUT.north_ref] = d[TRAJ.north]
    out[PID_OUT.east_ref] = d[TRAJ.east]
    cs[CS.psi] = psi
    cs[CS.int_psi] = int_psi
    cs[CS.int_u] = int_u


@jit
def controller_update(t, y, c, st, sc, cmd, out):
    """:func:`di_update` or :func:`pid_update` by ``c.kind``."""
    if c.kind == 1:
        di_update(t, y, c, st, sc, cmd, out)
    else:
        pid_update(t, y, c, st, sc, cmd, out)


@dataclass(frozen=True)
class DIController:
    """Approximate dynamic inversion + PD + (adaptive) LSSVM compensation.

    Parameters
    ----------
    trajectory : Trajectory
    guidance : GuidanceParams
    nominal : NominalModel
    speed, heading : ChannelDesign
    period : float
        Controller period [s] (the reference model is discretised for it).
    wave_filter_s : float
        Time constant [s] of a first-order low-pass on the measurements the controller uses
        (0: off). Wave-frequency motion (about 2.5 rad/s at sea state 2) is what the vehicle
        should ride, not fight with rudder and propeller.
    hedging : bool
        Pseudo-control hedging: the reference model is moved by v - v_ach, the part of the
        pseudo-control the modified inversion could not deliver, so neither the PD nor the
        adaptive element tries to make up for saturation.
    name : str
    """

    trajectory: Trajectory
    guidance: GuidanceParams
    nominal: NominalModel
    speed: ChannelDesign
    heading: ChannelDesign
    period: float
    hedging: bool = True
    name: str = "adaptive-lssvm"
    wave_filter_s: float = 0.0
    loop: LoopOptions = LoopOptions()
    output_labels: tuple[str, ...] = DI_OUTPUT_LABELS
    output_units: tuple[str, ...] = DI_OUTPUT_UNITS
    _ref_s: ReferenceModel = field(init=False, repr=False, default=None)  # type: ignore
    _ref_psi: ReferenceModel = field(init=False, repr=False, default=None)  # type: ignore

    def __post_init__(self) -> None:
        object.__setattr__(self, "_ref_s", ReferenceModel(self.speed.gains, self.period))
        object.__setattr__(self, "_ref_psi", ReferenceModel(self.heading.gains, self.period))

    @cached_property
    def record(self) -> ControllerRecord:
        """The kernels' typed record of this controller (:class:`ControllerRecord`)."""
        pr = self.trajectory.profile
        wf = float(self.wave_filter_s)
        return ControllerRecord(
            kind=1, nominal=self.nominal.record,
            guidance=guidance_record(self.guidance, float(self.period)),
            trajectory=self.trajectory.record, period=float(self.period),
            speed=channel_record(self.speed, self._ref_s),
            heading=channel_record(self.heading, self._ref_psi), hedging=bool(self.hedging),
            wave_filter_s=wf, wave_a=min(1.0, self.period / wf) if wf > 0 else 0.0,
            tc_margin=float(self.loop.thrust_critical_margin),
            tc_lead=float(self.loop.thrust_critical_lead_m), v_peak=float(pr.peak_speed),
            t_ramp=float(pr.accel_time), t_stop=float(pr.accel_time + pr.cruise_time))

    def initial_state(self, t0: float, y0: np.ndarray) -> DIState:
        d = self.trajectory.at(t0)
        psi0 = d.heading + wrap_pi(y0[MEAS.psi] - d.heading)
        gs = GuidanceState()
        ref = guidance_references(t0, y0, self.trajectory, self.guidance, gs, self.period)
        w_s = None if self.speed.element is None else self.speed.element.weights0.copy()
        w_psi = None if self.heading.element is None else self.heading.element.weights0.copy()
        yf = np.array(y0, dtype=float)
        yf[MEAS.psi] = psi0
        return DIState(guidance=gs, xm_s=(ref.s_vehicle, ref.s_rate_vehicle),
                       xm_psi=(psi0, y0[MEAS.r]), psi=psi0, w_s=w_s, w_psi=w_psi, y_filtered=yf)

    def update(self, t: float, y: np.ndarray, st: DIState):
        """One sample (one kernel call, :func:`di_update`): (command, new state, outputs)."""
        ks = make_controller_state(st)
        cmd, out = np.empty(N_INPUT), np.empty(len(DI_OUT))
        di_update(float(t), np.ascontiguousarray(y, dtype=np.float64), self.record, ks,
                  make_controller_scratch(ks), cmd, out)
        cs = ks.cs
        st.guidance.set_from(ks.gs)  # the guidance state is shared, as the loop expects
        new = DIState(guidance=st.guidance, xm_s=(float(cs[CS.xm_s]), float(cs[CS.xmd_s])),
                      xm_psi=(float(cs[CS.xm_psi]), float(cs[CS.xmd_psi])),
                      psi=float(cs[CS.psi]), w_s=None if st.w_s is None else ks.w_s,
                      w_psi=None if st.w_psi is None else ks.w_p,
                      y_filtered=None if st.y_filtered is None else ks.yf)
        return cmd, new, out


# ----- PID baseline ----------------------------------------------------------------------------


@dataclass(frozen=True)
class PIDGains:
    """Classic autopilot gains. Heading: rudder = -(kp e + ki int e + kd e') [rad per rad],
    with e = psi_ref - psi (a negative rudder turns to starboard on REMUS 100). Speed: shaft =
    n_trim(U_ref) + kp_u e_u + ki_u int e_u [rad/s per m/s]; U_ref adds k_along * (-e_along)."""

    kp: float = 4.0
    ki: float = 0.5
    kd: float = 1.0
    kp_u: float = 800.0
    ki_u: float = 50.0
    k_along: float = 1.5
    integral_limit: float = 0.3  # anti-windup: |ki * int e| <= this [rad]


@dataclass
class PIDState:
    guidance: GuidanceState
    psi: float
    int_psi: float
    int_u: float


@dataclass(frozen=True)
class PIDController:
    """PID heading autopilot with PI speed control on the same guidance."""

    trajectory: Trajectory
    guidance: GuidanceParams
    nominal: NominalModel
    gains: PIDGains
    period: float
    name: str = "pid"
    output_labels: tuple[str, ...] = PID_OUTPUT_LABELS
    output_units: tuple[str, ...] = PID_OUTPUT_UNITS

    def initial_state(self, t0, y0) -> PIDState:
        d = self.trajectory.at(t0)
        return PIDState(GuidanceState(), d.heading + wrap_pi(y0[MEAS.psi] - d.heading), 0.0,
                        0.0)

    @cached_property
    def record(self) -> ControllerRecord:
        """The kernels' typed record of this controller (:class:`ControllerRecord`)."""
        g = self.gains
        return ControllerRecord(
            kind=2, nominal=self.nominal.record,
            guidance=guidance_record(self.guidance, float(self.period)),
            trajectory=self.trajectory.record, period=float(self.period),
            pid=PIDRecord(kp=float(g.kp), ki=float(g.ki), kd=float(g.kd), kp_u=float(g.kp_u),
                          ki_u=float(g.ki_u), k_along=float(g.k_along),
                          int_limit=g.integral_limit / g.ki if g.ki > 0 else 0.0,
                          int_u_limit=100.0 / g.ki_u if g.ki_u > 0 else 0.0))

    def update(self, t, y, st: PIDState):
        """One sample (one kernel call, :func:`pid_update`)."""
        ks = make_controller_state(st)
        cmd, out = np.empty(N_INPUT), np.empty(len(PID_OUT))
        pid_update(float(t), np.ascontiguousarray(y, dtype=np.float64), self.record, ks,
                   make_controller_scratch(ks), cmd, out)
        cs = ks.cs
        st.guidance.set_from(ks.gs)
        return cmd, PIDState(st.guidance, float(cs[CS.psi]), float(cs[CS.int_psi]),
                             float(cs[CS.int_u])), out
