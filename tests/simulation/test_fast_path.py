"""The compiled fast loop against the reference NumPy loop (issue 5).

Tolerance: every logged signal agrees to 1e-9 times max(1, the signal's largest magnitude),
i.e. to 1e-9 absolute for signals of order one and 1e-9 relative for larger ones (the weight
norms ||W|| ~ 500, summed in another order by BLAS, agree to ~1e-12 relative); every signal
below 10 in magnitude but the shaft signals agrees to 1e-9 absolute (checked separately).

The shaft-speed command and the shaft speed it drives are compared as the thrust they give,
k_T n|n| [N]. The speed inversion n = sign(T) sqrt(|T| / k_T) has an unbounded slope
dn/dT = 1 / (2 k_T |n|) at T = 0 (~360 rad/s per N at n = 9 rad/s), so a rounding-level
1e-9 N difference in thrust (the reference sums its wave strips with BLAS, the fast path in
its own order) is up to ~1e-6 rad/s in n there. ``test_reference_is_itself_that_sensitive``
shows that moving x0 by 1e-15 m changes the reference's own shaft command by as much, so no
reordering of the arithmetic could do better.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from auvtrack.analysis.runs import run_scenario
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation import scenario as S
from auvtrack.simulation.fast import jit_mode, simulate_fast, unsupported_reason
from auvtrack.simulation.loop import OpenLoop, simulate
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.sensors import SensorParams
from auvtrack.vehicles import Remus100Params

SHAFT = ("shaft_speed_cmd", "shaft_speed", "meas_shaft_speed")


def assert_same(ref, fast):
    assert fast.labels == ref.labels and fast.units == ref.units
    assert fast.status == ref.status and fast.message == ref.message
    assert fast.config == ref.config and fast.seed == ref.seed
    np.testing.assert_array_equal(fast.time, ref.time)
    assert fast.data.shape == ref.data.shape
    a, b = ref.data.copy(), fast.data.copy()
    k_t = Remus100Params().thrust_coefficient
    for lab in SHAFT:  # as thrust [N] (see the module docstring)
        j = ref.labels.index(lab)
        a[:, j] = k_t * a[:, j] * np.abs(a[:, j])
        b[:, j] = k_t * b[:, j] * np.abs(b[:, j])
    diff = np.abs(b - a).max(axis=0)
    scale = np.maximum(1.0, np.abs(a).max(axis=0))
    bad = {lab: float(d) for lab, d, s in zip(ref.labels, diff, scale, strict=True) if d > 1e-9 * s}
    assert not bad, f"signals beyond 1e-9 x max(1, |signal|) (shaft signals as thrust): {bad}"
    absolute = {lab: float(d) for lab, d, sc in zip(ref.labels, diff, scale, strict=True)
                if d > 1e-9 and lab not in SHAFT and sc < 10.0}
    assert not absolute, f"signals beyond 1e-9 absolute: {absolute}"


@pytest.fixture(scope="module")
def paper():
    sc = load_scenario("paper")
    st = S.rngs(sc.seed)
    duration = S.duration_of(sc)
    plant = S.make_plant(sc, st["current"], st["waves"], duration)
    _, elements, _, _ = S.collect_and_train(sc, S.rngs(sc.seed))
    return sc, plant, elements, duration


def _args(sc, plant, duration):
    return (plant, None, S.initial_state(sc), duration, sc.simulation.controller_period_s,
            sc.simulation.substeps)


def _run_both(sc, plant, ctrl, duration, sensors=None, seed=3, bound=None):
    args = list(_args(sc, plant, duration))
    args[1] = ctrl
    kw = dict(sensors=sensors or S.sensors_of(sc), divergence_bound_m=bound
              or sc.simulation.divergence_bound_m, reference=S.trajectory_of(sc).position,
              config={"controller": getattr(ctrl, "name", "")}, seed=seed)
    ref = simulate(*args, rng=np.random.default_rng(seed), **kw)
    fast = simulate_fast(*args, rng=np.random.default_rng(seed), **kw)
    return ref, fast


@pytest.mark.parametrize("name", ["adaptive-lssvm", "di-pd", "di-pd-lssvm-frozen", "pid"])
def test_paper_controllers_match_reference(paper, name):
    sc, plant, elements, duration = paper
    ctrl = S.make_controller(sc, name, elements)
    assert unsupported_reason(plant, ctrl) == ""
    ref, fast = _run_both(sc, plant, ctrl, duration)
    assert ref.status == "ok"
    assert_same(ref, fast)
    if name == "adaptive-lssvm":  # the adaptation did act, so the test covers it
        assert fast["adapt_psi"].sum() > 10 and fast["w_norm_psi"][-1] != fast["w_norm_psi"][0]


def test_sensor_noise_and_bias_same_draws(paper):
    sc, plant, elements, duration = paper
    sensors = SensorParams(noise_std={"psi": 0.01, "u": 0.02, "x_n": 0.05, "vel_east": 0.01},
                           bias={"r": 0.001})
    ctrl = S.make_controller(sc, "adaptive-lssvm", elements)
    ref, fast = _run_both(sc, plant, ctrl, duration, sensors=sensors, seed=11)
    assert_same(ref, fast)
    assert np.std(fast["meas_psi"] - fast["psi"]) > 0.005


def test_divergence_stops_at_the_same_sample(paper):
    sc, plant, elements, duration = paper
    ctrl = S.make_controller(sc, "di-pd", elements)
    ref, fast = _run_both(sc, plant, ctrl, duration, bound=0.05)
    assert ref.status == "diverged"
    assert_same(ref, fast)


def test_nonfinite_current_stops_at_the_same_sample(paper):
    from dataclasses import replace

    from auvtrack.environment.current import CurrentRealisation

    sc, plant, elements, duration = paper
    c = plant.current
    speed = np.array(c.speed)
    speed[20:] = np.nan  # from t = 10 s
    bad = replace(plant, current=CurrentRealisation(c.times, speed, c.direction_to_rad))
    ctrl = S.make_controller(sc, "pid")
    ref, fast = _run_both(sc, bad, ctrl, duration)
    assert ref.status == "nonfinite"
    assert_same(ref, fast)


def test_remus100_stock_di_pd_matches_reference():
    sc = load_scenario("remus100-stock")
    out_ref = S.run_scenario(sc, controllers=("di-pd", "pid"), engine="reference")
    out_fast = S.run_scenario(sc, controllers=("di-pd", "pid"), engine="fast")
    for name in ("di-pd", "pid"):
        assert_same(out_ref.results[name], out_fast.results[name])


@pytest.mark.slow
def test_remus100_stock_matches_reference():
    sc = load_scenario("remus100-stock")
    out_ref = S.run_scenario(sc, controllers=("adaptive-lssvm",), engine="reference")
    out_fast = S.run_scenario(sc, controllers=("adaptive-lssvm",), engine="fast")
    assert_same(out_ref.collection, out_fast.collection)
    assert_same(out_ref.results["adaptive-lssvm"], out_fast.results["adaptive-lssvm"])


def test_fast_path_is_deterministic(paper):
    sc, plant, elements, duration = paper
    ctrl = S.make_controller(sc, "adaptive-lssvm", elements)
    _, a = _run_both(sc, plant, ctrl, duration)
    _, b = _run_both(sc, plant, ctrl, duration)
    np.testing.assert_array_equal(a.data, b.data)


def test_reference_is_itself_that_sensitive(paper):
    """Why the shaft channel gets a relative tolerance: 1e-15 m on x0 moves it by ~1e-9."""
    sc, plant, elements, duration = paper
    ctrl = S.make_controller(sc, "adaptive-lssvm", elements)
    x0 = S.initial_state(sc)
    x1 = x0.copy()
    x1[0] += 1e-15
    a = simulate(plant, ctrl, x0, duration, 0.05, 2)
    b = simulate(plant, ctrl, x1, duration, 0.05, 2)
    j = a.labels.index("shaft_speed_cmd")
    assert np.abs(a.data[:, j] - b.data[:, j]).max() > 1e-10


# ----- fallback ----------------------------------------------------------------------------
class _PassHooks:
    def measurement(self, t, y):
        return y

    def command(self, t, cmd, x):
        return np.array([cmd[0], 0.5 * cmd[1]])


def test_unsupported_hooks_fall_back_with_a_notice(paper):
    sc, plant, elements, duration = paper
    ctrl = S.make_controller(sc, "di-pd", elements)
    notes = []
    args = (plant, ctrl, S.initial_state(sc), 5.0)
    ref = simulate(*args, hooks=_PassHooks())
    fast = simulate_fast(*args, hooks=_PassHooks(), notice=notes.append)
    assert len(notes) == 1 and "hooks" in notes[0] and "reference loop" in notes[0]
    np.testing.assert_array_equal(ref.data, fast.data)


def test_unsupported_controllers_fall_back(paper):
    from dataclasses import replace

    sc, plant, elements, duration = paper
    open_loop = OpenLoop(lambda t: (150.0, 0.02))
    assert "OpenLoop" in unsupported_reason(plant, open_loop)
    notes = []
    res = simulate_fast(plant, open_loop, S.initial_state(sc), 2.0, notice=notes.append)
    np.testing.assert_array_equal(
        res.data, simulate(plant, open_loop, S.initial_state(sc), 2.0).data)
    assert notes

    class OtherLaw:  # a user's own law
        def step(self, w, beta, e, ed, w0, ctx):
            return 0.99 * w, 1.0

    ctrl = S.make_controller(sc, "adaptive-lssvm", elements)
    ctrl = replace(ctrl, heading=replace(ctrl.heading, law=OtherLaw()))
    assert "OtherLaw" in unsupported_reason(plant, ctrl)
    notes = []
    a = simulate_fast(plant, ctrl, S.initial_state(sc), 3.0, notice=notes.append)
    b = simulate(plant, ctrl, S.initial_state(sc), 3.0)
    np.testing.assert_array_equal(a.data, b.data)
    assert notes and "OtherLaw" in notes[0]
    from auvtrack.control.robust_laws import RobustLaw

    base = S.make_controller(sc, "adaptive-lssvm", elements)
    ellipsoid = RobustLaw(1.0, 0.02, base.heading.gains, projection_radius=1.0,
                          projection_scale=tuple([1.0] * base.heading.element.weights0.size))
    ctrl = replace(base, heading=replace(base.heading, law=ellipsoid))
    assert "ellipsoidal" in unsupported_reason(plant, ctrl)


def test_run_scenario_engine_validates():
    with pytest.raises(ValueError, match="engine"):
        S.run_scenario(load_scenario("paper"), controllers=("pid",), engine="numba")


def test_runs_without_the_jit_with_a_notice(tmp_path):
    """NUMBA_DISABLE_JIT=1: the kernels run as Python, same result, one notice on stderr."""
    code = (
        "import numpy as np\n"
        "from auvtrack.scenarios.config import load_scenario\n"
        "from auvtrack.simulation import scenario as S\n"
        "from auvtrack.simulation.fast import simulate_fast, jit_mode\n"
        "from auvtrack.simulation.loop import simulate\n"
        "sc = load_scenario('paper'); st = S.rngs(1)\n"
        "p = S.make_plant(sc, st['current'], st['waves'], 2.0)\n"
        "c = S.make_controller(sc, 'di-pd')\n"
        "a = simulate_fast(p, c, S.initial_state(sc), 1.0)\n"
        "b = simulate(p, c, S.initial_state(sc), 1.0)\n"
        "print(jit_mode(), float(np.abs(a.data - b.data).max()))\n"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    mode, diff = out.stdout.split()
    assert mode == "python" and float(diff) <= 1e-9
    notices = [ln for ln in out.stderr.splitlines() if "uncompiled" in ln]
    assert len(notices) == 1


def test_jit_mode_is_reported():
    assert jit_mode() in ("numba", "numba-nocache", "python")


def test_anchored_wave_loads_match_the_reference_kernel(paper):
    """The compiled wave loads against Plant.wave_load at an RK4 step's four stages, with the
    phases rotated from the first stage's anchor, and after a move too large to rotate (libm)."""
    from auvtrack.simulation import fast
    from auvtrack.simulation import fast_kernels as K

    sc, plant, _, _ = paper
    has, wv, sx, sv, svx, uniform, dx, c_ax, c_lat = fast._wave_arrays(plant)
    assert has and uniform
    wbuf, wa, out = np.empty((9, wv.shape[1])), np.zeros(3), np.empty(3)
    base = np.array([12.3, 1.7, -2.2, 0.4])  # t, north, east, heading
    moves = [(0.0, 0.0, 0.0, 0.0), (0.0125, 0.02, 0.01, 0.004), (0.025, 0.04, -0.02, 0.008),
             (0.7, 1.3, -0.9, 0.5)]  # the last is beyond SMALL_ANGLE for the short waves
    for q, mv in enumerate(moves):
        t, xn, ye, psi = base + np.array(mv)
        K.wave_loads(t, xn, ye, psi, wv, sx, sv, svx, uniform, dx, c_ax, c_lat, q == 0, wbuf, wa,
                     out)
        state = np.zeros(8)
        state[0], state[1], state[2] = xn, ye, psi
        ref = np.asarray(plant.wave_load(t, state))
        np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_vectorised_exp_is_within_one_ulp_of_libm():
    from auvtrack.simulation import fast_kernels as K

    rng = np.random.default_rng(7)
    a = -np.concatenate([np.linspace(0.0, 40.0, 40001), rng.uniform(0.0, 708.0, 20000),
                         [0.0, 1e-300, 5e-324, 0.5 * np.log(2.0), np.log(2.0), 700.0]])
    out, kbits = np.empty_like(a), np.empty(a.size, dtype=np.int64)
    K.exp_nonpositive(a, out, kbits)
    ref = np.exp(a)
    ulp = np.spacing(ref)
    assert np.max(np.abs(out - ref) / ulp) <= 1.0
    assert np.all(out[a == 0.0] == 1.0)
    # below -708 the kernel value is 0 (libm: a subnormal or 0), no subnormal is produced
    deep = -np.array([708.5, 745.2, 1e4, np.inf])
    low = np.empty(4)
    K.exp_nonpositive(deep, low, np.empty(4, dtype=np.int64))
    assert low.tolist() == [0.0, 0.0, 0.0, 0.0]
    assert np.all(np.abs(low - np.exp(deep)) < 3.3e-308)


