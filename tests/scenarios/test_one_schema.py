"""One schema per parameter set (issue 12): a field that both a section of the scenario TOML
(``auvtrack.scenarios.config``) and the dataclass it is turned into declare has one default.

The config side's default is the value a section gets when the key is left out (after its
validators: a vehicle's values come from the vehicle file, a path kind's from its kind). A
``None`` the loader drops (``faults_of`` leaves out a fault's inapplicable parameters, so the
dataclass's default applies) declares nothing; nor does a field either side requires.
"""

from __future__ import annotations

import dataclasses

from pydantic import BaseModel

from auvtrack.control.adaptive import LSSVMElement, PaperLaw
from auvtrack.control.controllers import DIController, LoopOptions, PIDGains
from auvtrack.control.depth import DepthAutopilot
from auvtrack.control.nominal import ModelErrors
from auvtrack.control.robust_laws import (
    LAW_OPTIONS,
    EModLaw,
    ProjectionLaw,
    RobustLaw,
    SigmaModLaw,
)
from auvtrack.environment.current import CurrentParams
from auvtrack.environment.waves import WaveParams
from auvtrack.guidance.outer_loop import GuidanceParams
from auvtrack.guidance.paths import FigureEightPath, LawnmowerPath, LinePath, WaypointPath
from auvtrack.guidance.trajectory import CirclePath
from auvtrack.scenarios import config as C
from auvtrack.simulation.faults import Fault
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.sensors import SensorParams
from auvtrack.vehicles.remus100 import Remus100Params

_REQUIRED = object()


def _section(model, **given):
    return lambda: model(**given)


def _path(kind: str):
    needs = {"radius_m": 5.0, "length_m": 50.0, "waypoints": ((0.0, 0.0), (50.0, 0.0)),
             "fillet_radius_m": 5.0, "lane_length_m": 40.0, "lane_spacing_m": 10.0,
             "turn_radius_m": 5.0, "size_m": 40.0}
    given = {k: needs[k] for k in C._KIND_NEEDS.get(kind, ())}
    return (lambda: C.TrajectoryConfig(kind=kind, **given)), set(given)


#: (label, the section with every key left out, keys it had to be given, the dataclass)
PAIRS = [
    ("controller.guidance", _section(C.GuidanceConfig), set(), GuidanceParams),
    ("current", _section(C.CurrentConfig), set(), CurrentParams),
    ("waves", _section(C.WavesConfig), set(), WaveParams),
    ("sensors", _section(C.SensorsConfig), set(), SensorParams),
    ("environment", _section(C.EnvironmentConfig), set(), Plant),
    ("controller.model_errors", _section(C.ModelErrorsConfig), set(), ModelErrors),
    ("controller.pid", _section(C.PIDConfig), set(), PIDGains),
    ("controller.loop", _section(C.LoopConfig), set(), LoopOptions),
    ("controller.depth_autopilot", _section(C.DepthAutopilotConfig), set(), DepthAutopilot),
    ("controller", _section(C.ControllerConfig), set(), DIController),
    ("controller.lssvm", _section(C.LSSVMConfig), set(), LSSVMElement),
    # the section naming each law is the one turned into it
    ("controller.adaptation", _section(C.AdaptationConfig, law="paper"), set(), PaperLaw),
    ("controller.adaptation", _section(C.AdaptationConfig), set(), RobustLaw),
    ("controller.adaptation", _section(C.AdaptationConfig, law="sigma"), set(), SigmaModLaw),
    ("controller.adaptation", _section(C.AdaptationConfig, law="emod"), set(), EModLaw),
    ("controller.adaptation", _section(C.AdaptationConfig, law="projection"), set(),
     ProjectionLaw),
    ("vehicle", _section(C.VehicleConfig), set(), Remus100Params),
    ("faults", _section(C.FaultConfig, kind="thrust-loss", start_s=0.0, duration_s=1.0,
                        fraction=0.5), {"kind", "start_s", "duration_s", "fraction"}, Fault),
    ("trajectory(circle)", *_path("circle"), CirclePath),
    ("trajectory(line)", *_path("line"), LinePath),
    ("trajectory(lawnmower)", *_path("lawnmower"), LawnmowerPath),
    ("trajectory(figure-eight)", *_path("figure-eight"), FigureEightPath),
    ("trajectory(waypoints)", *_path("waypoints"), WaypointPath),
]

#: sections whose left-out ``None`` the loader drops, so the dataclass's own default applies
#: (a fault's inapplicable parameters); and single fields whose None the loader maps to the
#: dataclass's default (``current.speed_max_m_s``: no upper bound, inf; test below)
NONE_LEFT_TO_DATACLASS = {C.FaultConfig}
NONE_FIELDS_LEFT_TO_DATACLASS = {(C.CurrentConfig, "speed_max_m_s")}
#: single fields whose None the loader computes from the rest of the scenario (the depth
#: autopilot's schedule holds environment.depth_m, its trim is the vehicle's at the cruise speed)
NONE_FIELDS_COMPUTED = {(C.DepthAutopilotConfig, "schedule"),
                        (C.DepthAutopilotConfig, "stern_plane_trim_deg")}

