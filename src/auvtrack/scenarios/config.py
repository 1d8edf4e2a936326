"""Scenario configuration: the schema of a scenario TOML file, validated at the edge.

Every section is a frozen pydantic model that forbids unknown keys; a bad file or ``--set``
value raises :class:`ScenarioError` (a ``ValueError``) with one line naming the key, the value
and what was expected.  Angles are degrees here (the user-facing edge), radians inside.
"""

from __future__ import annotations

import math
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

from pydantic import ConfigDict, Field, ValidationError, field_validator, model_validator

from auvtrack._safe import NoBoolNumbers
from auvtrack._toml import read_named_toml  # noqa: F401  (used by campaigns.spec too)
from auvtrack.control.adaptive import PaperLaw
from auvtrack.control.depth import DepthAutopilot
from auvtrack.control.robust_laws import EModLaw, ProjectionLaw, RobustLaw, SigmaModLaw
from auvtrack.environment.current import CurrentParams, realise_current
from auvtrack.environment.waves import WaveParams
from auvtrack.guidance.outer_loop import GuidanceParams
from auvtrack.scenarios.faults import FaultConfig
from auvtrack.scenarios.kinds import Kind, default_of, error_parts, union
from auvtrack.scenarios.trajectory import (  # noqa: F401  (TrajectoryConfig: the family's root)
    CircleConfig,
    PathConfig,
    TrajectoryConfig,
    build_trajectory,
)


class ScenarioError(ValueError):
    """A scenario file or override that does not validate."""


class _Section(NoBoolNumbers):  # a number field refuses true/false (docs/trust.md)
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


_default_of = default_of  # a schema field's default is its dataclass's


PositiveFloat = Field(gt=0, allow_inf_nan=False)
DeadZone = Annotated[float, Field(ge=0, allow_inf_nan=False)] | Literal["auto"]


