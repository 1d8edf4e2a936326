"""The native vector environment, the residual mode and the rendering of ``auvtrack/Tracking-v0``."""

import math

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import auvtrack.envs  # noqa: E402,F401 - registers the environment
from auvtrack.envs import ENV_ID, TrackingEnv, TrackingVectorEnv  # noqa: E402
from auvtrack.envs.batch import OBS_RESIDUAL, Batch  # noqa: E402


def _native(n, **kw):
    return gymnasium.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **kw)


def _sync(n, **kw):
    return gymnasium.make_vec(ENV_ID, num_envs=n, vectorization_mode="sync", **kw)


def _same(a, b):
    """Equal bit for bit (float arrays by their bytes, so -0.0 != 0.0 and NaN == NaN)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "f":
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return a.shape == b.shape and bool(np.all(a == b))


@pytest.mark.parametrize("mode", ["direct", "residual"])
def test_native_equals_n_single_environments_bit_for_bit(mode):
    """Gymnasium's SyncVectorEnv of N TrackingEnv is the reference: observations, rewards,
    flags and infos equal through autoresets (NEXT_STEP), seeded by seed + i, then by each
    sub-environment's own generator, and through a partial reset."""
    n, steps = 3, 130
    kw = {"scenario": "paper-faults", "action_mode": mode, "max_episode_steps": 50}
    native, sync = _native(n, **kw), _sync(n, **kw)
    assert native.metadata["autoreset_mode"] == sync.metadata["autoreset_mode"] == \
        gymnasium.vector.AutoresetMode.NEXT_STEP
    o1, i1 = native.reset(seed=7)
    o2, i2 = sync.reset(seed=7)
    assert _same(o1, o2) and i1.keys() == i2.keys()
    assert all(_same(i1[k], i2[k]) for k in i2)
    rng = np.random.default_rng(3)
    ends = 0
    for t in range(steps):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        r1, r2 = native.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            assert _same(x, y), t
        assert r1[4].keys() == r2[4].keys() and all(_same(r1[4][k], r2[4][k]) for k in r2[4])
        ends += int(np.sum(r1[3]))
        if t == 70:  # a partial reset with a seed list
            mask = np.array([True, False, True])
            p1 = native.reset(seed=[40, None, 41], options={"reset_mask": mask.copy()})
            p2 = sync.reset(seed=[40, None, 41], options={"reset_mask": mask.copy()})
            assert _same(p1[0], p2[0])
            assert p1[1]["run_seed"][[0, 2]].tolist() == [40, 41]
    assert ends >= 2 * n  # the autoresets were exercised
    seeds = r1[4]["run_seed"]
    assert len(set(seeds.tolist())) == n and not set(seeds.tolist()) & {7, 8, 9, 40, 41}


def test_parallel_and_serial_loops_give_the_same_numbers():
    from auvtrack.scenarios.config import load_scenario

    sc = load_scenario("paper")
    out = {}
    for par in (False, True, None):
        b = Batch(sc, 9, parallel=par)
        b.reset(list(range(100, 109)))
        rng = np.random.default_rng(0)
        rows = []
        for _ in range(40):
            obs, r, _, _ = b.step(rng.uniform(-1, 1, (9, 2)))
            rows.append((obs.copy(), r.copy()))
        out[par] = rows
    for par in (True, None):
        assert all(_same(a[0], b[0]) and _same(a[1], b[1])
                   for a, b in zip(out[False], out[par], strict=True))


