"""Build and run a scenario: environment realisation, offline training, closed loop, metrics.

Random streams: the scenario seed feeds one ``numpy.random.SeedSequence``, whose children are,
in order, the evaluation run's current, waves and sensors, the data-collection run's current,
waves and sensors, and the train/test split.  Every controller in a comparison sees the same
evaluation realisation and the same sensor noise.  The data-collection run (DI + PD without
compensation, on the same scenario) uses its own wave realisation, so the LSSVM is never tested
on the waves it was trained on.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from auvtrack.control.adaptive import LSSVMElement
from auvtrack.control.controllers import ChannelDesign, DIController, LoopOptions, PIDController, PIDGains
from auvtrack.control.depth import DepthAutopilot
from auvtrack.control.ideal import IdealCompensator
from auvtrack.control.nominal import ModelErrors, NominalModel, NominalPlant, nominal_vehicle
from auvtrack.control.reference_model import ChannelGains
from auvtrack.control.user import PluginError
from auvtrack.environment import WaveParams, realise_waves
from auvtrack.guidance.trajectory import Trajectory
from auvtrack.scenarios.config import (
    CONTROLLER_NAMES,
    ELEMENT_MPC_CONTROLLERS,
    LSSVM_CONTROLLERS,
    OPTIONAL_CONTROLLERS,
    REFERENCES,
    Scenario,
    check_controller_name,
    controller_keys,
)
from auvtrack.simulation.loop import path_end, simulate
from auvtrack.simulation.plant import Plant, Plant6
from auvtrack.simulation.result import SimulationResult
from auvtrack.simulation.sensors import SensorParams
from auvtrack.simulation.user_controller import ControllerParts, build_user_controller, flight
from auvtrack.vehicles.remus100 import N_STATE, STATE, Remus100Params, get_vehicle
from auvtrack.vehicles.sixdof import STATE as STATE6
from auvtrack.vehicles.sixdof import SixDofParams

if TYPE_CHECKING:  # the learning stack (scikit-learn, pandas: ~70 MB) loads only to train
    from auvtrack.control.training import TrainingReport

STREAMS = ("current", "waves", "sensors", "collect_current", "collect_waves", "collect_sensors",
           "split", "faults", "mpc_dither")  # appended last: the earlier children are unchanged


def rngs(seed: int) -> dict[str, np.random.Generator]:
    children = np.random.SeedSequence(seed).spawn(len(STREAMS))
    return {name: np.random.default_rng(c) for name, c in zip(STREAMS, children, strict=True)}


def vehicle_of(sc: Scenario) -> Remus100Params | SixDofParams:
    """The scenario's vehicle: ``vehicle.file`` or ``vehicle.name``, with the scenario's
    overrides (``fin_lift_scale``, ``rudder_limit_deg``, ...) applied; a vehicle file with
    ``dof = 6`` gives a :class:`~auvtrack.vehicles.sixdof.SixDofParams`."""
    from auvtrack.scenarios.config import vehicle_dof_of
    from auvtrack.vehicles.remus100 import load_vehicle
    from auvtrack.vehicles.vehicle_file import OVERRIDE_KEYS

    v = sc.vehicle
    if vehicle_dof_of(sc) == 6:
        return _six_vehicle(v.file or v.name, v.fin_lift_scale, v.rudder_limit_deg,
                            v.rudder_rate_limit_deg_s, v.top_speed_m_s)
    if v.file is not None:
        return load_vehicle(v.file, {k: getattr(v, k) for k in OVERRIDE_KEYS})
    return _named_vehicle(v.name or "remus100", v.fin_lift_scale, v.rudder_limit_deg,
                          v.rudder_rate_limit_deg_s, v.top_speed_m_s)


@lru_cache(maxsize=16)
def _six_vehicle(name_or_file: str, fin_lift_scale, rudder_limit_deg, rudder_rate_limit_deg_s,
                 top_speed_m_s) -> SixDofParams:
    from dataclasses import replace

    from auvtrack.vehicles.sixdof import load_vehicle6

    return replace(load_vehicle6(name_or_file), fin_lift_scale=fin_lift_scale,
                   rudder_limit_deg=rudder_limit_deg,
                   rudder_rate_limit_deg_s=rudder_rate_limit_deg_s, top_speed_m_s=top_speed_m_s)


def horizontal_vehicle_of(sc: Scenario) -> Remus100Params:
    """The horizontal-plane vehicle the controllers' nominal models and the envelope use: the
    scenario's vehicle, or a 6-DOF vehicle's restriction to surge, sway and yaw
    (:meth:`SixDofParams.horizontal`)."""
    p = vehicle_of(sc)
    if isinstance(p, SixDofParams):
        try:
            return p.horizontal()
        except ValueError as exc:
            raise ValueError(f"the controllers' nominal model is the horizontal plant: {exc}"
                             ) from None
    return p


def depth_autopilot_of(sc: Scenario) -> DepthAutopilot | None:
    """The stern plane's autopilot of a 6-DOF scenario (``controller.depth_autopilot``; its
    schedule by default holds ``environment.depth_m``, its trim feedforward by default the
    vehicle's level-flight stern plane at the cruise speed); None otherwise."""
    d = sc.controller.depth_autopilot
    if d is None:
        return None
    p = vehicle_of(sc)
    trim_deg = d.stern_plane_trim_deg
    if trim_deg is None:
        trim_deg = _trim_plane_deg(p, sc.trajectory.cruise_speed_m_s)
    schedule = tuple(tuple(r) for r in d.schedule) if d.schedule is not None else \
        ((0.0, sc.environment.depth_m),)
    return DepthAutopilot(schedule=schedule, kp_depth=d.kp_depth, ki_depth=d.ki_depth,
                          pitch_limit_deg=d.pitch_limit_deg, kp_pitch=d.kp_pitch,
                          ki_pitch=d.ki_pitch, kd_pitch=d.kd_pitch, k_heave=d.k_heave,
                          reference_time_constant_s=d.reference_time_constant_s,
                          stern_plane_trim_deg=trim_deg,
                          stern_plane_limit_deg=p.stern_plane_limit_deg,
                          period=sc.simulation.controller_period_s)


