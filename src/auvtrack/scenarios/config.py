"""Scenario configuration: the schema of a scenario TOML file, validated at the edge.

Every section is a frozen pydantic model that forbids unknown keys; a bad file or ``--set``
value raises :class:`ScenarioError` (a ``ValueError``) with one line naming the key, the value
and what was expected.  Angles are degrees here (the user-facing edge), radians inside.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from auvtrack._toml import read_named_toml  # noqa: F401  (used by campaigns.spec too)
from auvtrack.control.depth import DepthAutopilot
from auvtrack.environment.waves import WaveParams
from auvtrack.guidance.outer_loop import GuidanceParams


class ScenarioError(ValueError):
    """A scenario file or override that does not validate."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


def _default_of(cls, name: str) -> Any:
    """The default of field ``name`` of dataclass ``cls``: a schema field that a dataclass also
    declares takes its default from there, so the two cannot drift apart (issue 12;
    tests/scenarios/test_one_schema.py checks every pair)."""
    (f,) = (f for f in dataclasses.fields(cls) if f.name == name)
    if f.default is dataclasses.MISSING:
        raise TypeError(f"{cls.__name__}.{name} has no plain default")
    return f.default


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
        from auvtrack.vehicles.remus100 import VEHICLES, get_vehicle, load_vehicle
        from auvtrack.vehicles.vehicle_file import OVERRIDE_KEYS, shipped_vehicles

        name, file = data.get("name"), data.get("file")
        if name is not None and file is not None:
            raise ValueError(f"give vehicle.name or vehicle.file, not both (name={name!r}, "
                             f"file={file!r})")
        from auvtrack.vehicles.sixdof import load_vehicle6
        from auvtrack.vehicles.vehicle_file import vehicle_dof

        if file is not None:
            if not isinstance(file, str) or not file:
                raise ValueError(f"vehicle.file={file!r}: expected the path of a vehicle file")
            six = Path(file).is_file() and vehicle_dof(file) == 6
            base = load_vehicle6(file) if six else load_vehicle(file)
            data = {**data, "file": str(Path(file).resolve())}
        else:
            names = sorted(set(VEHICLES) | set(shipped_vehicles()))
            if name is not None and name not in names:
                raise ValueError(f"vehicle.name={name!r}: expected one of {', '.join(names)} "
                                 "(or give vehicle.file)")
            six = name not in VEHICLES and name is not None and vehicle_dof(name) == 6
            base = load_vehicle6(name) if six else get_vehicle(name or "remus100")
        return {**{k: getattr(base, k) for k in OVERRIDE_KEYS}, **data}


PATH_KINDS = ("circle", "line", "waypoints", "lawnmower", "figure-eight", "csv")
CLOSED_KINDS = ("circle", "figure-eight")
# the keys of each path kind (beyond kind, cruise_speed_m_s, accel_m_s2, laps)
_KIND_KEYS = {
    "circle": ("radius_m", "centre_north_m", "centre_east_m", "start_angle_deg", "clockwise"),
    "line": ("start_north_m", "start_east_m", "heading_deg", "length_m"),
    "waypoints": ("waypoints", "fillet_radius_m"),
    "lawnmower": ("start_north_m", "start_east_m", "heading_deg", "lanes", "lane_spacing_m",
                  "lane_length_m", "turn_radius_m", "first_turn"),
    "figure-eight": ("centre_north_m", "centre_east_m", "size_m", "heading_deg", "first_turn"),
    "csv": ("file",),
}
_KIND_NEEDS = {"line": ("length_m",), "waypoints": ("waypoints", "fillet_radius_m"),
               "lawnmower": ("lane_length_m", "lane_spacing_m", "turn_radius_m"),
               "figure-eight": ("size_m",), "csv": ("file",)}