def test_vector_env_contract():
    """What Gymnasium's vector API asks: batched spaces that contain what is returned, arrays
    not reused between calls, infos with their masks, the vector wrappers working on it."""
    envs = _native(4, scenario="paper")
    assert isinstance(envs.unwrapped, TrackingVectorEnv) and envs.num_envs == 4
    assert envs.observation_space.shape == (4, 12) and envs.action_space.shape == (4, 2)
    assert envs.single_observation_space == TrackingEnv("paper").observation_space
    obs, infos = envs.reset(seed=0)
    assert envs.observation_space.contains(obs)
    envs.action_space.seed(0)
    o1, r1, *_ = envs.step(envs.action_space.sample())
    o2, r2, *_, infos = envs.step(envs.action_space.sample())
    assert envs.observation_space.contains(o2) and o1 is not o2 and not np.shares_memory(o1, o2)
    assert not np.shares_memory(r1, r2)
    assert set(infos) == {"time_s", "_time_s", "position_error_m", "_position_error_m",
                          "run_seed", "_run_seed", "status", "_status"}
    assert np.allclose(infos["time_s"], 2 * 0.05) and infos["_status"].all()
    wrapped = gymnasium.wrappers.vector.RecordEpisodeStatistics(
        gymnasium.wrappers.vector.NormalizeObservation(_native(2, scenario="paper",
                                                               max_episode_steps=5)))
    wrapped.reset(seed=1)
    for _ in range(5):
        *_, info = wrapped.step(np.zeros((2, 2), np.float32))
    assert info["_episode"].all() and np.all(info["episode"]["l"] == 5)
    with pytest.raises(ValueError, match="seed as a list must have num_envs=4 entries, got 2"):
        envs.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="num_envs must be an integer >= 1, got 0"):
        TrackingVectorEnv(0)


def test_residual_zero_action_is_di_pd_bit_for_bit():
    """The residual mode with v_ad = 0 flies the scenario's DI + PD: the same states as the
    compiled closed loop of ``auvtrack run --controller di-pd``, the controller's inputs in the
    observation, and the return of its position errors."""
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation import scenario as S

    sc = load_scenario("learning", ["trajectory.laps=1"])
    seed = 101
    streams = S.rngs(seed)
    plant = S.make_plant(sc, streams["current"], streams["waves"], S.duration_of(sc),
                         S.faults_of(sc), changed=True)
    res, _ = S.evaluate_controller(sc, S.make_controller(sc, "di-pd"), seed, streams, plant)
    env = TrackingEnv("learning", ["trajectory.laps=1"], action_mode="residual",
                      actuator_penalty=0.0)
    obs, _ = env.reset(seed=seed)
    all_obs, total, done = [obs], 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(np.zeros(2, np.float32))
        all_obs.append(obs)
        total += r
        done = term or trunc
    mine = env.result()
    assert trunc and mine.status == res.status == "ok" and len(mine.time) == len(res.time)
    for label in ("x_n", "y_e", "psi", "u", "v", "r", "shaft_speed", "rudder_angle", "meas_psi"):
        assert _same(mine[label], res[label]), label
    for label in ("shaft_speed_cmd", "rudder_angle_cmd", "e_s", "vbar_psi"):
        assert _same(mine[label][:-1], res[label][:-1]), label  # the last row repeats
    all_obs = np.array(all_obs)
    for name in ("e_s", "ed_s", "vbar_s", "e_psi", "vbar_psi", "e_cross"):
        j = getattr(OBS_RESIDUAL, name)
        want = np.clip(res[name] / env.obs_scale[j], -10, 10).astype(np.float32)
        assert _same(all_obs[:, j], want), name
    traj = S.trajectory_of(sc)
    ref = traj.sample(res.time)
    e = np.hypot(res["x_n"] - ref[:, 0], res["y_e"] - ref[:, 1])[1:]
    assert total == pytest.approx(-np.sum(np.minimum(e ** 2, 25.0)), rel=1e-12)


def test_residual_action_is_the_compensation_in_both_channels():
    """A constant action adds v_ad = a * residual_scale to the channel accelerations (the
    DI outputs vad_s, vad_psi: v = v_base + v_ad, v_bar = v_base saturated) and changes the
    run."""
    runs = {}
    for a in ((0.4, -0.2), (0.0, 0.0)):
        env = TrackingEnv("paper", action_mode="residual", residual_scale=(0.5, 1.5))
        env.reset(seed=2)
        for _ in range(20):
            env.step(np.array(a, np.float32))
        runs[a] = env.result()
    res = runs[(0.4, -0.2)]
    assert np.all(res["vad_s"][:-1] == float(np.float32(0.4)) * 0.5)
    assert np.all(res["vad_psi"][:-1] == float(np.float32(-0.2)) * 1.5)
    free = np.abs(res["vbar_s"][:-1]) < 1.0  # the speed channel's v_bar below its limit
    assert free.any()
    assert np.allclose((res["v_s"] - res["vbar_s"])[:-1][free], res["vad_s"][:-1][free])
    assert not np.array_equal(res["x_n"], runs[(0.0, 0.0)]["x_n"])