@lru_cache(maxsize=16)
def _trim_plane_deg(p: SixDofParams, speed: float) -> float:
    from auvtrack.vehicles.trim import trim

    return math.degrees(trim(p, min(speed, p.top_speed_m_s)).stern_plane_rad)


@lru_cache(maxsize=64)
def _named_vehicle(name: str, fin_lift_scale, rudder_limit_deg, rudder_rate_limit_deg_s,
                   top_speed_m_s) -> Remus100Params:
    """A shipped vehicle with overrides (frozen: one instance per combination is shared)."""
    from dataclasses import replace

    p = get_vehicle(name, fin_lift_scale, rudder_limit_deg)
    return replace(p, rudder_rate_limit_deg_s=rudder_rate_limit_deg_s,
                   top_speed_m_s=top_speed_m_s)


def trajectory_of(sc: Scenario) -> Trajectory:
    """The scenario's trajectory (any path kind of ``auvtrack.scenarios.trajectory``).

    A turn the path's parameters declare (a waypoint fillet, a lawnmower turn:
    ``declared_turns``) tighter than the vehicle's smallest steady turn at the cruise speed
    (``vehicles.envelope.min_feasible_radius``) is refused with a ValueError.
    """
    from auvtrack.scenarios.trajectory import build_trajectory

    t = sc.trajectory
    for what, r in t.declared_turns():
        r_min = _min_turn_radius(horizontal_vehicle_of(sc), t.cruise_speed_m_s)
        if r_min is None or r < r_min:
            have = "no steady turn" if r_min is None else f"{r_min:.3g} m"
            raise ValueError(f"{what}: the vehicle's smallest steady turn at "
                             f"{t.cruise_speed_m_s:g} m/s is {have} (rudder +/-"
                             f"{sc.vehicle.rudder_limit_deg:g} deg, fin-lift scale "
                             f"{sc.vehicle.fin_lift_scale:g})")
    return build_trajectory(t)


@lru_cache(maxsize=64)
def _min_turn_radius(p: Remus100Params, speed: float) -> float | None:
    from auvtrack.vehicles.envelope import min_feasible_radius

    radii = [min_feasible_radius(p, speed, starboard=side) for side in (True, False)]
    return None if None in radii else max(radii)


def duration_of(sc: Scenario) -> float:
    """The planned time of the scenario's path plus its settle time [s] (a tracking run's
    length)."""
    return trajectory_of(sc).duration + sc.simulation.settle_s


def following(sc: Scenario) -> bool:
    """Whether the scenario follows its path (guidance ``los``/``ilos``) rather than tracking
    the timed reference."""
    return sc.controller.guidance.mode != "tracking"


def run_duration(sc: Scenario) -> float:
    """How long an evaluation run may last [s]: :func:`duration_of` when tracking; in path
    following the time limit, ``trajectory.time_limit_factor`` times the planned time plus the
    settle time (a run ends earlier, at the path's end: :func:`~auvtrack.simulation.loop
    .path_end`)."""
    if not following(sc):
        return duration_of(sc)
    return sc.trajectory.time_limit_factor * trajectory_of(sc).duration + sc.simulation.settle_s


