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
from typing import Any

import numpy as np

from auvtrack.control.adaptive import AdaptationContext, LSSVMElement
from auvtrack.control.nominal import NominalModel
from auvtrack.control.reference_model import ChannelGains, ReferenceModel
from auvtrack.guidance.outer_loop import GuidanceParams, GuidanceState, guidance_references
from auvtrack.guidance.trajectory import Trajectory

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


def wrap_pi(a: float) -> float:
    """Wrap an angle to [-pi, pi)."""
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


def channel_pseudo_control(design: ChannelDesign, ref_model: ReferenceModel, xm, x: float,
                           xd: float, r_in: float, w, psi: float = 0.0):
    """Pseudo-control of one channel (paper eq. 8-9 with the sign convention e = x - x_m).

    v = x_m'' - K_p e - K_D e' + v_ad, v_ad = W^T beta(x_bar), x_bar the element's input
    (``LSSVMElement.features``: [x, x', e, e', v_bar] or [cos psi, sin psi, x', e, e', v_bar])
    with v_bar the saturated pseudo-control before v_ad is added and psi the heading [rad].

    Returns (v, v_bar, v_ad, e, e', beta or None).
    """
    e, ed = x - xm[0], xd - xm[1]
    v_m = ref_model.accel(xm, r_in)
    g = design.gains
    v_base = v_m - g.k_p * e - g.k_d * ed
    vbar = min(max(v_base, -design.v_saturation), design.v_saturation)
    v_ad, beta = 0.0, None
    if design.element is not None and w is not None:
        beta = design.element.beta(design.element.features(x, xd, e, ed, vbar, psi))
        v_ad = float(w @ beta)
    return v_base + v_ad, vbar, v_ad, e, ed, beta


def adapt_channel(design: ChannelDesign, w, beta, e: float, ed: float, dt: float,
                  saturated: bool = False, ramp: bool = False):
    """One period of the channel's adaptation law; (W, activity). No law: W unchanged."""
    if design.law is None or w is None or beta is None:
        return w, 0.0
    return design.law.step(w, beta, e, ed, design.element.weights0,
                           AdaptationContext(dt=dt, saturated=saturated, ramp=ramp))


