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
from auvtrack.control.adaptive import (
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
    GuidanceMode,
    GuidanceParams,
    GuidanceRecord,
    GuidanceState,
    guidance_kernel,
    guidance_record,
    guidance_references,
)
from auvtrack.guidance.trajectory import Trajectory, TrajectoryRecord, trajectory_kernel

CHANNELS = ("speed", "heading")

DI_OUTPUT_LABELS = (
    "s_vehicle", "s_rate_vehicle", "s_ref", "xm_s", "xmd_s", "e_s", "ed_s", "v_s", "vbar_s",
    "vad_s", "vach_s",
    "psi_unwrapped", "heading_ref", "xm_psi", "xmd_psi", "e_psi", "ed_psi", "v_psi", "vbar_psi",
    "vad_psi", "vach_psi",
    "w_norm_s", "w_norm_psi", "adapt_s", "adapt_psi",
    "e_along", "e_cross", "north_ref", "east_ref", "current_north_est", "current_east_est",
    "w_change_s", "w_change_psi", "vad_learned_s", "vad_learned_psi",
)
DI_OUTPUT_UNITS = (
    "m", "m/s", "m", "m", "m/s", "m", "m/s", "m/s^2", "m/s^2", "m/s^2", "m/s^2",
    "rad", "rad", "rad", "rad/s", "rad", "rad/s", "rad/s^2", "rad/s^2", "rad/s^2", "rad/s^2",
    "-", "-", "-", "-",
    "m", "m", "m", "m", "m/s", "m/s",
    "-", "-", "m/s^2", "rad/s^2",
)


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
    return ChannelRecord(ref_model.record, float(design.v_saturation), el, law)


@jit
def channel_kernel(ch, xm0, xm1, x, xd, r_in, w, beta, xb, z, d2, kbits, res, psi):
    """The pseudo-control of one channel (paper eq. 8-9, e = x - x_m) into ``res``: v, v_bar,
    v_ad, e, e'. v = x_m'' - K_p e - K_D e' + v_ad, v_ad = W^T beta(x_bar), v_bar the
    saturated pseudo-control before v_ad is added; ``beta`` is written when there is an
    element; the rest scratch."""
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
    res[0] = v_base + v_ad
    res[1] = vbar
    res[2] = v_ad
    res[3] = e
    res[4] = ed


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
    res = np.empty(5)
    w_arr = np.zeros(1) if w is None else np.ascontiguousarray(w, dtype=np.float64)
    channel_kernel(ch, float(xm[0]), float(xm[1]), float(x), float(xd), float(r_in), w_arr,
                   beta, np.zeros(6), np.empty(6), np.empty(n), np.empty(n, dtype=np.int64), res,
                   float(psi))
    v, vbar, v_ad, e, ed = (float(q) for q in res)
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
    kp: float
    ki: float
    kd: float
    kp_u: float
    ki_u: float
    k_along: float
    int_limit: float  # |int e| limit [rad s]
    int_u_limit: float


