"""``auvtrack/Tracking-v0`` with a 6-DOF vehicle (``paper-6dof``): the third action, the depth
channel's observations and reward, the end of an episode where ``auvtrack run`` ends the run, and
the native vector environment."""

import math
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from test_vector_env import _native, _same, _sync  # noqa: E402 - the vector tests' helpers

import auvtrack.envs  # noqa: E402,F401 - registers the environment
from auvtrack.envs import ENV_ID, TrackingEnv  # noqa: E402
from auvtrack.envs.batch import (  # noqa: E402
    OBS_DIRECT6,
    OBS_RESIDUAL,
    OBS_RESIDUAL6,
    PLANE_RESIDUAL_RAD,
    Batch,
)

SIX = "paper-6dof"




def _auvtrack_run(name, seed, overrides=()):
    """The evaluation run of ``auvtrack run NAME --controller di-pd --seed SEED``."""
    from auvtrack.scenarios.config import load_scenario
    from auvtrack.simulation import scenario as S

    sc = load_scenario(name, list(overrides))
    streams = S.rngs(seed)
    plant = S.make_plant(sc, streams["current"], streams["waves"], S.run_duration(sc),
                         S.faults_of(sc), changed=True)
    res, _ = S.evaluate_controller(sc, S.make_controller(sc, "di-pd"), seed, streams, plant)
    return sc, res


@pytest.mark.parametrize("mode", ["direct", "residual"])
def test_check_env_passes_without_warnings(mode):
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make(ENV_ID, scenario=SIX, action_mode=mode,
                         render_mode="rgb_array").unwrapped
    assert env.action_space.shape == (3,)
    assert env.observation_space.shape == ((19,) if mode == "direct" else (27,))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)


def test_residual_zero_action_is_di_pd_and_the_depth_autopilot_bit_for_bit():
    """The residual mode with zero compensation in all three channels flies ``auvtrack run``'s
    DI + PD with the depth autopilot: the same states, commands, measurements and outputs of
    both, the inputs of both in the observation, the depth error in the info, and the return
    of the position and depth errors."""
    seed = 101
    sc, res = _auvtrack_run(SIX, seed)
    assert res.status == "ok" and res.engine == "compiled"
    env = TrackingEnv(SIX, action_mode="residual", actuator_penalty=0.0)
    obs, info = env.reset(seed=seed)
    all_obs, infos, total, done = [obs], [info], 0.0, False
    while not done:
        obs, r, term, trunc, info = env.step(np.zeros(3, np.float32))
        all_obs.append(obs)
        infos.append(info)
        total += r
        done = term or trunc
    mine = env.result()
    assert trunc and not term and mine.status == "ok" and len(mine.time) == len(res.time)
    assert mine.labels == res.labels[:len(mine.labels)]  # LOG6, DI's outputs, the autopilot's
    for label in ("x_n", "y_e", "z_d", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
                  "shaft_speed", "rudder_angle", "stern_plane_angle", "meas_z_d", "meas_theta",
                  "meas_psi", "depth_autopilot_depth_ref", "depth_autopilot_pitch_ref"):
        assert _same(mine[label][:-1], res[label][:-1]), label
    for label in ("x_n", "z_d", "theta", "stern_plane_angle"):  # states: the last row too
        assert _same(mine[label], res[label]), label
    for label in ("shaft_speed_cmd", "rudder_angle_cmd", "stern_plane_cmd", "e_s", "vbar_psi"):
        assert _same(mine[label][:-1], res[label][:-1]), label  # the last row repeats
    all_obs = np.array(all_obs)
    plane = env._batch.vehicle.stern_plane_limit
    zc = res["depth_autopilot_depth_cmd"]
    for j, want in ((OBS_RESIDUAL.e_s, res["e_s"]), (OBS_RESIDUAL.vbar_psi, res["vbar_psi"]),
                    (OBS_RESIDUAL6.depth_error, res["meas_z_d"] - zc),
                    (OBS_RESIDUAL6.depth_ref_error,
                     res["meas_z_d"] - res["depth_autopilot_depth_ref"]),
                    (OBS_RESIDUAL6.pitch_ref, res["depth_autopilot_pitch_ref"]),
                    (OBS_RESIDUAL6.theta, res["meas_theta"]), (OBS_RESIDUAL6.q, res["meas_q"]),
                    (OBS_RESIDUAL6.w, res["meas_w"]), (OBS_RESIDUAL6.phi, res["meas_phi"]),
                    (OBS_RESIDUAL6.p, res["meas_p"]),
                    (OBS_RESIDUAL6.plane_cmd_fraction, res["stern_plane_cmd"] / plane)):
        got = all_obs[:-1, j]  # the last sample's command is not flown
        want = np.clip(want[:-1] / env.obs_scale[j], -10, 10).astype(np.float32)
        assert _same(got, want), env.obs_names[j]
    dz = res["z_d"] - zc
    assert _same(np.array([i["depth_error_m"] for i in infos]), dz)
    ref = env._batch.ref
    e = np.hypot(res["x_n"] - ref[:, 0], res["y_e"] - ref[:, 1])[1:]
    want = -np.sum(np.minimum(e ** 2, 25.0) + np.minimum((dz[1:] / 0.25) ** 2, 25.0))
    assert total == pytest.approx(want, rel=1e-12)
    assert np.max(np.abs(dz)) > 0.05  # the depth term is not trivially zero on this run


