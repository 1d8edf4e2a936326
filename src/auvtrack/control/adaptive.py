"""The adaptive LSSVM element (paper eq. 18-23) and its online adaptation laws.

v_ad = W^T beta(x_bar), beta = [1, K(x_1, x_bar), ..., K(x_N, x_bar)], W = [b, alpha_1..alpha_N]
initialised from the offline LSSVM solution, the centres x_i the (scaled) training inputs.
The input x_bar (``LSSVMElement.inputs``) is the paper's ``"paper"`` = [x, x', e, e', v_bar]
(eq. 20, Fig. 2), or ``"stationary"`` = [cos psi, sin psi, x', e, e', v_bar], with v_bar the
saturated pseudo-control before v_ad is added. The paper's x is the along-track distance s or the
unwrapped heading psi, both of which grow without bound lap after lap: an element trained on one
lap sees inputs outside its training range from the second lap on, its kernels fall silent and
v_ad collapses to the bias b. cos psi and sin psi repeat every lap, and the other entries are
rates and errors that stay bounded, so a stationary element keeps seeing the inputs it was
trained on.

Sign convention (``docs/theory.md``, sec. 5): e = x - x_m, E = [e, e'],
E' = A E + B (v_ad + Delta); the offline target is -Delta; the paper's law in this convention is

    W' = -gamma * beta * (E^T P B)   if ||E|| > e_0,   W' = 0 otherwise        (eq. 23)

discretised with the controller period (forward Euler).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from functools import cached_property
from typing import NamedTuple

import numpy as np

from auvtrack._jit import jit
from auvtrack._layout import layout
from auvtrack.control.reference_model import ChannelGains, lyapunov_p

INPUT_KINDS = ("paper", "stationary")
# the element's raw input x_bar of each kind (the module docstring): the channel's x (s or the
# unwrapped psi), its rate x', e, e' and v_bar, or cos psi and sin psi in place of x
INPUT_LAYOUTS = {"paper": layout("PaperElementInput", "x xd e ed vbar"),
                 "stationary": layout("StationaryElementInput", "cos_psi sin_psi xd e ed vbar")}
PAPER_INPUT, STATIONARY_INPUT = INPUT_LAYOUTS["paper"], INPUT_LAYOUTS["stationary"]
N_FEATURES = {kind: len(lay) for kind, lay in INPUT_LAYOUTS.items()}
MAX_FEATURES = max(N_FEATURES.values())  # the size of the kernels' x_bar scratch


@dataclass(frozen=True)
class LSSVMElement:
    """The kernel network of one channel: centres, width, feature scaling, initial weights.

    Inputs are scaled as (x_bar - feature_mean) / feature_scale before the kernel.
    """

    centres: np.ndarray  # (N, d), scaled
    sigma: float
    feature_mean: np.ndarray  # (d,)
    feature_scale: np.ndarray  # (d,)
    weights0: np.ndarray  # (N + 1,) = [b, alpha]
    v_saturation: float  # |v_bar| limit [channel acceleration units]
    inputs: str = "stationary"  # "stationary" or "paper" (see the module docstring)
    _inv2s2: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        c = np.ascontiguousarray(self.centres, dtype=float)
        if c.ndim != 2 or self.weights0.shape != (c.shape[0] + 1,):
            raise ValueError(f"centres {c.shape} and weights0 {self.weights0.shape} do not match")
        if not (self.sigma > 0 and math.isfinite(self.sigma)):
            raise ValueError(f"sigma must be > 0, got {self.sigma!r}")
        if np.any(~(np.asarray(self.feature_scale) > 0)):
            raise ValueError(f"feature_scale must be > 0, got {self.feature_scale}")
        if self.inputs not in INPUT_KINDS:
            raise ValueError(f"inputs must be one of {INPUT_KINDS}, got {self.inputs!r}")
        if c.shape[1] != N_FEATURES[self.inputs]:
            raise ValueError(f"{self.inputs!r} inputs have {N_FEATURES[self.inputs]} features, the "
                             f"centres have {c.shape[1]}")
        object.__setattr__(self, "centres", c)
        object.__setattr__(self, "_inv2s2", 1.0 / (2.0 * self.sigma**2))

    @classmethod
    def bias_only(cls, inputs: str = "stationary", v_saturation: float = 1.0) -> LSSVMElement:
        """An element with no kernel centres: beta = [1], v_ad = W[0] starting from 0.

        Adapted by a law, W[0] integrates -gamma E^T P B: integral action on the filtered
        error, the ``di-pd-i`` baseline (what adaptation gives without any learned structure).

        Examples
        --------
        >>> el = LSSVMElement.bias_only("stationary")
        >>> el.beta(np.zeros(6)).tolist(), el.weights0.tolist()
        ([1.0], [0.0])
        """
        d = N_FEATURES[inputs] if inputs in N_FEATURES else 0
        return cls(centres=np.zeros((0, d)), sigma=1.0, feature_mean=np.zeros(d),
                   feature_scale=np.ones(d), weights0=np.zeros(1), v_saturation=v_saturation,
                   inputs=inputs)

    @classmethod
    def from_lssvr(cls, model, feature_mean, feature_scale, v_saturation: float,
                   inputs: str = "stationary") -> LSSVMElement:
        """From a fitted ``auvtrack.learning.LSSVR`` trained on scaled features."""
        if getattr(model, "kernel", "rbf") != "rbf":
            raise ValueError(f"the adaptive element needs an RBF LSSVR, got kernel={model.kernel!r}")
        return cls(centres=np.asarray(model.support_vectors_, dtype=float),
                   sigma=float(model.sigma), feature_mean=np.asarray(feature_mean, dtype=float),
                   feature_scale=np.asarray(feature_scale, dtype=float),
                   weights0=np.asarray(model.weights_, dtype=float).ravel().copy(),
                   v_saturation=float(v_saturation), inputs=inputs)

    @property
    def n_centres(self) -> int:
        return self.centres.shape[0]

    def features(self, x: float, xd: float, e: float, ed: float, vbar: float,
                 psi: float) -> np.ndarray:
        """The raw input x_bar of this element's ``inputs`` kind.

        Examples
        --------
        >>> el = LSSVMElement.bias_only("stationary")
        >>> el.features(30.0, 1.4, 0.1, 0.0, 0.2, 0.0).tolist()
        [1.0, 0.0, 1.4, 0.1, 0.0, 0.2]
        """
        out = np.empty(MAX_FEATURES)
        element_input(self.record, x, xd, e, ed, vbar, psi, out)
        return out[:N_FEATURES[self.inputs]]

    def beta(self, x_bar: np.ndarray) -> np.ndarray:
        """beta(x_bar) = [1, K(x_1, x_bar), ..., K(x_N, x_bar)] for one raw input (d,)."""
        rec = self.record
        n = self.n_centres
        out = np.empty(n + 1)
        xb = np.zeros(MAX_FEATURES)
        xb[:rec.centres_t.shape[0]] = x_bar
        element_beta(xb, rec, out, np.empty(MAX_FEATURES), np.empty(max(n, 1)),
                     np.empty(max(n, 1), dtype=np.int64))
        return out

    @cached_property
    def record(self) -> ElementRecord:
        """The kernels' typed record of this element (:class:`ElementRecord`)."""
        return ElementRecord(
            has=True, inputs=INPUT_KINDS.index(self.inputs), inv2s2=float(self._inv2s2),
            centres_t=np.ascontiguousarray(self.centres.T, dtype=np.float64),
            mean=np.ascontiguousarray(self.feature_mean, dtype=np.float64),
            scale=np.ascontiguousarray(self.feature_scale, dtype=np.float64),
            w0=np.ascontiguousarray(self.weights0, dtype=np.float64))