def test_rendering_frames_and_modes():
    env = gymnasium.make(ENV_ID, scenario="paper", render_mode="rgb_array")  # make_vec_env's way
    env.reset(seed=1)
    for _ in range(40):
        env.step(np.array([0.6, -0.3], np.float32))
    frame = env.render()
    assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10  # path, vehicle, axes drawn
    with pytest.raises(ValueError, match="render_mode must be None or one of"):
        TrackingEnv("paper", render_mode="human")
    with pytest.warns(UserWarning, match="without a render_mode"):
        assert TrackingEnv("paper").render() is None
    frames = _native(2, scenario="paper", render_mode="rgb_array").unwrapped
    frames.reset(seed=0)
    got = frames.render()
    assert len(got) == 2 and got[0].shape == (480, 480, 3)


def test_same_seed_same_episode_other_seed_other_waves():
    envs = _native(2, scenario="paper")
    a = [envs.reset(seed=[5, 5])[0]]
    for _ in range(60):
        a.append(envs.step(np.full((2, 2), 0.3, np.float32))[0])
    a = np.array(a)
    assert _same(a[:, 0], a[:, 1])  # two sub-environments of the same seed
    envs.reset(seed=[5, 6])
    b = [envs.step(np.full((2, 2), 0.3, np.float32))[0] for _ in range(60)]
    assert not np.array_equal(np.array(b)[:, 1], a[1:, 1])
    assert math.isfinite(float(np.sum(a)))


LOS_ONE_LANE = ["trajectory.lanes=1", "trajectory.time_limit_factor=1", "simulation.settle_s=0"]


@pytest.mark.parametrize(("current", "status", "flag"), [
    (["current.direction_from_deg=180", "current.speed_m_s=0.6"], "ok", "terminated"),
    (["current.direction_from_deg=0", "current.speed_m_s=0.6"], "incomplete", "truncated"),
])
def test_path_following_episode_ends_where_auvtrack_run_ends(current, status, flag):
    """LOS guidance: the episode ends as ``auvtrack run``'s closed loop ends the run, at the
    path's end (terminated, status ok) before the time limit, or at the time limit when the
    path's end was not reached (truncated, status incomplete, the same message), with the
    same states bit for bit; the native vector environment the same."""
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation import scenario as S

    ov = LOS_ONE_LANE + current  # a following current (ends early), an opposing one (late)
    sc = load_scenario("survey-los", ov)
    seed = 5
    streams = S.rngs(seed)
    plant = S.make_plant(sc, streams["current"], streams["waves"], S.run_duration(sc),
                         S.faults_of(sc), changed=True)
    res, _ = S.evaluate_controller(sc, S.make_controller(sc, "di-pd"), seed, streams, plant)
    assert res.status == status
    env = TrackingEnv("survey-los", ov, action_mode="residual")
    envs = _native(2, scenario="survey-los", overrides=ov, action_mode="residual")
    env.reset(seed=seed)
    envs.reset(seed=[seed, seed])
    steps, done = 0, False
    while not done:
        _, r, term, trunc, info = env.step(np.zeros(2, np.float32))
        _, rv, tv, uv, iv = envs.step(np.zeros((2, 2), np.float32))
        assert rv.tolist() == [r, r] and tv.tolist() == [term, term] == [done or term] * 2
        assert uv.tolist() == [trunc, trunc] and iv["status"].tolist() == [info["status"]] * 2
        steps += 1
        done = term or trunc
    assert {"terminated": term, "truncated": trunc}[flag] and not (term and trunc)
    assert info["status"] == status
    mine = env.result()
    assert mine.status == status and mine.message == res.message
    assert len(mine.time) == len(res.time) == steps + 1
    if status == "ok":
        assert steps < env.n_steps  # before the time limit: not at the planned time
    for label in ("x_n", "y_e", "psi", "u", "v", "r", "shaft_speed", "rudder_angle"):
        assert _same(mine[label], res[label]), label


def test_the_loops_computation_delay_is_refused_in_one_line():
    with pytest.raises(ValueError, match=r"^scenario 'paper': controller.loop.computation_delay "
                                         r"is not available in the environment"):
        TrackingEnv("paper", ["controller.loop.computation_delay=true"])