def test_third_residual_is_added_to_the_autopilots_stern_plane_command():
    """A constant third action adds a * residual_scale[2] [rad] to the depth autopilot's
    stern-plane command (the observation's plane_cmd_fraction: the autopilot's own command at
    that sample) before the stern-plane limit, and changes the dive."""
    scale = 0.08
    env = TrackingEnv(SIX, action_mode="residual", residual_scale=(1.0, 2.0, scale))
    obs = [env.reset(seed=3)[0]]
    steps = 200  # the autopilot saturates the stern plane while the vehicle gathers speed
    for _ in range(steps):
        obs.append(env.step(np.array([0.0, 0.0, -0.5], np.float32))[0])
    res = env.result()
    limit = env._batch.vehicle.stern_plane_limit
    auto = np.array(obs)[:-1, OBS_RESIDUAL6.plane_cmd_fraction].astype(float) * limit
    residual = float(np.float32(-0.5)) * scale
    want = np.clip(auto + residual, -limit, limit)
    np.testing.assert_allclose(res["stern_plane_cmd"][:-1], want, rtol=0, atol=1e-6 * limit)
    assert np.sum(np.abs(auto + residual) < limit) > 100  # the residual in full there
    plain = TrackingEnv(SIX, action_mode="residual")
    plain.reset(seed=3)
    for _ in range(steps):
        plain.step(np.zeros(3, np.float32))
    assert not np.array_equal(plain.result()["z_d"], res["z_d"])
    assert TrackingEnv(SIX, action_mode="residual")._batch.act_scale[2] == PLANE_RESIDUAL_RAD


def _open_loop_reference(sc, seed, cmd, steps):
    """loop.simulate (the Python loop on the compiled 6-DOF plant) playing ``cmd``: the run
    ``auvtrack run`` would make with that command, classified as it classifies runs."""
    from auvtrack.simulation import scenario as S
    from auvtrack.simulation.loop import OpenLoop, simulate

    streams = S.rngs(seed)
    period = sc.simulation.controller_period_s
    plant = S.make_plant(sc, streams["current"], streams["waves"], S.run_duration(sc),
                         S.faults_of(sc), changed=True)
    traj = S.trajectory_of(sc)
    return simulate(plant, OpenLoop(lambda t: cmd), S.initial_state(sc), steps * period, period,
                    sc.simulation.substeps, S.sensors_of(sc),
                    np.random.default_rng(streams["sensors"].bit_generator.seed_seq),
                    sc.simulation.divergence_bound_m, traj.position,
                    hooks=S.fault_hooks(sc, streams))


