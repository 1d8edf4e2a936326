"""``auvtrack/Tracking-v0``: track a scenario's trajectory, with actuator commands or a residual.

An episode is one run of a scenario (its trajectory, current, waves, sensors, actuator limits,
plant change and faults; the length of ``auvtrack run``'s closed loop), stepped at the
scenario's controller period. Every step the compiled plant
(:func:`auvtrack.simulation.plant.plant_steps`, the RK4 substeps of the closed loop)
integrates the REMUS 100 in the current and the waves with the command held; the actuators
follow the commands with their own lags, rate and angle limits, and the scenario's faults
(rudder jam, thrust loss, sensor dropouts, noise bursts, current steps) act as in
``auvtrack run``. The environment is the N = 1 case of the compiled batch of
:mod:`auvtrack.envs.batch`, which :class:`~auvtrack.envs.vector.TrackingVectorEnv` steps for
N sub-environments at once (``gymnasium.make_vec``).

Action modes (``Box(-1, 1, (2,), float32)``; values outside [-1, 1] are clipped)
    ``action_mode="direct"``: the agent takes the place of the controller. ``a[0]``: the
    shaft-speed command as a fraction of the maximum shaft speed (``a[0] = 1``:
    ``vehicle.max_shaft_speed``, forward); ``a[1]``: the rudder command as a fraction of the
    rudder limit (positive turns to port, Prestero's sign).

    ``action_mode="residual"``: the scenario's DI + PD controller (the ``di-pd`` of
    ``auvtrack compare``: guidance, reference models, PD on the reference-model error,
    inversion of the nominal model, hedging) flies the vehicle, and the action is the
    compensation ``v_ad`` added to its two channel accelerations, the slot the paper's LSSVM
    element fills: ``v_ad,s = a[0] * residual_scale[0]`` [m/s²] (speed channel) and
    ``v_ad,psi = a[1] * residual_scale[1]`` [rad/s²] (heading channel); default scales
    (1 m/s², 2 rad/s²), about twice the ideal compensator's largest on ``learning``. The zero
    action is DI + PD itself, bit for bit.

Observation (``Box(low, high, (n,), float32)``): each value divided by its scale, then clipped
to ±10 (the time fraction to [0, 1]); values from the *measurements* (sensor noise, biases and
faults included) and the plan at the step's time, in the body frame (x forward, y
starboard). ``TrackingEnv.obs_scale`` holds the scales (``obs * obs_scale`` is the value).

    Direct mode (12 values):

    ====  ==========================================================  ==========  =====
    0     reference point relative to the vehicle, body x (ahead)     m           5
    1     reference point relative to the vehicle, body y (starboard) m           5
    2     heading error: plan heading minus heading, wrapped          rad         pi
    3-5   surge speed u, sway speed v, yaw rate r                     m/s, rad/s  2, 1, 1
    6-7   plan velocity (ds/dt along the path) in body x, y           m/s         2, 2
    8     plan yaw rate                                               rad/s       1
    9     shaft speed / maximum shaft speed                           -           1
    10    rudder angle / rudder limit                                 -           1
    11    time / episode duration                                     -           1
    ====  ==========================================================  ==========  =====

    Residual mode (17 values): what the DI + PD controller sees at this sample before any
    compensation (its outputs with ``v_ad = 0``, from a copy of its state), the LSSVM
    element's inputs among them:

    ====  ==========================================================  ==========  =====
    0-1   speed channel: reference-model error e_s, its rate           m, m/s      0.1, 0.1
    2     speed channel: saturated pseudo-control v_bar_s              m/s²        1
    3     along-track speed of the vehicle (the channel's x')          m/s         2
    4-5   heading channel: reference-model error e_psi, its rate       rad, rad/s  0.05, 0.05
    6     heading channel: saturated pseudo-control v_bar_psi          rad/s²      1
    7     yaw rate r                                                   rad/s       1
    8-9   cos psi, sin psi                                             -           1, 1
    10-11 along-track and cross-track position errors                  m           0.5, 0.5
    12-13 surge and sway speeds u, v                                   m/s         2, 1
    14-15 shaft speed and rudder angle as fractions of their limits    -           1, 1
    16    time / episode duration                                      -           1
    ====  ==========================================================  ==========  =====

Reward
    ``-min((e / error_scale_m)**2, reward_clip) - actuator_penalty * (a[0]**2 + a[1]**2)``
    per step, with ``e`` the *true* distance [m] from the vehicle to the reference point at
    the end of the step (what the paper's figures 7-8 measure; ``info["position_error_m"]``)
    and ``a`` the clipped action (in path following, guidance ``los``/``ilos``, ``e`` is the
    true distance from the path, which is what such a run is judged by); defaults
    ``error_scale_m=1``, ``reward_clip=25`` (errors above 5 m all cost 25),
    ``actuator_penalty=0.01``. An episode that diverges or turns non-finite is charged
    ``reward_clip`` for every step it leaves out, so that ending it never pays (reaching the
    path's end is not charged).

Episode end
    Where ``auvtrack run`` ends the run. Tracking: ``truncated`` at the scenario's duration
    (trajectory + settle time). Path following (guidance ``los``/``ilos``): ``terminated`` with
    status ``"ok"`` once the vehicle has reached the path's end and ``simulation.settle_s``
    has passed (:func:`auvtrack.simulation.loop.path_end`), else ``truncated`` at the time
    limit (``trajectory.time_limit_factor`` times the planned time plus the settle time) with
    status ``"incomplete"``. Both: ``terminated`` when the true error exceeds
    ``simulation.divergence_bound_m`` or the state is not finite (``info["status"]``:
    ``"ok"``, ``"diverged"``, ``"nonfinite"`` or ``"incomplete"``).

Seeding
    ``reset(seed=s)`` uses ``s`` as the run seed of the scenario (the same current, waves, sensor
    noise and fault draws as ``auvtrack run SCENARIO --seed s``), so the same seed and actions
    give the same episode bit for bit. ``reset()`` without a seed draws the run seed from the
    environment's ``np_random``.

Rendering
    ``render_mode="rgb_array"``: :meth:`TrackingEnv.render` returns a plan view of the path,
    the reference point, the vehicle and its track so far (``(480, 480, 3)`` uint8, Matplotlib
    Agg). ``gymnasium.make(..., render_mode="human")`` shows those frames through Gymnasium's
    ``HumanRendering`` wrapper (needs pygame); the class itself refuses ``"human"``.

A 6-DOF vehicle (a scenario whose vehicle file has ``dof = 6``, e.g. ``paper-6dof``)
    The plant is the 6-DOF one (:func:`auvtrack.simulation.plant.plant6_steps`, the kernel of
    ``auvtrack run``), and the action has a third value (``Box(-1, 1, (3,))``, ``ACTION6``).
    Direct: ``a[2]`` the stern-plane command as a fraction of the stern-plane limit (positive
    dives). Residual: the scenario's depth autopilot (:mod:`auvtrack.control.depth`, the
    cascade depth -> pitch -> stern plane of ``auvtrack run``) flies the depth, and ``a[2] *
    residual_scale[2]`` [rad] (default 0.1 rad) is added to its stern-plane command before the
    stern-plane limit (:func:`~auvtrack.control.depth.depth_update_residual`), the depth
    channel's compensation; the zero action is ``auvtrack run``'s DI + PD with the depth
    autopilot, bit for bit. Residual mode needs a ``[controller.depth_autopilot]``.

    The observation appends, after the 3-DOF values (same slots; the time fraction stays at
    11 or 16), the depth channel's (``OBS_DIRECT6``, 19 values; ``OBS_RESIDUAL6``, 27):

    ======  ========  ==================================================  =======  =====
    direct  residual  value                                               unit     scale
    ======  ========  ==================================================  =======  =====
    12      17        depth error: measured depth - commanded depth       m        0.25
    -       18        measured depth - the autopilot's filtered reference m        0.25
    -       19        the autopilot's pitch command (zero compensation)   rad      0.1
    13-15   20-22     pitch theta, pitch rate q, heave speed w            rad,     0.1
                                                                          rad/s,
                                                                          m/s
    16-17   23-24     roll phi, roll rate p                               rad,     0.25,
                                                                          rad/s    0.5
    -       25        the autopilot's stern-plane command / limit         -        1
    18      26        stern-plane angle / limit                           -        1
    ======  ========  ==================================================  =======  =====

    The commanded depth is the autopilot's schedule (else ``environment.depth_m``). The reward
    adds ``-min((dz / depth_error_scale_m)**2, reward_clip)`` (default 0.25 m), ``dz`` the true
    depth less the commanded depth at the end of the step (``info["depth_error_m"]``, signed),
    and the action penalty takes all three values; an episode that ends early is charged
    ``2 * reward_clip`` for every step it leaves out. The episode also ends (``terminated``,
    status ``"broached"``) when the vehicle comes above its broach depth, as ``auvtrack run``
    ends the run (after the divergence check, as the closed loop orders them). The frame adds
    an inset of the depth over time.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from auvtrack.envs.batch import (
    ACTION,
    ACTION6,
    MODES,
    OBS_DIRECT,
    OBS_DIRECT6,
    OBS_RESIDUAL,
    OBS_RESIDUAL6,
    STATUS,
    Batch,
)

__all__ = ["ACTION", "ACTION6", "OBS", "OBS_DIRECT6", "OBS_RESIDUAL", "OBS_RESIDUAL6",
           "RENDER_MODES", "TrackingEnv", "check_options"]

OBS = OBS_DIRECT  # the direct mode's observation layout (the older name)
RENDER_MODES = ("rgb_array",)


def _nonneg(name: str, value: float, positive: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not (math.isfinite(v) and (v > 0.0 if positive else v >= 0.0)):
        raise ValueError(f"{name} must be a finite number {'>' if positive else '>='} 0, "
                         f"got {value!r}")
    return v


def check_options(action_mode: str, error_scale_m: float, reward_clip: float,
                  actuator_penalty: float, residual_scale, render_mode: str | None,
                  depth_error_scale_m: float = 0.25) -> dict:
    """The environments' options checked (one-line errors naming the parameter): a dict of
    the keyword arguments of :class:`~auvtrack.envs.batch.Batch` (``residual_scale`` two
    numbers, or three for a 6-DOF vehicle, which the batch checks against the scenario).

    Examples
    --------
    >>> check_options("residual", 0.5, 25, 0, (1, 2), None)["error_scale_m"]
    0.5
    >>> check_options("steer", 1, 25, 0, (1, 2), None)
    Traceback (most recent call last):
    ...
    ValueError: action_mode must be one of ('direct', 'residual'), got 'steer'
    """
    if action_mode not in MODES:
        raise ValueError(f"action_mode must be one of {MODES}, got {action_mode!r}")
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode must be None or one of {RENDER_MODES} (gymnasium.make("
                         f"..., render_mode='human') shows the rgb_array frames through "
                         f"Gymnasium's HumanRendering wrapper), got {render_mode!r}")
    scale = tuple(residual_scale) if isinstance(residual_scale, (tuple, list)) else ()
    if len(scale) not in (2, 3):
        raise ValueError(f"residual_scale must be two numbers (speed [m/s^2], heading "
                         f"[rad/s^2]), or three with a 6-DOF vehicle (and the depth channel's "
                         f"stern plane [rad]), got {residual_scale!r}")
    return {"mode": action_mode,
            "depth_error_scale_m": _nonneg("depth_error_scale_m", depth_error_scale_m,
                                           positive=True),
            "error_scale_m": _nonneg("error_scale_m", error_scale_m, positive=True),
            "reward_clip": _nonneg("reward_clip", reward_clip, positive=True),
            "actuator_penalty": _nonneg("actuator_penalty", actuator_penalty),
            "residual_scale": tuple(_nonneg("residual_scale", v, positive=True)
                                    for v in scale)}


class TrackingEnv(gymnasium.Env):
    """Trajectory tracking of a scenario, direct or residual; see the module docstring.

    Parameters
    ----------
    scenario : str
        A shipped scenario name (``"paper"``, ``"learning"``, ...) or a scenario TOML file.
    overrides : list of str, optional
        ``dotted.key=value`` overrides, as ``auvtrack run --set``.
    action_mode : {"direct", "residual"}
        Shaft and rudder commands, or the compensation added to DI + PD's channel
        accelerations.
    error_scale_m : float
        The position error [m] that costs 1 per step (default 1).
    reward_clip : float
        The largest position cost of a step (default 25).
    actuator_penalty : float
        Weight of the squared (scaled) action in the reward (default 0.01).
    residual_scale : (float, float) or (float, float, float)
        The residual mode's compensation at ``a = 1``: speed channel [m/s²], heading channel
        [rad/s²] (default (1, 2)) and, with a 6-DOF vehicle, the depth channel's stern-plane
        angle [rad] (default :data:`~auvtrack.envs.batch.PLANE_RESIDUAL_RAD`, 0.1).
    depth_error_scale_m : float
        With a 6-DOF vehicle: the depth error [m] that costs 1 per step (default 0.25).
    render_mode : {None, "rgb_array"}

    Examples
    --------
    >>> import numpy as np
    >>> env = TrackingEnv("paper")
    >>> obs, info = env.reset(seed=1)
    >>> obs.shape, env.action_space.shape
    ((12,), (2,))
    >>> obs, reward, terminated, truncated, info = env.step(np.array([0.5, 0.0], np.float32))
    >>> bool(reward <= 0.0), terminated, truncated, info["status"]
    (True, False, False, 'ok')
    >>> residual = TrackingEnv("paper", action_mode="residual")
    >>> residual.reset(seed=1)[0].shape
    (17,)

    A 6-DOF vehicle (the depth autopilot flies the stern plane; the third action adds to it):

    >>> six = TrackingEnv("paper-6dof", action_mode="residual")
    >>> obs, info = six.reset(seed=1)
    >>> obs.shape, six.action_space.shape, info["depth_error_m"]
    ((27,), (3,), 0.0)
    >>> obs, reward, terminated, truncated, info = six.step(np.zeros(3, np.float32))
    >>> info["status"], bool(abs(info["depth_error_m"]) < 0.01)
    ('ok', True)
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 20}

    def __init__(self, scenario: str = "paper", overrides: list[str] | None = None,
                 action_mode: str = "direct", error_scale_m: float = 1.0,
                 reward_clip: float = 25.0, actuator_penalty: float = 0.01,
                 residual_scale: tuple[float, ...] = (1.0, 2.0),
                 render_mode: str | None = None, depth_error_scale_m: float = 0.25):
        from auvtrack.scenarios.config import load_scenario

        options = check_options(action_mode, error_scale_m, reward_clip, actuator_penalty,
                                residual_scale, render_mode, depth_error_scale_m)
        self.render_mode = render_mode
        self.action_mode = action_mode
        self.scenario = load_scenario(scenario, list(overrides or []))
        self._batch = Batch(self.scenario, 1, record=True, parallel=False, **options)
        b = self._batch
        self.metadata = {**self.metadata, "render_fps": 1.0 / b.period}
        self.period, self.substeps, self.duration = b.period, b.substeps, b.duration
        self.n_steps = b.n
        self.trajectory = b.trajectory
        self.max_shaft_speed = float(b.vehicle.max_shaft_speed)
        self.rudder_limit = float(b.vehicle.rudder_limit)
        self.obs_scale = b.obs_scale.copy()
        self.obs_names = b.obs_names
        self.six = b.six
        self.action_space = spaces.Box(-1.0, 1.0, shape=(b.n_act,), dtype=np.float32)
        self.observation_space = spaces.Box(b.obs_low, b.obs_high, dtype=np.float32)
        self.run_seed: int | None = None

    @property
    def state(self) -> np.ndarray:
        """The plant's true state (a copy): x_n, y_e, psi, u, v, r, shaft speed, rudder angle
        (``auvtrack.vehicles.remus100.STATE``; of a 6-DOF vehicle ``sixdof.STATE``)."""
        if self.run_seed is None:
            raise RuntimeError("call reset() first")
        return self._batch.items[0].x.copy()

    def result(self):
        """This episode so far as a :class:`~auvtrack.simulation.result.SimulationResult`
        (:meth:`auvtrack.envs.batch.Batch.result`), e.g. for ``analysis.runs.run_metrics``."""
        if self.run_seed is None:
            raise RuntimeError("call reset() first")
        return self._batch.result(0)

    def _info(self) -> dict[str, Any]:
        b = self._batch
        info = {"time_s": float(b.k[0] * b.period), "position_error_m": float(b.err[0]),
                "run_seed": int(b.run_seed[0]), "status": STATUS[int(b.status[0])]}
        if b.six:
            info["depth_error_m"] = float(b.depth_err[0])
        return info

    # ----- Gymnasium API -----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if seed is not None and int(seed) < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        super().reset(seed=seed)
        run_seed = int(seed) if seed is not None else int(self.np_random.integers(0, 2**31 - 1))
        obs = self._batch.reset([run_seed])
        self.run_seed = run_seed
        return obs[0].copy(), self._info()

    def step(self, action):
        if self.run_seed is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float64).reshape(1, self._batch.n_act)
        obs, reward, terminated, truncated = self._batch.step(a)
        return (obs[0].copy(), float(reward[0]), bool(terminated[0]), bool(truncated[0]),
                self._info())

    def render(self):
        """The frame of the episode so far (``render_mode="rgb_array"``), else None."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without a render_mode (use "
                                  "render_mode='rgb_array')")
            return None
        from auvtrack.envs.render import plan_view

        b = self._batch
        return plan_view(b.ref, b.log(0) if self.run_seed is not None else None,
                         int(b.k[0]), self.scenario.name, six=b.six, depth_cmd=b.depth_cmd,
                         period=b.period)