NO_PID = PIDRecord(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


class ControllerRecord(NamedTuple):
    """A built-in controller as the kernels read it (``kind`` 1: DI, 2: PID)."""

    kind: int
    nominal: NominalRecord
    guidance: GuidanceRecord
    trajectory: TrajectoryRecord
    speed: ChannelRecord
    heading: ChannelRecord
    period: float
    hedging: bool
    wave_filter_s: float
    wave_a: float
    tc_margin: float
    tc_lead: float
    v_peak: float
    t_ramp: float
    t_stop: float
    pid: PIDRecord


# the controller's own state as the kernels hold it: reference models, unwrapped heading, PID
CS_XMS0, CS_XMS1, CS_XMP0, CS_XMP1, CS_PSI, CS_INTPSI, CS_INTU = range(7)


@jit
def di_update(t, y, c, cs, gs, yf, w_s, w_p, beta_s, beta_p, ebuf, kbits, work, cmd, out):
    """One sample of :class:`DIController`: guidance, reference models, pseudo-controls,
    inversion (with the thrust-critical rule), adaptation; ``cmd`` (2,) and ``out``
    (``DI_OUTPUT_LABELS``) written, the state ``cs``, ``gs``, ``yf``, ``w_s``, ``w_p`` updated in
    place; ``work`` (>= 48), ``ebuf``, ``kbits`` scratch."""
    d = work[0:8]
    ref = work[8:21]
    res = work[21:26]
    xb = work[26:32]
    ym = work[32:42]
    z = work[42:48]
    nm = c.nominal
    st_psi = cs[CS_PSI]
    psi = st_psi + wrap_pi(y[2] - st_psi)
    for q in range(10):
        ym[q] = y[q]
    if c.wave_filter_s > 0.0:
        a = c.wave_a
        for q in range(10):
            yu = psi if q == 2 else y[q]
            yf[q] = yf[q] + a * (yu - yf[q])
            ym[q] = yf[q]
        psi = yf[2]
    guidance_kernel(t, ym, c.trajectory, c.guidance, c.period, gs, d, ref)
    u, v, r = ym[3], ym[4], ym[5]
    sp, hd = c.speed, c.heading
    # speed channel
    rs = ref_shaped_input(sp.rm, ref[2], ref[3], ref[4])
    xms0, xms1 = cs[CS_XMS0], cs[CS_XMS1]
    channel_kernel(sp, xms0, xms1, ref[0], ref[1], rs, w_s, beta_s, xb, z, ebuf, kbits, res, psi)
    vs, vbar_s, vad_s, es, eds = res[0], res[1], res[2], res[3], res[4]
    n, _ = invert_speed(nm, u, vs)
    if c.tc_margin > 0.0 and ref[4] > 0.0:  # the thrust-critical ramp rule (LoopOptions)
        m11, xuu, kt, nmax = nm.m11, nm.x_uu, nm.thrust_coefficient, nm.max_shaft_speed
        u_end = c.v_peak + math.hypot(ref[11], ref[12])
        need = m11 * ref[4] - xuu * u_end * u_end
        if need > (1.0 - c.tc_margin) * (kt * nmax * nmax):
            if ref[8] < c.tc_lead:
                n = nmax
            else:
                uw = max(0.0, ref[10])
                t_plan = m11 * ref[4] - xuu * uw * uw
                n = max(n, math.copysign(math.sqrt(abs(t_plan) / kt), t_plan))
    shaft_cmd = n
    vach_s = nominal_speed_accel(nm, u, n)
    # heading channel
    rp = ref_shaped_input(hd.rm, ref[5], ref[6], ref[7])
    xmp0, xmp1 = cs[CS_XMP0], cs[CS_XMP1]
    channel_kernel(hd, xmp0, xmp1, psi, r, rp, w_p, beta_p, xb, z, ebuf, kbits, res, psi)
    vp, vbar_p, vad_p, ep, edp = res[0], res[1], res[2], res[3], res[4]
    rudder_cmd, vach_p = invert_heading(nm, u, v, r, vp)
    sat_s = abs(vs - vach_s) > 1e-9
    sat_p = abs(vp - vach_p) > 1e-9
    ramp = t < c.t_ramp or t >= c.t_stop  # outside the constant-speed part
    has_s, has_p = sp.element.has, hd.element.has
    learned_s = learned_kernel(w_s, sp.element.w0, beta_s, has_s)[1]
    learned_p = learned_kernel(w_p, hd.element.w0, beta_p, has_p)[1]
    act_s = adapt_kernel(sp.law, w_s, sp.element.w0, beta_s, es, eds, c.period, sat_s, ramp,
                         ebuf) if has_s else 0.0
    act_p = adapt_kernel(hd.law, w_p, hd.element.w0, beta_p, ep, edp, c.period, sat_p, ramp,
                         ebuf) if has_p else 0.0
    hs = (vs - vach_s) if c.hedging else 0.0
    hp = (vp - vach_p) if c.hedging else 0.0
    cs[CS_XMS0], cs[CS_XMS1] = ref_step(sp.rm, xms0, xms1, rs, hs)
    cs[CS_XMP0], cs[CS_XMP1] = ref_step(hd.rm, xmp0, xmp1, rp, hp)
    cs[CS_PSI] = psi  # the unwrapped heading (filtered with the wave filter on)
    if c.guidance.mode != GuidanceMode.TRACKING:  # tracking: the guidance left the plan at t in d
        trajectory_kernel(t, c.trajectory, d)
    cmd[0] = shaft_cmd
    cmd[1] = rudder_cmd
    vals = (ref[0], ref[1], ref[2], xms0, xms1, es, eds, vs, vbar_s, vad_s, vach_s,
            psi, ref[5], xmp0, xmp1, ep, edp, vp, vbar_p, vad_p, vach_p)
    for q in range(21):
        out[q] = vals[q]
    out[21] = _norm(w_s, has_s)
    out[22] = _norm(w_p, has_p)
    out[23] = act_s
    out[24] = act_p
    out[25] = ref[8]
    out[26] = ref[9]
    out[27] = d[0]
    out[28] = d[1]
    out[29] = ref[11]
    out[30] = ref[12]
    out[31] = learned_kernel(w_s, sp.element.w0, beta_s, has_s)[0]
    out[32] = learned_kernel(w_p, hd.element.w0, beta_p, has_p)[0]
    out[33] = learned_s
    out[34] = learned_p


@jit
def pid_update(t, y, c, cs, gs, work, cmd, out):
    """One sample of :class:`PIDController` (see there); state ``cs``, ``gs`` in place."""
    d = work[0:8]
    ref = work[8:21]
    period = c.period
    g = c.pid
    nm = c.nominal
    guidance_kernel(t, y, c.trajectory, c.guidance, period, gs, d, ref)
    psi = cs[CS_PSI] + wrap_pi(y[2] - cs[CS_PSI])
    e = ref[5] - psi
    ed = ref[6] - y[5]
    lim = g.int_limit
    int_psi = min(max(cs[CS_INTPSI] + e * period, -lim), lim)
    rudder = -(g.kp * e + g.ki * int_psi + g.kd * ed)
    rlim = nm.rudder_limit
    rudder = min(max(rudder, -rlim), rlim)
    u_ref = max(0.0, ref[10] - g.k_along * ref[8])
    eu = u_ref - y[3]
    n_trim = math.sqrt(max(0.0, -nm.x_uu * u_ref * u_ref) / nm.thrust_coefficient)
    ulim = g.int_u_limit
    int_u = min(max(cs[CS_INTU] + eu * period, -ulim), ulim)
    shaft = n_trim + g.kp_u * eu + g.ki_u * int_u
    nmax = nm.max_shaft_speed
    shaft = min(max(shaft, -nmax), nmax)
    if c.guidance.mode != GuidanceMode.TRACKING:  # tracking: the guidance left the plan at t in d
        trajectory_kernel(t, c.trajectory, d)
    cmd[0] = shaft
    cmd[1] = rudder
    out[0] = psi
    out[1] = ref[5]
    out[2] = e
    out[3] = u_ref
    out[4] = eu
    out[5] = ref[8]
    out[6] = ref[9]
    out[7] = d[0]
    out[8] = d[1]
    cs[CS_PSI] = psi
    cs[CS_INTPSI] = int_psi
    cs[CS_INTU] = int_u


@jit
def controller_update(t, y, c, cs, gs, yf, w_s, w_p, beta_s, beta_p, ebuf, kbits, work, cmd,
                      out):
    """:func:`di_update` or :func:`pid_update` by ``c.kind``."""
    if c.kind == 1:
        di_update(t, y, c, cs, gs, yf, w_s, w_p, beta_s, beta_p, ebuf, kbits, work, cmd, out)
    else:
        pid_update(t, y, c, cs, gs, work, cmd, out)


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
            1, self.nominal.record, guidance_record(self.guidance, float(self.period)),
            self.trajectory.record, channel_record(self.speed, self._ref_s),
            channel_record(self.heading, self._ref_psi), float(self.period),
            bool(self.hedging), wf, min(1.0, self.period / wf) if wf > 0 else 0.0,
            float(self.loop.thrust_critical_margin), float(self.loop.thrust_critical_lead_m),
            float(pr.peak_speed), float(pr.accel_time), float(pr.accel_time + pr.cruise_time),
            NO_PID)

    def initial_state(self, t0: float, y0: np.ndarray) -> DIState:
        d = self.trajectory.at(t0)
        psi0 = d.heading + wrap_pi(y0[2] - d.heading)
        gs = GuidanceState()
        ref = guidance_references(t0, y0, self.trajectory, self.guidance, gs, self.period)
        w_s = None if self.speed.element is None else self.speed.element.weights0.copy()
        w_psi = None if self.heading.element is None else self.heading.element.weights0.copy()
        yf = np.array(y0, dtype=float)
        yf[2] = psi0
        return DIState(guidance=gs, xm_s=(ref.s_vehicle, ref.s_rate_vehicle), xm_psi=(psi0, y0[5]),
                       psi=psi0, w_s=w_s, w_psi=w_psi, y_filtered=yf)

    def update(self, t: float, y: np.ndarray, st: DIState):
        """One sample (one kernel call, :func:`di_update`): (command, new state, outputs)."""
        rec = self.record
        cs, gs, yf, w_s, w_p = state_arrays(st)
        nmax = max(w_s.shape[0], w_p.shape[0])
        cmd, out = np.empty(2), np.empty(len(DI_OUTPUT_LABELS))
        di_update(float(t), np.ascontiguousarray(y, dtype=np.float64), rec, cs, gs, yf, w_s,
                  w_p, np.empty(w_s.shape[0]), np.empty(w_p.shape[0]), np.empty(nmax),
                  np.empty(nmax, dtype=np.int64), np.empty(48), cmd, out)
        st.guidance.set_from(gs)  # the guidance state is shared, as the loop expects
        new = DIState(guidance=st.guidance, xm_s=(float(cs[CS_XMS0]), float(cs[CS_XMS1])),
                      xm_psi=(float(cs[CS_XMP0]), float(cs[CS_XMP1])), psi=float(cs[CS_PSI]),
                      w_s=None if st.w_s is None else w_s,
                      w_psi=None if st.w_psi is None else w_p,
                      y_filtered=None if st.y_filtered is None else yf)
        return cmd, new, out