@pytest.mark.parametrize(("action", "overrides", "status"), [
    ((0.6, -0.3, 0.25), [], "ok"),  # a starboard turn, diving a little
    ((1.0, 0.0, -1.0), ["simulation.divergence_bound_m=100"], "broached"),  # full rise
    ((0.8, 1.0, 0.3), ["simulation.divergence_bound_m=3"], "diverged"),  # port, off the circle
])
def test_direct_mode_flies_the_loops_plant_and_ends_where_auvtrack_run_ends(action, overrides,
                                                                             status):
    """Direct mode: the three commands (fractions of the shaft speed, rudder and stern-plane
    limits) drive the 6-DOF plant as the reference loop's open loop does, bit for bit, and the
    episode ends (terminated, charged the largest error cost of each step left out) at the
    sample and with the status and message of ``auvtrack run``'s classification."""
    from auvtrack.scenarios.config import load_scenario

    sc = load_scenario(SIX, overrides)
    seed = 4
    env = TrackingEnv(SIX, overrides, actuator_penalty=0.0, reward_clip=9.0)
    a = np.array(action, np.float32)
    lim = (env.max_shaft_speed, env.rudder_limit, env._batch.vehicle.stern_plane_limit)
    cmd = tuple(float(v) * s for v, s in zip(a, lim, strict=True))
    steps = 300
    ref = _open_loop_reference(sc, seed, cmd, steps)
    assert ref.status == status
    env.reset(seed=seed)
    for k in range(1, steps + 1):
        _, r, term, trunc, info = env.step(a)
        e, dz = info["position_error_m"], info["depth_error_m"]
        cost = min(e ** 2, 9.0) + min((dz / 0.25) ** 2, 9.0)
        if term:
            assert r == pytest.approx(-cost - 2 * 9.0 * (env.n_steps - k), rel=1e-12)
            break
        assert r == pytest.approx(-cost, rel=1e-12) and not trunc
    assert info["status"] == status and term == (status != "ok")
    mine = env.result()
    assert mine.status == ref.status and mine.message == ref.message
    assert len(mine.time) == len(ref.time)
    rows = slice(None) if term else slice(None, -1)  # a running episode's last row is to come
    for label in ("x_n", "y_e", "z_d", "phi", "theta", "psi", "u", "w", "q", "stern_plane_angle",
                  "meas_z_d", "meas_theta", "stern_plane_cmd"):
        assert _same(mine[label][rows], ref[label][rows]), label
    if status == "broached":
        assert mine["z_d"][-1] < 0.1 < mine["z_d"][-2]


@pytest.mark.parametrize("mode", ["direct", "residual"])
def test_native_equals_n_single_environments_bit_for_bit(mode):
    """SyncVectorEnv of N TrackingEnv on the 6-DOF scenario is the reference: observations,
    rewards, flags and infos (depth error included) equal through autoresets and a partial
    reset."""
    n, steps = 3, 110
    kw = {"scenario": SIX, "action_mode": mode, "max_episode_steps": 40}
    native, sync = _native(n, **kw), _sync(n, **kw)
    o1, i1 = native.reset(seed=7)
    o2, i2 = sync.reset(seed=7)
    assert o1.shape == (n, 19 if mode == "direct" else 27)
    assert _same(o1, o2) and i1.keys() == i2.keys() and "depth_error_m" in i1
    rng = np.random.default_rng(3)
    ends = 0
    for t in range(steps):
        a = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
        if mode == "residual":
            a *= 0.3
        r1, r2 = native.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            assert _same(x, y), t
        assert r1[4].keys() == r2[4].keys() and all(_same(r1[4][k], r2[4][k]) for k in r2[4])
        ends += int(np.sum(r1[3]))
        if t == 60:
            mask = np.array([False, True, True])
            p1 = native.reset(seed=[None, 50, 51], options={"reset_mask": mask.copy()})
            p2 = sync.reset(seed=[None, 50, 51], options={"reset_mask": mask.copy()})
            assert _same(p1[0], p2[0]) and p1[1]["run_seed"][[1, 2]].tolist() == [50, 51]
    assert ends >= 2 * n


def test_vector_env_contract():
    """Gymnasium's vector API with a 6-DOF scenario: batched spaces of three actions that
    contain what is returned, the depth error among the infos with its mask, the vector
    wrappers working on it."""
    envs = _native(4, scenario=SIX, action_mode="residual")
    assert envs.observation_space.shape == (4, 27) and envs.action_space.shape == (4, 3)
    assert envs.single_observation_space == TrackingEnv(SIX, action_mode="residual") \
        .observation_space
    obs, infos = envs.reset(seed=0)
    assert envs.observation_space.contains(obs)
    envs.action_space.seed(0)
    o1, r1, *_ = envs.step(envs.action_space.sample())
    o2, r2, *_, infos = envs.step(envs.action_space.sample())
    assert envs.observation_space.contains(o2) and not np.shares_memory(o1, o2)
    assert set(infos) == {"time_s", "_time_s", "position_error_m", "_position_error_m",
                          "run_seed", "_run_seed", "status", "_status", "depth_error_m",
                          "_depth_error_m"}
    assert infos["depth_error_m"].shape == (4,) and infos["_depth_error_m"].all()
    wrapped = gymnasium.wrappers.vector.RecordEpisodeStatistics(
        gymnasium.wrappers.vector.NormalizeObservation(_native(2, scenario=SIX,
                                                               max_episode_steps=5)))
    wrapped.reset(seed=1)
    for _ in range(5):
        *_, info = wrapped.step(np.zeros((2, 3), np.float32))
    assert info["_episode"].all() and np.all(info["episode"]["l"] == 5)