def make_plant(sc: Scenario, rng_current, rng_waves, duration: float,
               faults: tuple = (), changed: bool = False) -> Plant:
    """The plant of one run; ``changed``: with the scenario's ``[plant_change]`` (evaluation
    runs only)."""
    c = sc.current
    current = c.realise(duration + 1.0, 0.5, rng_current)
    w = sc.waves
    waves = None
    if w.spectrum != "none" and w.significant_height_m > 0:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            wp = WaveParams(w.spectrum, w.significant_height_m, w.peak_period_s, w.gamma,
                            w.toward_deg, w.n_components, spreading=w.spreading)
        waves = realise_waves(wp, rng_waves)
    steps = tuple(f for f in faults if f.changes_current)
    if steps:  # a step change of current wraps the realisation
        from auvtrack.simulation.faults import SteppedCurrent

        current = SteppedCurrent(current, steps, c.toward_deg)
    vehicle = vehicle_of(sc)
    pc = sc.plant_change
    if isinstance(vehicle, SixDofParams):
        if pc.active:
            raise ValueError("plant_change is not available for a 6-DOF vehicle yet")
        return Plant6(vehicle, current=current, waves=waves, depth_m=sc.environment.depth_m,
                      current_down_m_s=c.vertical_speed_m_s,
                      current_profile_exponent=c.build().profile_exponent_or_zero(),
                      seabed_depth_m=c.build().seabed_depth_m)
    new = vehicle.changed(pc.fin_lift_factor, pc.mass_factor, pc.drag_factor) \
        if changed and pc.active else None
    return Plant(vehicle, current=current, waves=waves, depth_m=sc.environment.depth_m,
                 changed=new, change_start_s=pc.start_s)


def faults_of(sc: Scenario) -> tuple:
    """The scenario's ``[[faults]]`` (the fault kinds of :mod:`auvtrack.scenarios.faults`)."""
    return tuple(sc.faults)


def fault_hooks(sc: Scenario, streams: dict):
    """A fresh hooks object for one evaluation run, or None without measurement/command faults.

    Its generator is re-created from the "faults" stream's seed for every controller, so all
    controllers of a comparison meet the same noise bursts.
    """
    from auvtrack.simulation.faults import FaultHooks

    faults = tuple(f for f in faults_of(sc) if f.to_row() is not None)
    if not faults:
        return None
    seed_seq = streams["faults"].bit_generator.seed_seq  # type: ignore[attr-defined]
    return FaultHooks(faults, np.random.default_rng(seed_seq))


def initial_state(sc: Scenario) -> np.ndarray:
    """At rest in the water at the start of the path, heading along it (a 6-DOF vehicle
    level, at ``environment.depth_m``)."""
    traj = trajectory_of(sc)
    d = traj.at(0.0)
    if isinstance(vehicle_of(sc), SixDofParams):
        x0 = np.zeros(len(STATE6))
        x0[STATE6.x_n], x0[STATE6.y_e], x0[STATE6.psi] = d.north, d.east, d.heading
        x0[STATE6.z_d] = sc.environment.depth_m
        return x0
    x0 = np.zeros(N_STATE)
    x0[STATE.x_n], x0[STATE.y_e], x0[STATE.psi] = d.north, d.east, d.heading
    return x0


def sensors_of(sc: Scenario) -> SensorParams:
    return SensorParams(noise_std=dict(sc.sensors.noise_std), bias=dict(sc.sensors.bias))


def _base_parts(sc: Scenario):
    c = sc.controller
    p = horizontal_vehicle_of(sc)
    e = c.model_errors
    nominal = NominalModel.from_vehicle(p, ModelErrors(e.damping, e.added_mass, e.rudder,
                                                       e.sway_yaw_coupling),
                                        c.min_inversion_speed_m_s)
    guidance = c.guidance.build()
    gs = ChannelGains.from_frequency(c.speed_natural_frequency, c.damping_ratio)
    gp = ChannelGains.from_frequency(c.heading_natural_frequency, c.damping_ratio)
    return nominal, guidance, gs, gp


#: the measured signals behind each channel's error E = (e, e'): the speed channel's e is the
#: along-track position (from the position fix), e' its rate (from the ground velocity)
NOISE_SIGNALS = {"speed": (("x_n", "y_e"), ("vel_north", "vel_east")),
                 "heading": (("psi",), ("r",))}


def noise_floor(sc: Scenario, channel: str) -> float:
    """RMS of ||E|| that the sensor noise alone causes: sqrt(sigma_e^2 + sigma_e'^2), with the
    larger std of the signals behind e and behind e' (``NOISE_SIGNALS``); 0 without noise.

    ``"auto"`` dead zones use it: below it the gradient E^T P B is noise, and adapting on it
    makes W drift; above it the law should act (a fixed e_0 = 0.02 on the heading channel holds
    adaptation off for inversion errors up to K_p e_0).

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> noise_floor(load_scenario("paper"), "heading")
    0.0
    >>> sc = load_scenario("paper", ["sensors.noise_std.psi=0.003", "sensors.noise_std.r=0.004"])
    >>> round(noise_floor(sc, "heading"), 12)
    0.005
    """
    std = sc.sensors.noise_std
    e_sig, ed_sig = NOISE_SIGNALS[channel]
    se = max(std.get(k, 0.0) for k in e_sig)
    sed = max(std.get(k, 0.0) for k in ed_sig)
    return math.hypot(se, sed)