# ----- PID baseline ----------------------------------------------------------------------------
PID_OUTPUT_LABELS = ("psi_unwrapped", "heading_ref", "e_psi_pid", "speed_ref", "e_u_pid",
                     "e_along", "e_cross", "north_ref", "east_ref")
PID_OUTPUT_UNITS = ("rad", "rad", "rad", "m/s", "m/s", "m", "m", "m", "m")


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


def state_arrays(st: DIState | PIDState):
    """A built-in controller's state as the kernels' arrays (cs, gs, yf, w_s, w_p), copies."""
    cs = np.zeros(7)
    cs[CS_PSI] = st.psi
    gs = st.guidance.to_array()
    if isinstance(st, PIDState):
        cs[CS_INTPSI], cs[CS_INTU] = st.int_psi, st.int_u
        return cs, gs, np.zeros(10), np.zeros(1), np.zeros(1)
    cs[CS_XMS0], cs[CS_XMS1] = st.xm_s
    cs[CS_XMP0], cs[CS_XMP1] = st.xm_psi
    yf = np.zeros(10) if st.y_filtered is None else np.array(st.y_filtered, dtype=float)
    w_s = np.zeros(1) if st.w_s is None else np.array(st.w_s, dtype=float)
    w_p = np.zeros(1) if st.w_psi is None else np.array(st.w_psi, dtype=float)
    return cs, gs, yf, w_s, w_p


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
        return PIDState(GuidanceState(), d.heading + wrap_pi(y0[2] - d.heading), 0.0, 0.0)

    @cached_property
    def record(self) -> ControllerRecord:
        """The kernels' typed record of this controller (:class:`ControllerRecord`)."""
        g = self.gains
        rm = ReferenceModel(ChannelGains(1.0, 1.0), self.period)
        dummy = ChannelDesign(ChannelGains(1.0, 1.0))
        return ControllerRecord(
            2, self.nominal.record, guidance_record(self.guidance, float(self.period)),
            self.trajectory.record, channel_record(dummy, rm), channel_record(dummy, rm),
            float(self.period), False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            PIDRecord(float(g.kp), float(g.ki), float(g.kd), float(g.kp_u), float(g.ki_u),
                      float(g.k_along), g.integral_limit / g.ki if g.ki > 0 else 0.0,
                      100.0 / g.ki_u if g.ki_u > 0 else 0.0))

    def update(self, t, y, st: PIDState):
        """One sample (one kernel call, :func:`pid_update`)."""
        cs, gs = state_arrays(st)[:2]
        cmd, out = np.empty(2), np.empty(len(PID_OUTPUT_LABELS))
        pid_update(float(t), np.ascontiguousarray(y, dtype=np.float64), self.record, cs, gs,
                   np.empty(48), cmd, out)
        st.guidance.set_from(gs)
        return cmd, PIDState(st.guidance, float(cs[CS_PSI]), float(cs[CS_INTPSI]),
                             float(cs[CS_INTU])), out
