"""The Gymnasium environment ``auvtrack/Tracking-v0``."""

import importlib
import math
import runpy
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import auvtrack.envs  # noqa: E402,F401 - registers the environment
from auvtrack.envs import ENV_ID, TrackingEnv  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def _example():
    return runpy.run_path(str(REPO / "examples/gym_policies.py"), run_name="gym_policies")


@pytest.mark.parametrize("mode", ["direct", "residual"])
def test_check_env_passes_without_warnings(mode):
    from gymnasium.utils.env_checker import check_env

    # through make, so that the checker finds the spec and tries the other render modes
    env = gymnasium.make(ENV_ID, scenario="paper", action_mode=mode,
                         render_mode="rgb_array").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any checker warning fails the test
        check_env(env)


def _rollout(env, seed, steps, action_seed=0):
    rng = np.random.default_rng(action_seed)
    obs, _ = env.reset(seed=seed)
    out_obs, rewards = [obs], []
    for _ in range(steps):
        obs, r, term, trunc, _ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out_obs.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out_obs), np.array(rewards)


def test_reset_seed_reproduces_the_run_bit_for_bit():
    a = gymnasium.make(ENV_ID, scenario="paper")
    b = gymnasium.make(ENV_ID, scenario="paper")
    o1, r1 = _rollout(a, 5, 120)
    _rollout(a, 9, 30)  # another episode in between changes nothing
    o2, r2 = _rollout(a, 5, 120)
    o3, r3 = _rollout(b, 5, 120)
    assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
    assert np.array_equal(o1, o3) and np.array_equal(r1, r3)
    o4, _ = _rollout(a, 6, 120)  # another seed: other waves and sensor noise
    assert not np.array_equal(o1, o4)


@pytest.mark.parametrize("scenario, steps", [("paper", 200), ("paper-faults", 420)])
def test_plant_matches_the_reference_loop(scenario, steps):
    """The env's plant against loop.simulate (the NumPy plant) playing the same commands."""
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation import scenario as S
    from auvtrack.simulation.loop import OpenLoop, simulate

    sc = load_scenario(scenario)
    env = TrackingEnv(scenario, actuator_penalty=0.0, reward_clip=1e12)
    shaft, rudder = 0.5, -0.4  # a steady starboard turn; the faults act from 10 s on
    seed = 3
    obs0, _ = env.reset(seed=seed)
    states, obs, rewards = [env.state], [obs0], []
    for _ in range(steps):
        o, r, term, trunc, _ = env.step(np.array([shaft, rudder], dtype=np.float32))
        states.append(env.state)
        obs.append(o)
        rewards.append(r)
        assert not term
    streams = S.rngs(seed)
    period = sc.simulation.controller_period_s
    plant = S.make_plant(sc, streams["current"], streams["waves"], S.duration_of(sc),
                         S.faults_of(sc))
    cmd = (float(np.float32(shaft)) * env.max_shaft_speed, float(np.float32(rudder)) * env.rudder_limit)
    res = simulate(plant, OpenLoop(lambda t: cmd), S.initial_state(sc), steps * period, period,
                   sc.simulation.substeps, S.sensors_of(sc),
                   np.random.default_rng(streams["sensors"].bit_generator.seed_seq),
                   hooks=S.fault_hooks(sc, streams))
    x_ref = res.data[:, :8]
    np.testing.assert_allclose(np.array(states), x_ref, rtol=0, atol=1e-8)
    obs = np.array(obs)
    for j, label in ((3, "meas_u"), (4, "meas_v"), (5, "meas_r")):  # scaled by obs_scale
        np.testing.assert_allclose(obs[:, j], (res[label] / env.obs_scale[j]).astype(np.float32),
                                   rtol=1e-6, atol=1e-6)
    traj = S.trajectory_of(sc)
    e2 = [(res["x_n"][k] - traj.position(res.time[k])[0]) ** 2
          + (res["y_e"][k] - traj.position(res.time[k])[1]) ** 2 for k in range(1, steps + 1)]
    np.testing.assert_allclose(-np.array(rewards), e2, rtol=1e-7, atol=1e-9)
    if scenario == "paper-faults":  # the jam holds the rudder at 0 deg from 10 to 12 s
        k = int(round(11.9 / period))
        assert abs(states[k][7]) < math.radians(1.0) < abs(states[int(round(9.9 / period))][7])