def controller_parts(sc: Scenario, name: str = "", options: dict | None = None
                     ) -> ControllerParts:
    """The :class:`~auvtrack.simulation.user_controller.ControllerParts` of a scenario (what a
    user controller is built from); ``options`` its options (default the shared
    ``[controller.options]``).

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> parts = controller_parts(load_scenario("paper"), "mine.py:Mine")
    >>> parts.name, round(parts.nominal.rudder_limit, 4)  # the paper's +/-25 deg fins
    ('mine.py:Mine', 0.4363)
    """
    nominal, guidance, gs, gp = _base_parts(sc)
    e = sc.controller.model_errors
    plant = NominalPlant(nominal_vehicle(horizontal_vehicle_of(sc), ModelErrors(
        e.damping, e.added_mass, e.rudder, e.sway_yaw_coupling)))
    return ControllerParts(name or sc.controller.name, trajectory_of(sc), nominal, guidance, gs,
                           gp, sc.simulation.controller_period_s,
                           dict(sc.controller.options if options is None else options), sc, plant)


def make_law(sc: Scenario, channel: str, gains: ChannelGains):
    """The channel's adaptation law, from ``controller.adaptation`` (``"auto"`` dead zones
    resolved by :func:`noise_floor`)."""
    a = sc.controller.adaptation
    gamma = a.speed_gamma if channel == "speed" else a.heading_gamma
    dz = a.speed_dead_zone if channel == "speed" else a.heading_dead_zone
    if dz == "auto":
        dz = noise_floor(sc, channel)
    return a.build(gamma, dz, gains)


def _loop_of(sc: Scenario) -> LoopOptions:
    return LoopOptions(**sc.controller.loop.model_dump(exclude={"computation_delay"}))


def make_controller(sc: Scenario, name: str, elements: dict | None = None,
                    key: str | None = None):
    """One of ``CONTROLLER_NAMES`` for this scenario (LSSVM ones need ``elements``; for
    ``lssvm-learned-frozen`` the elements whose ``weights0`` are the adapted weights), a
    label of ``controller.plugins`` (its class with its own options) or a user controller
    named directly, ``"module:Class"`` / ``"file.py:Class"`` (with the shared
    ``controller.options``; auvtrack.simulation.user_controller). ``key``: the plug-in's name
    in the results (default ``name``)."""
    plugin = sc.controller.plugin(name)
    if plugin is not None:  # a user controller: a label, "file.py:Class" or "module:Class"
        spec, options = plugin
        key = key or name
        return build_user_controller(controller_parts(sc, key, options), spec, key)
    if name not in CONTROLLER_NAMES + OPTIONAL_CONTROLLERS:
        raise ValueError(f"controller must be one of {CONTROLLER_NAMES + OPTIONAL_CONTROLLERS},"
                         f" got {name!r}")
    if name in OPTIONAL_CONTROLLERS:  # the NMPC family: the horizontal plane's plant
        from auvtrack.scenarios.config import vehicle_dof_of

        if vehicle_dof_of(sc) == 6:
            raise ValueError(f"controller {name!r} predicts the 3-DOF horizontal plant and "
                             "reads its measurements; a 6-DOF vehicle is not available to it "
                             "yet (fly di-pd, adaptive-lssvm or pid)")
    if name == "nmpc":  # CasADi; flown by the Python loop on the compiled plant
        from auvtrack.control.mpc import build_nmpc

        e = sc.controller.model_errors
        return build_nmpc(trajectory_of(sc), vehicle_of(sc),
                          ModelErrors(e.damping, e.added_mass, e.rudder, e.sway_yaw_coupling),
                          sc.controller.mpc.params(), sc.simulation.controller_period_s,
                          _base_parts(sc)[1], name)
    if name in ELEMENT_MPC_CONTROLLERS:  # the NMPC with its model-error element
        from auvtrack.control.mpc import ModelErrorElement, build_lssvm_nmpc

        learning = sc.controller.mpc_element.params()
        element = (elements or {}).get("mpc")
        if element is None:
            if name == "lssvm-mpc-frozen" or learning.needs_collection:
                raise ValueError(f"controller {name!r} needs the element's offline fit "
                                 "(collect_and_fit_element)")
            element = ModelErrorElement.zero(learning.basis)
        e = sc.controller.model_errors
        return build_lssvm_nmpc(trajectory_of(sc), vehicle_of(sc),
                                ModelErrors(e.damping, e.added_mass, e.rudder,
                                            e.sway_yaw_coupling),
                                sc.controller.mpc.params(), sc.simulation.controller_period_s,
                                _base_parts(sc)[1], element,
                                None if name == "lssvm-mpc-frozen" else learning, name)
    if name == "ideal-compensator":
        return ideal_compensator(sc)
    nominal, guidance, gs, gp = _base_parts(sc)
    traj = trajectory_of(sc)
    period = sc.simulation.controller_period_s
    ls = sc.controller.lssvm
    if name == "pid":
        k = sc.controller.pid
        return PIDController(traj, guidance, nominal, PIDGains(k.kp, k.ki, k.kd, k.kp_u, k.ki_u,
                                                               k.k_along), period)
    if name == "di-pd":
        return DIController(traj, guidance, nominal, ChannelDesign(gs, v_saturation=ls.speed_v_saturation),
                            ChannelDesign(gp, v_saturation=ls.heading_v_saturation), period,
                            sc.controller.hedging, name, sc.controller.wave_filter_s,
                            loop=_loop_of(sc))
    if name == "di-pd-i":  # integral action: a bias-only element adapted by the same law
        unit = LSSVMElement.bias_only(ls.inputs)
        return DIController(
            traj, guidance, nominal,
            ChannelDesign(gs, unit, make_law(sc, "speed", gs), ls.speed_v_saturation),
            ChannelDesign(gp, unit, make_law(sc, "heading", gp), ls.heading_v_saturation),
            period, sc.controller.hedging, name, sc.controller.wave_filter_s, loop=_loop_of(sc))
    if not elements:
        raise ValueError(f"controller {name!r} needs the offline-trained LSSVM elements")
    adaptive = name == "adaptive-lssvm"
    return DIController(
        traj, guidance, nominal,
        ChannelDesign(gs, elements["speed"], make_law(sc, "speed", gs) if adaptive else None,
                      ls.speed_v_saturation),
        ChannelDesign(gp, elements["heading"], make_law(sc, "heading", gp) if adaptive else None,
                      ls.heading_v_saturation),
        period, sc.controller.hedging, name, sc.controller.wave_filter_s, loop=_loop_of(sc))