class ElementRecord(NamedTuple):
    """An LSSVM element as the kernels read it: ``has`` (false: no element), the input kind
    (0 paper, 1 stationary), 1 / (2 sigma^2), the centres transposed (dim, N) so that the
    distance loops run over the centres (SIMD), the feature scaling and W0."""

    has: bool
    inputs: int
    inv2s2: float
    centres_t: np.ndarray
    mean: np.ndarray
    scale: np.ndarray
    w0: np.ndarray


NO_ELEMENT = ElementRecord(has=False, inputs=0, inv2s2=0.0,
                           centres_t=np.zeros((MAX_FEATURES, 1)), mean=np.zeros(MAX_FEATURES),
                           scale=np.ones(MAX_FEATURES), w0=np.zeros(1))

# exp on a vector of non-positive arguments (the Gaussian kernel's), in a form LLVM vectorises
# (libm's exp is a call per element: no SIMD). exp(a) = 2^k exp(r), k = round(a / ln 2),
# r = a - k ln 2 in two parts (Cody-Waite: k ln2_hi is exact), |r| <= ln 2 / 2, exp(r) by its
# Taylor series to degree 13 (truncation < 4e-18 relative), 2^k built in the exponent bits.
# Within 1 ulp of libm (tests/control/test_learning.py); arguments below -708 give 0
# (libm: a subnormal < 3.3e-308 or 0), so that no subnormal reaches the W.beta sums, where
# subnormal arithmetic costs ~100 cycles an operation.
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.0 / math.log(2.0)
_EXP_C = tuple(1.0 / math.factorial(q) for q in range(13, -1, -1))  # 1/13!, ..., 1/1!, 1


