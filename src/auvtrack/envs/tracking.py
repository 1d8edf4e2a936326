"""``auvtrack/Tracking-v0``: track a scenario's trajectory with direct actuator commands.

An episode is one run of a scenario (its trajectory, current, waves, sensors, actuator limits
and faults; the length of ``auvtrack run``'s closed loop), stepped at the scenario's controller
period. The agent takes the place of the controller: every step it sets the shaft-speed and
rudder commands, which are held for one period while the compiled plant
(:func:`auvtrack.simulation.plant.plant_steps`, the RK4 substeps of the closed loop)
integrates the REMUS 100 in the current and the waves. The actuators then follow the
commands with their own lags, rate and angle limits, and the scenario's faults (rudder
jam, thrust loss, sensor dropouts, noise bursts) act as in ``auvtrack run``.

Action (``Box(-1, 1, (2,), float32)``)
    ``a[0]``: shaft-speed command as a fraction of the maximum shaft speed (``a[0] = 1``:
    ``vehicle.max_shaft_speed``, forward); ``a[1]``: rudder command as a fraction of the rudder
    limit (positive turns to port, Prestero's sign). Values outside [-1, 1] are clipped.

Observation (``Box(low, high, (12,), float32)``, bounds ±1e4 m on positions, ±pi on the
heading error, ±50 on speeds and rates, ±10 on the actuator fractions, [0, 1] on the time;
observations are clipped to them), from the *measurements* (sensor noise,
biases and faults included) and the reference point of the trajectory at the step's time,
in the body frame (x forward, y starboard):

    ====  ===========================================================  ========
    0     reference point relative to the vehicle, body x (ahead)      [m]
    1     reference point relative to the vehicle, body y (starboard)  [m]
    2     heading error: reference path heading minus heading, wrapped  [rad]
    3-5   surge speed u, sway speed v, yaw rate r                        [m/s, m/s, rad/s]
    6-7   reference velocity (ds/dt along the path) in body x, y         [m/s]
    8     reference yaw rate                                             [rad/s]
    9     shaft speed / maximum shaft speed                              [-]
    10    rudder angle / rudder limit                                    [-]
    11    time / episode duration                                        [-]
    ====  ===========================================================  ========

Reward
    ``-position_weight * e**2 - actuator_penalty * (a[0]**2 + a[1]**2)`` per step, with ``e``
    the *true* distance [m] from the vehicle to the reference point at the end of the step
    (what the paper's figures 7-8 measure) and ``a`` the clipped action; defaults
    ``position_weight=1``, ``actuator_penalty=0.01``.

Episode end
    ``truncated`` at the scenario's duration (trajectory + settle time); ``terminated`` when the
    true position error exceeds ``simulation.divergence_bound_m`` or the state is not finite.

Seeding
    ``reset(seed=s)`` uses ``s`` as the run seed of the scenario (the same current, waves, sensor
    noise and fault draws as ``auvtrack run SCENARIO --seed s``), so the same seed and actions
    give the same episode bit for bit. ``reset()`` without a seed draws the run seed from the
    environment's ``np_random``.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from auvtrack._layout import layout
from auvtrack.environment.current import CURRENT
from auvtrack.simulation.faults import command_faults
from auvtrack.simulation.loop import run_draws, sense
from auvtrack.simulation.plant import PlantStepper
from auvtrack.vehicles.measurements import MEAS, N_MEAS
from auvtrack.vehicles.remus100 import INPUT, N_INPUT, STATE

__all__ = ["TrackingEnv"]

# the action: shaft-speed and rudder commands as fractions of their limits
ACTION = layout("TrackingAction", "shaft_fraction rudder_fraction")
# the observation (the module docstring's table), name and bound (far outside any run that has
# not diverged; observations are clipped to [-bound, bound], the time to [0, 1])
_OBSERVATION = (
    ("ref_ahead", 1e4), ("ref_starboard", 1e4), ("heading_error", math.pi), ("u", 50.0),
    ("v", 50.0), ("r", 50.0), ("ref_velocity_ahead", 50.0), ("ref_velocity_starboard", 50.0),
    ("ref_yaw_rate", 50.0), ("shaft_fraction", 10.0), ("rudder_fraction", 10.0),
    ("time_fraction", 1.0),
)
OBS = layout("TrackingObservation", [n for n, _ in _OBSERVATION])
_OBS_BOUND = np.array([b for _, b in _OBSERVATION], dtype=np.float32)
_OBS_LOW = np.ones(len(OBS), dtype=np.float32)
_OBS_LOW[OBS.time_fraction] = 0.0  # time runs from 0


def _nonneg(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


class TrackingEnv(gymnasium.Env):
    """Trajectory tracking of a scenario with (shaft, rudder) commands; see the module docstring.

    Parameters
    ----------
    scenario : str
        A shipped scenario name (``"paper"``, ...) or a scenario TOML file.
    overrides : list of str, optional
        ``dotted.key=value`` overrides, as ``auvtrack run --set``.
    position_weight : float
        Weight of the squared position error in the reward [1/m²] (default 1).
    actuator_penalty : float
        Weight of the squared (scaled) action in the reward (default 0.01).

    Examples
    --------
    >>> import numpy as np
    >>> env = TrackingEnv("paper")
    >>> obs, info = env.reset(seed=1)
    >>> obs.shape, env.action_space.shape
    ((12,), (2,))
    >>> obs, reward, terminated, truncated, info = env.step(np.array([0.5, 0.0], np.float32))
    >>> bool(reward <= 0.0), terminated, truncated
    (True, False, False)
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: str = "paper", overrides: list[str] | None = None,
                 position_weight: float = 1.0, actuator_penalty: float = 0.01,
                 render_mode: str | None = None):
        from auvtrack.scenarios.config import load_scenario
        from auvtrack.simulation.scenario import duration_of, trajectory_of, vehicle_of

        if render_mode is not None:
            raise ValueError(f"render_mode must be None (no rendering), got {render_mode!r}")
        self.render_mode = None
        self.position_weight = _nonneg("position_weight", position_weight)
        self.actuator_penalty = _nonneg("actuator_penalty", actuator_penalty)
        self.scenario = load_scenario(scenario, list(overrides or []))
        from auvtrack.scenarios.config import vehicle_dof_of

        if vehicle_dof_of(self.scenario) != 3:
            raise ValueError(f"scenario {scenario!r}: the environment flies a horizontal-plane "
                             "(3-DOF) vehicle; this one has six degrees of freedom")
        sim = self.scenario.simulation
        self.period = float(sim.controller_period_s)
        self.substeps = int(sim.substeps)
        self.duration = duration_of(self.scenario)
        self.n_steps = round(self.duration / self.period)
        self.trajectory = trajectory_of(self.scenario)
        p = vehicle_of(self.scenario)
        self.max_shaft_speed = float(p.max_shaft_speed)
        self.rudder_limit = float(p.rudder_limit)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(len(ACTION),), dtype=np.float32)
        self.observation_space = spaces.Box(-_OBS_BOUND * _OBS_LOW, _OBS_BOUND, dtype=np.float32)
        self._x: np.ndarray | None = None

    # ----- the run's realisation ---------------------------------------------------------------
    def _setup(self, run_seed: int) -> None:
        from auvtrack.simulation.loop import check_run_inputs
        from auvtrack.simulation.scenario import (
            fault_hooks,
            faults_of,
            initial_state,
            make_plant,
            rngs,
            sensors_of,
        )

        sc = self.scenario
        streams = rngs(run_seed)
        plant = make_plant(sc, streams["current"], streams["waves"], self.duration, faults_of(sc))
        hooks = fault_hooks(sc, streams)
        rng = np.random.default_rng(streams["sensors"].bit_generator.seed_seq)
        n, _, std, bias, x = check_run_inputs(self.duration, self.period, self.substeps,
                                              initial_state(sc), sensors_of(sc), rng)
        # the run's draws in the loop's order (sensor noise, the noise bursts of the faults)
        self._noisy, self._noise, self._faults, self._fnoise = run_draws(n, self.period, std, rng,
                                                                        hooks)
        self._std, self._bias = std, bias
        self._fstate = np.zeros((5, max(10, self._faults.shape[0])))
        self._fptr = 0
        self._plant = PlantStepper(plant.record)
        self._cbuf = np.empty(len(CURRENT))
        self._y = np.empty(N_MEAS)
        self._cmd = np.empty(N_INPUT)
        self._x = np.array(x, dtype=np.float64)
        self._step = 0
        self.run_seed = run_seed

    def _measure(self) -> np.ndarray:
        t = self._step * self.period
        row = self._noise[self._step if self._noisy else 0]
        self._fptr = sense(t, self._x, self._plant.record.current, self._bias, self._std,
                           self._noisy, row, self._faults, self._fstate, self._fnoise, self._fptr,
                           self._cbuf, self._y)
        return self._y

    def _observation(self, y: np.ndarray) -> np.ndarray:
        t = self._step * self.period
        d = self.trajectory.at(t)
        psi = y[MEAS.psi]
        c, s = math.cos(psi), math.sin(psi)
        dn, de = d.north - y[MEAS.x_n], d.east - y[MEAS.y_e]
        vn, ve = d.speed * math.cos(d.heading), d.speed * math.sin(d.heading)
        obs = np.empty(len(OBS))
        obs[OBS.ref_ahead] = c * dn + s * de
        obs[OBS.ref_starboard] = -s * dn + c * de
        obs[OBS.heading_error] = (d.heading - psi + math.pi) % (2.0 * math.pi) - math.pi
        obs[OBS.u], obs[OBS.v], obs[OBS.r] = y[MEAS.u], y[MEAS.v], y[MEAS.r]
        obs[OBS.ref_velocity_ahead] = c * vn + s * ve
        obs[OBS.ref_velocity_starboard] = -s * vn + c * ve
        obs[OBS.ref_yaw_rate] = d.yaw_rate
        obs[OBS.shaft_fraction] = y[MEAS.shaft_speed] / self.max_shaft_speed
        obs[OBS.rudder_fraction] = y[MEAS.rudder_angle] / self.rudder_limit
        obs[OBS.time_fraction] = t / self.duration
        return obs.astype(np.float32).clip(-_OBS_BOUND * _OBS_LOW, _OBS_BOUND)

    def _position_error(self) -> float:
        pn, pe = self.trajectory.position(self._step * self.period)
        return math.hypot(self._x[STATE.x_n] - pn, self._x[STATE.y_e] - pe)

    @property
    def state(self) -> np.ndarray:
        """The plant's true state (a copy): x_n, y_e, psi, u, v, r, shaft speed, rudder angle."""
        if self._x is None:
            raise RuntimeError("call reset() first")
        return self._x.copy()

    # ----- Gymnasium API -----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None and int(seed) < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        run_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        self._setup(run_seed)
        obs = self._observation(self._measure())
        return obs, {"time_s": 0.0, "position_error_m": self._position_error(),
                     "run_seed": run_seed}

    def step(self, action):
        if self._x is None:
            raise RuntimeError("call reset() before step()")
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(len(ACTION)), -1.0, 1.0)
        t = self._step * self.period
        sh, ru = a[ACTION.shaft_fraction], a[ACTION.rudder_fraction]
        self._cmd[INPUT.shaft_speed_cmd] = sh * self.max_shaft_speed
        self._cmd[INPUT.rudder_angle_cmd] = ru * self.rudder_limit
        if self._faults.shape[0]:
            command_faults(t, self._cmd, self._faults)
        self._plant.step(t, self._x, self._cmd, self.period / self.substeps, self.substeps)
        self._step += 1
        finite = bool(np.all(np.isfinite(self._x)))
        err = self._position_error() if finite else math.inf
        status = "ok"
        if not finite:
            status = "nonfinite"
            obs = np.zeros(len(OBS), dtype=np.float32)
            reward = -1e6
        else:
            obs = self._observation(self._measure())
            reward = -(self.position_weight * err * err
                       + self.actuator_penalty * float(sh * sh + ru * ru))
            bound = self.scenario.simulation.divergence_bound_m
            if bound is not None and err > bound:
                status = "diverged"
        terminated = status != "ok"
        truncated = (not terminated) and self._step >= self.n_steps
        info = {"time_s": self._step * self.period, "position_error_m": err,
                "run_seed": self.run_seed, "status": status}
        return obs, float(reward), terminated, truncated, info
