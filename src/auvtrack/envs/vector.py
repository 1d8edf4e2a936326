"""The native vector environment of ``auvtrack/Tracking-v0``: N sub-environments in one call.

``gymnasium.make_vec("auvtrack/Tracking-v0", num_envs=N, vectorization_mode=
"vector_entry_point", scenario=...)`` builds a :class:`TrackingVectorEnv`: one compiled call
(:class:`auvtrack.envs.batch.Batch`) steps all N vehicles, on every core from
:data:`~auvtrack.envs.batch.PARALLEL_FROM` sub-environments up, where Gymnasium's
``SyncVectorEnv`` steps N Python environments one after the other.

Semantics, the same as N :class:`~auvtrack.envs.tracking.TrackingEnv` in Gymnasium's
``SyncVectorEnv`` (bit for bit: observations, rewards, flags and infos):

* autoreset ``NEXT_STEP`` (``metadata["autoreset_mode"]``, Gymnasium 1.x's default): the
  step after a sub-environment's episode ended resets it, returning its first observation,
  reward 0 and both flags false; the action given for it is not used;
* seeds: ``reset(seed=s)`` seeds sub-environment ``i`` with ``s + i`` (a list gives each its
  own; None draws them), and a sub-environment's later episodes take their run seeds from its
  own generator, as a single environment's ``reset()`` does;
* ``reset(options={"reset_mask": mask})`` resets only the sub-environments of ``mask``;
* infos: ``time_s``, ``position_error_m``, ``run_seed`` and ``status`` (and with a 6-DOF
  vehicle ``depth_error_m``) per sub-environment, each with its ``_key`` mask (all true).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from auvtrack.envs.batch import STATUS, Batch
from auvtrack.envs.tracking import RENDER_MODES, check_options

__all__ = ["TrackingVectorEnv"]

_STATUS = np.array(STATUS, dtype=object)


class TrackingVectorEnv(VectorEnv):
    """N sub-environments of ``auvtrack/Tracking-v0`` stepped by one compiled call.

    Parameters
    ----------
    num_envs : int
    scenario, overrides, action_mode, error_scale_m, reward_clip, actuator_penalty,
    residual_scale, render_mode
        As :class:`~auvtrack.envs.tracking.TrackingEnv`; ``render_mode="rgb_array"`` makes
        :meth:`render` return one frame per sub-environment.
    max_episode_steps : int, optional
        Truncate the episodes after this many steps (as ``gymnasium.make``'s ``TimeLimit``).
    parallel : bool, optional
        Spread the sub-environments over the cores (default: from
        :data:`~auvtrack.envs.batch.PARALLEL_FROM` sub-environments on).
    record : bool
        Log every sample of every sub-environment (:meth:`result`); on with rendering.

    Examples
    --------
    >>> import gymnasium
    >>> envs = gymnasium.make_vec("auvtrack/Tracking-v0", num_envs=3,
    ...                           vectorization_mode="vector_entry_point", scenario="paper")
    >>> obs, infos = envs.reset(seed=10)
    >>> obs.shape, infos["run_seed"].tolist()
    ((3, 12), [10, 11, 12])
    >>> obs, rewards, terminated, truncated, infos = envs.step(np.zeros((3, 2), np.float32))
    >>> rewards.shape, terminated.tolist(), infos["status"].tolist()
    ((3,), [False, False, False], ['ok', 'ok', 'ok'])
    >>> envs.metadata["autoreset_mode"].name
    'NEXT_STEP'
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 20,
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, scenario: str = "paper",
                 overrides: list[str] | None = None, action_mode: str = "direct",
                 error_scale_m: float = 1.0, reward_clip: float = 25.0,
                 actuator_penalty: float = 0.01,
                 residual_scale: tuple[float, ...] = (1.0, 2.0),
                 render_mode: str | None = None, max_episode_steps: int | None = None,
                 parallel: bool | None = None, record: bool = False,
                 depth_error_scale_m: float = 0.25):
        from auvtrack.scenarios.config import load_scenario

        options = check_options(action_mode, error_scale_m, reward_clip, actuator_penalty,
                                residual_scale, render_mode, depth_error_scale_m)
        self.render_mode = render_mode
        self.action_mode = action_mode
        self.scenario = load_scenario(scenario, list(overrides or []))
        self._batch = Batch(self.scenario, num_envs, record=bool(record or render_mode),
                            parallel=parallel, max_episode_steps=max_episode_steps, **options)
        b = self._batch
        self.num_envs = b.num_envs
        self.metadata = {**self.metadata, "render_fps": 1.0 / b.period}
        self.period, self.duration, self.n_steps = b.period, b.duration, b.n
        self.trajectory = b.trajectory
        self.obs_scale = b.obs_scale.copy()
        self.obs_names = b.obs_names
        self.six = b.six
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(b.n_act,), dtype=np.float32)
        self.single_observation_space = spaces.Box(b.obs_low, b.obs_high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._all = np.ones(self.num_envs, dtype=bool)

    @property
    def parallel(self) -> bool:
        """Whether the compiled step spreads the sub-environments over the cores."""
        return self._batch.parallel

    def _run_seed(self, i: int, seed: int | None) -> int:
        """Sub-environment ``i``'s next run seed, drawn as a single environment's reset draws it."""
        if seed is not None:
            if int(seed) < 0:
                raise ValueError(f"seed must be >= 0, got {seed}")
            self._rngs[i], _ = seeding.np_random(int(seed))
            return int(seed)
        if self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random()
        return int(self._rngs[i].integers(0, 2**31 - 1))

    def _infos(self) -> dict[str, Any]:
        b = self._batch
        infos = {"time_s": b.k * b.period, "_time_s": self._all.copy(),
                 "position_error_m": b.err.copy(), "_position_error_m": self._all.copy(),
                 "run_seed": b.run_seed.copy(), "_run_seed": self._all.copy(),
                 "status": _STATUS[b.status], "_status": self._all.copy()}
        if b.six:
            infos["depth_error_m"] = b.depth_err.copy()
            infos["_depth_error_m"] = self._all.copy()
        return infos

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None):
        """Reset every sub-environment (or those of ``options["reset_mask"]``); see the module
        docstring for the seeds."""
        super().reset(seed=seed if isinstance(seed, int) else None)
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed as a list must have num_envs={self.num_envs} entries, "
                                 f"got {len(seeds)}")
        mask = self._all
        if options is not None and "reset_mask" in options:
            mask = options["reset_mask"]
            if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_
                    and mask.shape == (self.num_envs,)):
                raise ValueError(f"options['reset_mask'] must be a bool array of shape "
                                 f"({self.num_envs},), got {mask!r}")
        run_seeds = [self._run_seed(i, seeds[i]) if mask[i] else 0
                     for i in range(self.num_envs)]
        obs = self._batch.reset(run_seeds, mask)
        self._autoreset[mask] = False
        return obs.copy(), self._infos()

    def step(self, actions):
        """One period of every sub-environment (NEXT_STEP autoreset: see the module docstring)."""
        resets = {int(i): self._run_seed(int(i), None) for i in np.flatnonzero(self._autoreset)}
        obs, reward, terminated, truncated = self._batch.step(actions, resets)
        self._autoreset = terminated | truncated
        return obs.copy(), reward.copy(), terminated, truncated, self._infos()

    def result(self, i: int = 0):
        """Sub-environment ``i``'s episode so far (``record=True``; see
        :meth:`auvtrack.envs.batch.Batch.result`)."""
        return self._batch.result(i)

    def render(self):
        """One frame per sub-environment (``render_mode="rgb_array"``), else None."""
        if self.render_mode is None:
            return None
        from auvtrack.envs.render import plan_view

        b = self._batch
        return tuple(plan_view(b.ref, b.log(i) if b.started[i] else None, int(b.k[i]),
                               f"{self.scenario.name} #{i}", six=b.six, depth_cmd=b.depth_cmd,
                               period=b.period) for i in range(self.num_envs))