@jit
def exp_nonpositive(a, out, kbits):
    """out[i] = exp(a[i]) for a[i] <= 0, i < a.shape[0]; ``kbits`` int64 scratch (>= a.size)."""
    n = a.shape[0]
    kf = kbits.view(np.float64)
    for i in range(n):  # vectorisable: no calls
        x = max(a[i], -708.0)
        k = math.floor(x * _INV_LN2 + 0.5)
        r = (x - k * _LN2_HI) - k * _LN2_LO
        p = _EXP_C[0]  # Horner written out: see _sincos_small for why not a loop
        p = p * r + _EXP_C[1]
        p = p * r + _EXP_C[2]
        p = p * r + _EXP_C[3]
        p = p * r + _EXP_C[4]
        p = p * r + _EXP_C[5]
        p = p * r + _EXP_C[6]
        p = p * r + _EXP_C[7]
        p = p * r + _EXP_C[8]
        p = p * r + _EXP_C[9]
        p = p * r + _EXP_C[10]
        p = p * r + _EXP_C[11]
        p = p * r + _EXP_C[12]
        p = p * r + _EXP_C[13]
        out[i] = p if a[i] >= -708.0 else 0.0
        kbits[i] = (np.int64(k) + 1023) << 52
    for i in range(n):
        out[i] *= kf[i]


@jit
def element_input(el, x, xd, e, ed, vbar, psi, xb):
    """The raw input x_bar of ``el``'s kind into ``xb`` (``MAX_FEATURES``,): [x, x', e, e',
    v_bar] (``PAPER_INPUT``) or [cos psi, sin psi, x', e, e', v_bar] (``STATIONARY_INPUT``)."""
    if el.inputs == 0:
        xb[PAPER_INPUT.x], xb[PAPER_INPUT.xd], xb[PAPER_INPUT.e] = x, xd, e
        xb[PAPER_INPUT.ed], xb[PAPER_INPUT.vbar] = ed, vbar
    else:
        xb[STATIONARY_INPUT.cos_psi], xb[STATIONARY_INPUT.sin_psi] = math.cos(psi), math.sin(psi)
        xb[STATIONARY_INPUT.xd], xb[STATIONARY_INPUT.e] = xd, e
        xb[STATIONARY_INPUT.ed], xb[STATIONARY_INPUT.vbar] = ed, vbar


