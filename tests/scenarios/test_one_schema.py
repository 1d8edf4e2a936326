"""One schema per parameter set (issue 12): a field that both a section of the scenario TOML
(``auvtrack.scenarios.config``) and the dataclass it is turned into declare has one default.

The config side's default is the value a section gets when the key is left out (after its
validators: a vehicle's values come from the vehicle file). A kind of a family
(``auvtrack.scenarios.kinds``: a path kind, a guidance mode, a law, a current model) is paired
with the class it declares it ``builds``; a fault's declaration is the fault the loop flies (no
second class). A field either side requires declares no default.
"""

from __future__ import annotations

import dataclasses
import typing

from pydantic import BaseModel

from auvtrack.control.adaptive import LSSVMElement
from auvtrack.control.controllers import DIController, LoopOptions, PIDGains
from auvtrack.control.depth import DepthAutopilot
from auvtrack.control.mpc import MPCParams
from auvtrack.control.nominal import ModelErrors
from auvtrack.control.robust_laws import LAW_OPTIONS
from auvtrack.environment.waves import WaveParams
from auvtrack.scenarios import config as C
from auvtrack.scenarios.kinds import Kind, kinds, members
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.sensors import SensorParams
from auvtrack.vehicles.remus100 import Remus100Params

_REQUIRED = object()


def _section(cls, /, **given):
    """The section ``cls`` (a family of kinds: the kind ``given`` names, else its default)."""
    if issubclass(cls, Kind):
        return lambda: cls.of(**given)
    return lambda: cls(**given)


def _families(model: type[BaseModel]) -> list[type[Kind]]:
    """The families of kinds in the scenario schema (found from its unions)."""
    out: list[type[Kind]] = []
    for field in model.model_fields.values():
        found = members(field.annotation)
        if found and found[0].root() not in out:
            out.append(found[0].root())
        for arg in (field.annotation, *typing.get_args(field.annotation)):
            if isinstance(arg, type) and issubclass(arg, BaseModel) and not issubclass(arg, Kind):
                out += [f for f in _families(arg) if f not in out]
    return out


def _kind(cls: type[Kind]):
    """A kind with the keys it requires at their declared examples (the section each kind is
    turned into is the one naming it)."""
    given = {k: f.examples[0] for k, f in cls.model_fields.items() if f.is_required()}
    return (lambda: cls(**given)), set(given)


#: (label, the section with every key left out, keys it had to be given, the dataclass)
PAIRS = [
    ("waves", _section(C.WavesConfig), set(), WaveParams),
    ("sensors", _section(C.SensorsConfig), set(), SensorParams),
    ("environment", _section(C.EnvironmentConfig), set(), Plant),
    ("controller.model_errors", _section(C.ModelErrorsConfig), set(), ModelErrors),
    ("controller.pid", _section(C.PIDConfig), set(), PIDGains),
    ("controller.loop", _section(C.LoopConfig), set(), LoopOptions),
    ("controller.mpc", _section(C.MPCConfig), set(), MPCParams),
    ("controller.depth_autopilot", _section(C.DepthAutopilotConfig), set(), DepthAutopilot),
    ("controller", _section(C.ControllerConfig), set(), DIController),
    ("controller.lssvm", _section(C.LSSVMConfig), set(), LSSVMElement),
    ("vehicle", _section(C.VehicleConfig), set(), Remus100Params),
    # every kind of every family that is turned into a dataclass (its ``builds``)
    *((f"{root.family}({tag})", *_kind(cls), cls.builds)
      for root in _families(C.Scenario) for tag, cls in kinds(root).items() if cls.builds),
]

#: (a fault's declaration, auvtrack.scenarios.faults, is the fault the loop flies: no dataclass)
#: single fields whose None the loader maps to the dataclass's default
#: (``current.speed_max_m_s``: no upper bound, inf; test below)
NONE_FIELDS_LEFT_TO_DATACLASS = {(C.CurrentConfig, "speed_max_m_s"),
                                 (C.CurrentConfig, "seabed_depth_m")}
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
        if isinstance(section, Kind) and f.name == model.selector:
            continue  # which kind it is (the dataclass's default is one of them)
        a, b = _config_default(section, f.name), _dataclass_default(f)
        if b is _REQUIRED:
            continue  # the dataclass requires it: no second default (a key the section had
            # to be given is in ``given``; one its validator fills in is a default)
        if isinstance(a, BaseModel):
            continue  # a nested section: its own pair checks it
        if a is None and (any(issubclass(model, m) and f.name == n
                              for m, n in NONE_FIELDS_LEFT_TO_DATACLASS)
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
    # each law's section shows that law's defaults
    assert shared["PaperLaw"]["freeze_when_saturated"] == (False, False)  # eq. 23 as published
    assert shared["RobustLaw"]["projection_radius"] == (10.0, 10.0)
    assert shared["SigmaModLaw"]["sigma"] == (0.01, 0.01)
    assert shared["EModLaw"]["kappa"] == (0.1, 0.1)
    assert "sigma" not in shared["EModLaw"]  # not an option e-modification takes
    assert shared["LSSVMElement"]["inputs"] == ("stationary", "stationary")
    # every family's kinds are paired
    assert {"CirclePath", "LinePath", "WaypointPath", "LawnmowerPath", "FigureEightPath",
            "GuidanceParams", "CurrentParams", "PaperLaw", "RobustLaw"} <= set(shared)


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