def test_reward_penalises_the_action_as_documented():
    env = TrackingEnv("paper", error_scale_m=0.5, actuator_penalty=0.5)
    env.reset(seed=1)
    _, r, _, _, info = env.step(np.array([0.6, -0.8], dtype=np.float32))
    a0, a1 = float(np.float32(0.6)), float(np.float32(-0.8))
    e = info["position_error_m"]
    assert r == pytest.approx(-((e / 0.5) ** 2 + 0.5 * (a0 ** 2 + a1 ** 2)))


def test_reward_is_clipped_and_an_early_end_charges_the_clip_for_the_steps_left():
    # full port rudder from the start: the vehicle leaves the starboard circle; a 1.5 m bound
    env = TrackingEnv("paper", overrides=["simulation.divergence_bound_m=1.5"],
                      error_scale_m=0.25, reward_clip=9.0, actuator_penalty=0.0)
    env.reset(seed=1)
    clipped = False
    for k in range(1, env.n_steps + 1):
        _, r, term, trunc, info = env.step(np.array([1.0, 1.0], dtype=np.float32))
        e = info["position_error_m"]
        if term:
            assert info["status"] == "diverged" and e > 1.5
            assert r == pytest.approx(-9.0 - 9.0 * (env.n_steps - k))  # (e / 0.25)^2 > 9
            break
        assert r == pytest.approx(-min((e / 0.25) ** 2, 9.0))
        clipped |= (e / 0.25) ** 2 > 9.0
    assert term and clipped and not trunc


def test_scenario_file_and_module_syntax(tmp_path):
    src = (REPO / "src/auvtrack/scenarios/paper.toml").read_text()
    path = tmp_path / "short.toml"
    path.write_text(src.replace('name = "paper"', 'name = "short"'))
    env = gymnasium.make("auvtrack.envs:auvtrack/Tracking-v0", scenario=str(path),
                         overrides=["trajectory.radius_m=8"])
    obs, info = env.reset(seed=2)
    assert env.unwrapped.trajectory.path.radius == 8.0 and obs.shape == (12,)
    with pytest.raises(ValueError, match="actuator_penalty"):
        TrackingEnv("paper", actuator_penalty=-1.0)
    with pytest.raises(ValueError, match="error_scale_m must be a finite number > 0, got 0"):
        TrackingEnv("paper", error_scale_m=0)
    with pytest.raises(ValueError, match="action_mode must be one of"):
        TrackingEnv("paper", action_mode="steer")
    with pytest.raises(ValueError, match="residual_scale must be two numbers"):
        TrackingEnv("paper", residual_scale=(1.0,))


def test_episode_is_one_run_of_the_scenario():
    env = TrackingEnv("paper")
    obs, _ = env.reset(seed=1)
    n = 0
    done = False
    pd_policy = _example()["pd_policy"]

    while not done:  # the policy reads physical values: the observation times its scales
        obs, _, term, trunc, info = env.step(pd_policy(obs * env.obs_scale, 1.4 / 2.6))
        n += 1
        done = term or trunc
    assert trunc and not term and info["status"] == "ok"
    assert n == env.n_steps == round(env.duration / env.period)


def test_example_prints_returns_and_pd_beats_random(capsys):
    assert _example()["main"](["--episodes", "1", "--max-steps", "150"]) == 0
    out = capsys.readouterr().out
    ret = {ln.split(":")[0]: float(ln.split("mean return ")[1].split()[0])
           for ln in out.splitlines()}
    assert set(ret) == {"random policy", "PD policy"}
    assert ret["PD policy"] > ret["random policy"]


def test_missing_gymnasium_is_one_error_line(monkeypatch, capsys):
    for name in [m for m in sys.modules if m == "auvtrack.envs" or m.startswith("auvtrack.envs.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "gymnasium", None)
    from auvtrack._optional import MissingExtraError

    with pytest.raises(MissingExtraError, match=r'pip install "auvtrack\[gym\]"'):
        importlib.import_module("auvtrack.envs")
    assert _example()["main"]([]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "auvtrack[gym]" in err[0]