def ideal_compensator(sc) -> IdealCompensator:
    """The scenario's DI + PD controller with the ideal compensator in both channels."""
    base = make_controller(sc, "di-pd")
    unit = LSSVMElement.bias_only("paper")  # no centres: beta = [1] whatever the inputs
    return IdealCompensator(dataclasses.replace(
        base, speed=dataclasses.replace(base.speed, element=unit),
        heading=dataclasses.replace(base.heading, element=unit), name="ideal-compensator"))


@dataclass
class ScenarioOutcome:
    """Everything one scenario run produced."""

    scenario: Scenario
    seed: int
    results: dict[str, SimulationResult]
    metrics: dict[str, dict[str, Any]]
    training: dict[str, TrainingReport] = field(default_factory=dict)
    collection: SimulationResult | None = None
    envelope: dict[str, Any] = field(default_factory=dict)
    models: dict[str, Any] = field(default_factory=dict)
    elements: dict[str, LSSVMElement] = field(default_factory=dict)  # the offline elements


def envelope_check(sc: Scenario) -> dict[str, Any]:
    """Steady-turn envelope at the path's worst point (largest curvature; the circle's radius
    for a circle), from the steady-state equations, at the path's top speed."""
    from auvtrack.vehicles.envelope import envelope

    traj = trajectory_of(sc)
    speed = sc.trajectory.envelope_speed(traj)
    radius, worst = sc.trajectory.worst_turn(traj)
    try:
        res = envelope(horizontal_vehicle_of(sc), radius, speed).to_dict()
    except ValueError as exc:
        res = {"feasible": False, "reasons": [str(exc)]}
    res["worst_point"] = worst
    if sc.current.speed_m_s > 0:
        # water-relative speed varies around the lap; the slowest part of the lap is hardest
        slow = speed - sc.current.speed_m_s
        if slow > 0.25:
            r_w = radius * slow / speed  # same yaw rate at the lower speed
            try:
                res_w = envelope(horizontal_vehicle_of(sc), r_w, slow).to_dict()
                res["with_current_worst_case"] = {
                    "water_speed_m_s": slow, "water_relative_radius_m": abs(r_w),
                    "required_rudder_deg": res_w.get("required_rudder_deg"),
                    "feasible": res_w.get("feasible")}
            except ValueError as exc:
                res["with_current_worst_case"] = {"feasible": False, "reasons": [str(exc)]}
    res["acceleration"] = acceleration_margin(sc)
    if not res["acceleration"]["feasible"]:
        res.setdefault("reasons", []).append(res["acceleration"]["reason"])
    return res