def test_parallel_and_serial_loops_give_the_same_numbers():
    from auvtrack.scenarios.config import load_scenario

    sc = load_scenario(SIX)
    out = {}
    for par in (False, True):
        b = Batch(sc, 9, mode="residual", parallel=par)
        b.reset(list(range(100, 109)))
        rng = np.random.default_rng(0)
        rows = []
        for _ in range(40):
            obs, r, _, _ = b.step(0.3 * rng.uniform(-1, 1, (9, 3)))
            rows.append((obs.copy(), r.copy(), b.depth_err.copy()))
        out[par] = rows
    assert all(_same(x, y) for a, b in zip(out[False], out[True], strict=True)
               for x, y in zip(a, b, strict=True))
    first = out[False][0][0]
    assert not _same(first[0], first[1])  # sub-environments of other seeds differ


def test_observation_is_the_measurement_over_its_scale():
    env = TrackingEnv(SIX)
    obs = [env.reset(seed=2)[0]]
    for _ in range(80):
        obs.append(env.step(np.array([0.7, -0.2, 0.1], np.float32))[0])
    res = env.result()  # rows 0..79 logged (a running episode's last row is to come)
    zc = env._batch.depth_cmd
    limit = env._batch.vehicle.stern_plane_limit
    obs = np.array(obs)[:-1]
    for name, want in (("theta", res["meas_theta"]), ("q", res["meas_q"]),
                       ("w", res["meas_w"]), ("phi", res["meas_phi"]), ("p", res["meas_p"]),
                       ("depth_error", res["meas_z_d"] - zc[:81]),
                       ("stern_plane_fraction", res["meas_stern_plane_angle"] / limit)):
        j = getattr(OBS_DIRECT6, name)
        assert _same(obs[:, j], np.clip(want[:-1] / env.obs_scale[j], -10, 10)
                     .astype(np.float32)), name
    assert np.ptp(obs[:, OBS_DIRECT6.theta]) > 0.1  # the values move
    assert env.obs_names[OBS_DIRECT6.time_fraction] == "time_fraction"
    assert env.observation_space.low[OBS_DIRECT6.time_fraction] == 0.0
    assert env.observation_space.low[OBS_DIRECT6.depth_error] == -10.0


def test_rendering_adds_the_depth_inset():
    env = gymnasium.make(ENV_ID, scenario=SIX, render_mode="rgb_array")
    env.reset(seed=1)
    for _ in range(30):
        env.step(np.array([0.6, -0.3, 0.2], np.float32))
    frame = env.render()
    assert frame.shape == (480, 480, 3) and frame.dtype == np.uint8
    flat = gymnasium.make(ENV_ID, scenario="paper", render_mode="rgb_array")
    flat.reset(seed=1)
    for _ in range(30):
        flat.step(np.array([0.6, -0.3], np.float32))
    # the inset's depth trace (in the plan view's lower left) is drawn only for 6-DOF
    corner = (slice(320, 400), slice(100, 240))
    assert len(np.unique(frame[corner].reshape(-1, 3), axis=0)) > \
        len(np.unique(flat.render()[corner].reshape(-1, 3), axis=0))


def test_bad_options_are_one_line_errors(tmp_path):
    with pytest.raises(ValueError, match=r"^residual_scale: three numbers .* need a 6-DOF "
                                         r"vehicle; scenario 'paper'"):
        TrackingEnv("paper", action_mode="residual", residual_scale=(1.0, 2.0, 0.1))
    with pytest.raises(ValueError, match="depth_error_scale_m must be a finite number > 0"):
        TrackingEnv(SIX, depth_error_scale_m=0.0)
    path = tmp_path / "six-no-autopilot.toml"
    path.write_text('extends = "paper"\nname = "six-no-autopilot"\n[vehicle]\n'
                    'name = "remus100-6dof"\n[environment]\ndepth_m = 5.0\n')
    with pytest.raises(ValueError, match=r"^scenario 'six-no-autopilot': the residual mode adds "
                                         r"its third action to the depth autopilot's"):
        TrackingEnv(str(path), action_mode="residual")
    env = TrackingEnv(str(path))  # direct mode: the agent flies the stern plane itself
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(3, np.float32))
    assert math.isfinite(info["depth_error_m"])