def learned_part(design: ChannelDesign, w, beta) -> tuple[float, float]:
    """(||W - W0||, (W - W0)^T beta): how far adaptation moved the element and what that adds
    to v_ad now (the offline weights' own output excluded)."""
    if w is None or design.element is None:
        return 0.0, 0.0
    dw = w - design.element.weights0
    return float(np.sqrt(dw @ dw)), float(dw @ beta) if beta is not None else 0.0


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

    def _thrust_critical(self, ref, u: float, shaft_cmd: float, vach_s: float):
        """The thrust-critical ramp rule (see ``LoopOptions``): (shaft command, v_ach)."""
        nm, lo = self.nominal, self.loop
        u_end = self.trajectory.profile.peak_speed + math.hypot(ref.current_north,
                                                                ref.current_east)
        t_max = nm.thrust_coefficient * nm.max_shaft_speed * nm.max_shaft_speed
        need = nm.m11 * ref.s_accel_ref - nm.x_uu * u_end * u_end
        if need <= (1.0 - lo.thrust_critical_margin) * t_max:
            return shaft_cmd, vach_s
        if ref.e_along < lo.thrust_critical_lead_m:
            shaft_cmd = nm.max_shaft_speed
        else:
            uw = max(0.0, ref.water_speed_ref)
            t_plan = nm.m11 * ref.s_accel_ref - nm.x_uu * uw * uw
            shaft_cmd = max(shaft_cmd, math.copysign(
                math.sqrt(abs(t_plan) / nm.thrust_coefficient), t_plan))
        return shaft_cmd, nm.speed_accel(u, shaft_cmd)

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
        psi = st.psi + wrap_pi(y[2] - st.psi)
        yf = st.y_filtered
        if self.wave_filter_s > 0 and yf is not None:
            yu = np.array(y, dtype=float)
            yu[2] = psi
            yf = yf + min(1.0, self.period / self.wave_filter_s) * (yu - yf)
            y = yf
            psi = float(yf[2])
        ref = guidance_references(t, y, self.trajectory, self.guidance, st.guidance, self.period)
        u, v, r = y[3], y[4], y[5]
        # speed channel
        rs = self._ref_s.shaped_input(ref.s_ref, ref.s_rate_ref, ref.s_accel_ref)
        vs, vbar_s, vad_s, es, eds, beta_s = channel_pseudo_control(
            self.speed, self._ref_s, st.xm_s, ref.s_vehicle, ref.s_rate_vehicle, rs, st.w_s, psi)
        shaft_cmd, vach_s = self.nominal.invert_speed(u, vs)
        if self.loop.thrust_critical_margin > 0 and ref.s_accel_ref > 0:
            shaft_cmd, vach_s = self._thrust_critical(ref, u, shaft_cmd, vach_s)
        # heading channel
        rp = self._ref_psi.shaped_input(ref.heading_ref, ref.heading_rate_ff, ref.heading_accel_ff)
        vp, vbar_p, vad_p, ep, edp, beta_p = channel_pseudo_control(
            self.heading, self._ref_psi, st.xm_psi, psi, r, rp, st.w_psi, psi)
        rudder_cmd, vach_p = self.nominal.invert_heading(u, v, r, vp)
        sat_s = abs(vs - vach_s) > 1e-9
        sat_p = abs(vp - vach_p) > 1e-9
        pr = self.trajectory.profile  # outside the constant-speed part: the ramps, the stop
        ramp = t < pr.accel_time or t >= pr.accel_time + pr.cruise_time
        _, learned_s = learned_part(self.speed, st.w_s, beta_s)
        _, learned_p = learned_part(self.heading, st.w_psi, beta_p)
        w_s, act_s = adapt_channel(self.speed, st.w_s, beta_s, es, eds, self.period, sat_s, ramp)
        w_psi, act_p = adapt_channel(self.heading, st.w_psi, beta_p, ep, edp, self.period,
                                     sat_p, ramp)
        hs = (vs - vach_s) if self.hedging else 0.0
        hp = (vp - vach_p) if self.hedging else 0.0
        new = DIState(guidance=st.guidance, xm_s=self._ref_s.step(st.xm_s, rs, hs),
                      xm_psi=self._ref_psi.step(st.xm_psi, rp, hp), psi=st.psi + wrap_pi(
                           float(y[2]) - st.psi) if self.wave_filter_s <= 0 else psi,
                       w_s=w_s, w_psi=w_psi, y_filtered=yf)
        d = self.trajectory.at(t)
        out = np.array([
            ref.s_vehicle, ref.s_rate_vehicle, ref.s_ref, st.xm_s[0], st.xm_s[1], es, eds, vs,
            vbar_s, vad_s, vach_s,
            psi, ref.heading_ref, st.xm_psi[0], st.xm_psi[1], ep, edp, vp, vbar_p, vad_p, vach_p,
            _norm(w_s), _norm(w_psi), act_s, act_p,
            ref.e_along, ref.e_cross, d.north, d.east, ref.current_north, ref.current_east,
            learned_part(self.speed, w_s, None)[0], learned_part(self.heading, w_psi, None)[0],
            learned_s, learned_p])
        return np.array([shaft_cmd, rudder_cmd]), new, out


def _norm(w) -> float:
    return float(np.sqrt(w @ w)) if w is not None else 0.0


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

    def update(self, t, y, st: PIDState):
        ref = guidance_references(t, y, self.trajectory, self.guidance, st.guidance, self.period)
        g = self.gains
        psi = st.psi + wrap_pi(y[2] - st.psi)
        e = ref.heading_ref - psi
        ed = ref.heading_rate_ff - y[5]
        lim = g.integral_limit / g.ki if g.ki > 0 else 0.0
        int_psi = min(max(st.int_psi + e * self.period, -lim), lim)
        rudder = -(g.kp * e + g.ki * int_psi + g.kd * ed)
        rudder = min(max(rudder, -self.nominal.rudder_limit), self.nominal.rudder_limit)
        u_ref = max(0.0, ref.water_speed_ref - g.k_along * ref.e_along)
        eu = u_ref - y[3]
        n_trim = math.sqrt(max(0.0, -self.nominal.x_uu * u_ref * u_ref)
                           / self.nominal.thrust_coefficient)
        ulim = 100.0 / g.ki_u if g.ki_u > 0 else 0.0
        int_u = min(max(st.int_u + eu * self.period, -ulim), ulim)
        shaft = n_trim + g.kp_u * eu + g.ki_u * int_u
        shaft = min(max(shaft, -self.nominal.max_shaft_speed), self.nominal.max_shaft_speed)
        d = self.trajectory.at(t)
        out = np.array([psi, ref.heading_ref, e, u_ref, eu, ref.e_along, ref.e_cross, d.north,
                        d.east])
        return np.array([shaft, rudder]), PIDState(st.guidance, psi, int_psi, int_u), out
