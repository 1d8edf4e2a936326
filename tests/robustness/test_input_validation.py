"""Hostile input: every scenario file and --set either runs or ends with one `error:` line and
status 2 -- never a traceback, never a hang."""

import json
import math
import string

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from auvtrack.cli import main
from auvtrack.control.adaptive import PaperLaw
from auvtrack.control.robust_laws import (
    LAW_OPTIONS,
    EModLaw,
    ProjectionLaw,
    RobustLaw,
    SigmaModLaw,
)
from auvtrack.scenarios.config import (
    ScenarioError,
    load_scenario,
    read_scenario_dict,
    scenario_from_dict,
)
from auvtrack.simulation.scenario import _base_parts, duration_of, make_law

# a cheap valid base: DI + PD on a 2 m circle at 0.8 m/s, no LSSVM training
CHEAP = {"controller": {"name": "di-pd"},
         "trajectory": {"radius_m": 2.0, "centre_east_m": 2.0, "cruise_speed_m_s": 0.8}}


def _leaf_paths(d, prefix=()):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaf_paths(v, prefix + (k,))
        else:
            yield prefix + (k,)


PAPER, _ = read_scenario_dict("paper")
KEYS = sorted(set(_leaf_paths(PAPER)) | {
    ("controller", "adaptation", k) for k in (
        "sigma", "kappa", "projection_radius", "projection_epsilon", "smooth_dead_zone_delta",
        "freeze_when_saturated", "robust_base")} | {("trajectory", "laps"),
                                                    ("current", "model")})


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string (invalid escapes just make invalid TOML)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


scalars = st.one_of(
    st.booleans(), st.integers(-2**70, 2**70), st.integers(-5, 1000),
    st.floats(allow_nan=True, allow_infinity=True), st.floats(-10, 10),
    st.sampled_from([0, -1, 1e308, -1e-308, 1e-300, 0.5, 2.5, 13.6, 25.0]),
    st.text(string.printable, max_size=12),
    st.sampled_from(["paper", "sigma", "emod", "projection", "robust", "di-pd", "pid",
                     "gauss-markov", "jonswap", "none", "psi", "rudder-jam"]))
values = st.recursive(scalars, lambda ch: st.one_of(
    st.lists(ch, max_size=3), st.dictionaries(st.text(string.ascii_letters + "_", min_size=1,
                                                       max_size=6), ch, max_size=3)),
    max_leaves=6)
key_paths = st.one_of(st.sampled_from(KEYS), st.lists(
    st.text(string.ascii_lowercase + "_", min_size=1, max_size=8), min_size=1, max_size=3
).map(tuple))
faults = st.lists(st.fixed_dictionaries(
    {"kind": st.sampled_from(["rudder-jam", "thrust-loss", "sensor-dropout", "noise-burst",
                              "current-step", "bogus"]),
     "start_s": st.one_of(st.floats(-1, 8), values),
     "duration_s": st.floats(-1, 5)},
    optional={"angle_deg": st.floats(-40, 40), "fraction": st.floats(-0.5, 1.5),
              "signal": st.sampled_from(["psi", "r", "u", "x_n", "gps"]),
              "std": st.floats(-0.1, 0.2), "delta_speed_m_s": st.floats(-0.5, 0.5),
              "delta_direction_deg": st.floats(-90, 90), "extra": values}), max_size=3)


@st.composite
def scenario_texts(draw):
    kind = draw(st.sampled_from(["bytes", "mutated", "mutated", "mutated", "faults"]))
    if kind == "bytes":
        return draw(st.binary(max_size=200))
    lines = [f"{'.'.join(json.dumps(p) for p in path)} = {_toml_value(v)}"
             for path, v in ((("controller", "name"), "di-pd"), (("trajectory", "radius_m"), 2.0),
                             (("trajectory", "centre_east_m"), 2.0),
                             (("trajectory", "cruise_speed_m_s"), 0.8))]
    changes = draw(st.dictionaries(key_paths, values, max_size=3))
    for path, v in changes.items():
        lines.append(f"{'.'.join(json.dumps(p) for p in path)} = {_toml_value(v)}")
    if kind == "faults":
        lines.append(f"faults = {_toml_value(draw(faults))}")
    text = "\n".join(lines) + "\n"
    if draw(st.booleans()):  # and sometimes garbage spliced in
        pos = draw(st.integers(0, len(text)))
        text = text[:pos] + draw(st.text(max_size=6)) + text[pos:]
    return text.encode("utf-8", "surrogatepass")