_COMMON_KEYS = ("kind", "cruise_speed_m_s", "accel_m_s2", "laps")
_KIND_DEFAULTS: dict[str, dict[str, Any]] = {
    "circle": {"radius_m": 4.8, "centre_north_m": 0.0, "centre_east_m": 4.8,
               "start_angle_deg": -90.0, "clockwise": True},
    "line": {"start_north_m": 0.0, "start_east_m": 0.0, "heading_deg": 0.0},
    "lawnmower": {"start_north_m": 0.0, "start_east_m": 0.0, "heading_deg": 0.0, "lanes": 4,
                  "first_turn": "starboard"},
    "figure-eight": {"centre_north_m": 0.0, "centre_east_m": 0.0, "heading_deg": 0.0,
                     "first_turn": "starboard"},
}


class TrajectoryConfig(_Section):
    """The path and its speed profile (``kind``: circle, line, waypoints, lawnmower,
    figure-eight or csv; see :mod:`auvtrack.guidance.paths`). Each kind takes its own keys;
    a key of another kind is an error. Lengths [m], angles [deg] clockwise from north."""

    kind: Literal["circle", "line", "waypoints", "lawnmower", "figure-eight", "csv"] = "circle"
    radius_m: float | None = Field(None, gt=0, le=1e4, allow_inf_nan=False)
    centre_north_m: float | None = Field(None, ge=-1e6, le=1e6, allow_inf_nan=False)
    centre_east_m: float | None = Field(None, ge=-1e6, le=1e6, allow_inf_nan=False)
    start_angle_deg: float | None = Field(None, allow_inf_nan=False)
    clockwise: bool | None = None
    cruise_speed_m_s: float = Field(1.4, gt=0, le=2.6, allow_inf_nan=False)
    accel_m_s2: float = Field(0.2, gt=0, le=5, allow_inf_nan=False)
    laps: int = Field(1, ge=1, le=1000)
    # line, lawnmower: start point and heading of the (first) line
    start_north_m: float | None = Field(None, ge=-1e6, le=1e6, allow_inf_nan=False)
    start_east_m: float | None = Field(None, ge=-1e6, le=1e6, allow_inf_nan=False)
    heading_deg: float | None = Field(None, ge=-360, le=360, allow_inf_nan=False)
    length_m: float | None = Field(None, gt=0, le=1e5, allow_inf_nan=False)
    # waypoints: [[north, east], ...] joined by fillets of fillet_radius_m
    waypoints: tuple[tuple[float, float], ...] | None = Field(None, min_length=2,
                                                                max_length=10000)
    fillet_radius_m: float | None = Field(None, gt=0, le=1e4, allow_inf_nan=False)
    # lawnmower
    lanes: int | None = Field(None, ge=1, le=1000)
    lane_spacing_m: float | None = Field(None, gt=0, le=1e4, allow_inf_nan=False)
    lane_length_m: float | None = Field(None, gt=0, le=1e5, allow_inf_nan=False)
    turn_radius_m: float | None = Field(None, gt=0, le=1e4, allow_inf_nan=False)
    first_turn: Literal["starboard", "port"] | None = None
    # figure-eight (lemniscate of Bernoulli): tip-to-tip size along the axis heading_deg
    size_m: float | None = Field(None, gt=0, le=1e5, allow_inf_nan=False)
    # csv: a file of t,north,east or north,east rows with a header line; a relative path is
    # relative to the scenario file
    file: str | None = Field(None, min_length=1, max_length=4096)

    @model_validator(mode="before")
    @classmethod
    def _kind_defaults(cls, data):
        if isinstance(data, dict):
            kind = data.get("kind", "circle")
            defaults = _KIND_DEFAULTS.get(kind, {}) if isinstance(kind, str) else {}
            data = {**{k: v for k, v in defaults.items() if data.get(k) is None},
                    **{k: v for k, v in data.items() if v is not None or k not in defaults}}
        return data

    @field_validator("waypoints")
    @classmethod
    def _finite_points(cls, v):
        if v is not None and not all(math.isfinite(c) for p in v for c in p):
            raise ValueError("waypoints must be finite [north, east] pairs")
        return v

    @model_validator(mode="after")
    def _keys_of_kind(self):
        own = _KIND_KEYS[self.kind]
        for key in type(self).model_fields:
            if key not in own and key not in _COMMON_KEYS and getattr(self, key) is not None:
                raise ValueError(f"trajectory.{key} does not apply to kind {self.kind!r} (its "
                                 f"keys: {', '.join(own)})")
        for key in _KIND_NEEDS.get(self.kind, ()):
            if getattr(self, key) is None:
                raise ValueError(f"trajectory kind {self.kind!r} needs trajectory.{key}")
        if self.laps > 1 and self.kind not in CLOSED_KINDS:
            raise ValueError(f"trajectory.laps={self.laps}: only closed paths "
                             f"({', '.join(CLOSED_KINDS)}) take laps")
        return self

    @property
    def closed(self) -> bool:
        """Whether the path is closed (laps apply)."""
        return self.kind in CLOSED_KINDS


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