def acceleration_margin(sc: Scenario) -> dict[str, Any]:
    """Thrust the planned acceleration needs at the end of the ramp against a head current.

    Surge balance m11 a + |X_u|u|| (U + V_c)^2 <= T_max (drag on the water-relative speed);
    a small margin means any disturbance saturates the propeller while the plan accelerates.
    """
    p = horizontal_vehicle_of(sc)
    t = sc.trajectory
    u_w = t.cruise_speed_m_s + sc.current.speed_m_s
    need = (p.mass - p.x_udot) * t.accel_m_s2 - p.x_uu * u_w * u_w
    t_max = p.thrust_coefficient * p.max_shaft_speed**2
    out = {"required_thrust_n": float(need), "max_thrust_n": float(t_max),
           "margin_fraction": float(1.0 - need / t_max), "feasible": bool(need <= t_max)}
    if need > t_max:
        out["reason"] = (f"accelerating at {t.accel_m_s2} m/s^2 to {t.cruise_speed_m_s} m/s against "
                         f"a {sc.current.speed_m_s} m/s current needs {need:.1f} N of thrust; the "
                         f"propeller gives {t_max:.1f} N")
    return out


def collection_scenario(sc: Scenario) -> Scenario:
    """The scenario of the data-collection run: a closed path flown ``training.laps`` times."""
    if sc.training.laps == sc.trajectory.laps or not sc.trajectory.closed:
        return sc  # an open path is flown once
    return sc.model_copy(update={"trajectory": sc.trajectory.model_copy(
        update={"laps": sc.training.laps})})


def collect_and_train(sc: Scenario, streams: dict, progress=None):
    """The data-collection run (DI + PD) and the offline fit of both channels.

    The run flies ``training.laps`` laps of the path with the unchanged vehicle (no
    ``[plant_change]``). With ``training.with_compensator`` a second run (same current and
    waves, fresh sensor draws from the collection stream's seed) flies DI + PD with the first
    fit's elements frozen in the loop, and the elements are fitted again on it. The scenario's
    faults are not injected here: they stand for unforeseen events, and the offline fit should
    describe the healthy vehicle.
    """
    from auvtrack.control.training import channel_dataset, train_element

    csc = collection_scenario(sc)
    duration = duration_of(csc)
    plant = make_plant(csc, streams["collect_current"], streams["collect_waves"], duration)
    ls = sc.controller.lssvm
    sensor_rngs = [streams["collect_sensors"]]
    if sc.training.with_compensator:
        seed_seq = streams["collect_sensors"].bit_generator.seed_seq  # type: ignore[attr-defined]
        sensor_rngs.append(np.random.default_rng(seed_seq.spawn(1)[0]))
    elements = None
    for stage, rng in enumerate(sensor_rngs):
        ctrl = make_controller(csc, "di-pd" if elements is None else "di-pd-lssvm-frozen",
                               elements)
        res = simulate(plant, ctrl, initial_state(csc), duration,
                       sc.simulation.controller_period_s, sc.simulation.substeps, sensors_of(sc),
                       rng, config={"purpose": "data collection", "stage": stage},
                       depth_autopilot=depth_autopilot_of(csc))
        if res.status != "ok":
            raise ValueError(f"the data-collection run failed: {res.message}")
        elements, reports, models = {}, {}, {}
        for ch, vsat in (("speed", ls.speed_v_saturation), ("heading", ls.heading_v_saturation)):
            X, y = channel_dataset(res, ch, ls.inputs)
            el, rep, model = train_element(X, y, streams["split"], ch, vsat, ls.n_train,
                                           ls.n_test, inputs=ls.inputs, min_sigma=ls.min_sigma)
            elements[ch], reports[ch], models[ch] = el, rep, model
            if progress:
                tag = " (with the first fit in the loop)" if stage else ""
                progress(f"offline LSSVM {ch}{tag}: train RMSE {rep.train_rmse:.4g}, test RMSE "
                         f"{rep.test_rmse:.4g} (target std {rep.target_std:.3g}), C={rep.C:.3g}, "
                         f"sigma={rep.sigma:.3g}")
    return res, elements, reports, models