set_items = st.one_of(
    st.builds(lambda p, v: ".".join(p) + "=" + _toml_value(v), key_paths, values),
    st.builds(lambda p, v: ".".join(p) + "=" + v, key_paths, st.text(max_size=10)),
    st.text(max_size=20))


def _expensive(sc) -> bool:
    return (duration_of(sc) > 40 or sc.controller.name not in ("di-pd", "pid")
            or sc.waves.n_components > 100)


def _check_cli(argv, load, capsys):
    """The loader's verdict, and the command line agrees with it."""
    try:
        sc = load()
    except ValueError as exc:
        assert "\n" not in str(exc)
        sc = None
    if sc is not None and _expensive(sc):
        event("valid, too long to run")
        return  # a valid but long run: the loader's answer is what this test is about
    capsys.readouterr()
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own usage errors (e.g. --set -x): exit(2, "error: ..")
        rc = exc.code
    event(f"exit {rc}")
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert not any("Traceback" in ln for ln in err), err
    if sc is None:
        assert rc == 2, (rc, err)
    else:
        assert rc in (0, 1), (rc, err)
    if rc != 0:
        errors = [ln for ln in err if ln.startswith("error:")]
        assert len(errors) == 1 and (rc == 1 or len(err) == 1), err


FUZZ = settings(max_examples=20, deadline=30_000,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


@FUZZ
@given(text=scenario_texts())
def test_fuzzed_scenario_files(tmp_path, capsys, text):
    path = tmp_path / "fuzz.toml"
    path.write_bytes(text)
    _check_cli(["run", str(path), "--quiet", "--no-figures", "--out", str(tmp_path / "o")],
               lambda: load_scenario(str(path)), capsys)


@FUZZ
@given(items=st.lists(set_items, min_size=1, max_size=3))
def test_fuzzed_set_overrides(tmp_path, capsys, items):
    base = tmp_path / "base.toml"
    base.write_text('controller.name = "di-pd"\ntrajectory.radius_m = 2.0\n'
                    "trajectory.centre_east_m = 2.0\ntrajectory.cruise_speed_m_s = 0.8\n")
    argv = ["run", str(base), "--quiet", "--no-figures", "--out", str(tmp_path / "o")]
    for it in items:
        argv += ["--set", it]
    _check_cli(argv, lambda: load_scenario(str(base), items), capsys)


@pytest.mark.slow
@settings(max_examples=300, deadline=60_000,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(text=scenario_texts(), items=st.lists(set_items, max_size=2))
def test_fuzzed_files_and_overrides_long(tmp_path, capsys, text, items):
    path = tmp_path / "fuzz.toml"
    path.write_bytes(text)
    argv = ["run", str(path), "--quiet", "--no-figures", "--out", str(tmp_path / "o")]
    for it in items:
        argv += ["--set", it]
    _check_cli(argv, lambda: load_scenario(str(path), items), capsys)


# ----- specific cases the issue names --------------------------------------------------------
def _load(**sets):
    return load_scenario("paper", [f"{k}={v}" for k, v in sets.items()])


@pytest.mark.parametrize("value", ["0", "-0.5"])
def test_damping_ratio_that_makes_a_non_hurwitz_is_rejected(value):
    with pytest.raises(ScenarioError, match=r"controller\.damping_ratio.*greater than 0"):
        _load(**{"controller.damping_ratio": value})


@pytest.mark.parametrize("value,needle", [("2.5", "fractional part"), ('"two"', "integer"),
                                          ("0", "greater than or equal to 1")])
def test_substeps_must_be_a_positive_integer(value, needle):
    # the plant step is controller_period / substeps, so an integer keeps the period a multiple
    with pytest.raises(ScenarioError, match=rf"simulation\.substeps.*{needle}"):
        _load(**{"simulation.substeps": value})


@pytest.mark.parametrize("key,value,needle", [
    ("controller.adaptation.law", '"leaky"', "controller.adaptation.law"),
    ("controller.adaptation.sigma", "-1", "controller.adaptation.sigma"),
    ("controller.adaptation.projection_radius", "0", "projection_radius"),
    ("controller.adaptation.projection_radius", "inf", "projection_radius"),
    ("controller.adaptation.smooth_dead_zone_delta", "1.0", "smooth_dead_zone_delta"),
    ("controller.adaptation.robust_base", '"l1"', "robust_base"),
    ("controller.adaptation.freeze_when_saturated", '"maybe"', "freeze_when_saturated"),
    ("controller.adaptation.tau", "1", "unknown key 'controller.adaptation.tau'"),
    ("trajectory.cruise_speed_m_s", "1e-9", "controller samples"),
])
def test_adaptation_and_run_length_errors_name_the_key(key, value, needle):
    robust = {"controller.adaptation.law": '"robust"'} if key.startswith(
        "controller.adaptation.") and key != "controller.adaptation.law" else {}
    with pytest.raises(ScenarioError, match=needle.replace(".", r"\.")):
        _load(**robust, **{key: value})


@pytest.mark.parametrize("law,key", [("paper", "sigma"), ("paper", "robust_base"),
                                     ("sigma", "projection_radius"), ("emod", "sigma"),
                                     ("projection", "kappa")])
def test_an_option_the_law_does_not_take_is_one_error_line(law, key):
    with pytest.raises(ScenarioError, match=rf"controller\.adaptation: {key} does not apply to "
                                            rf"law '{law}' \(its options: "):
        _load(**{"controller.adaptation.law": f'"{law}"', f"controller.adaptation.{key}": "1"
                 if key != "robust_base" else '"sigma"'})


@pytest.mark.parametrize("law,cls", [("paper", PaperLaw), ("sigma", SigmaModLaw),
                                     ("emod", EModLaw), ("projection", ProjectionLaw),
                                     ("robust", RobustLaw)])
def test_make_law_dispatches_with_the_scenario_parameters(law, cls):
    given = {"sigma": "0.2", "projection_radius": "3.0", "freeze_when_saturated": "true"}
    own = LAW_OPTIONS[law][1]  # an option the law does not take is an error (test above)
    sc = _load(**{"controller.adaptation.law": f'"{law}"'},
               **{f"controller.adaptation.{k}": v for k, v in given.items() if k in own})
    _, _, gs, _ = _base_parts(sc)
    obj = make_law(sc, "speed", gs)
    assert type(obj) is cls
    if cls is not PaperLaw:
        assert obj.freeze_when_saturated
    if cls in (SigmaModLaw, RobustLaw):
        assert obj.sigma == 0.2
    if cls in (ProjectionLaw, RobustLaw):
        assert obj.projection_radius == 3.0


def test_paper_file_keeps_the_paper_law_new_scenarios_get_the_robust_one():
    assert load_scenario("paper").controller.adaptation.law == "paper"
    a = scenario_from_dict({}).controller.adaptation
    assert a.law == "robust" and a.robust_base == "sigma"
    assert a.freeze_when_saturated and a.smooth_dead_zone_delta == 0.5


@pytest.mark.parametrize("text", ["a = " + "[" * 3000 + "]" * 3000,
                                  "a = " + "{b=" * 800 + "1" + "}" * 800])
def test_deeply_nested_files_are_one_line_errors(tmp_path, capsys, text):
    p = tmp_path / "deep.toml"
    p.write_text(text)
    assert main(["run", str(p), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and "nested too deeply" in err[0]