@jit
def element_beta(xb, el, beta, z, d2, kbits):
    """beta = [1, exp(-|c_i - z|^2 / (2 sigma^2))] into ``beta``, z the scaled input (scratch
    (``MAX_FEATURES``,)); ``d2`` float scratch (>= N), ``kbits`` int64 scratch (>= N)."""
    centres_t = el.centres_t
    dim, n = centres_t.shape
    for q in range(dim):
        z[q] = (xb[q] - el.mean[q]) / el.scale[q]
    for i in range(n):
        d2[i] = 0.0
    for q in range(dim):
        zq = z[q]
        for i in range(n):
            diff = centres_t[q, i] - zq
            d2[i] += diff * diff
    for i in range(n):
        d2[i] = -d2[i] * el.inv2s2
    beta[0] = 1.0
    exp_nonpositive(d2[:n], beta[1:n + 1], kbits)


# ----- adaptation laws -------------------------------------------------------------------------
@dataclass(frozen=True)
class AdaptationContext:
    """What a law may look at besides W, beta and E.

    ``saturated``: the inversion could not deliver the pseudo-control this period; ``ramp``:
    the plan is outside its constant-speed part (start-up acceleration, final stop).
    """

    dt: float
    saturated: bool = False
    ramp: bool = False




class Leakage(IntEnum):
    """The leakage toward W0 of a law as the kernels read it (``LawRecord.base``): none,
    sigma-modification or e-modification; its name, in lower case, is the robust laws'
    ``base``.

    Examples
    --------
    >>> Leakage["SIGMA"].value
    1
    """

    NONE = 0
    SIGMA = 1
    EMOD = 2


class LawRecord(NamedTuple):
    """An adaptation law as the kernels read it (:func:`adapt_kernel`); ``has`` false: no law
    (frozen). ``base`` the :class:`Leakage` toward W0; ``radius`` of the
    projection (inf: none) with ``inv_scale`` the ellipsoid's D^-1 (empty: a ball);
    ``dz_delta`` the smooth dead zone's delta (< 0: the paper's hard one)."""

    has: bool
    gamma: float
    dead_zone: float
    p12: float
    p22: float
    base: int
    sigma: float
    kappa: float
    radius: float
    eps: float
    dz_delta: float
    freeze: bool
    normalise: bool
    ramp_hold: bool
    inv_scale: np.ndarray


NO_LAW = LawRecord(has=False, gamma=1.0, dead_zone=0.0, p12=0.0, p22=0.0, base=int(Leakage.NONE), sigma=0.0,
                   kappa=0.0, radius=math.inf, eps=0.1, dz_delta=-1.0, freeze=False,
                   normalise=False, ramp_hold=False, inv_scale=np.zeros(0))


def law_record(law) -> LawRecord:
    """The record of ``law``: None, a :class:`PaperLaw` or anything with a ``record``."""
    if law is None:
        return NO_LAW
    rec = getattr(law, "record", None)
    if not isinstance(rec, LawRecord):
        raise TypeError(f"adaptation law {type(law).__name__} has no kernel record (a "
                        f"LawRecord)")
    return rec


@jit
def dead_zone_activity(norm_e, e0, delta):
    """The dead zone's activity mu in [0, 1] at ||E|| = ``norm_e``: the paper's hard zone
    (``delta`` < 0: 1 above e_0, else 0) or the smooth one, 0 below delta e_0, 1 above e_0,
    linear between."""
    if delta < 0.0:
        return 1.0 if norm_e > e0 else 0.0
    width = (1.0 - delta) * e0
    if width <= 0.0:  # no zone (e_0 = 0), or one too thin to divide by (e_0 subnormal)
        return 1.0 if norm_e > e0 else 0.0
    return min(max((norm_e - delta * e0) / width, 0.0), 1.0)