def collect_and_fit_element(sc: Scenario, streams: dict, progress=None):
    """The data-collection run of the NMPC's model-error element (``lssvm-mpc``) and its
    offline fit: ``nmpc`` flies ``training.laps`` laps of the path (the unchanged vehicle, the
    collection streams' current, waves and sensor draws, no faults, as
    :func:`collect_and_train`) with the dither of ``controller.mpc_element`` on its commands
    (drawn from the ``mpc_dither`` stream); the element is fitted by ridge least squares to the
    model's one-period acceleration error along that flight
    (:func:`auvtrack.control.mpc.element_dataset`). Returns (the run, the element, a report
    dict: samples, the fit's RMS residual and the targets' RMS per acceleration)."""
    from auvtrack.control.mpc import DitheredNMPC, element_dataset, fit_element

    params = sc.controller.mpc_element.params()
    csc = collection_scenario(sc)
    duration = duration_of(csc)
    plant = make_plant(csc, streams["collect_current"], streams["collect_waves"], duration)
    seed_seq = streams["collect_sensors"].bit_generator.seed_seq  # type: ignore[attr-defined]
    ctrl = DitheredNMPC(make_controller(csc, "nmpc"), params, streams["mpc_dither"])
    res = simulate(plant, ctrl, initial_state(csc), duration, sc.simulation.controller_period_s,
                   sc.simulation.substeps, sensors_of(sc), np.random.default_rng(seed_seq),
                   config={"purpose": "element data collection"},
                   computation_delay=sc.controller.loop.computation_delay)
    Z, A = element_dataset(ctrl.base, ctrl.rows, params)
    element = fit_element(Z, A, params)
    fitted = np.array([element.features_of_inputs(z) for z in Z]) @ element.weights0
    report = {"samples": int(len(Z)),
              "residual_rms": np.sqrt(np.mean((A - fitted) ** 2, axis=0)).tolist(),
              "target_rms": np.sqrt(np.mean(A**2, axis=0)).tolist(),
              "run_status": res.status}
    if progress:
        progress(f"NMPC element ({params.basis}): {len(Z)} samples of the dithered "
                 f"collection run ({res.status}); RMS u' v' r' "
                 + ", ".join(f"{a:.3g} -> {b:.3g}" for a, b in zip(report["target_rms"],
                                                                 report["residual_rms"],
                                                                 strict=True)))
    return res, element, report


def evaluate_controller(sc: Scenario, ctrl, seed: int, streams: dict, plant: Plant | Plant6,
                        metrics=None) -> tuple[SimulationResult, dict[str, Any]]:
    """One evaluation run of ``ctrl`` on ``plant`` (the scenario's sensors, fault hooks and
    divergence bound, the sensor draws of ``streams``) and its metrics: ``metrics(res, traj,
    sc) -> dict`` (none without it) followed by the run's seed, controller, engine and
    is_reference. The simulation layer does
    not compute metrics itself: the analysis layer passes
    ``auvtrack.analysis.runs.run_metrics`` (or call ``auvtrack.analysis.runs
    .evaluate_controller``)."""
    traj = trajectory_of(sc)
    name = getattr(ctrl, "name", type(ctrl).__name__)
    sensor_seed = streams["sensors"].bit_generator.seed_seq  # type: ignore[attr-defined]
    # path following ends at the path's end (or at the time limit, "incomplete"), and is
    # judged against the path there: the timed reference does not apply
    follow = following(sc)
    end = path_end(traj, sc.simulation.settle_s, sc.simulation.controller_period_s) \
        if follow else None
    with flight(ctrl):  # a user controller's wall-clock watchdog (none for the built-ins)
        res = simulate(plant, ctrl, initial_state(sc), run_duration(sc),
                       sc.simulation.controller_period_s, sc.simulation.substeps,
                       sensors_of(sc), np.random.default_rng(sensor_seed),
                       sc.simulation.divergence_bound_m, None if follow else traj.position,
                       config={"scenario": sc.model_dump(mode="json"), "controller": name,
                               "seed": seed},
                       seed=seed, hooks=fault_hooks(sc, streams), path_end=end,
                       depth_autopilot=depth_autopilot_of(sc),
                       computation_delay=sc.controller.loop.computation_delay)
    m = dict(metrics(res, traj, sc)) if metrics is not None else {}
    m["seed"] = seed
    m["controller"] = name
    m["engine"] = res.engine
    m["is_reference"] = name in REFERENCES
    stats = getattr(ctrl, "run_statistics", None)
    if callable(stats) and res.status != "failed":  # a user controller's own numbers
        try:
            m.update(stats(set(m)))
        except PluginError as exc:  # the run's samples are kept; it ends "failed"
            res = dataclasses.replace(res, status="failed", message=str(exc))
            m["status"], m["message"] = res.status, res.message
    return res, m


def learned_elements(elements: dict, res: SimulationResult) -> dict:
    """The elements with the weights an adaptive run ended with as their (frozen) weights."""
    if not res.final_weights:
        raise ValueError("the adaptive run did not report its final weights")
    return {ch: dataclasses.replace(el, weights0=np.array(res.final_weights[ch], dtype=float))
            for ch, el in elements.items()}