class CurrentConfig(_Directional):
    speed_m_s: float = Field(0.0, ge=0, le=3, allow_inf_nan=False)
    model: Literal["constant", "gauss-markov"] = "constant"
    speed_time_constant_s: float = Field(300.0, gt=0, allow_inf_nan=False)
    speed_noise_std: float = Field(0.0, ge=0, allow_inf_nan=False)
    speed_min_m_s: float = Field(0.0, ge=0, allow_inf_nan=False)
    speed_max_m_s: float | None = Field(None, gt=0, allow_inf_nan=False)  # None: no upper bound
    direction_time_constant_s: float = Field(300.0, gt=0, allow_inf_nan=False)
    direction_noise_std_deg: float = Field(0.0, ge=0, allow_inf_nan=False)
    # the 3-D parts of a 6-DOF vehicle's sea: a vertical speed (down positive) and a shear (the
    # horizontal current grows by this fraction per metre below environment.depth_m)
    vertical_speed_m_s: float = Field(0.0, ge=-1, le=1, allow_inf_nan=False)
    shear_per_m: float = Field(0.0, ge=-10, le=10, allow_inf_nan=False)

    @model_validator(mode="after")
    def _one_direction(self):
        self._check_one_direction("current")
        top = math.inf if self.speed_max_m_s is None else self.speed_max_m_s
        if not self.speed_min_m_s <= self.speed_m_s <= top:
            raise ValueError(f"current.speed_m_s={self.speed_m_s} must lie in [speed_min_m_s, "
                             f"speed_max_m_s] = [{self.speed_min_m_s}, {top}]")
        return self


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


class GuidanceConfig(_Section):
    # "tracking": follow p_d(t) (time-constrained); "los" / "ilos": path following, the speed
    # from the profile at the vehicle's own progress along the path, no time constraint
    mode: Literal["tracking", "los", "ilos"] = "tracking"
    ilos_kappa: float = Field(0.3, gt=0, le=100, allow_inf_nan=False)  # ILOS integral gain
    lookahead_m: float = Field(_default_of(GuidanceParams, "lookahead_m"), gt=0, le=1000,
                               allow_inf_nan=False)
    max_crab_deg: float = Field(30.0, gt=0, lt=90, allow_inf_nan=False)
    fade_start_m_s: float = Field(0.3, gt=0, allow_inf_nan=False)
    fade_speed_m_s: float = Field(1.0, gt=0, allow_inf_nan=False)
    current_filter_s: float = Field(3.0, gt=0, allow_inf_nan=False)
    drift_filter_s: float = Field(1.0, gt=0, allow_inf_nan=False)
    current_compensation: bool = True
    drift_compensation: bool = True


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