@pytest.mark.parametrize("law,extra", [
    ("robust", []),  # the default: sigma toward W0, smooth dead zone 0.5, freeze when saturated
    ("sigma", ["controller.adaptation.sigma=0.5"]),
    ("emod", ["controller.adaptation.kappa=2.0"]),
    # a small ball, so that the projection acts (the boundary layer and the radial pull-back)
    ("projection", ["controller.adaptation.projection_radius=0.05"]),
    ("robust", ["controller.adaptation.robust_base=\"emod\"",
                "controller.adaptation.projection_radius=0.05",
                "controller.adaptation.freeze_when_saturated=false",
                "controller.adaptation.smooth_dead_zone_delta=0.2"]),
])
def test_robust_laws_match_reference(paper, law, extra):
    sc0, plant, elements, duration = paper
    sc = load_scenario("paper", [f"controller.adaptation.law=\"{law}\"",
                                 "controller.adaptation.speed_gamma=20",
                                 "controller.adaptation.heading_gamma=20"] + extra)
    ctrl = S.make_controller(sc, "adaptive-lssvm", elements)
    assert unsupported_reason(plant, ctrl) == ""
    ref, fast = _run_both(sc, plant, ctrl, duration)
    assert_same(ref, fast)
    w0 = np.linalg.norm(elements["heading"].weights0)
    moved = np.abs(ref["w_norm_psi"] - w0).max()
    assert moved > 1e-6  # the law did act
    if "projection_radius=0.05" in " ".join(extra):
        # the ball holds: ||W - W0|| <= R implies | ||W|| - ||W0|| | <= R
        assert moved <= 0.05 + 1e-9


