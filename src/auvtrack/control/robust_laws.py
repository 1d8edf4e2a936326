"""Robust variants of the adaptation law (``docs/theory.md``, sec. 5, "Robust variants").

All laws share the interface of :class:`auvtrack.control.adaptive.PaperLaw`::

    step(w, beta, e, ed, w0, ctx) -> (w_new, activity)

with s = E^T P B (P from P A + A^T P = -I) and the continuous-time law, discretised by forward
Euler over the controller period ``ctx.dt``,

    W' = -gamma * mu(E) * [ beta * s + sigma * (W - W0) ]            sigma-modification
    W' = -gamma * mu(E) * [ beta * s + kappa * |s| * (W - W0) ]      e-modification
    W' = Proj(W, -gamma * mu(E) * [ ... ])                            projection (ball/ellipsoid)

The leakage terms pull W toward the *offline* solution W0, not toward zero (Lavretsky & Wise
write sigma * W): W0 is what the offline LSSVM fit says the inversion error is, so leaking toward
it keeps that knowledge instead of forgetting it. mu(E) is the dead zone: the paper's hard one
(mu = 1 if ||E|| > e_0 else 0) or the smooth one mu = clip((||E|| - delta e_0)/((1 - delta) e_0),
0, 1); it multiplies the whole right-hand side, so inside the dead zone W is held as in the paper.
``freeze_when_saturated``: no adaptation while the inversion could not deliver the pseudo-control
(``ctx.saturated``), so the element does not learn the actuator limit.

Projection (Lavretsky, Gibson & Annaswamy, arXiv:1112.4232): with theta = D^-1 (W - W0) (D = I for
a ball, a diagonal scale for an ellipsoid) and the convex f(theta) = ((1 + eps)||theta||^2 - R^2) /
(eps R^2), which is 0 on ||theta|| = R / sqrt(1 + eps) and 1 on ||theta|| = R, the update y is
replaced by y - grad f (grad f^T y) f / ||grad f||^2 when f > 0 and y points outward. In continuous
time this keeps ||theta|| <= R; forward Euler can overshoot by O(dt), so after the step theta is
pulled back radially onto ||theta|| = R if it left the ball (a discrete-time safeguard).

With every option off (``PAPER_OPTIONS``), :class:`RobustLaw` computes exactly the paper's law
(bit-identical to ``PaperLaw``). The dataclasses' defaults are the defaults of a scenario file
too (``auvtrack.scenarios.config.AdaptationConfig`` takes them from the law it names): ``RobustLaw``
is the combination measured in the one-hour soak (sigma-modification 0.01 toward W0, projection
onto ||W - W0|| <= 10, smooth dead zone delta 0.5, frozen while saturated); each single remedy
keeps the shared options (smooth dead zone, freezing) and turns the other remedies off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np

from auvtrack.control.adaptive import (
    AdaptationContext,
    LawRecord,
    Leakage,
    PaperLaw,
    check_law_options,
    dead_zone_activity,
    law_step,
)
from auvtrack.control.reference_model import ChannelGains, lyapunov_p

BASES = tuple(m.name.lower() for m in Leakage)  # ("none", "sigma", "emod")
#: the options that turn a RobustLaw into the paper's law (eq. 23)
PAPER_OPTIONS = dict(base="none", sigma=0.0, kappa=0.0, projection_radius=math.inf,
                     smooth_dead_zone_delta=None, freeze_when_saturated=False)


def _number(name: str, v, *, lo: float = 0.0, strict: bool = False, allow_inf: bool = False,
            hi: float | None = None, hi_strict: bool = False) -> float:
    if not isinstance(v, (int, float)) or isinstance(v, bool) or math.isnan(v) or (
            math.isinf(v) and not allow_inf):
        raise ValueError(f"{name} must be a finite number, got {v!r}")
    if v < lo or (strict and v == lo):
        raise ValueError(f"{name} must be {'>' if strict else '>='} {lo:g}, got {v!r}")
    if hi is not None and (v > hi or (hi_strict and v == hi)):
        raise ValueError(f"{name} must be {'<' if hi_strict else '<='} {hi:g}, got {v!r}")
    return float(v)


def dead_zone_mu(norm_e: float, e0: float, delta: float | None) -> float:
    """Dead-zone factor mu(||E||) in [0, 1].

    ``delta=None``: the paper's hard dead zone, 1 if ||E|| > e_0 else 0. Otherwise the smooth one,
    mu = clip((||E|| - delta e_0) / ((1 - delta) e_0), 0, 1), 0 <= delta < 1.

    Examples
    --------
    >>> round(dead_zone_mu(0.15, 0.2, 0.5), 12)
    0.5
    >>> dead_zone_mu(0.15, 0.2, None)
    0.0
    """
    return float(dead_zone_activity(float(norm_e), float(e0), -1.0 if delta is None
                                    else float(delta)))


@dataclass(frozen=True)
class RobustLaw:
    """Gradient law (paper eq. 23) with optional leakage, projection, smooth dead zone and
    freezing while saturated. The defaults are the combination measured in the one-hour soak
    (sigma 0.01 toward W0, projection R 10, smooth dead zone 0.5, frozen while saturated) and
    are the defaults of ``law = "robust"`` in a scenario file; ``PAPER_OPTIONS`` turns every
    option off (the paper's law, bit for bit).

    Parameters
    ----------
    gamma : float
        Adaptation gain Gamma = gamma I (> 0).
    dead_zone : float
        e_0 (>= 0) [channel error units, ||(e, e')||].
    gains : ChannelGains
        K_p, K_D of the channel (for A and P).
    base : {"none", "sigma", "emod"}
        Leakage toward W0: none, sigma * (W - W0), or kappa * |E^T P B| * (W - W0).
    sigma, kappa : float
        Leakage gains (>= 0) [1/s per unit gamma], used by ``base="sigma"``/``"emod"``.
    projection_radius : float
        R of the ball ||D^-1 (W - W0)|| <= R; ``inf`` turns projection off.
    projection_epsilon : float
        Width eps of the boundary layer, 0 < eps (the projection acts for
        R / sqrt(1 + eps) < ||theta|| <= R).
    projection_scale : tuple of float, optional
        Diagonal D of an ellipsoid (one entry per weight, > 0); None for a ball.
    smooth_dead_zone_delta : float, optional
        delta in [0, 1) for the smooth dead zone; None for the paper's hard one.
    freeze_when_saturated, normalise, adapt_during_ramp : bool
        The options every law has; see :class:`auvtrack.control.adaptive.PaperLaw` for what
        each does to the Lyapunov argument.

    Examples
    --------
    >>> import numpy as np
    >>> law = RobustLaw(1.0, 0.0, ChannelGains(4.0, 4.0), base="sigma", sigma=0.5)
    >>> w, act = law.step(np.ones(3), np.zeros(3), 0.1, 0.0, np.zeros(3),
    ...                   AdaptationContext(dt=0.1))
    >>> float(w[0]), act
    (0.95, 1.0)
    """

    gamma: float
    dead_zone: float
    gains: ChannelGains
    base: Literal["none", "sigma", "emod"] = "sigma"
    sigma: float = 0.01
    kappa: float = 0.1
    projection_radius: float = 10.0
    projection_epsilon: float = 0.1
    projection_scale: tuple[float, ...] | None = None
    smooth_dead_zone_delta: float | None = 0.5
    freeze_when_saturated: bool = True
    name: str = "robust"
    normalise: bool = False
    adapt_during_ramp: bool = True
    _pb: tuple[float, float] = field(init=False, repr=False, default=(0.0, 0.0))
    _inv_scale: np.ndarray | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        _number("adaptation.gamma", self.gamma, strict=True)
        _number("adaptation.dead_zone", self.dead_zone)
        if self.base not in BASES:
            raise ValueError(f"adaptation base must be one of {BASES}, got {self.base!r}")
        _number("adaptation.sigma", self.sigma)
        _number("adaptation.kappa", self.kappa)
        _number("adaptation.projection_radius", self.projection_radius, strict=True,
                allow_inf=True)
        _number("adaptation.projection_epsilon", self.projection_epsilon, strict=True)
        if self.smooth_dead_zone_delta is not None:
            _number("adaptation.smooth_dead_zone_delta", self.smooth_dead_zone_delta, hi=1.0,
                    hi_strict=True)
        check_law_options(self)
        if self.projection_scale is not None:
            s = np.asarray(self.projection_scale, dtype=float)
            if s.ndim != 1 or s.size == 0 or not np.all(np.isfinite(s)) or np.any(s <= 0):
                raise ValueError(f"projection_scale must be a 1-d sequence of finite numbers > 0, "
                                 f"got {self.projection_scale!r}")
            object.__setattr__(self, "projection_scale", tuple(float(v) for v in s))
            object.__setattr__(self, "_inv_scale", 1.0 / s)
        p = lyapunov_p(self.gains)
        object.__setattr__(self, "_pb", (float(p[0, 1]), float(p[1, 1])))

    @classmethod
    def from_paper(cls, law: PaperLaw, **options) -> RobustLaw:
        """The paper's law as a RobustLaw (``PAPER_OPTIONS``), with ``options`` added."""
        keep = {k: getattr(law, k) for k in ("normalise", "freeze_when_saturated",
                                             "adapt_during_ramp")}
        return cls(law.gamma, law.dead_zone, law.gains, **(PAPER_OPTIONS | keep | options))

    def pb(self) -> tuple[float, float]:
        """P B = (P_12, P_22), so that E^T P B = P_12 e + P_22 e'."""
        return self._pb

    @property
    def projects(self) -> bool:
        return math.isfinite(self.projection_radius)

    def step(self, w: np.ndarray, beta: np.ndarray, e: float, ed: float, w0: np.ndarray,
             ctx: AdaptationContext) -> tuple[np.ndarray, float]:
        """One period of adaptation. Returns (new W, activity mu in [0, 1])."""
        return law_step(self, w, beta, e, ed, ctx, w0)

    @cached_property
    def record(self) -> LawRecord:
        """The kernels' typed record of this law (:class:`LawRecord`)."""
        p12, p22 = self._pb
        return LawRecord(
            has=True, gamma=float(self.gamma), dead_zone=float(self.dead_zone), p12=p12, p22=p22,
            base=int(Leakage[self.base.upper()]), sigma=float(self.sigma), kappa=float(self.kappa),
            radius=float(self.projection_radius), eps=float(self.projection_epsilon),
            dz_delta=(-1.0 if self.smooth_dead_zone_delta is None
                      else float(self.smooth_dead_zone_delta)),
            freeze=self.freeze_when_saturated, normalise=self.normalise,
            ramp_hold=not self.adapt_during_ramp,
            inv_scale=(np.zeros(0) if self._inv_scale is None
                       else np.ascontiguousarray(self._inv_scale)))


@dataclass(frozen=True)
class SigmaModLaw(RobustLaw):
    """sigma-modification toward W0: W' = -gamma (beta E^T P B + sigma (W - W0)).

    Examples
    --------
    >>> SigmaModLaw(1.0, 0.02, ChannelGains(9.0, 6.0), sigma=0.1).name
    'sigma'
    """

    base: Literal["none", "sigma", "emod"] = "sigma"
    projection_radius: float = math.inf
    name: str = "sigma"

    def __post_init__(self) -> None:
        if self.base != "sigma":
            raise ValueError(f"SigmaModLaw has base 'sigma', got {self.base!r}")
        super().__post_init__()


@dataclass(frozen=True)
class EModLaw(RobustLaw):
    """e-modification toward W0: W' = -gamma (beta E^T P B + kappa |E^T P B| (W - W0)).

    Examples
    --------
    >>> EModLaw(1.0, 0.02, ChannelGains(9.0, 6.0), kappa=1.0).name
    'emod'
    """

    base: Literal["none", "sigma", "emod"] = "emod"
    projection_radius: float = math.inf
    name: str = "emod"

    def __post_init__(self) -> None:
        if self.base != "emod":
            raise ValueError(f"EModLaw has base 'emod', got {self.base!r}")
        super().__post_init__()


@dataclass(frozen=True)
class ProjectionLaw(RobustLaw):
    """The gradient law with smooth projection onto ||D^-1 (W - W0)|| <= R.

    Examples
    --------
    >>> ProjectionLaw(1.0, 0.02, ChannelGains(9.0, 6.0), projection_radius=5.0).projects
    True
    """

    base: Literal["none", "sigma", "emod"] = "none"
    name: str = "projection"

    def __post_init__(self) -> None:
        if not (isinstance(self.projection_radius, (int, float))
                and math.isfinite(self.projection_radius)):
            raise ValueError(f"ProjectionLaw needs a finite projection_radius, got "
                             f"{self.projection_radius!r}")
        super().__post_init__()


@dataclass(frozen=True)
class SmoothDeadZone:
    """Wrap a law so that its hard dead zone becomes the smooth one with ``delta``.

    The wrapped law's own hard dead zone is bypassed; its e_0 is used as the smooth zone's e_0.
    A ``PaperLaw`` is wrapped as the equivalent ``RobustLaw``.

    Examples
    --------
    >>> import numpy as np
    >>> law = SmoothDeadZone(PaperLaw(1.0, 0.2, ChannelGains(4.0, 4.0)), delta=0.5)
    >>> round(law.step(np.zeros(2), np.ones(2), 0.15, 0.0, np.zeros(2), AdaptationContext(0.1))[1], 12)
    0.5
    """

    law: RobustLaw | PaperLaw
    delta: float = 0.5
    name: str = "smooth-dead-zone"

    def __post_init__(self) -> None:
        _number("smooth_dead_zone_delta", self.delta, hi=1.0, hi_strict=True)
        if isinstance(self.law, PaperLaw):
            object.__setattr__(self, "law", RobustLaw.from_paper(self.law))
        if not isinstance(self.law, RobustLaw):
            raise ValueError(f"SmoothDeadZone wraps a PaperLaw or RobustLaw, got "
                             f"{type(self.law).__name__}")

    def step(self, w, beta, e, ed, w0, ctx: AdaptationContext):
        return law_step(self, w, beta, e, ed, ctx, w0)

    @cached_property
    def record(self) -> LawRecord:
        """The wrapped law's record with this smooth dead zone."""
        return self.law.record._replace(dz_delta=float(self.delta))



def build_law(law: str, gamma: float, dead_zone: float, gains: ChannelGains, **options):
    """The law named ``law``, with its parameters (a scenario's law is built by its declaration,
    ``auvtrack.scenarios.config.AdaptationConfig``, which takes the same options). An option
    not given is the law's own default (its dataclass's); one the law does not take is ignored
    (``LAW_OPTIONS`` lists what each takes).

    ``paper`` is :class:`PaperLaw` (eq. 23; of the options it takes the ones every law has:
    ``normalise``, ``freeze_when_saturated``, ``adapt_during_ramp``). ``sigma``/``emod``/
    ``projection`` are the single remedies plus the shared options (smooth dead zone,
    freezing); ``robust`` combines ``base`` leakage with projection and the options.

    Examples
    --------
    >>> build_law("paper", 1.0, 0.02, ChannelGains(9.0, 6.0), normalise=True).normalise
    True
    >>> build_law("sigma", 1.0, 0.02, ChannelGains(9.0, 6.0), kappa=5.0).sigma  # kappa: not sigma's
    0.01
    """
    if law not in LAW_OPTIONS:
        raise ValueError(f"adaptation law must be one of {LAW_NAMES}, got {law!r}")
    unknown = sorted(set(options) - set(LAW_OPTIONS["robust"][1]))
    if unknown:
        raise TypeError(f"build_law: unknown option(s) {', '.join(unknown)}")
    cls, own = LAW_OPTIONS[law]
    return cls(gamma, dead_zone, gains, **{k: v for k, v in options.items() if k in own})


_EVERY = ("freeze_when_saturated", "normalise", "adapt_during_ramp")
_SHARED = (*_EVERY, "smooth_dead_zone_delta", "projection_epsilon")
#: each law's class and the options it takes (the others are ignored)
LAW_OPTIONS = {
    "paper": (PaperLaw, _EVERY),
    "sigma": (SigmaModLaw, (*_SHARED, "sigma")),
    "emod": (EModLaw, (*_SHARED, "kappa")),
    "projection": (ProjectionLaw, (*_SHARED, "projection_radius")),
    "robust": (RobustLaw, (*_SHARED, "base", "sigma", "kappa", "projection_radius")),
}
LAW_NAMES = tuple(LAW_OPTIONS)