#: an option a law does not take (the config shows RobustLaw's value; build_law ignores it)
NOT_TAKEN = {(cls.__name__, k) for _n, (cls, own) in LAW_OPTIONS.items()
             for k in ("sigma", "kappa", "projection_radius", "projection_epsilon",
                       "smooth_dead_zone_delta", "base") if k not in own}


def _dataclass_default(f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return _REQUIRED


def _config_default(section, name: str):
    if name == "direction_to_deg" and isinstance(section, C._Directional):
        return section.toward_deg  # neither direction given: toward 0 deg
    if name == "name" and isinstance(section, C.VehicleConfig):
        return section.name or "remus100"  # as simulation.scenario.vehicle_of reads it
    return getattr(section, name)


def _shared_defaults(make, given, dc):
    """{field: (config default, dataclass default)} of the fields both declare a default of."""
    section = make()
    model = type(section)
    out = {}
    for f in dataclasses.fields(dc):
        if f.name not in model.model_fields or f.name in given or not f.init:
            continue
        a, b = _config_default(section, f.name), _dataclass_default(f)
        if b is _REQUIRED:
            continue  # the dataclass requires it: no second default (a key the section had
            # to be given is in ``given``; one its validator fills in is a default)
        if isinstance(a, BaseModel):
            continue  # a nested section: its own pair checks it
        if a is None and (model in NONE_LEFT_TO_DATACLASS
                          or (model, f.name) in NONE_FIELDS_LEFT_TO_DATACLASS
                          or (model, f.name) in NONE_FIELDS_COMPUTED):
            continue
        if (dc.__name__, f.name) in NOT_TAKEN:
            continue
        out[f.name] = (a, b)
    return out


def _mismatches():
    found = {}
    for _label, make, given, dc in PAIRS:
        for name, (a, b) in _shared_defaults(make, given, dc).items():
            if a != b:
                found[(dc.__name__, name)] = (a, b)
    return found


def test_a_field_of_a_section_and_its_dataclass_has_one_default():
    assert _mismatches() == {}


def test_the_check_sees_the_shared_fields():
    # guards against a check that compares nothing: known shared fields of each kind are seen
    shared = {dc.__name__: _shared_defaults(make, given, dc) for _l, make, given, dc in PAIRS}
    assert shared["GuidanceParams"]["lookahead_m"] == (2.0, 2.0)  # the example
    assert shared["WaveParams"]["n_components"][0] == WaveParams().n_components
    assert set(shared["PIDGains"]) == {"kp", "ki", "kd", "kp_u", "ki_u", "k_along"}
    assert set(shared["LoopOptions"]) == {"thrust_critical_margin", "thrust_critical_lead_m"}
    assert "rudder_limit_deg" in shared["Remus100Params"]  # filled in from the vehicle file
    assert shared["LawnmowerPath"]["lanes"] == (4, 4)  # a path kind's own default
    assert shared["CurrentParams"]["direction_to_deg"] == (0.0, 0.0)
    assert "angle_deg" not in shared["Fault"]  # None: left to the dataclass
    # each law's section shows that law's defaults
    assert shared["PaperLaw"]["freeze_when_saturated"] == (False, False)  # eq. 23 as published
    assert shared["RobustLaw"]["projection_radius"] == (10.0, 10.0)
    assert shared["SigmaModLaw"]["sigma"] == (0.01, 0.01)
    assert shared["EModLaw"]["kappa"] == (0.1, 0.1)
    assert "sigma" not in shared["EModLaw"]  # not an option e-modification takes
    assert shared["LSSVMElement"]["inputs"] == ("stationary", "stationary")


def test_shipped_scenarios_set_the_keys_whose_default_came_from_the_dataclass():
    # lookahead_m and n_components defaulted to 4.0 and 60 in the schema, 2.0 and 100 in the
    # dataclasses; the schema now takes the dataclass's. Every shipped scenario sets both, so
    # none changed (and none follows a later change of the dataclass default)
    for name in C.shipped_scenarios():
        data, _ = C.read_scenario_dict(name)
        assert "lookahead_m" in data["controller"]["guidance"], name
        assert "n_components" in data["waves"], name


def test_a_current_without_an_upper_bound_flies_as_the_dataclass_default():
    import numpy as np

    from auvtrack.simulation import scenario as S

    sc = C.load_scenario("paper", ["current.speed_m_s=1.5", "current.model=\"gauss-markov\"",
                                   "current.speed_noise_std=0.3"])
    assert sc.current.speed_max_m_s is None  # a file that leaves it out: no upper bound
    st = S.rngs(3)
    plant = S.make_plant(sc, st["current"], st["waves"], 60.0)
    speed = np.hypot(*plant.current.velocity_ned(np.linspace(0.0, 60.0, 121)))
    assert speed.min() > 1.0  # not clipped at the old file default of 1 m/s (nor rejected)


def test_shipped_paper_law_scenarios_say_whether_they_freeze():
    # PaperLaw does not freeze (eq. 23 as published); the scenarios that flew with the old
    # file default (freeze) say so, so none of their results moved when the default did
    for name in C.shipped_scenarios():
        data, _ = C.read_scenario_dict(name)
        a = data["controller"]["adaptation"]
        if a.get("law", "robust") == "paper":
            assert "freeze_when_saturated" in a, name