def test_shipped_fault_scenario_matches_reference():
    """paper-faults (robust law, a rudder jam and a thrust loss) runs compiled, and agrees."""
    sc = load_scenario("paper-faults")
    notes = []
    fast = run_scenario(sc, controllers=("adaptive-lssvm", "di-pd"), engine="fast",
                          progress=notes.append)
    assert not [n for n in notes if "fast path not used" in n]
    ref = run_scenario(sc, controllers=("adaptive-lssvm", "di-pd"), engine="reference")
    for name in ("adaptive-lssvm", "di-pd"):
        assert_same(ref.results[name], fast.results[name])
        # each records the loop that ran; everything else agrees
        assert (ref.metrics[name].pop("engine"), fast.metrics[name].pop("engine")) == (
            "python", "compiled")
        _assert_close(ref.metrics[name], fast.metrics[name])


def _assert_close(a, b, path="metrics"):
    """Equal structure, floats to 1e-7 relative / 1e-9 absolute, everything else equal."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and a.keys() == b.keys(), path
        for k in a:
            _assert_close(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _assert_close(x, y, f"{path}[{i}]")
    elif isinstance(a, float):
        assert b == pytest.approx(a, rel=1e-7, abs=1e-9, nan_ok=True), path
    else:
        assert a == b, path


def test_every_fault_kind_matches_reference(paper):
    """All five fault kinds at once (with overlaps), noise bursts drawn from the hooks' own
    generator in the reference's order."""
    from auvtrack.simulation.faults import Fault, FaultHooks, SteppedCurrent

    sc, plant, elements, duration = paper
    faults = (Fault("rudder-jam", 6.0, 1.5, angle_deg=-5.0),
              Fault("thrust-loss", 9.0, 3.0, fraction=0.4),
              Fault("sensor-dropout", 0.0, 0.5, signal="psi"),  # active from the first sample
              Fault("sensor-dropout", 12.0, 1.0, signal="vel_north"),
              Fault("noise-burst", 14.0, 2.0, signal="r", std=0.02),
              Fault("noise-burst", 15.0, 2.0, signal="u", std=0.05))
    steps = (Fault("current-step", 4.0, 6.0, delta_speed_m_s=0.15, delta_direction_deg=70.0),
             Fault("current-step", 8.0, 3.0, delta_speed_m_s=-0.5))  # speed clipped at 0
    stepped = Plant(plant.vehicle, current=SteppedCurrent(plant.current, steps, 240.0),
                    waves=plant.waves, depth_m=plant.depth_m)
    ctrl = S.make_controller(sc, "adaptive-lssvm", elements)
    args = (stepped, ctrl, S.initial_state(sc), duration, sc.simulation.controller_period_s,
            sc.simulation.substeps, S.sensors_of(sc), None, sc.simulation.divergence_bound_m,
            S.trajectory_of(sc).position)
    hooks = FaultHooks(faults, np.random.default_rng(11))
    assert unsupported_reason(stepped, ctrl, hooks) == ""
    ref = simulate(*args, hooks=hooks)
    fast = simulate_fast(*args, hooks=FaultHooks(faults, np.random.default_rng(11)))
    assert_same(ref, fast)
    t = ref.time
    jam = (t >= 6.0) & (t < 7.5)
    assert np.all(ref["rudder_angle_cmd"][jam] == np.radians(-5.0))
    held = (t >= 12.0) & (t < 13.0)
    assert np.ptp(fast["meas_vel_north"][held]) == 0.0
    # the bursts come from the hooks' generator: another seed gives other draws
    other = simulate_fast(*args, hooks=FaultHooks(faults, np.random.default_rng(12)))
    assert np.abs(other["meas_r"] - fast["meas_r"]).max() > 1e-3