@jit
def adapt_kernel(law, w, w0, beta, e, ed, dt, saturated, ramp, dw):
    """One period of ``law`` on W in place; returns the activity mu in [0, 1].

    dW = -gamma dt mu (E^T P B) beta (gamma over 1 + beta^T beta with ``normalise``), plus
    the leakage, then the smooth projection's correction (Ioannou & Sun) and a radial pull
    back onto the boundary after an Euler overshoot. ``dw`` scratch (>= W.size).
    """
    if not law.has:
        return 0.0
    if (law.freeze and saturated) or (law.ramp_hold and ramp):
        return 0.0
    mu = dead_zone_activity(math.hypot(e, ed), law.dead_zone, law.dz_delta)
    if mu == 0.0:
        return 0.0
    s = e * law.p12 + ed * law.p22
    g = law.gamma * dt
    n = w.shape[0]
    if law.normalise:
        bb = 0.0
        for i in range(n):
            bb += beta[i] * beta[i]
        g = g / (1.0 + bb)
    a = g * s if mu == 1.0 else g * mu * s
    for i in range(n):
        dw[i] = a * beta[i]
    if law.base == Leakage.SIGMA and law.sigma > 0.0:
        c = g * mu * law.sigma
        for i in range(n):
            dw[i] = dw[i] + c * (w[i] - w0[i])
    elif law.base == Leakage.EMOD and law.kappa > 0.0:
        c = g * mu * law.kappa * abs(s)
        for i in range(n):
            dw[i] = dw[i] + c * (w[i] - w0[i])
    radius = law.radius
    if not math.isfinite(radius):
        for i in range(n):
            w[i] = w[i] - dw[i]
        return mu
    r2 = radius * radius
    eps = law.eps
    d = law.inv_scale
    ball = d.shape[0] == 0
    t2 = 0.0  # ||theta||^2, theta = D^-1 (W - W0)
    for i in range(n):
        th = (w[i] - w0[i]) if ball else (w[i] - w0[i]) * d[i]
        t2 += th * th
    f = ((1.0 + eps) * t2 - r2) / (eps * r2)
    if f > 0.0:
        outward = 0.0  # -grad f . dw, grad f ~ D^-1 theta
        gg = 0.0
        for i in range(n):
            gr = (w[i] - w0[i]) if ball else (w[i] - w0[i]) * d[i] * d[i]
            outward -= gr * dw[i]
            gg += gr * gr
        if outward > 0.0:
            k = outward * min(f, 1.0) / (t2 if ball else gg)
            for i in range(n):
                gr = (w[i] - w0[i]) if ball else (w[i] - w0[i]) * d[i] * d[i]
                dw[i] = dw[i] + gr * k
    for i in range(n):
        w[i] = w[i] - dw[i]
    nn = 0.0
    for i in range(n):
        th = (w[i] - w0[i]) if ball else (w[i] - w0[i]) * d[i]
        nn += th * th
    nn = math.sqrt(nn)
    if nn > radius:  # Euler overshoot: back onto the boundary, radially
        q = radius / nn
        for i in range(n):
            w[i] = w0[i] + (w[i] - w0[i]) * q
    return mu


def law_step(law, w, beta, e: float, ed: float, ctx: AdaptationContext, w0
             ) -> tuple[np.ndarray, float]:
    """One period of ``law`` (its record) on a copy of W: (new W, activity)."""
    w_new = np.array(w, dtype=np.float64)
    beta = np.ascontiguousarray(beta, dtype=np.float64)
    mu = adapt_kernel(law_record(law), w_new, np.ascontiguousarray(w0, dtype=np.float64), beta,
                      float(e), float(ed), float(ctx.dt), bool(getattr(ctx, "saturated", False)),
                      bool(getattr(ctx, "ramp", False)),
                      np.empty(w_new.shape[0]))
    return w_new, float(mu)


def check_law_options(law) -> None:
    for key in ("normalise", "freeze_when_saturated", "adapt_during_ramp"):
        if not isinstance(getattr(law, key), bool):
            raise ValueError(f"adaptation.{key} must be true or false, got {getattr(law, key)!r}")