def run_scenario(sc: Scenario, seed: int | None = None, controllers: tuple[str, ...] | None = None,
                 progress=None, metrics=None) -> ScenarioOutcome:
    """Run a scenario for one or several controllers on the same seed.

    ``controllers``: built-in names, labels of the scenario's ``[controller.plugins]`` and
    plug-ins named directly (``file.py:Class``, ``module:Class``); default the scenario's
    ``controller.name``. The outcome's ``results`` and ``metrics`` are keyed by each
    controller's key (:func:`auvtrack.scenarios.config.controller_keys`: a label as it is, a
    plug-in named directly by its class name); a plug-in's metrics record its resolved
    ``controller_class`` and the ``controller_options`` it was built with.

    ``metrics``: ``metrics(res, traj, sc) -> dict``, each evaluation run's metrics, supplied by
    the analysis layer (the simulation layer does not import it); without it
    ``ScenarioOutcome.metrics`` holds only each run's bookkeeping (seed, controller, engine,
    is_reference, envelope, the offline fit's ``lssvm_*``). Callers that want the tracking metrics
    call ``auvtrack.analysis.runs.run_scenario``, which passes them.

    Every built-in controller runs the compiled loop; a user's controller and the ideal
    compensator (a reference, ``REFERENCES``) the Python loop on the same compiled plant. Each
    controller's metrics record the loop that ran as ``"engine"``: ``"compiled"`` or
    ``"python"``.

    ``lssvm-learned-frozen`` flies the weights the ``adaptive-lssvm`` run of the same seed
    ended with, frozen: the adaptive run is flown first (and reported only if asked for).

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> out = run_scenario(load_scenario("paper"), controllers=("di-pd",))  # doctest: +SKIP
    """
    seed = sc.seed if seed is None else int(seed)
    if seed < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    controllers = tuple(controllers or (sc.controller.name,))
    for name in controllers:
        check_controller_name(name, sc.controller.plugins)  # a built-in, a label or a plug-in
    keys = controller_keys(controllers)
    if len(set(keys)) != len(keys):
        raise ValueError(f"controllers must not repeat, got {controllers!r}")
    key_of = dict(zip(controllers, keys, strict=True))
    streams = rngs(seed)
    env = envelope_check(sc)
    if progress and not env.get("feasible", False):
        progress("warning: the path is beyond the vehicle's steady-turn envelope: "
                 + "; ".join(env.get("reasons", [])))
    plant = make_plant(sc, streams["current"], streams["waves"], run_duration(sc),
                       faults_of(sc), changed=True)
    collection, elements, reports, models = None, None, {}, {}
    if any(n in LSSVM_CONTROLLERS for n in controllers):
        collection, elements, reports, models = collect_and_train(sc, streams, progress)
    mpc_element, element_report = None, None
    if "lssvm-mpc-frozen" in controllers or (
            "lssvm-mpc" in controllers and sc.controller.mpc_element.params().needs_collection):
        _, mpc_element, element_report = collect_and_fit_element(sc, streams, progress)
    order = list(controllers)
    if "lssvm-learned-frozen" in order:  # the adaptive run's weights are needed first
        if "adaptive-lssvm" in order:
            order.remove("adaptive-lssvm")
        order.insert(order.index("lssvm-learned-frozen"), "adaptive-lssvm")
    runs: dict[str, tuple[SimulationResult, dict[str, Any]]] = {}
    for name in order:
        els = {"mpc": mpc_element} if name in ELEMENT_MPC_CONTROLLERS else elements
        if name == "lssvm-learned-frozen":
            els = learned_elements(elements, runs["adaptive-lssvm"][0])
        ctrl = make_controller(sc, "di-pd-lssvm-frozen" if name == "lssvm-learned-frozen"
                               else name, els, key_of.get(name, name))
        if name == "lssvm-learned-frozen":
            ctrl = dataclasses.replace(ctrl, name=name)
        runs[name] = evaluate_controller(sc, ctrl, seed, streams, plant, metrics)
        plugin = sc.controller.plugin(name)
        if plugin is not None:  # where its code came from (the key is short)
            runs[name][1]["controller_class"] = plugin[0]
            runs[name][1]["controller_options"] = plugin[1]
        if progress:
            res = runs[name][0]
            progress(f"{key_of.get(name, name)}: flown to t = {res.time[-1]:.1f} s "
                     f"({res.status})")
    results, run_metrics = {}, {}
    for name in controllers:
        res, m = runs[name]
        name = key_of[name]
        results[name] = res
        m["envelope"] = env
        for ch, rep in reports.items():
            m[f"lssvm_train_rmse_{ch}"] = rep.train_rmse
            m[f"lssvm_test_rmse_{ch}"] = rep.test_rmse
            m[f"lssvm_target_std_{ch}"] = rep.target_std
            m[f"lssvm_C_{ch}"] = rep.C
            m[f"lssvm_sigma_{ch}"] = rep.sigma
        if element_report is not None and name in ELEMENT_MPC_CONTROLLERS:
            m["mpc_element_fit"] = element_report
        run_metrics[name] = m
    return ScenarioOutcome(sc, seed, results, run_metrics, reports, collection, env, models,
                           elements or {})