# ----- every path kind and guidance mode (issue 13) ----------------------------------------
_PAPER_FINS = ["vehicle.fin_lift_scale=2.0", "vehicle.rudder_limit_deg=25.0"]
_PATHS = {
    "line": ['trajectory={kind="line", heading_deg=30.0, length_m=25.0}'],
    "waypoints": ['trajectory={kind="waypoints", waypoints=[[0.0, 0.0], [6.0, 0.0], '
                  '[10.0, 8.0], [4.0, 16.0]], fillet_radius_m=4.0}'],
    "lawnmower": ['trajectory={kind="lawnmower", lanes=3, lane_length_m=6.0, '
                  'lane_spacing_m=9.0, turn_radius_m=4.0, first_turn="port"}'],
    "figure-eight": ['trajectory={kind="figure-eight", size_m=26.0, laps=2}'],
    "csv-points": ['trajectory={kind="csv", file="POINTS"}'],
    "csv-timed": ['trajectory={kind="csv", file="TIMED"}'],
}


def _path_scenario(kind, mode, tmp_path_factory):
    d = tmp_path_factory.mktemp("paths")
    pts = d / "points.csv"
    pts.write_text("north,east\n0,0\n5,0.5\n10,3\n13,8\n14,14\n")
    timed = d / "timed.csv"
    timed.write_text("t,north,east\n0,0,0\n4,1.6,0\n8,6.4,0.3\n12,12,2\n16,16.5,5.5\n20,19,10\n")
    over = [o.replace("POINTS", str(pts)).replace("TIMED", str(timed)) for o in _PATHS[kind]]
    over += _PAPER_FINS + [f'controller.guidance.mode="{mode}"', 'controller.name="di-pd"']
    return load_scenario("paper", over)