class VehicleConfig(_Section):
    """The vehicle: a shipped one by ``name`` or a vehicle file by ``file`` (not both), and
    overrides of the vehicle's own values, spelled as in the vehicle file. A value left out is
    the vehicle's (its file is the single source of the defaults); validation fills it in, so
    ``scenario.vehicle.rudder_limit_deg`` is always the value flown."""

    name: str | None = None  # a shipped vehicle or variant (default remus100)
    file: str | None = None  # a vehicle file; relative to the scenario file
    fin_lift_scale: float | None = Field(None, gt=0, le=10, allow_inf_nan=False)
    rudder_limit_deg: float | None = Field(None, gt=0, lt=60, allow_inf_nan=False)
    rudder_rate_limit_deg_s: float | None = Field(None, gt=0, le=1000, allow_inf_nan=False)
    # the spec's top speed sets the maximum shaft speed (thrust = drag there): a stronger
    # motor is a higher top speed; maximum thrust scales with its square
    top_speed_m_s: float | None = Field(None, gt=0, le=10, allow_inf_nan=False)
    note: str = ""

    @model_validator(mode="before")
    @classmethod
    def _defaults_from_vehicle(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        from auvtrack.vehicles.vehicle_file import OVERRIDE_KEYS

        name, file = data.get("name"), data.get("file")
        if name is not None and file is not None:
            raise ValueError(f"give vehicle.name or vehicle.file, not both (name={name!r}, "
                             f"file={file!r})")
        if file is not None:
            if not isinstance(file, str) or not file:
                raise ValueError(f"vehicle.file={file!r}: expected the path of a vehicle file")
            data = {**data, "file": str(Path(file).resolve())}
        base = file_vehicle(name, file)
        return {**{k: getattr(base, k) for k in OVERRIDE_KEYS}, **data}


def file_vehicle(name: str | None = None, file: str | None = None):
    """The vehicle a scenario's ``vehicle.name`` or ``vehicle.file`` names, as its file (or
    the shipped table) gives it, before the scenario's overrides: a
    :class:`~auvtrack.vehicles.remus100.Remus100Params`, or a
    :class:`~auvtrack.vehicles.sixdof.SixDofParams` for a file with ``dof = 6``.

    Examples
    --------
    >>> type(file_vehicle("remus100-6dof")).__name__, file_vehicle().fin_lift_scale
    ('SixDofParams', 1.0)
    """
    from auvtrack.vehicles.remus100 import VEHICLES, get_vehicle, load_vehicle
    from auvtrack.vehicles.sixdof import load_vehicle6
    from auvtrack.vehicles.vehicle_file import shipped_vehicles, vehicle_dof

    if file is not None:
        six = Path(file).is_file() and vehicle_dof(file) == 6
        return load_vehicle6(file) if six else load_vehicle(file)
    names = sorted(set(VEHICLES) | set(shipped_vehicles()))
    if name is not None and name not in names:
        raise ValueError(f"vehicle.name={name!r}: expected one of {', '.join(names)} "
                         "(or give vehicle.file)")
    six = name not in VEHICLES and name is not None and vehicle_dof(name) == 6
    return load_vehicle6(name) if six else get_vehicle(name or "remus100")


class _Directional(_Section):
    """A direction given either as where it comes from or where it goes to (not both)."""

    direction_from_deg: float | None = Field(None, allow_inf_nan=False)
    direction_to_deg: float | None = Field(None, allow_inf_nan=False)

    def _check_one_direction(self, section: str) -> None:
        if self.direction_from_deg is not None and self.direction_to_deg is not None:
            raise ValueError(f"give {section}.direction_from_deg or {section}.direction_to_deg, "
                             "not both")

    @property
    def toward_deg(self) -> float:
        """Direction of travel (the water's, or the waves'), clockwise from north [deg]."""
        if self.direction_to_deg is not None:
            return self.direction_to_deg
        if self.direction_from_deg is not None:
            return (self.direction_from_deg + 180.0) % 360.0
        return 0.0


class CurrentConfig(_Directional, Kind):
    """The water current (``auvtrack.environment.current``): the family of the current models,
    selected by ``model`` (default ``constant``). Every model takes the nominal speed and
    direction and the bounds of the speed; a key of another model (a Gauss-Markov process
    parameter with ``model = "constant"``) is accepted and dropped, as every model took it
    before.

    Examples
    --------
    >>> c = CurrentConfig.of(model="gauss-markov", speed_m_s=0.2, speed_noise_std=0.05)
    >>> type(c).__name__, c.build().speed_noise_std
    ('GaussMarkovCurrentConfig', 0.05)
    """

    family = "current"
    selector = "model"
    default = "constant"
    foreign = "ignore"
    builds = CurrentParams

    model: str
    speed_m_s: float = Field(0.0, ge=0, le=3, allow_inf_nan=False)
    speed_min_m_s: float = Field(_default_of(CurrentParams, "speed_min_m_s"), ge=0,
                                 allow_inf_nan=False)
    speed_max_m_s: float | None = Field(None, gt=0, allow_inf_nan=False)  # None: no upper bound
    # the 3-D parts of a 6-DOF vehicle's sea: a vertical speed (down positive) and a depth
    # profile of the horizontal current (the nominal speed holds at environment.depth_m)
    vertical_speed_m_s: float = Field(_default_of(CurrentParams, "vertical_speed_m_s"), ge=-1,
                                      le=1, allow_inf_nan=False)
    profile: Literal["constant", "power-law"] = _default_of(CurrentParams, "profile")
    profile_exponent: float = Field(_default_of(CurrentParams, "profile_exponent"), gt=0, le=1,
                                    allow_inf_nan=False)
    seabed_depth_m: float | None = Field(None, gt=0, le=11000, allow_inf_nan=False)

    @model_validator(mode="after")
    def _one_direction(self):
        self._check_one_direction("current")
        top = math.inf if self.speed_max_m_s is None else self.speed_max_m_s
        if not self.speed_min_m_s <= self.speed_m_s <= top:
            raise ValueError(f"current.speed_m_s={self.speed_m_s} must lie in [speed_min_m_s, "
                             f"speed_max_m_s] = [{self.speed_min_m_s}, {top}]")
        if self.profile == "power-law" and self.seabed_depth_m is None:
            raise ValueError("current.seabed_depth_m is required with current.profile="
                             "'power-law'")
        return self

    def build(self) -> CurrentParams:
        """The current's parameters (the model's own keys and the common ones)."""
        own = {k: getattr(self, k) for k in self.own_keys()}
        return CurrentParams(speed_m_s=self.speed_m_s, direction_to_deg=self.toward_deg,
                             model=self.model, speed_min_m_s=self.speed_min_m_s,
                             speed_max_m_s=math.inf if self.speed_max_m_s is None
                             else self.speed_max_m_s, vertical_speed_m_s=self.vertical_speed_m_s,
                             profile=self.profile, profile_exponent=self.profile_exponent,
                             seabed_depth_m=math.inf if self.seabed_depth_m is None
                             else self.seabed_depth_m, **own)

    def realise(self, duration_s: float, dt_s: float, rng):
        """One realisation on the grid ``0, dt_s, ... >= duration_s`` [s] (``rng`` draws a
        random one), or None where there is no current."""
        return realise_current(self.build(), duration_s, dt_s, rng)


class ConstantCurrentConfig(CurrentConfig):
    """``model = "constant"``: speed and direction fixed at the nominal values; none (no
    realisation) at speed 0.

    Examples
    --------
    >>> ConstantCurrentConfig().realise(10.0, 0.5, None) is None
    True
    """

    model: Literal["constant"] = "constant"

    def realise(self, duration_s: float, dt_s: float, rng):
        return super().realise(duration_s, dt_s, rng) if self.speed_m_s > 0 else None


class GaussMarkovCurrentConfig(CurrentConfig):
    """``model = "gauss-markov"``: first-order Gauss-Markov processes of speed and direction
    around the nominal values (time constants [s] and stationary standard deviations), the
    speed saturated to its bounds (``auvtrack.environment.current`` gives the SDE).

    Examples
    --------
    >>> GaussMarkovCurrentConfig(speed_m_s=0.2).speed_time_constant_s
    300.0
    """

    model: Literal["gauss-markov"] = "gauss-markov"
    speed_time_constant_s: float = Field(_default_of(CurrentParams, "speed_time_constant_s"),
                                         gt=0, allow_inf_nan=False)
    speed_noise_std: float = Field(_default_of(CurrentParams, "speed_noise_std"), ge=0,
                                   allow_inf_nan=False)
    direction_time_constant_s: float = Field(
        _default_of(CurrentParams, "direction_time_constant_s"), gt=0, allow_inf_nan=False)
    direction_noise_std_deg: float = Field(_default_of(CurrentParams, "direction_noise_std_deg"),
                                           ge=0, allow_inf_nan=False)


class WavesConfig(_Directional):
    spectrum: Literal["jonswap", "pierson-moskowitz", "none"] = "none"
    sea_state: int | None = Field(None, ge=0, le=6)
    significant_height_m: float = Field(0.0, ge=0, le=20, allow_inf_nan=False)
    peak_period_s: float = Field(0.0, ge=0, le=30, allow_inf_nan=False)
    gamma: float = Field(3.3, ge=1, le=7, allow_inf_nan=False)
    n_components: int = Field(_default_of(WaveParams, "n_components"), ge=1, le=2000)
    spreading: Literal["none", "cos2"] = "none"

    @model_validator(mode="after")
    def _consistent(self):
        self._check_one_direction("waves")
        if self.spectrum != "none" and self.significant_height_m > 0 and self.peak_period_s <= 0:
            raise ValueError(f"waves.peak_period_s must be > 0 with spectrum={self.spectrum!r}, "
                             f"got {self.peak_period_s}")
        return self


class EnvironmentConfig(_Section):
    depth_m: float = Field(2.0, ge=0, le=6000, allow_inf_nan=False)


class SensorsConfig(_Section):
    noise_std: dict[str, float] = Field(default_factory=dict)
    bias: dict[str, float] = Field(default_factory=dict)


class SimulationConfig(_Section):
    controller_period_s: float = Field(0.05, gt=0, le=1, allow_inf_nan=False)
    substeps: int = Field(2, ge=1, le=100)
    settle_s: float = Field(1.0, ge=0, le=600, allow_inf_nan=False)
    divergence_bound_m: float = Field(20.0, gt=0, allow_inf_nan=False)


class ModelErrorsConfig(_Section):
    damping: float = Field(-0.3, gt=-1, le=10, allow_inf_nan=False)
    added_mass: float = Field(-0.3, gt=-1, le=10, allow_inf_nan=False)
    rudder: float = Field(0.3, gt=-1, le=10, allow_inf_nan=False)
    sway_yaw_coupling: bool = False


class GuidanceConfig(Kind):
    """The outer loop (``auvtrack.guidance.outer_loop``): the family of the guidance modes,
    selected by ``mode`` (default ``tracking``). Every mode takes the line-of-sight lookahead,
    the crab and drift corrections and their fade-in; a key of another mode (``ilos_kappa``
    without ``mode = "ilos"``) is accepted and dropped, as every mode took it before.

    Examples
    --------
    >>> g = GuidanceConfig.of(mode="ilos", ilos_kappa=0.5)
    >>> type(g).__name__, g.build().ilos_kappa, g.follows_path
    ('ILOSGuidance', 0.5, True)
    """

    family = "controller.guidance"
    selector = "mode"
    default = "tracking"
    foreign = "ignore"
    follows_path: ClassVar[bool] = False  # path following: needs a speed profile, not times

    builds = GuidanceParams

    mode: str
    lookahead_m: float = Field(_default_of(GuidanceParams, "lookahead_m"), gt=0, le=1000,
                               allow_inf_nan=False)
    max_crab_deg: float = Field(_default_of(GuidanceParams, "max_crab_deg"), gt=0, lt=90,
                                allow_inf_nan=False)
    fade_start_m_s: float = Field(_default_of(GuidanceParams, "fade_start_m_s"), gt=0,
                                  allow_inf_nan=False)
    fade_speed_m_s: float = Field(_default_of(GuidanceParams, "fade_speed_m_s"), gt=0,
                                  allow_inf_nan=False)
    current_filter_s: float = Field(_default_of(GuidanceParams, "current_filter_s"), gt=0,
                                    allow_inf_nan=False)
    drift_filter_s: float = Field(_default_of(GuidanceParams, "drift_filter_s"), gt=0,
                                  allow_inf_nan=False)
    current_compensation: bool = _default_of(GuidanceParams, "current_compensation")
    drift_compensation: bool = _default_of(GuidanceParams, "drift_compensation")

    def build(self) -> GuidanceParams:
        """The outer loop's parameters (its mode and this mode's keys)."""
        return GuidanceParams(**self.model_dump())


class TrackingGuidance(GuidanceConfig):
    """``mode = "tracking"``: follow the planned point p_d(t), a time constraint (the paper's).

    Examples
    --------
    >>> TrackingGuidance().build().mode
    'tracking'
    """

    mode: Literal["tracking"] = "tracking"


class LOSGuidance(GuidanceConfig):
    """``mode = "los"``: line-of-sight path following: the reference point is the vehicle's
    projection onto the path, the speed the profile's at the vehicle's own progress; no time
    constraint.

    Examples
    --------
    >>> LOSGuidance(lookahead_m=3.0).build().lookahead_m
    3.0
    """

    follows_path: ClassVar[bool] = True
    mode: Literal["los"] = "los"


class ILOSGuidance(GuidanceConfig):
    """``mode = "ilos"``: integral line-of-sight path following, LOS with the integral of the
    cross-track error (gain ``ilos_kappa``), which removes the steady offset a side current
    leaves under LOS.

    Examples
    --------
    >>> ILOSGuidance().ilos_kappa
    0.3
    """

    follows_path: ClassVar[bool] = True
    mode: Literal["ilos"] = "ilos"
    ilos_kappa: float = Field(_default_of(GuidanceParams, "ilos_kappa"), gt=0, le=100,
                              allow_inf_nan=False)


class LSSVMConfig(_Section):
    """The LSSVM element. ``inputs``: ``"paper"`` is eq. 20's x_bar = [x, x', e, e', v_bar]
    (x the along-track distance or the unwrapped heading, which grow lap after lap);
    ``"stationary"`` is [cos psi, sin psi, x', e, e', v_bar] for both channels, inputs that
    stay inside the training range over any number of laps (the default)."""

    inputs: Literal["paper", "stationary"] = "stationary"
    # narrowest RBF width the offline search may pick [std of the standardised inputs]; 0: any
    # (auvtrack.control.training.train_element says why an adaptive element wants wide ones)
    min_sigma: float = Field(1.0, ge=0, le=100, allow_inf_nan=False)
    n_train: int = Field(300, ge=2, le=20000)
    n_test: int = Field(200, ge=1, le=20000)
    speed_v_saturation: float = Field(1.0, gt=0, allow_inf_nan=False)
    heading_v_saturation: float = Field(3.0, gt=0, allow_inf_nan=False)


class AdaptationConfig(Kind):
    """Online adaptation: the family of the adaptation laws, selected by ``law``. ``"paper"`` is
    eq. 23 exactly as published; ``"robust"`` (the default for a scenario that does not choose)
    is the combination measured in the one-hour soak (benchmarks/soak.py): sigma-modification
    toward the offline weights, projection onto ||W - W0|| <= 10, a smooth dead zone (delta
    0.5) and no adaptation while the actuator saturates. Each law (a subclass) takes its own
    options; one left out is the law's own default, from the law's dataclass
    (``auvtrack.control.adaptive.PaperLaw``, ``auvtrack.control.robust_laws``), so
    ``scenario.controller.adaptation`` shows the values flown; an option the law does not take
    (e.g. ``sigma`` with ``law = "paper"``) is an error. Every law takes the gains and dead
    zones.

    Examples
    --------
    >>> a = AdaptationConfig.of(law="sigma", sigma=0.2)
    >>> type(a).__name__, a.own_keys()[-1], a.freeze_when_saturated
    ('SigmaLawConfig', 'sigma', True)
    """

    family = "controller.adaptation"
    selector = "law"
    default = "robust"

    law: str
    speed_gamma: float = Field(1.0, gt=0, allow_inf_nan=False)
    heading_gamma: float = Field(1.0, gt=0, allow_inf_nan=False)
    # e_0 on ||(e, e')||, or "auto": the channel's sensor noise floor (0 with noise-free sensors)
    speed_dead_zone: DeadZone = 0.02
    heading_dead_zone: DeadZone = 0.02

    @classmethod
    def foreign_message(cls, key: str) -> str:
        return (f"{key} does not apply to law {cls.tag()!r} (its options: "
                f"{', '.join(cls.own_keys())})")

    def build(self, gamma: float, dead_zone: float, gains):
        """The law of one channel: gain ``gamma``, dead zone e_0 ``dead_zone``, the channel's
        ``gains`` (``auvtrack.control.reference_model.ChannelGains``) and this law's options."""
        options = {("base" if k == "robust_base" else k): getattr(self, k)
                   for k in self.own_keys()}
        return self.builds(gamma, dead_zone, gains, **options)


class PaperLawConfig(AdaptationConfig):
    """``law = "paper"``: eq. 23 as published (:class:`~auvtrack.control.adaptive.PaperLaw`;
    it says what each option does).

    Examples
    --------
    >>> PaperLawConfig().own_keys(), PaperLawConfig().freeze_when_saturated
    (('freeze_when_saturated', 'normalise', 'adapt_during_ramp'), False)
    """

    builds = PaperLaw
    law: Literal["paper"] = "paper"
    freeze_when_saturated: bool = _default_of(PaperLaw, "freeze_when_saturated")
    normalise: bool = _default_of(PaperLaw, "normalise")  # gain gamma / (1 + beta^T beta)
    # false: hold W outside the constant-speed part (ramps, stop)
    adapt_during_ramp: bool = _default_of(PaperLaw, "adapt_during_ramp")


class _RobustOptions(AdaptationConfig):
    """The options every robust law takes (``auvtrack.control.robust_laws``), with the
    defaults the robust laws share (:class:`~auvtrack.control.robust_laws.RobustLaw`'s)."""

    freeze_when_saturated: bool = _default_of(RobustLaw, "freeze_when_saturated")
    normalise: bool = _default_of(RobustLaw, "normalise")
    adapt_during_ramp: bool = _default_of(RobustLaw, "adapt_during_ramp")
    smooth_dead_zone_delta: float | None = Field(_default_of(RobustLaw, "smooth_dead_zone_delta"),
                                                 ge=0, lt=1, allow_inf_nan=False)
    projection_epsilon: float = Field(_default_of(RobustLaw, "projection_epsilon"), gt=0, le=10,
                                      allow_inf_nan=False)


Sigma = Annotated[float, Field(ge=0, le=1e3, allow_inf_nan=False)]  # [1/s per unit gamma]
Kappa = Annotated[float, Field(ge=0, le=1e3, allow_inf_nan=False)]
ProjectionRadius = Annotated[float, Field(gt=0, allow_inf_nan=False)]  # ||W - W0|| <= R


class SigmaLawConfig(_RobustOptions):
    """``law = "sigma"``: sigma-modification toward W0
    (:class:`~auvtrack.control.robust_laws.SigmaModLaw`).

    Examples
    --------
    >>> from auvtrack.control.reference_model import ChannelGains
    >>> SigmaLawConfig(sigma=0.1).build(1.0, 0.02, ChannelGains(9.0, 6.0)).sigma
    0.1
    """

    builds = SigmaModLaw
    law: Literal["sigma"] = "sigma"
    sigma: Sigma = _default_of(SigmaModLaw, "sigma")


class EModLawConfig(_RobustOptions):
    """``law = "emod"``: e-modification toward W0
    (:class:`~auvtrack.control.robust_laws.EModLaw`).

    Examples
    --------
    >>> EModLawConfig().kappa
    0.1
    """

    builds = EModLaw
    law: Literal["emod"] = "emod"
    kappa: Kappa = _default_of(EModLaw, "kappa")


class ProjectionLawConfig(_RobustOptions):
    """``law = "projection"``: the gradient law projected onto ||W - W0|| <= R
    (:class:`~auvtrack.control.robust_laws.ProjectionLaw`).

    Examples
    --------
    >>> ProjectionLawConfig().projection_radius
    10.0
    """

    builds = ProjectionLaw
    law: Literal["projection"] = "projection"
    projection_radius: ProjectionRadius = _default_of(ProjectionLaw, "projection_radius")


class RobustLawConfig(_RobustOptions):
    """``law = "robust"``: leakage (``robust_base``) with projection and the shared options
    (:class:`~auvtrack.control.robust_laws.RobustLaw`); the default law.

    Examples
    --------
    >>> a = RobustLawConfig()
    >>> a.robust_base, a.sigma, a.projection_radius, a.smooth_dead_zone_delta
    ('sigma', 0.01, 10.0, 0.5)
    """

    builds = RobustLaw
    law: Literal["robust"] = "robust"
    robust_base: Literal["none", "sigma", "emod"] = _default_of(RobustLaw, "base")  # leakage
    sigma: Sigma = _default_of(RobustLaw, "sigma")
    kappa: Kappa = _default_of(RobustLaw, "kappa")
    projection_radius: ProjectionRadius = _default_of(RobustLaw, "projection_radius")


class PIDConfig(_Section):
    """PID baseline gains; defaults from a grid search on `paper`, seed 1 (a fair baseline)."""

    kp: float = Field(4.0, ge=0, allow_inf_nan=False)
    ki: float = Field(0.5, ge=0, allow_inf_nan=False)
    kd: float = Field(1.0, ge=0, allow_inf_nan=False)
    kp_u: float = Field(800.0, ge=0, allow_inf_nan=False)
    ki_u: float = Field(50.0, ge=0, allow_inf_nan=False)
    k_along: float = Field(1.5, ge=0, allow_inf_nan=False)


CONTROLLER_NAMES = ("di-pd", "di-pd-i", "di-pd-lssvm-frozen", "adaptive-lssvm",
                    "lssvm-learned-frozen", "pid", "ideal-compensator")
#: built-in controllers that need an optional extra (``nmpc``: CasADi, ``auvtrack[mpc]``):
#: valid names everywhere, flown only where named (not in the default comparison, whose rows
#: should not depend on what is installed)
OPTIONAL_CONTROLLERS = ("nmpc", "lssvm-mpc", "lssvm-mpc-frozen")
#: controllers that need the offline-trained elements (the DI's data-collection run)
LSSVM_CONTROLLERS = ("di-pd-lssvm-frozen", "adaptive-lssvm", "lssvm-learned-frozen")
#: controllers with the NMPC's model-error element (its own data-collection run, flown by
#: the NMPC: ``auvtrack.simulation.scenario.collect_and_fit_element``)
ELEMENT_MPC_CONTROLLERS = ("lssvm-mpc", "lssvm-mpc-frozen")
#: rows of a comparison that are references, not controllers one could build (the ideal
#: compensator: the inversion error one period late; not a lower bound: a controller may beat it)
REFERENCES = ("ideal-compensator",)
BOUNDS = REFERENCES  # the name it had while it was called a bound


class LoopConfig(_Section):
    """Loop-level options: the DI controllers' (``auvtrack.control.controllers.LoopOptions``)
    and ``computation_delay``, which applies every controller's command one controller period
    after the sample it was computed from (as it would run on a vehicle whose computer needs the
    period to compute it; ``simulation.loop.simulate``)."""

    thrust_critical_margin: float = Field(0.0, ge=0, lt=1, allow_inf_nan=False)  # 0: off
    thrust_critical_lead_m: float = Field(0.15, ge=0, le=100, allow_inf_nan=False)
    computation_delay: bool = False


def check_controller_name(name: str, plugins=None) -> str:
    """``name`` if it is one of ``CONTROLLER_NAMES``, a user controller
    (``package.module:ClassName``, ``path/to/file.py:ClassName``) or a label of ``plugins``
    (a scenario's ``controller.plugins``); ValueError otherwise.

    Examples
    --------
    >>> check_controller_name("pid"), check_controller_name("auvtrack.simulation.loop:OpenLoop")
    ('pid', 'auvtrack.simulation.loop:OpenLoop')
    >>> check_controller_name("smc", {"smc": None})
    'smc'
    """
    from auvtrack.control.user import check_user_spec, is_user_spec

    if not isinstance(name, str):
        raise ValueError(f"controller must be a name, got {name!r}")
    if is_user_spec(name):
        check_user_spec(name)
        return name
    if name in OPTIONAL_CONTROLLERS:
        from auvtrack.control.mpc import require_casadi

        require_casadi()  # one error naming the extra, before anything is flown
        return name
    if plugins and name in plugins:
        return name
    if name not in CONTROLLER_NAMES:
        labels = (f", a label of [controller.plugins] ({', '.join(plugins)})" if plugins
                  else ", a label of [controller.plugins]")
        raise ValueError(f"controller {name!r} is not one of "
                         f"{', '.join(CONTROLLER_NAMES + OPTIONAL_CONTROLLERS)}{labels} nor "
                         "'package.module:ClassName' / 'path/to/file.py:ClassName'")
    return name


#: a plug-in's label (``[controller.plugins.LABEL]``, a campaign's ``[plugins.LABEL]``): its
#: key in tables, metrics.json, results.csv and figures
PLUGIN_LABEL = re.compile(r"[A-Za-z][A-Za-z0-9_-]{0,63}")


def check_plugin_label(label: Any, where: str = "controller.plugins") -> str:
    """``label`` if it can name a plug-in entry: 1 to 64 characters of letters, digits, ``_``
    and ``-``, starting with a letter, and not the name of a built-in controller;
    ValueError (one line naming ``where`` and the label) otherwise.

    Examples
    --------
    >>> check_plugin_label("smc-soft")
    'smc-soft'
    >>> check_plugin_label("pid")
    Traceback (most recent call last):
    ...
    ValueError: controller.plugins.pid: the label 'pid' is a built-in controller's name; choose another
    """
    if not (isinstance(label, str) and PLUGIN_LABEL.fullmatch(label)):
        raise ValueError(f"{where}: label {label!r}: expected 1 to 64 characters of letters, "
                         "digits, '_' and '-', starting with a letter")
    if label in CONTROLLER_NAMES + OPTIONAL_CONTROLLERS + REFERENCES:
        raise ValueError(f"{where}.{label}: the label {label!r} is a built-in controller's name; "
                         "choose another")
    return label


def _check_plugin_class(v: Any, base: Path | None = None) -> str:
    from auvtrack.control.user import check_user_spec, is_user_spec, resolve_controller_spec

    if not (isinstance(v, str) and is_user_spec(v)):
        raise ValueError(f"expected 'package.module:ClassName' or 'path/to/file.py:ClassName', "
                         f"got {v!r}")
    v = resolve_controller_spec(v, Path.cwd() if base is None else base)
    check_user_spec(v)
    return v


def controller_keys(names) -> tuple[str, ...]:
    """The key of each controller of a comparison (its row in tables, metrics.json,
    results.csv, its figure legend), in order: a built-in name or a plug-in label as it is; a
    plug-in named directly (``path/to/file.py:Class``, ``package.module:Class``) by its class
    name, or, where that is not unique among ``names``, by as much of its file's path or its
    module as tells them apart (``a/ctl.Class`` and ``b/ctl.Class``, ``pkg.mod.Class``). The
    resolved spec is kept in metrics.json (``controller_class``).

    Examples
    --------
    >>> controller_keys(["di-pd", "/home/me/smc.py:Sliding", "soft"])
    ('di-pd', 'Sliding', 'soft')
    >>> controller_keys(["/x/a/ctl.py:C", "/x/b/ctl.py:C", "pkg.ctl:C"])
    ('a/ctl.C', 'b/ctl.C', 'pkg.ctl.C')
    """
    from auvtrack.control.user import is_user_spec

    names = list(names)
    level = [0] * len(names)

    def key(i: int) -> str:
        n = names[i]
        if not is_user_spec(n):
            return n
        target, _, cls = n.rpartition(":")
        if level[i] == 0:
            return cls
        if not target.endswith(".py"):
            return f"{target}.{cls}"
        parts = Path(target[:-3]).parts
        return "/".join(parts[-min(level[i], len(parts)):]).lstrip("/") + f".{cls}"

    while True:
        keys = [key(i) for i in range(len(names))]
        seen: dict[str, list[int]] = {}
        for i, k in enumerate(keys):
            seen.setdefault(k, []).append(i)
        bump = [i for idx in seen.values() if len(idx) > 1 for i in idx
                if is_user_spec(names[i]) and key(i) != _full_key(names[i])]
        if not bump:
            return tuple(keys)
        for i in bump:
            level[i] += 1


def _full_key(name: str) -> str:
    target, _, cls = name.rpartition(":")
    if not target.endswith(".py"):
        return f"{target}.{cls}"
    return "/".join(Path(target[:-3]).parts).lstrip("/") + f".{cls}"


#: what a plug-in's options may hold (``[controller.options]``, ``[controller.plugins.L]``)
PluginOptions = dict[str, bool | int | float | str | list[float]]


class PluginConfig(_Section):
    """One plug-in entry, ``[controller.plugins.LABEL]`` of a scenario (``[plugins.LABEL]`` of
    a campaign): the class (``class = "path/to/file.py:ClassName"``, a relative file relative
    to the file that says it, or ``"package.module:ClassName"``) and its own ``options``
    (handed to it as ``ControllerParts.options``; the shared ``[controller.options]`` is not
    merged in). The same class may be listed under two labels with different options.

    Examples
    --------
    >>> p = PluginConfig.model_validate({"class": "auvtrack.simulation.loop:OpenLoop",
    ...                                  "options": {"gain": 2.0}})
    >>> p.class_, p.options, p.model_dump()["class"]
    ('auvtrack.simulation.loop:OpenLoop', {'gain': 2.0}, 'auvtrack.simulation.loop:OpenLoop')
    """

    model_config = ConfigDict(serialize_by_alias=True, validate_by_alias=True,
                              validate_by_name=False)

    class_: str = Field(alias="class", max_length=4096)
    options: PluginOptions = Field(default_factory=dict, max_length=1000)

    @field_validator("class_")
    @classmethod
    def _class_ok(cls, v: Any) -> str:
        # a file still relative here came from --set: relative to the working directory
        return _check_plugin_class(v)


def check_plugins(v: dict[str, Any], where: str = "controller.plugins") -> dict[str, Any]:
    """The labels of a plug-in table checked (:func:`check_plugin_label`).

    Examples
    --------
    >>> list(check_plugins({"soft": {}, "stiff": {}}))
    ['soft', 'stiff']
    >>> check_plugins({"a b": {}}, "plugins")
    Traceback (most recent call last):
    ...
    ValueError: plugins: label 'a b': expected 1 to 64 characters of letters, digits, '_' and ...
    """
    for label in v:
        check_plugin_label(label, where)
    return v


def _mpc_default(name: str):
    from auvtrack.control.mpc import MPCParams

    return _default_of(MPCParams, name)


class MPCConfig(_Section):
    """The ``nmpc`` controller (:class:`auvtrack.control.mpc.MPCParams` says what each key
    does; the defaults are its)."""

    horizon_s: float = Field(_mpc_default("horizon_s"), gt=0, le=60, allow_inf_nan=False)
    step_s: float = Field(_mpc_default("step_s"), gt=0, le=10, allow_inf_nan=False)
    along_weight: float = Field(_mpc_default("along_weight"), ge=0, le=1e6, allow_inf_nan=False)
    cross_weight: float = Field(_mpc_default("cross_weight"), ge=0, le=1e6, allow_inf_nan=False)
    velocity_weight: float = Field(_mpc_default("velocity_weight"), ge=0, le=1e6,
                                   allow_inf_nan=False)
    heading_weight: float = Field(_mpc_default("heading_weight"), ge=0, le=1e6,
                                  allow_inf_nan=False)
    shaft_accel_weight: float = Field(_mpc_default("shaft_accel_weight"), ge=0, le=1e6,
                                      allow_inf_nan=False)
    rudder_rate_weight: float = Field(_mpc_default("rudder_rate_weight"), ge=0, le=1e6,
                                      allow_inf_nan=False)
    terminal_weight: float = Field(_mpc_default("terminal_weight"), ge=0, le=1e6,
                                   allow_inf_nan=False)
    sway_yaw_coupling: bool = _mpc_default("sway_yaw_coupling")
    disturbance_estimate: bool = _mpc_default("disturbance_estimate")
    disturbance_filter_s: float = Field(_mpc_default("disturbance_filter_s"), ge=0, le=1e4,
                                        allow_inf_nan=False)
    current_filter_s: float = Field(_mpc_default("current_filter_s"), ge=0, le=1e4,
                                    allow_inf_nan=False)
    computation_delay: bool = _mpc_default("computation_delay")
    solver: Literal["sqp", "ipopt"] = _mpc_default("solver")
    real_time_iteration: bool = _mpc_default("real_time_iteration")
    max_iter: int = Field(_mpc_default("max_iter"), ge=1, le=10000)
    tolerance: float = Field(_mpc_default("tolerance"), gt=0, le=1, allow_inf_nan=False)
    discard_late: bool = _mpc_default("discard_late")

    @model_validator(mode="after")
    def _consistent(self):
        self.params()  # the cross-checks (step within the horizon, ...) are MPCParams'
        return self

    def params(self):
        """The :class:`auvtrack.control.mpc.MPCParams` of this section."""
        from auvtrack.control.mpc import MPCParams

        return MPCParams(**self.model_dump())


def _element_default(name: str):
    from auvtrack.control.mpc import MPCElementParams

    return _default_of(MPCElementParams, name)


class MPCElementConfig(_Section):
    """The learning element inside the NMPC (``lssvm-mpc``, ``lssvm-mpc-frozen``;
    :class:`auvtrack.control.mpc.MPCElementParams` says what each key does; the defaults are
    its)."""

    basis: Literal["physical", "rbf"] = _element_default("basis")
    centres: int = Field(_element_default("centres"), ge=1, le=200)
    sigma: float = Field(_element_default("sigma"), gt=0, le=100, allow_inf_nan=False)
    ridge: float = Field(_element_default("ridge"), ge=0, le=1e6, allow_inf_nan=False)
    initial_weights: Literal["offline", "zero"] = _element_default("initial_weights")
    forgetting: float = Field(_element_default("forgetting"), gt=0, le=1, allow_inf_nan=False)
    initial_covariance: float = Field(_element_default("initial_covariance"), gt=0, le=1e9,
                                      allow_inf_nan=False)
    trace_max: float = Field(_element_default("trace_max"), gt=0, le=1e9, allow_inf_nan=False)
    dither_rudder_deg: float = Field(_element_default("dither_rudder_deg"), ge=0, le=90,
                                     allow_inf_nan=False)
    dither_shaft_rad_s: float = Field(_element_default("dither_shaft_rad_s"), ge=0, le=1e4,
                                      allow_inf_nan=False)
    dither_hold_s: float = Field(_element_default("dither_hold_s"), ge=0, le=1e4,
                                 allow_inf_nan=False)
    smoothing_samples: int = Field(_element_default("smoothing_samples"), ge=1, le=10000)
    skip_s: float = Field(_element_default("skip_s"), ge=0, le=1e6, allow_inf_nan=False)

    @model_validator(mode="after")
    def _consistent(self):
        self.params()  # the cross-checks are MPCElementParams'
        return self

    def params(self):
        """The :class:`auvtrack.control.mpc.MPCElementParams` of this section."""
        from auvtrack.control.mpc import MPCElementParams

        return MPCElementParams(**self.model_dump())


class DepthAutopilotConfig(_Section):
    """``[controller.depth_autopilot]``: the stern plane's cascaded depth -> pitch autopilot
    of a 6-DOF vehicle (:class:`auvtrack.control.depth.DepthAutopilot`). ``schedule``:
    [[t, depth], ...] from t = 0 (left out: hold ``environment.depth_m``);
    ``stern_plane_trim_deg`` left out: the vehicle's level-flight trim at the cruise speed."""

    schedule: list[tuple[float, float]] | None = Field(None, min_length=1, max_length=1000)
    kp_depth: float = Field(_default_of(DepthAutopilot, "kp_depth"), ge=0, le=100,
                            allow_inf_nan=False)
    ki_depth: float = Field(_default_of(DepthAutopilot, "ki_depth"), ge=0, le=100,
                            allow_inf_nan=False)
    pitch_limit_deg: float = Field(_default_of(DepthAutopilot, "pitch_limit_deg"), gt=0, le=80,
                                   allow_inf_nan=False)
    kp_pitch: float = Field(_default_of(DepthAutopilot, "kp_pitch"), ge=0, le=1000,
                            allow_inf_nan=False)
    ki_pitch: float = Field(_default_of(DepthAutopilot, "ki_pitch"), ge=0, le=1000,
                            allow_inf_nan=False)
    kd_pitch: float = Field(_default_of(DepthAutopilot, "kd_pitch"), ge=0, le=1000,
                            allow_inf_nan=False)
    k_heave: float = Field(_default_of(DepthAutopilot, "k_heave"), ge=0, le=1000,
                           allow_inf_nan=False)
    reference_time_constant_s: float = Field(
        _default_of(DepthAutopilot, "reference_time_constant_s"), ge=0, le=1e4,
        allow_inf_nan=False)
    stern_plane_trim_deg: float | None = Field(None, ge=-60, le=60, allow_inf_nan=False)


class ControllerConfig(_Section):
    # one of CONTROLLER_NAMES, or your own: "package.module:ClassName", "file.py:ClassName"
    name: str = "adaptive-lssvm"
    speed_natural_frequency: float = Field(3.0, gt=0, le=100, allow_inf_nan=False)
    heading_natural_frequency: float = Field(3.5, gt=0, le=100, allow_inf_nan=False)
    damping_ratio: float = Field(1.0, gt=0, le=10, allow_inf_nan=False)
    hedging: bool = True
    wave_filter_s: float = Field(0.0, ge=0, le=10, allow_inf_nan=False)
    min_inversion_speed_m_s: float = Field(0.3, gt=0, le=3, allow_inf_nan=False)
    model_errors: ModelErrorsConfig = ModelErrorsConfig()
    guidance: union(GuidanceConfig) = TrackingGuidance()
    lssvm: LSSVMConfig = LSSVMConfig()
    adaptation: union(AdaptationConfig) = RobustLawConfig()
    pid: PIDConfig = PIDConfig()
    loop: LoopConfig = LoopConfig()
    mpc: MPCConfig = MPCConfig()
    mpc_element: MPCElementConfig = MPCElementConfig()


    depth_autopilot: DepthAutopilotConfig | None = None  # of a 6-DOF vehicle
    # a user controller's wall-clock budget per run [s] (docs/trust.md); unused by the built-ins
    plugin_timeout_s: float = Field(600.0, gt=0, le=1e7, allow_inf_nan=False)
    # shared: handed to every plug-in named directly (name = "file.py:Class") as
    # ControllerParts.options; unused by the built-ins and by the labelled entries of plugins
    options: PluginOptions = Field(default_factory=dict)
    # labelled plug-in entries, each with its own class and options: [controller.plugins.LABEL]
    plugins: dict[str, PluginConfig] = Field(default_factory=dict, max_length=100)

    @field_validator("name")
    @classmethod
    def _name_ok(cls, v: str) -> str:
        from auvtrack.control.user import is_user_spec, resolve_controller_spec

        # a file still relative here came from --set: relative to the working directory
        v = resolve_controller_spec(v, Path.cwd())
        if isinstance(v, str) and not is_user_spec(v) and PLUGIN_LABEL.fullmatch(v) \
                and v not in CONTROLLER_NAMES + OPTIONAL_CONTROLLERS:
            return v  # a label: checked against plugins below
        return check_controller_name(v)

    @field_validator("plugins")
    @classmethod
    def _plugins_ok(cls, v: dict[str, Any]) -> dict[str, Any]:
        return check_plugins(v)

    @model_validator(mode="after")
    def _label_defined(self):
        try:
            check_controller_name(self.name, self.plugins)
        except ValueError as exc:  # reported at controller.name, as the field's own check is
            from pydantic_core import InitErrorDetails, PydanticCustomError

            raise ValidationError.from_exception_data(type(self).__name__, [InitErrorDetails(
                type=PydanticCustomError("value_error", "{msg}", {"msg": str(exc)}),
                loc=("name",), input=self.name)]) from None
        return self

    def plugin(self, name: str) -> tuple[str, dict[str, Any]] | None:
        """The class spec and options of the plug-in ``name`` flies: a label's own
        (``[controller.plugins.LABEL]``), a plug-in named directly (``file.py:Class``) with the
        shared ``[controller.options]``; None for a built-in controller.

        Examples
        --------
        >>> c = ControllerConfig.model_validate({"plugins": {"open": {
        ...     "class": "auvtrack.simulation.loop:OpenLoop", "options": {"k": 1}}}})
        >>> c.plugin("open"), c.plugin("di-pd")
        (('auvtrack.simulation.loop:OpenLoop', {'k': 1}), None)
        """
        from auvtrack.control.user import is_user_spec

        if name in self.plugins:
            entry = self.plugins[name]
            return entry.class_, dict(entry.options)
        if is_user_spec(name):
            return name, dict(self.options)
        return None


class TrainingConfig(_Section):
    """The data-collection run of the offline fit. ``laps``: its length in laps of the path,
    independent of ``trajectory.laps``; ``with_compensator``: collect a second time with the
    first offline element (frozen) in the loop and fit on that run, whose states are those of
    the compensated loop the element will serve."""

    laps: int = Field(1, ge=1, le=100)
    with_compensator: bool = False


class PlantChangeConfig(_Section):
    """A change of the true vehicle in the evaluation runs only (the data-collection run flies
    the unchanged vehicle; the controller's nominal model never hears of it):
    ``Remus100Params.changed`` with these multipliers, from ``start_s`` seconds into the run."""

    fin_lift_factor: float = Field(1.0, gt=0, le=10, allow_inf_nan=False)
    mass_factor: float = Field(1.0, gt=0, le=10, allow_inf_nan=False)
    drag_factor: float = Field(1.0, gt=0, le=10, allow_inf_nan=False)
    start_s: float = Field(0.0, ge=0, le=1e6, allow_inf_nan=False)

    @property
    def active(self) -> bool:
        return (self.fin_lift_factor, self.mass_factor, self.drag_factor) != (1.0, 1.0, 1.0)


class Scenario(_Section):
    """A whole scenario. ``Scenario.model_validate(dict)`` or :func:`load_scenario`."""

    name: str = Field("scenario", min_length=1, max_length=200)
    description: str = ""
    seed: int = Field(1, ge=0, le=2**63 - 1)
    vehicle: VehicleConfig = VehicleConfig()
    trajectory: PathConfig = CircleConfig()
    current: union(CurrentConfig) = ConstantCurrentConfig()
    waves: WavesConfig = WavesConfig()
    environment: EnvironmentConfig = EnvironmentConfig()
    sensors: SensorsConfig = SensorsConfig()
    simulation: SimulationConfig = SimulationConfig()
    controller: ControllerConfig = ControllerConfig()
    training: TrainingConfig = TrainingConfig()
    plant_change: PlantChangeConfig = PlantChangeConfig()
    faults: list[FaultConfig] = Field(default_factory=list, max_length=100)  # bounded input

    @field_validator("name")
    @classmethod
    def _name_ok(cls, v: str) -> str:
        if any(c in v for c in "/\\\0"):
            raise ValueError(f"name must not contain path separators, got {v!r}")
        return v


# ----- loading ---------------------------------------------------------------------------------
def _format_error(exc: ValidationError, source: str) -> str:
    parts = error_parts(exc)
    more = len(parts) - 3
    tail = f" (and {more} more)" if more > 0 else ""
    return f"invalid scenario {source}: " + "; ".join(parts[:3]) + tail


def shipped_scenarios() -> list[str]:
    """Names of the scenario files shipped in the package."""
    return sorted(p.name[:-5] for p in resources.files("auvtrack.scenarios").iterdir()
                  if p.name.endswith(".toml"))


def read_scenario_dict(name_or_path: str) -> tuple[dict[str, Any], str]:
    """The TOML table of a shipped scenario name or a path, with its ``extends`` chain merged
    (:func:`merge_scenario_tables`) and every relative file made absolute against the folder
    of the file that names it; and a label for messages.

    ``extends`` names a shipped scenario or a file relative to the file that says it; a cycle
    or a missing base is a :class:`ScenarioError`.

    Examples
    --------
    >>> data, label = read_scenario_dict("line")  # line extends remus100-stock extends paper
    >>> label, data["trajectory"]["kind"], data["vehicle"]["rudder_limit_deg"], "extends" in data
    ('line', 'line', 13.6, False)
    """
    shipped = shipped_scenarios()
    folder = Path(str(resources.files("auvtrack.scenarios")))
    tables: list[dict[str, Any]] = []  # the named file first, its root base last
    chain: list[str] = []  # each file as it was named, for messages
    seen: list[str] = []  # each file's resolved path
    target, written, label = name_or_path, name_or_path, None
    while True:
        data, this_label, path = read_named_toml(target, resources.files("auvtrack.scenarios"),
                                                 shipped, "scenario", ScenarioError)
        label = this_label if label is None else label
        file = (path if path is not None else folder / f"{target}.toml").resolve()
        chain.append(written)
        if str(file) in seen:
            raise ScenarioError(f"scenario {label!r}: its extends chain is a cycle: "
                                + " -> ".join(chain))
        seen.append(str(file))
        here = file.parent
        data = resolve_relative_files(data, here)
        parent = data.pop("extends", None)
        tables.append(data)
        if parent is None:
            break
        if not isinstance(parent, str) or not parent.strip():
            raise ScenarioError(f"scenario {written!r}: extends={parent!r}: expected the name of a "
                                "shipped scenario or the path of a scenario file")
        if parent in shipped:
            target = parent
        else:
            target = str(here / Path(parent).expanduser())
            if not Path(target).is_file():
                raise ScenarioError(f"scenario {written!r} extends {parent!r}, which is neither a "
                                    f"shipped scenario ({', '.join(shipped)}) nor a file "
                                    f"(looked for {target})")
        written = parent
    merged = tables.pop()
    while tables:
        merged = merge_scenario_tables(merged, tables.pop())
    return merged, label


#: a scenario's own keys, not inherited through ``extends``: a derived scenario is another
#: scenario (with the base's name its outputs would land in the base's folder)
_OWN_KEYS = ("name", "description")
#: keys that pick what the rest of their table means: a table that gives one with another
#: value than its base's starts afresh (the base's circle keys do not apply to a line)
_PICKS = ("kind", "law")
#: keys of a table of which at most one may be given: giving one drops the base's other
_EITHER_OR = {("vehicle",): ("name", "file"),
              ("current",): ("direction_from_deg", "direction_to_deg"),
              ("waves",): ("direction_from_deg", "direction_to_deg")}


def merge_scenario_tables(base: dict[str, Any], over: dict[str, Any],
                          where: tuple[str, ...] = ()) -> dict[str, Any]:
    """The scenario table ``over`` written on top of its base (``extends``): tables merge key
    by key, recursively; any other value, an array (of tables, ``[[faults]]``, too) included,
    replaces the base's whole. Three exceptions: ``name`` and ``description`` are not
    inherited; a table whose ``kind`` or ``law`` ``over`` sets to another value than the
    base's starts afresh, and so does a ``[vehicle]`` table that gives another ``file`` (a
    vehicle file is a whole vehicle: the base's ``fin_lift_scale``, ... were written for
    another one); and of ``vehicle.name`` / ``vehicle.file`` and of a
    ``direction_from_deg`` / ``direction_to_deg`` pair, the one ``over`` gives drops the
    base's other. Neither argument is modified.

    Examples
    --------
    >>> base = {"name": "b", "seed": 1, "current": {"speed_m_s": 0.2, "direction_from_deg": 60},
    ...         "trajectory": {"kind": "circle", "radius_m": 4.8}}
    >>> out = merge_scenario_tables(base, {"current": {"direction_to_deg": 0.0},
    ...                                    "trajectory": {"kind": "line", "length_m": 80.0}})
    >>> out["current"], out["trajectory"], sorted(out)
    ({'speed_m_s': 0.2, 'direction_to_deg': 0.0}, {'kind': 'line', 'length_m': 80.0}, \
['current', 'seed', 'trajectory'])
    """
    import copy

    out = {k: v for k, v in base.items() if where or k not in _OWN_KEYS}
    for key in _EITHER_OR.get(where, ()):
        if any(k in over for k in _EITHER_OR[where]) and key not in over:
            out.pop(key, None)
    for key, value in over.items():
        old = out.get(key)
        picks = _PICKS + (("file",) if (*where, key) == ("vehicle",) else ())
        if isinstance(value, dict) and isinstance(old, dict) and not any(
                k in value and value[k] != old.get(k) for k in picks):
            out[key] = merge_scenario_tables(old, value, (*where, key))
        else:
            out[key] = copy.deepcopy(value)
    return out


def resolve_relative_files(data: dict[str, Any], base: Path) -> dict[str, Any]:
    """``vehicle.file``, ``trajectory.file``, a ``controller.name`` naming a ``.py`` file and
    the ``class`` files of ``controller.plugins``, made absolute against ``base`` (the scenario
    file's folder, a shipped scenario's the package's scenarios folder) where they are
    relative.

    Examples
    --------
    >>> resolve_relative_files({"vehicle": {"file": "auv.toml"}}, Path("/data"))["vehicle"]
    {'file': '/data/auv.toml'}
    """
    from auvtrack.control.user import resolve_controller_spec

    out = dict(data)
    v = out.get("vehicle")
    if isinstance(v, dict) and isinstance(v.get("file"), str) and v["file"]:
        out["vehicle"] = {**v, "file": str((base / v["file"]).resolve())}
    t = out.get("trajectory")
    if isinstance(t, dict) and isinstance(t.get("file"), str):
        f = Path(t["file"]).expanduser()
        out["trajectory"] = {**t, "file": str(f if f.is_absolute() else base / f)}
    c = out.get("controller")
    if isinstance(c, dict) and isinstance(c.get("name"), str):
        out["controller"] = c = {**c, "name": resolve_controller_spec(c["name"], base)}
    if isinstance(c, dict) and isinstance(c.get("plugins"), dict):
        out["controller"] = {**c, "plugins": resolve_plugin_classes(c["plugins"], base)}
    return out


def resolve_plugin_classes(plugins: dict[str, Any], base: Path) -> dict[str, Any]:
    """A plug-in table (``controller.plugins``, a campaign's ``plugins``) with each entry's
    relative ``class`` file made absolute against ``base``.

    Examples
    --------
    >>> resolve_plugin_classes({"a": {"class": "ctl.py:C"}}, Path("/data"))
    {'a': {'class': '/data/ctl.py:C'}}
    """
    from auvtrack.control.user import resolve_controller_spec

    return {k: ({**e, "class": resolve_controller_spec(e["class"], base)}
                if isinstance(e, dict) and isinstance(e.get("class"), str) else e)
            for k, e in plugins.items()}


def parse_override(item: str) -> tuple[list[str], Any]:
    """``KEY=VALUE`` with a dotted KEY; VALUE is read as a TOML value, else as a string."""
    if not isinstance(item, str) or "=" not in item:
        raise ScenarioError(f"--set expects KEY=VALUE, got {item!r}")
    key, raw = item.split("=", 1)
    key = key.strip()
    parts = key.split(".")
    if not key or any(not p.strip() or not all(c.isalnum() or c in "_-" for c in p)
                      for p in parts):
        raise ScenarioError(f"--set key must be a dotted path like current.speed_m_s, got {key!r}")
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    except RecursionError:  # deeply nested input
        raise ScenarioError(f"--set {key}: the value is nested too deeply") from None
    return parts, value


def apply_overrides(data: dict[str, Any], overrides: list[str] | None) -> dict[str, Any]:
    import copy

    out = copy.deepcopy(data)
    for item in overrides or []:
        parts, value = parse_override(item)
        node = out
        for p in parts[:-1]:
            nxt = node.get(p)
            if nxt is None:
                nxt = node[p] = {}
            if not isinstance(nxt, dict):
                raise ScenarioError(f"--set {'.'.join(parts)}: {p!r} is a value, not a section")
            node = nxt
        node[parts[-1]] = value
    return out


def scenario_from_dict(data: dict[str, Any], source: str = "") -> Scenario:
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_format_error(exc, repr(source) if source else "")) from None
    except RecursionError:  # deeply nested input
        raise ScenarioError(f"invalid scenario {source!r}: nested too deeply") from None
    _cross_checks(sc)
    return sc


