"""The native vector environment as a Stable-Baselines3 ``VecEnv`` (optional extra ``rl``).

SB3 trains on its own ``VecEnv`` API, whose autoreset differs from Gymnasium 1.x's
``NEXT_STEP``: a sub-environment whose episode ends is reset in the same step, the step
returns its first new observation and puts the last one in ``info["terminal_observation"]``
(with ``info["TimeLimit.truncated"]`` for a truncation, so the value is bootstrapped).
``NativeVecEnv`` gives a :class:`~auvtrack.envs.vector.TrackingVectorEnv` that API: after a
step it resets the finished sub-environments at once (``reset(options={"reset_mask": ...})``,
their run seeds drawn by their own generators, as NEXT_STEP would have), so every compiled step
advances every vehicle. ``pip install "auvtrack[rl]"`` brings SB3 and torch (see
``examples/train_residual.py``); without SB3, using ``NativeVecEnv`` raises
:class:`~auvtrack._optional.MissingExtraError` naming the extra (importing this module does
not).

Examples
--------
>>> from auvtrack._optional import MissingExtraError
>>> from auvtrack.envs.vector import TrackingVectorEnv
>>> try:
...     from auvtrack.envs.sb3 import NativeVecEnv
...     venv = NativeVecEnv(TrackingVectorEnv(2, scenario="paper"))
... except MissingExtraError:  # SB3 not installed
...     venv = None
>>> venv is None or (venv.num_envs, venv.reset().shape) == (2, (2, 12))
True
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auvtrack._optional import require

__all__ = ["NativeVecEnv"]  # noqa: F822 - built by __getattr__


def __getattr__(name: str):
    if name == "NativeVecEnv":  # built on first use, so that the module imports without SB3
        cls = _build()
        globals()["NativeVecEnv"] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _build():
    require("stable_baselines3", "rl", "the Stable-Baselines3 adapter auvtrack.envs.sb3")
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    from auvtrack.envs.vector import TrackingVectorEnv

    class NativeVecEnv(VecEnv):
        """SB3's ``VecEnv`` over a :class:`~auvtrack.envs.vector.TrackingVectorEnv` (see the
        module docstring). ``run_seeds`` collects every episode's run seed (to check that
        evaluation seeds stay held out)."""

        def __init__(self, venv: TrackingVectorEnv):
            self.venv = venv
            super().__init__(venv.num_envs, venv.single_observation_space,
                             venv.single_action_space)
            self.run_seeds: list[int] = []
            self._actions: np.ndarray | None = None

        def reset(self):
            seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
            obs, infos = self.venv.reset(seed=seeds)
            self._reset_seeds()
            self._reset_options()
            self.run_seeds += [int(s) for s in infos["run_seed"]]
            self.reset_infos = self._split(infos)
            return obs

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = np.asarray(actions, dtype=np.float32)

        def step_wait(self):
            obs, reward, terminated, truncated, infos = self.venv.step(self._actions)
            done = terminated | truncated
            info_list = self._split(infos)
            for i in range(self.num_envs):
                info_list[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if done.any():
                for i in np.flatnonzero(done):
                    info_list[i]["terminal_observation"] = obs[i].copy()
                first, rinfos = self.venv.reset(options={"reset_mask": done.copy()})
                obs[done] = first[done]
                self.run_seeds += [int(s) for s in rinfos["run_seed"][done]]
            return obs, reward.astype(np.float32), done, info_list

        def _split(self, infos: dict[str, Any]) -> list[dict[str, Any]]:
            keys = [k for k in infos if not k.startswith("_")]
            return [{k: infos[k][i].item() if hasattr(infos[k][i], "item") else infos[k][i]
                     for k in keys} for i in range(self.num_envs)]

        def close(self) -> None:
            self.venv.close()

        def get_attr(self, attr_name: str, indices=None) -> list[Any]:
            return [getattr(self.venv, attr_name)] * len(self._get_indices(indices))

        def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
            setattr(self.venv, attr_name, value)

        def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
            return [getattr(self.venv, method_name)(*method_args, **method_kwargs)
                    for _ in self._get_indices(indices)]

        def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
            return [False] * len(self._get_indices(indices))

        def get_images(self):
            frames = self.venv.render()
            return list(frames) if frames is not None else [None] * self.num_envs

    return NativeVecEnv
