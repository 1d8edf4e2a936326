"""The loop's computation delay (``controller.loop.computation_delay``): every controller's
command applied one controller period after the sample it was computed from, the first sample
holding the actuators where they start; the same in the compiled and the Python driver, on the
horizontal and the 6-DOF plant."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvtrack.scenarios.config import ScenarioError, load_scenario
from auvtrack.simulation import scenario as S
from auvtrack.simulation.loop import OpenLoop, delay_command, simulate
from auvtrack.simulation.plant import Plant, Plant6
from auvtrack.vehicles import Remus100Params
from auvtrack.vehicles.remus100 import STATE
from auvtrack.vehicles.sixdof import STATE as STATE6
from auvtrack.vehicles.sixdof import SixDofParams, rest_state


def _schedule(t):
    return (80.0 + 10.0 * t, math.radians(5.0) * math.sin(t))


def test_an_open_loop_schedule_is_applied_one_period_late():
    """Commands that do not depend on the state: the delayed run's applied command at sample k
    is the undelayed run's at k - 1, the first one the actuators' initial states."""
    x0 = np.zeros(8)
    x0[STATE.u], x0[STATE.shaft_speed], x0[STATE.rudder_angle] = 1.0, 70.0, 0.02
    plant = Plant(Remus100Params())
    now = simulate(plant, OpenLoop(_schedule), x0, 3.0)
    late = simulate(plant, OpenLoop(_schedule), x0, 3.0, computation_delay=True)
    for col in ("shaft_speed_cmd", "rudder_angle_cmd"):
        np.testing.assert_array_equal(late[col][1:], now[col][:-1])
    assert (late["shaft_speed_cmd"][0], late["rudder_angle_cmd"][0]) == (70.0, 0.02)
    assert not np.array_equal(late["y_e"], now["y_e"])  # it did change the flight


def test_the_compiled_and_the_python_driver_delay_alike():
    from test_engine_record import PythonWrapped  # a built-in controller called from Python

    sc = load_scenario("paper")
    st = S.rngs(1)
    plant = S.make_plant(sc, st["current"], st["waves"], 4.0)
    ctrl = S.make_controller(sc, "di-pd")
    kw = dict(sensors=S.sensors_of(sc), computation_delay=True)
    a = simulate(plant, ctrl, S.initial_state(sc), 4.0, rng=np.random.default_rng(5), **kw)
    b = simulate(plant, PythonWrapped(ctrl), S.initial_state(sc), 4.0,
                 rng=np.random.default_rng(5), **kw)
    assert b.engine == "python"
    np.testing.assert_allclose(b.data, a.data, rtol=1e-12, atol=1e-12)
    c = simulate(plant, ctrl, S.initial_state(sc), 4.0, rng=np.random.default_rng(5),
                 sensors=S.sensors_of(sc))
    assert not np.array_equal(a.data, c.data)


def test_the_6dof_plant_delays_its_three_commands():
    x0 = rest_state(5.0)
    x0[STATE6.u], x0[STATE6.shaft_speed], x0[STATE6.stern_plane_angle] = 1.0, 60.0, 0.01
    plant = Plant6(SixDofParams(), depth_m=5.0)
    now = simulate(plant, OpenLoop(_schedule), x0, 2.0)
    late = simulate(plant, OpenLoop(_schedule), x0, 2.0, computation_delay=True)
    np.testing.assert_array_equal(late["rudder_angle_cmd"][1:], now["rudder_angle_cmd"][:-1])
    assert late["stern_plane_cmd"][0] == 0.01  # held where it started, then the (zero) command
    assert np.all(late["stern_plane_cmd"][1:] == 0.0)


def test_the_scenario_option_reaches_every_controller():
    from auvtrack.analysis.runs import run_scenario

    sc = load_scenario("paper", ["controller.loop.computation_delay=true"])
    assert sc.controller.loop.computation_delay is True
    assert load_scenario("paper").controller.loop.computation_delay is False
    late = run_scenario(sc, controllers=("di-pd", "pid"))
    now = run_scenario(load_scenario("paper"), controllers=("di-pd", "pid"))
    for name in ("di-pd", "pid"):
        a, b = late.results[name], now.results[name]
        assert a.status == b.status == "ok"
        # the first command holds the actuators at their initial states (at rest: zero)
        assert a["shaft_speed_cmd"][0] == a["shaft_speed"][0]
        assert b["shaft_speed_cmd"][0] != b["shaft_speed"][0]
        assert not np.array_equal(a["y_e"], b["y_e"])


def test_delay_command_swaps():
    cmd, pending = np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0, 6.0])
    delay_command(cmd, pending)
    assert cmd.tolist() == [4.0, 5.0, 6.0] and pending.tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(ScenarioError, match="controller.loop.computation_delay=2: Input should "
                                            "be a valid boolean"):
        load_scenario("paper", ["controller.loop.computation_delay=2"])