@pytest.mark.parametrize("kind, mode, name", [
    ("line", "tracking", "adaptive-lssvm"), ("waypoints", "tracking", "di-pd"),
    ("lawnmower", "tracking", "pid"), ("figure-eight", "tracking", "di-pd"),
    ("csv-points", "tracking", "pid"), ("csv-timed", "tracking", "adaptive-lssvm"),
    ("waypoints", "los", "pid"), ("figure-eight", "ilos", "adaptive-lssvm"),
    ("lawnmower", "ilos", "di-pd"), ("line", "los", "di-pd"),
])
def test_every_path_kind_and_mode_matches_reference(paper, tmp_path_factory, kind, mode, name):
    """The compiled loop flies every path kind and guidance mode as the reference does (the
    LSSVM elements are the paper's: the equivalence does not need them trained here)."""
    _, _, elements, _ = paper
    sc = _path_scenario(kind, mode, tmp_path_factory)
    st = S.rngs(sc.seed)
    duration = min(S.duration_of(sc), 22.0)
    plant = S.make_plant(sc, st["current"], st["waves"], duration)
    ctrl = S.make_controller(sc, name, elements)
    assert unsupported_reason(plant, ctrl) == ""
    ref, fast = _run_both(sc, plant, ctrl, duration)
    assert ref.status == "ok", ref.message
    assert_same(ref, fast)
    if mode != "tracking":  # path following: no along-track error by construction
        assert np.all(fast["e_along"] == 0.0)


def test_circle_in_los_and_ilos_matches_reference(paper):
    sc0, plant, elements, duration = paper
    for mode in ("los", "ilos"):
        sc = load_scenario("paper", [f'controller.guidance.mode="{mode}"'])
        ctrl = S.make_controller(sc, "adaptive-lssvm", elements)
        ref, fast = _run_both(sc, plant, ctrl, duration)
        assert_same(ref, fast)
