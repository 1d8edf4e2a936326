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

import numpy as np

from auvtrack.control.reference_model import ChannelGains, lyapunov_p

INPUT_KINDS = ("paper", "stationary")
N_FEATURES = {"paper": 5, "stationary": 6}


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
    inputs: str = "paper"  # "paper" or "stationary" (see the module docstring)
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
    def bias_only(cls, inputs: str = "paper", v_saturation: float = 1.0) -> LSSVMElement:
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
                   inputs: str = "paper") -> LSSVMElement:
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

    def saturate(self, v: float) -> float:
        s = self.v_saturation
        return min(max(v, -s), s)

    def features(self, x: float, xd: float, e: float, ed: float, vbar: float,
                 psi: float) -> np.ndarray:
        """The raw input x_bar of this element's ``inputs`` kind.

        Examples
        --------
        >>> el = LSSVMElement.bias_only("stationary")
        >>> el.features(30.0, 1.4, 0.1, 0.0, 0.2, 0.0).tolist()
        [1.0, 0.0, 1.4, 0.1, 0.0, 0.2]
        """
        if self.inputs == "paper":
            return np.array([x, xd, e, ed, vbar])
        return np.array([math.cos(psi), math.sin(psi), xd, e, ed, vbar])

    def beta(self, x_bar: np.ndarray) -> np.ndarray:
        """beta(x_bar) = [1, K(x_1, x_bar), ..., K(x_N, x_bar)] for one raw input (d,)."""
        z = (np.asarray(x_bar, dtype=float) - self.feature_mean) / self.feature_scale
        d2 = np.sum((self.centres - z) ** 2, axis=1)
        out = np.empty(self.n_centres + 1)
        out[0] = 1.0
        np.exp(-d2 * self._inv2s2, out=out[1:])
        return out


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




def law_held(law, ctx: AdaptationContext) -> bool:
    """True where the law's options hold W this period (saturation, the plan's ramps)."""
    return bool((law.freeze_when_saturated and ctx.saturated)
                or (not law.adapt_during_ramp and ctx.ramp))


def law_gain(law, beta: np.ndarray, dt: float) -> float:
    """gamma dt, or gamma dt / (1 + beta^T beta) with ``normalise``."""
    g = law.gamma * dt
    if law.normalise:
        g = g / (1.0 + float(beta @ beta))
    return g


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
        if law_held(self, ctx) or math.hypot(e, ed) <= self.dead_zone:
            return w, 0.0
        p12, p22 = self._pb
        s = e * p12 + ed * p22  # E^T P B
        return w - (law_gain(self, beta, ctx.dt) * s) * beta, 1.0