@dataclass(frozen=True)
class PaperLaw:
    """The paper's law (eq. 23) exactly: gradient with a hard dead zone on ||E||.

    Parameters
    ----------
    gamma : float
        Adaptation gain (> 0).
    dead_zone : float
        e_0: no adaptation while ||E|| <= e_0.
    gains : ChannelGains
        K_p, K_D of the channel, for A and P.
    normalise : bool
        Use the gain gamma / (1 + beta^T beta) instead of gamma. The step then never exceeds
        gamma dt |E^T P B| in its effect on v_ad, whatever the kernel activity, so one gain
        serves every element size and the discrete update stays stable for large gamma. For
        the Lyapunov argument the gain becomes time-varying, Gamma(t) = gamma / m^2(t) with
        m^2 = 1 + beta^T beta: with V = E^T P E + m^2 W~^T W~ / gamma (W~ = W - W*, Delta =
        -W*^T beta), V' = -E^T E + (d m^2/dt) W~^T W~ / gamma. V decreases wherever the kernel
        activity does not grow; in general the excess is bounded by the rate of change of
        beta^T beta (bounded for RBF kernels of smooth inputs) times ||W~||^2 / gamma, the
        standard slowly-varying-gain argument.
    freeze_when_saturated : bool
        Hold W while the inversion could not deliver the pseudo-control. With hedging the
        reference model absorbs the undelivered part, so E does not carry it; holding W on
        those stretches (V' = -E^T E + 2 E^T P B W~^T beta there, not sign-definite) only
        stops the law from learning the actuator limit as an inversion error. V can grow on a
        held stretch by at most what the bounded error dynamics allow over its length.
    adapt_during_ramp : bool
        False: hold W outside the plan's constant-speed part: during the start-up acceleration,
        when the vehicle crosses from rest to cruise speed through states it meets only once
        (and the inversion saturates), and during the final deceleration and the stop, which
        would otherwise leave the weights fitted to the stop (on `learning` the weights an
        adaptive run ended with flew seed 3 at 0.135 m instead of 0.064 m when the stop was
        learned). Finite holds: the Lyapunov argument resumes from wherever V stands.

    Notes
    -----
    With every option at its default the law is eq. 23 exactly.

    Examples
    --------
    >>> law = PaperLaw(2.0, 0.0, ChannelGains(9.0, 6.0), normalise=True)
    >>> w, act = law.step(np.zeros(2), np.ones(2), 0.1, 0.0, np.zeros(2), AdaptationContext(0.1))
    >>> round(float(w[0]) / (-2.0 * 0.1 * 0.1 * law.pb()[0] / 3.0), 12), act
    (1.0, 1.0)
    """

    gamma: float
    dead_zone: float
    gains: ChannelGains
    name: str = "paper"
    normalise: bool = False
    freeze_when_saturated: bool = False
    adapt_during_ramp: bool = True
    _pb: tuple[float, float] = field(init=False, repr=False, default=(0.0, 0.0))

    def __post_init__(self) -> None:
        p = lyapunov_p(self.gains)
        object.__setattr__(self, "_pb", (float(p[0, 1]), float(p[1, 1])))
        if not (isinstance(self.gamma, (int, float)) and math.isfinite(self.gamma)
                and self.gamma > 0):
            raise ValueError(f"adaptation.gamma must be > 0, got {self.gamma!r}")
        if not (isinstance(self.dead_zone, (int, float)) and math.isfinite(self.dead_zone)
                and self.dead_zone >= 0):
            raise ValueError(f"adaptation.dead_zone must be >= 0, got {self.dead_zone!r}")
        check_law_options(self)

    @property
    def p_matrix(self) -> np.ndarray:
        return lyapunov_p(self.gains)

    def pb(self) -> tuple[float, float]:
        """P B = (P_12, P_22), so that E^T P B = P_12 e + P_22 e'."""
        return self._pb

    def step(self, w: np.ndarray, beta: np.ndarray, e: float, ed: float, w0: np.ndarray,
             ctx: AdaptationContext) -> tuple[np.ndarray, float]:
        """One period of adaptation. Returns (new W, activity in [0, 1])."""
        return law_step(self, w, beta, e, ed, ctx, w0)

    @cached_property
    def record(self) -> LawRecord:
        """The kernels' typed record: eq. 23 with every robust option off."""
        return NO_LAW._replace(has=True, gamma=float(self.gamma), dead_zone=float(self.dead_zone),
                               p12=self._pb[0], p22=self._pb[1], freeze=self.freeze_when_saturated,
                               normalise=self.normalise, ramp_hold=not self.adapt_during_ramp)
