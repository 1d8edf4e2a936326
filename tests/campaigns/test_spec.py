"""Campaign files: validation messages, sampling laws and seeding."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvtrack.campaigns.spec import (
    CampaignError,
    campaign_from_dict,
    load_campaign,
    plan_run,
)
from auvtrack.cli import main

BASE = {"scenario": "paper", "controllers": ["di-pd"], "runs": 4, "seed": 1}


def spec_of(**kw):
    return campaign_from_dict({**BASE, **kw}, "t.toml")


@pytest.mark.parametrize("change, needles", [
    ({"runs": 0}, ["runs=0", "greater than or equal to 1"]),
    ({"seed": -3}, ["seed=-3"]),
    ({"controllers": ["di-pd", "lqr"]}, ["controllers", "'lqr'", "di-pd, di-pd-i, di-pd-lssvm-frozen"]),
    ({"parameters": {"current.speed_m_s": {"dist": "gamma", "k": 1}}},
     ["parameters.current.speed_m_s", "gamma", "uniform"]),
    ({"parameters": {"current.speed_m_s": {"dist": "uniform", "low": 1.0, "high": 0.5}}},
     ["parameters.current.speed_m_s", "low=1.0", "high=0.5"]),
    ({"parameters": {"current.sped_m_s": {"dist": "fixed", "value": 1}}},
     ["current.sped_m_s", "not a scenario field", "speed_m_s"]),
    ({"parameters": {"current.speed_m_s": {"dist": "normal", "mean": 0.1, "std": -1}}},
     ["std=-1", "greater than or equal to 0"]),
    ({"bogus": 1}, ["unknown key 'bogus'"]),
    ({"scenario": "nowhere.toml"}, ["scenario='nowhere.toml'", "neither a shipped scenario"]),
])
def test_validation_names_key_and_value(change, needles):
    with pytest.raises(CampaignError) as exc:
        spec_of(**change)
    msg = str(exc.value)
    assert "\n" not in msg
    for n in needles:
        assert n in msg, msg


def test_missing_key_named():
    d = dict(BASE)
    del d["runs"]
    with pytest.raises(CampaignError, match="missing key 'runs'"):
        campaign_from_dict(d, "t.toml")


def test_bare_dotted_toml_keys_equal_quoted(tmp_path):
    a = tmp_path / "a.toml"
    b = tmp_path / "b.toml"
    head = 'scenario = "paper"\ncontrollers = ["di-pd"]\nruns = 3\nseed = 2\n[parameters]\n'
    a.write_text(head + 'current.speed_m_s = {dist = "uniform", low = 0.0, high = 0.2}\n')
    b.write_text(head + '"current.speed_m_s" = {dist = "uniform", low = 0.0, high = 0.2}\n')
    assert load_campaign(a) == load_campaign(b)
    assert [plan_run(load_campaign(a), k) for k in range(3)] == \
        [plan_run(load_campaign(b), k) for k in range(3)]


def test_relative_scenario_path_resolved_against_campaign_folder(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "my.toml").write_text('name = "mine"\n')
    (tmp_path / "sub" / "c.toml").write_text('scenario = "my.toml"\ncontrollers = ["pid"]\n'
                                             'runs = 1\nseed = 0\n')
    spec = load_campaign(tmp_path / "sub" / "c.toml")
    assert spec.scenario == str((tmp_path / "sub" / "my.toml").resolve())


def test_shipped_example_by_name():
    spec = load_campaign("paper-mc")
    assert spec.runs == 24 and spec.controllers == ["di-pd", "adaptive-lssvm"]
    assert set(spec.varied_parameters) == {"current.speed_m_s", "current.direction_from_deg",
                                           "waves.significant_height_m",
                                           "controller.model_errors.damping"}


def test_run_seeds_come_from_seedsequence_spawn():
    spec = spec_of(runs=5, seed=123)
    for k in range(5):
        child = np.random.SeedSequence(123).spawn(5)[k]
        _, seed_seq = child.spawn(2)
        expect = int(seed_seq.generate_state(1, np.uint64)[0] >> np.uint64(1))
        assert plan_run(spec, k).run_seed == expect
    seeds = {plan_run(spec, k).run_seed for k in range(5)}
    assert len(seeds) == 5


def test_list_and_fixed_and_choice():
    spec = spec_of(runs=7, parameters={
        "environment.depth_m": {"dist": "list", "values": [2.0, 5.0, 9.0]},
        "waves.peak_period_s": {"dist": "fixed", "value": 3.0},
        "current.model": {"dist": "choice", "values": ["constant", "gauss-markov"]}})
    plans = [plan_run(spec, k) for k in range(7)]
    assert [p.parameters["environment.depth_m"] for p in plans] == [2, 5, 9, 2, 5, 9, 2]
    assert all(p.parameters["waves.peak_period_s"] == 3.0 for p in plans)
    assert {p.parameters["current.model"] for p in plans} <= {"constant", "gauss-markov"}
    assert spec.varied_parameters == ["environment.depth_m", "current.model"]


@settings(max_examples=40, deadline=None)
@given(low=st.floats(-10, 10), width=st.floats(0, 10), seed=st.integers(0, 2**40),
       runs=st.integers(1, 30), mean=st.floats(-5, 5), std=st.floats(0, 3))
def test_draws_in_bounds_and_independent_of_order(low, width, seed, runs, mean, std):
    spec = spec_of(runs=runs, seed=seed, parameters={
        "current.speed_m_s": {"dist": "uniform", "low": low, "high": low + width},
        "waves.significant_height_m": {"dist": "normal", "mean": mean, "std": std,
                                       "low": mean - std}})
    forward = [plan_run(spec, k) for k in range(runs)]
    backward = [plan_run(spec, k) for k in reversed(range(runs))][::-1]
    assert forward == backward  # a run's draws depend on k only, not on scheduling
    for p in forward:
        assert low <= p.parameters["current.speed_m_s"] <= low + width
        assert p.parameters["waves.significant_height_m"] >= mean - std


def test_normal_draws_match_moments():
    spec = spec_of(runs=4000, seed=5, parameters={
        "current.speed_m_s": {"dist": "normal", "mean": 0.2, "std": 0.05}})
    x = np.array([plan_run(spec, k).parameters["current.speed_m_s"] for k in range(4000)])
    # 4000 draws: standard error of the mean 0.05/63 = 8e-4, of the std about 6e-4
    assert abs(x.mean() - 0.2) < 4e-3 and abs(x.std() - 0.05) < 4e-3


def test_cli_bad_campaign_file_one_error_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('scenario = "paper"\ncontrollers = ["di-pd"]\nruns = -2\nseed = 0\n')
    rc = main(["campaign", str(bad), "--out", str(tmp_path / "o"), "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "runs=-2" in lines[0]


def test_cli_dask_needs_an_address(tiny_campaign, tmp_path, capsys):
    rc = main(["campaign", str(tiny_campaign()), "--out", str(tmp_path / "o"),
               "--executor", "dask"])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("error:") and "--scheduler" in err
