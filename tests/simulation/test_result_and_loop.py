"""SimulationResult persistence and labels; determinism; non-finite handling of the loop."""

import math

import numpy as np
import pytest

from auvtrack.simulation import (
    MEASUREMENT_LABELS,
    Plant,
    SensorParams,
    SimulationResult,
    simulate,
)
from auvtrack.vehicles import INPUT_LABELS, STATE_LABELS, Remus100Params

P = Remus100Params()
N14 = math.sqrt(1.62 * 1.4**2 / (3.86 / (1500 * 2 * math.pi / 60) ** 2))
X0 = np.array([0.0, 0.0, 0.0, 1.4, 0.0, 0.0, N14, 0.0])


class Pulse:
    """A rudder pulse with one controller output; optionally turns NaN after ``nan_at``."""

    output_labels = ("rudder_demand",)
    output_units = ("rad",)

    def __init__(self, nan_at=None):
        self.nan_at = nan_at

    def initial_state(self, t0, y0):
        return 0

    def update(self, t, y, state):
        rudder = 0.1 if 1.0 <= t < 3.0 else -0.05 * y[2]
        if self.nan_at is not None and t >= self.nan_at:
            rudder = math.nan
        return np.array([N14, rudder]), state + 1, np.array([rudder])


def noisy_run(seed):
    sensors = SensorParams(noise_std={"psi": 0.01, "r": 0.002}, bias={"u": 0.01})
    return simulate(Plant(P), Pulse(), X0, 5.0, sensors=sensors,
                    rng=np.random.default_rng(seed), seed=seed, config={"case": "noisy"})


def test_labels_units_and_dataframe():
    res = simulate(Plant(P), Pulse(), X0, 2.0)
    expected = (STATE_LABELS + INPUT_LABELS + tuple("meas_" + s for s in MEASUREMENT_LABELS)
                + ("rudder_demand",))
    assert res.labels == expected
    assert len(res.units) == len(res.labels)
    assert res.unit("psi") == "rad" and res.unit("u") == "m/s" and res.unit("r") == "rad/s"
    assert res.unit("meas_vel_north") == "m/s" and res.unit("rudder_demand") == "rad"
    assert res.data.shape == (41, len(expected)) and res.time[-1] == pytest.approx(2.0)
    df = res.to_dataframe()
    assert list(df.columns) == ["time", *expected]
    assert df.attrs["units"]["shaft_speed"] == "rad/s"
    np.testing.assert_array_equal(df["rudder_angle"].to_numpy(), res["rudder_angle"])
    with pytest.raises(KeyError, match="no signal"):
        res["nope"]


def test_save_load_round_trip_is_bit_exact(tmp_path):
    res = noisy_run(7)
    res.data[3, 2] = np.nan  # NaN payloads survive too
    path = res.save(tmp_path / "run.npz")
    back = SimulationResult.load(path)
    assert back.time.tobytes() == res.time.tobytes()
    assert back.data.tobytes() == res.data.tobytes()
    assert back.data.dtype == res.data.dtype and back.data.shape == res.data.shape
    assert back.labels == res.labels and back.units == res.units
    assert back.config == res.config and back.seed == 7
    assert (back.status, back.message) == (res.status, res.message)
    # not a pickle: loadable with allow_pickle=False
    with np.load(path, allow_pickle=False) as z:
        assert set(z.files) == {"time", "data", "meta"}


def test_same_inputs_give_bit_identical_logs_and_seeds_matter():
    a, b = noisy_run(11), noisy_run(11)
    assert a.data.tobytes() == b.data.tobytes()
    c = noisy_run(12)
    assert not np.array_equal(a["meas_psi"], c["meas_psi"])
    quiet1 = simulate(Plant(P), Pulse(), X0, 3.0)
    quiet2 = simulate(Plant(P), Pulse(), X0, 3.0)
    assert quiet1.data.tobytes() == quiet2.data.tobytes()


def test_nonfinite_command_stops_the_run_and_keeps_the_earlier_samples():
    clean = simulate(Plant(P), Pulse(), X0, 4.0)
    bad = simulate(Plant(P), Pulse(nan_at=2.0), X0, 4.0)
    assert bad.status == "nonfinite"
    assert "rudder_angle_cmd" in bad.message and "command" in bad.message
    assert "2.000" in bad.message
    k = int(round(2.0 / 0.05))
    assert bad.time[-1] == pytest.approx(2.0) and bad.data.shape[0] == k + 1
    assert bad.data[:k].tobytes() == clean.data[:k].tobytes()
    assert np.all(np.isfinite(bad.data[:k]))
    # the plant state at the failing sample is still the good one
    np.testing.assert_array_equal(bad.data[k, :8], clean.data[k, :8])


def test_noise_requires_a_generator():
    with pytest.raises(ValueError, match="rng"):
        simulate(Plant(P), Pulse(), X0, 1.0, sensors=SensorParams(noise_std={"psi": 0.1}))


def test_python_measurement_hooks_apply_from_sample_zero_once_per_sample():
    class Offset:  # a user's fault hook: shifts the measured north position, counts its calls
        def __init__(self):
            self.calls = []

        def measurement(self, t, y):
            self.calls.append(t)
            y = y.copy()
            y[0] += 100.0
            return y

        def command(self, t, cmd, x):
            return cmd

    class Seen(Pulse):
        def __init__(self):
            super().__init__()
            self.first = []

        def initial_state(self, t0, y0):
            self.first.append(float(y0[0]))
            return 0

        def update(self, t, y, state):
            if t == 0.0:
                self.first.append(float(y[0]))
            return super().update(t, y, state)

    hook, ctrl = Offset(), Seen()
    res = simulate(Plant(P), ctrl, X0, 1.0, hooks=hook)
    assert np.all(res["meas_x_n"] - res["x_n"] == 100.0)  # sample 0 included
    assert ctrl.first == [100.0, 100.0]  # initial_state and the first update see the hook
    assert hook.calls == sorted(set(hook.calls)) and len(hook.calls) == res.time.size