MAX_CONTROLLER_SAMPLES = 2e6  # about 28 h at 20 Hz; the log is preallocated


def vehicle_dof_of(sc: Scenario) -> int:
    """The degrees of freedom (3 or 6) of the scenario's vehicle."""
    from auvtrack.vehicles.remus100 import VEHICLES
    from auvtrack.vehicles.vehicle_file import vehicle_dof

    v = sc.vehicle
    if v.file is not None:
        return vehicle_dof(v.file)
    return 3 if (v.name or "remus100") in VEHICLES else vehicle_dof(v.name)


def _cross_checks(sc: Scenario) -> None:
    sim = sc.simulation
    g = sc.controller.guidance
    if g.fade_start_m_s >= g.fade_speed_m_s:
        raise ScenarioError(f"controller.guidance.fade_start_m_s={g.fade_start_m_s} must be below "
                            f"controller.guidance.fade_speed_m_s={g.fade_speed_m_s}")
    six = vehicle_dof_of(sc) == 6
    if six:
        from auvtrack.vehicles.sixdof import load_vehicle6

        try:
            load_vehicle6(sc.vehicle.file or sc.vehicle.name).horizontal()
        except ValueError as exc:
            raise ScenarioError(f"vehicle {sc.vehicle.file or sc.vehicle.name!r}: the "
                                f"controllers' nominal model is its horizontal plant: {exc}"
                                ) from None
        if sc.plant_change.active:
            raise ScenarioError("plant_change: a change of the plant during the run is not "
                                "available for a 6-DOF vehicle (its file's coefficients are "
                                "Prestero's set; scale them in a copy of the file instead)")
    else:
        if sc.controller.depth_autopilot is not None:
            raise ScenarioError("controller.depth_autopilot needs a 6-DOF vehicle (a vehicle "
                                "file with dof = 6, e.g. vehicle.name = 'remus100-6dof')")
        if sc.current.vertical_speed_m_s != 0.0:
            raise ScenarioError(f"current.vertical_speed_m_s={sc.current.vertical_speed_m_s!r}: "
                                "the 3-D current acts on a 6-DOF vehicle only")
        if sc.current.profile != "constant":
            raise ScenarioError(f"current.profile={sc.current.profile!r}: the 3-D current acts "
                                "on a 6-DOF vehicle only")
    bed = sc.current.seabed_depth_m
    if sc.current.profile == "power-law" and bed is not None and bed <= sc.environment.depth_m:
        raise ScenarioError(f"current.seabed_depth_m={bed!r} must be below "
                            f"environment.depth_m={sc.environment.depth_m!r} (the depth the "
                            "nominal current holds at)")
    for key in ("noise_std", "bias"):
        from auvtrack.vehicles.measurements import MEASUREMENT6_LABELS, MEASUREMENT_LABELS

        labels = MEASUREMENT6_LABELS if six else MEASUREMENT_LABELS
        for sig, v in getattr(sc.sensors, key).items():
            if sig not in labels:
                raise ScenarioError(f"unknown key 'sensors.{key}.{sig}': expected one of "
                                    f"{', '.join(labels)}")
            if not math.isfinite(v) or (key == "noise_std" and v < 0):
                raise ScenarioError(f"sensors.{key}.{sig}={v!r}: expected a finite number"
                                    + (" >= 0" if key == "noise_std" else ""))
    if sim.controller_period_s / sim.substeps < 1e-4:
        raise ScenarioError(f"simulation.controller_period_s / substeps = "
                            f"{sim.controller_period_s / sim.substeps:g} s is below 0.1 ms")
    for i, f in enumerate(sc.faults):  # e.g. a fin cannot jam beyond its stops
        problem = f.cross_check(sc)
        if problem:
            raise ScenarioError(f"faults.{i}.{problem}")
    try:  # bound the run length
        traj = build_trajectory(sc.trajectory)
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    if g.follows_path and traj.profile.__class__.__name__ == "TimedProfile":
        raise ScenarioError(f"controller.guidance.mode={g.mode!r} needs a speed profile; the "
                            f"path of {sc.trajectory.file!r} has times and is flown as given "
                            "(mode 'tracking')")
    run_s = traj.duration + sim.settle_s
    if not run_s / sim.controller_period_s <= MAX_CONTROLLER_SAMPLES:
        raise ScenarioError(f"the run would last {run_s:.4g} s = {run_s / sim.controller_period_s:.4g}"
                            f" controller samples (trajectory length / cruise_speed_m_s, laps, "
                            f"settle_s); expected at most {MAX_CONTROLLER_SAMPLES:g}")
    ls = sc.controller.lssvm
    if sc.controller.name in LSSVM_CONTROLLERS:
        if sc.trajectory.closed and sc.training.laps != sc.trajectory.laps:
            try:  # the data-collection run flies training.laps laps
                traj = build_trajectory(sc.trajectory.model_copy(update={"laps": sc.training.laps}))
            except ValueError as exc:
                raise ScenarioError(str(exc)) from None
        n_samples = int((traj.duration + sim.settle_s) / sim.controller_period_s)
        if ls.n_train + ls.n_test > n_samples:
            raise ScenarioError(f"controller.lssvm.n_train + n_test = {ls.n_train + ls.n_test} "
                                f"exceeds the {n_samples} samples of the data-collection run "
                                f"(training.laps = {sc.training.laps})")


def load_scenario(name_or_path: str, overrides: list[str] | None = None) -> Scenario:
    """Load a shipped scenario by name, or a TOML file, with ``--set`` style overrides.

    Examples
    --------
    >>> sc = load_scenario("paper", ["current.speed_m_s=0.3"])
    >>> sc.current.speed_m_s
    0.3
    """
    # files named in a scenario are relative to it (each file of an extends chain to itself);
    # those given by --set, to the cwd; --set applies after the chain is merged
    data, label = read_scenario_dict(name_or_path)
    return scenario_from_dict(apply_overrides(data, overrides), label)