class AdaptationConfig(_Section):
    """Online adaptation. ``law = "paper"`` is eq. 23 exactly as published; ``"robust"`` (the
    default for a scenario that does not choose) is the combination measured in the one-hour
    soak (benchmarks/soak.py): sigma-modification toward the offline weights, projection onto
    ||W - W0|| <= 10, a smooth dead zone (delta 0.5) and no adaptation while the actuator
    saturates. An option left out is the named law's own default: the defaults live in the law's
    dataclass (``auvtrack.control.robust_laws``) and validation fills them in, so
    ``scenario.controller.adaptation`` shows the values flown. An option the law does not take
    (``robust_laws.LAW_OPTIONS``; e.g. ``sigma`` with ``law = "paper"``) is None, and giving
    one is an error."""

    law: Literal["paper", "sigma", "emod", "projection", "robust"] = "robust"
    speed_gamma: float = Field(1.0, gt=0, allow_inf_nan=False)
    heading_gamma: float = Field(1.0, gt=0, allow_inf_nan=False)
    # e_0 on ||(e, e')||, or "auto": the channel's sensor noise floor (0 with noise-free sensors)
    speed_dead_zone: DeadZone = 0.02
    heading_dead_zone: DeadZone = 0.02
    # --- options of every law (auvtrack.control.adaptive.PaperLaw says what each does) ---
    normalise: bool  # gain gamma / (1 + beta^T beta)
    adapt_during_ramp: bool  # false: hold W outside the constant-speed part (ramps, stop)
    freeze_when_saturated: bool  # hold W while the inversion saturates
    # --- robust laws (auvtrack.control.robust_laws); None where the law does not take them ---
    robust_base: Literal["none", "sigma", "emod"] | None  # leakage used by law = "robust"
    sigma: float | None = Field(ge=0, le=1e3, allow_inf_nan=False)  # [1/s per unit gamma]
    kappa: float | None = Field(ge=0, le=1e3, allow_inf_nan=False)
    projection_radius: float | None = Field(gt=0, allow_inf_nan=False)  # ||W - W0|| <= R
    projection_epsilon: float | None = Field(gt=0, le=10, allow_inf_nan=False)
    smooth_dead_zone_delta: float | None = Field(ge=0, lt=1, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _defaults_from_law(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        from auvtrack.control.robust_laws import LAW_OPTIONS

        law = data.get("law", "robust")
        if not (isinstance(law, str) and law in LAW_OPTIONS):
            return data  # the law's own validation says what is wrong
        law_cls, own = LAW_OPTIONS[law]

        def key(option: str) -> str:
            return "robust_base" if option == "base" else option

        for option in LAW_OPTIONS["robust"][1]:  # every option of any law
            if option not in own and data.get(key(option)) is not None:
                raise ValueError(f"{key(option)} does not apply to law {law!r} (its options: "
                                 f"{', '.join(key(o) for o in own)})")
        filled = {key(o): None for o in LAW_OPTIONS["robust"][1]}
        filled |= {key(f.name): f.default for f in dataclasses.fields(law_cls)
                   if f.name in own and f.default is not dataclasses.MISSING}
        return {**filled, **data}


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
#: controllers that need the offline-trained elements
LSSVM_CONTROLLERS = ("di-pd-lssvm-frozen", "adaptive-lssvm", "lssvm-learned-frozen")
#: rows of a comparison that are bounds, not controllers one could build
BOUNDS = ("ideal-compensator",)


class LoopConfig(_Section):
    """Loop-level options of the DI controllers (``auvtrack.control.controllers.LoopOptions``)."""

    thrust_critical_margin: float = Field(0.0, ge=0, lt=1, allow_inf_nan=False)  # 0: off
    thrust_critical_lead_m: float = Field(0.15, ge=0, le=100, allow_inf_nan=False)


def check_controller_name(name: str) -> str:
    """``name`` if it is one of ``CONTROLLER_NAMES`` or a user controller
    (``package.module:ClassName``, ``path/to/file.py:ClassName``); ValueError otherwise.

    Examples
    --------
    >>> check_controller_name("pid"), check_controller_name("my_pkg.ctrl:Mine")
    ('pid', 'my_pkg.ctrl:Mine')
    """
    from auvtrack.control.user import check_user_spec, is_user_spec

    if not isinstance(name, str):
        raise ValueError(f"controller must be a name, got {name!r}")
    if is_user_spec(name):
        check_user_spec(name)
        return name
    if name not in CONTROLLER_NAMES:
        raise ValueError(f"controller {name!r} is not one of {', '.join(CONTROLLER_NAMES)} nor "
                         "'package.module:ClassName' / 'path/to/file.py:ClassName'")
    return name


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
    guidance: GuidanceConfig = GuidanceConfig()
    lssvm: LSSVMConfig = LSSVMConfig()
    adaptation: AdaptationConfig = AdaptationConfig()
    pid: PIDConfig = PIDConfig()
    loop: LoopConfig = LoopConfig()
    depth_autopilot: DepthAutopilotConfig | None = None  # of a 6-DOF vehicle
    # handed to a user controller as ControllerParts.options (issue 13); unused by the built-ins
    options: dict[str, bool | int | float | str | list[float]] = Field(default_factory=dict)

    @field_validator("name")
    @classmethod
    def _name_ok(cls, v: str) -> str:
        from auvtrack.control.user import resolve_controller_spec

        # a file still relative here came from --set: relative to the working directory
        return check_controller_name(resolve_controller_spec(v, Path.cwd()))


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


class FaultConfig(_Section):
    """One ``[[faults]]`` entry (issue 7; see ``auvtrack.simulation.faults``)."""

    kind: Literal["rudder-jam", "thrust-loss", "sensor-dropout", "noise-burst", "current-step"]
    start_s: float = Field(ge=0, le=1e6, allow_inf_nan=False)
    duration_s: float = Field(gt=0, le=1e6, allow_inf_nan=False)
    angle_deg: float | None = Field(None, ge=-90, le=90, allow_inf_nan=False)
    fraction: float | None = Field(None, ge=0, le=1, allow_inf_nan=False)
    signal: str | None = None
    std: float | None = Field(None, ge=0, le=1e3, allow_inf_nan=False)
    delta_speed_m_s: float | None = Field(None, ge=-3, le=3, allow_inf_nan=False)
    delta_direction_deg: float | None = Field(None, ge=-360, le=360, allow_inf_nan=False)

    @model_validator(mode="after")
    def _params_of_kind(self):
        from auvtrack.vehicles.measurements import MEASUREMENT_LABELS

        needs = {"rudder-jam": ("angle_deg",), "thrust-loss": ("fraction",),
                 "sensor-dropout": ("signal",), "noise-burst": ("signal", "std"),
                 "current-step": ()}[self.kind]
        optional = ("delta_speed_m_s", "delta_direction_deg") if self.kind == "current-step" \
            else ()
        for key in ("angle_deg", "fraction", "signal", "std", "delta_speed_m_s",
                    "delta_direction_deg"):
            v = getattr(self, key)
            if key in needs and v is None:
                raise ValueError(f"a {self.kind!r} fault needs {key}")
            if key not in needs and key not in optional and v is not None:
                raise ValueError(f"{key} does not apply to a {self.kind!r} fault")
        if self.kind == "current-step" and not (self.delta_speed_m_s or self.delta_direction_deg):
            raise ValueError("a 'current-step' fault needs delta_speed_m_s or "
                             "delta_direction_deg")
        if self.signal is not None and self.signal not in MEASUREMENT_LABELS:
            raise ValueError(f"signal={self.signal!r}: expected one of "
                             f"{', '.join(MEASUREMENT_LABELS)}")
        return self


class Scenario(_Section):
    """A whole scenario. ``Scenario.model_validate(dict)`` or :func:`load_scenario`."""

    name: str = Field("scenario", min_length=1, max_length=200)
    description: str = ""
    seed: int = Field(1, ge=0, le=2**63 - 1)
    vehicle: VehicleConfig = VehicleConfig()
    trajectory: TrajectoryConfig = TrajectoryConfig()
    current: CurrentConfig = CurrentConfig()
    waves: WavesConfig = WavesConfig()
    environment: EnvironmentConfig = EnvironmentConfig()
    sensors: SensorsConfig = SensorsConfig()
    simulation: SimulationConfig = SimulationConfig()
    controller: ControllerConfig = ControllerConfig()
    training: TrainingConfig = TrainingConfig()
    plant_change: PlantChangeConfig = PlantChangeConfig()
    faults: list[FaultConfig] = Field(default_factory=list, max_length=100)  # issue 7

    @field_validator("name")
    @classmethod
    def _name_ok(cls, v: str) -> str:
        if any(c in v for c in "/\\\0"):
            raise ValueError(f"name must not contain path separators, got {v!r}")
        return v


# ----- loading ---------------------------------------------------------------------------------
def _format_error(exc: ValidationError, source: str) -> str:
    parts = []
    for err in exc.errors()[:3]:
        loc = ".".join(str(p) for p in err["loc"]) or "(top level)"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "model_type":  # a value where a section belongs
            msg = f"expected a table (the [{loc}] section), not a value"
        if err["type"] == "extra_forbidden":
            parts.append(f"unknown key {loc!r}")
        elif "input" in err and err["type"] not in ("missing",) and not isinstance(
                err["input"], dict):
            parts.append(f"{loc}={err['input']!r}: {msg}")
        else:
            parts.append(f"{loc}: {msg}")
    more = len(exc.errors()) - 3
    tail = f" (and {more} more)" if more > 0 else ""
    return f"invalid scenario {source}: " + "; ".join(parts) + tail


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
    base's starts afresh; and of ``vehicle.name`` / ``vehicle.file`` and of a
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
        if isinstance(value, dict) and isinstance(old, dict) and not any(
                k in value and value[k] != old.get(k) for k in _PICKS):
            out[key] = merge_scenario_tables(old, value, (*where, key))
        else:
            out[key] = copy.deepcopy(value)
    return out


def resolve_relative_files(data: dict[str, Any], base: Path) -> dict[str, Any]:
    """``vehicle.file``, ``trajectory.file`` and a ``controller.name`` naming a ``.py`` file,
    made absolute against ``base`` (the scenario file's folder, a shipped scenario's the
    package's scenarios folder) where they are relative (issue 13).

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
        out["controller"] = {**c, "name": resolve_controller_spec(c["name"], base)}
    return out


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
    except RecursionError:  # issue 7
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
    except RecursionError:  # issue 7
        raise ScenarioError(f"invalid scenario {source!r}: nested too deeply") from None
    _cross_checks(sc)
    return sc


MAX_CONTROLLER_SAMPLES = 2e6  # issue 7: about 28 h at 20 Hz; the log is preallocated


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
    else:
        if sc.controller.depth_autopilot is not None:
            raise ScenarioError("controller.depth_autopilot needs a 6-DOF vehicle (a vehicle "
                                "file with dof = 6, e.g. vehicle.name = 'remus100-6dof')")
        for key in ("vertical_speed_m_s", "shear_per_m"):
            if getattr(sc.current, key) != 0.0:
                raise ScenarioError(f"current.{key}={getattr(sc.current, key)!r}: the 3-D "
                                    "current acts on a 6-DOF vehicle only")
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
    for i, f in enumerate(sc.faults):  # issue 7: a fin cannot jam beyond its stops
        if f.kind == "rudder-jam" and abs(f.angle_deg) > sc.vehicle.rudder_limit_deg:
            raise ScenarioError(f"faults.{i}.angle_deg={f.angle_deg}: expected within the rudder "
                                f"limit +/-{sc.vehicle.rudder_limit_deg:g} deg")
    from auvtrack.scenarios.trajectory import build_trajectory  # issue 7: bound the run length

    try:
        traj = build_trajectory(sc.trajectory)
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    if g.mode != "tracking" and traj.profile.__class__.__name__ == "TimedProfile":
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
