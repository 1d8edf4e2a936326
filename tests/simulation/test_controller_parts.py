"""What a user controller is built from: the reference over a horizon (``parts.plan``) and the
nominal model as the whole horizontal plant (``parts.plant``), checked against the trajectory's
own samples and the plant the loop flies."""

from __future__ import annotations

import numpy as np
import pytest

from auvtrack.control.nominal import ModelErrors, NominalPlant, nominal_vehicle
from auvtrack.scenarios.config import load_scenario
from auvtrack.simulation.plant import Plant
from auvtrack.simulation.scenario import controller_parts, horizontal_vehicle_of
from auvtrack.vehicles.remus100 import STATE


def test_the_plan_over_a_horizon_is_the_trajectory_sampled():
    parts = controller_parts(load_scenario("paper"))
    times, rows = parts.plan(12.3, 3.0, 0.25)
    assert times[0] == 12.3 and times[-1] == pytest.approx(15.3) and len(times) == 13
    for t, row in zip(times, rows, strict=True):
        s = parts.trajectory.at(t)
        assert row.tolist() == pytest.approx([s.north, s.east, s.heading, s.s, s.speed, s.accel,
                                              s.yaw_rate, s.yaw_accel], abs=1e-12)
    with pytest.raises(ValueError, match="step_s must be a finite number > 0, got 0"):
        parts.plan(0.0, 3.0, 0)


def test_the_nominal_plant_is_the_loops_plant_with_the_declared_errors():
    import math

    exact = ["controller.model_errors.damping=0", "controller.model_errors.added_mass=0",
             "controller.model_errors.rudder=0"]
    sc = load_scenario("paper", exact)  # a nominal model without coefficient errors
    parts = controller_parts(sc)
    rng = np.random.default_rng(4)
    x = np.zeros(8)
    x[STATE.u], x[STATE.v], x[STATE.r], x[STATE.shaft_speed] = 1.3, 0.05, 0.2, 140.0
    cmd = np.array([150.0, 0.1])
    plant = Plant(horizontal_vehicle_of(sc))  # the loop's plant, still water
    e = sc.controller.model_errors
    assert (e.damping, e.added_mass, e.rudder) == (0.0, 0.0, 0.0)
    # with the sway-yaw coupling kept, the nominal plant is the loop's plant
    coupled = NominalPlant(nominal_vehicle(horizontal_vehicle_of(sc), ModelErrors(0.0, 0.0, 0.0),
                                           True))
    for _ in range(5):
        x[STATE.psi] = rng.uniform(-3.0, 3.0)
        np.testing.assert_allclose(coupled.derivative(x, cmd), plant.derivative(0.0, x, cmd),
                                   rtol=1e-13, atol=1e-13)
        # a current enters the kinematics: x_n' = u cos psi - v sin psi + V_north
        d = coupled.derivative(x, cmd, (0.1, -0.2))
        psi = x[STATE.psi]
        assert d[STATE.x_n] == pytest.approx(x[STATE.u] * math.cos(psi)
                                             - x[STATE.v] * math.sin(psi) + 0.1, abs=1e-12)
        assert d[STATE.y_e] == pytest.approx(x[STATE.u] * math.sin(psi)
                                             + x[STATE.v] * math.cos(psi) - 0.2, abs=1e-12)
    # the scenario's parts neglect the coupling (as the DI's model does): the yaw rate differs
    assert parts.plant.derivative(x, cmd)[STATE.r] != coupled.derivative(x, cmd)[STATE.r]
    # paper's declared errors reach it: 30 % less damping (the surge drag 0.7 of the plant's),
    # 30 % less added mass, 30 % more rudder lift
    sc2 = load_scenario("paper")
    p2, v2 = controller_parts(sc2).plant, horizontal_vehicle_of(sc2)
    assert p2.vehicle.x_uu == pytest.approx(0.7 * v2.x_uu, rel=1e-12)
    assert p2.vehicle.x_udot == pytest.approx(0.7 * v2.x_udot, rel=1e-12)
    assert p2.vehicle.fin_lift_scale == pytest.approx(1.3 * v2.fin_lift_scale, rel=1e-12)
    assert p2.derivative(x, cmd)[STATE.u] > parts.plant.derivative(x, cmd)[STATE.u]


def test_setup_runs_once_per_process_and_its_failure_is_one_line(tmp_path):
    from auvtrack.simulation.user_controller import build_user_controller

    f = tmp_path / "counted.py"
    f.write_text("import numpy as np\n"
                 "class Counted:\n"
                 "    output_labels, output_units = (), ()\n"
                 "    calls = 0\n"
                 "    @classmethod\n"
                 "    def setup(cls):\n"
                 "        cls.calls += 1\n"
                 "    def __init__(self, parts):\n"
                 "        self.calls_seen = type(self).calls\n"
                 "    def initial_state(self, t0, y0):\n"
                 "        return None\n"
                 "    def update(self, t, y, s):\n"
                 "        return np.zeros(2), s, np.empty(0)\n"
                 "class Broken(Counted):\n"
                 "    @staticmethod\n"
                 "    def setup():\n"
                 "        raise RuntimeError('no licence')\n")
    parts = controller_parts(load_scenario("paper"))
    a = build_user_controller(parts, f"{f}:Counted")
    b = build_user_controller(parts, f"{f}:Counted")
    assert a.inner.calls_seen == b.inner.calls_seen == 1 and type(a.inner).calls == 1
    with pytest.raises(ValueError, match=r"Broken.setup\(\) failed: RuntimeError: no licence"):
        build_user_controller(parts, f"{f}:Broken")
