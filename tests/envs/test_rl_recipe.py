"""The reinforcement-learning recipe: SB3's tooling on the environments, the training script."""

import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import auvtrack.envs  # noqa: E402,F401 - registers the environment
from auvtrack.envs import ENV_ID  # noqa: E402
from auvtrack.envs.vector import TrackingVectorEnv  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def _recipe():
    return runpy.run_path(str(REPO / "examples/train_residual.py"), run_name="train_residual")


def test_the_recipe_names_the_rl_extra_when_sb3_is_missing(monkeypatch):
    monkeypatch.setitem(sys.modules, "torch", None)
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    with pytest.raises(SystemExit, match=r'pip install "auvtrack\[rl\]"'):
        _recipe()["main"](["--minutes", "0.01", "--out", "unused"])
    import importlib

    from auvtrack._optional import MissingExtraError

    monkeypatch.delitem(sys.modules, "auvtrack.envs.sb3", raising=False)
    sb3_module = importlib.import_module("auvtrack.envs.sb3")  # imports without SB3
    with pytest.raises(MissingExtraError, match=r"auvtrack\[rl\]"):
        sb3_module.NativeVecEnv  # noqa: B018 - built on first use


def test_the_recipe_rollout_scores_the_zero_residual_as_di_pd():
    """The evaluation helper of the recipe: one episode per seed on the native vector env; the
    zero residual's last-lap cruise RMS is DI + PD's (``auvtrack compare``'s metric)."""
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    tr = _recipe()
    rows = tr["rollout"]("learning", "residual", [101, 102],
                         lambda o: np.zeros((o.shape[0], 2), np.float32))
    assert [r["status"] for r in rows] == ["ok", "ok"] and len(rows[0]["metrics"]
                                                              ["per_lap_cruise_rms_m"]) == 5
    out = run_scenario(load_scenario("learning"), 101, ("di-pd",))
    assert tr["last_lap"](rows[0]["metrics"]) == tr["last_lap"](out.metrics["di-pd"])
    assert rows[0]["return"] < 0


def test_sb3_make_vec_env_check_env_and_the_native_adapter():
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(ENV_ID, n_envs=2)  # SB3 asks for render_mode="rgb_array"
    assert venv.reset().shape == (2, 12) and sb3.__version__
    for mode in ("direct", "residual"):
        check_env(gymnasium.make(ENV_ID, action_mode=mode).unwrapped)
    from auvtrack.envs.sb3 import NativeVecEnv

    v = NativeVecEnv(TrackingVectorEnv(3, scenario="paper", max_episode_steps=5))
    v.seed(4)
    obs = v.reset()
    assert obs.shape == (3, 12) and v.run_seeds == [4, 5, 6]
    for _ in range(5):  # SB3's autoreset: the step that ends an episode returns the next one's
        obs, reward, done, info = v.step(np.zeros((3, 2), np.float32))
    assert done.all() and all(i["TimeLimit.truncated"] for i in info)
    assert info[0]["terminal_observation"].shape == (12,)
    assert np.all(obs[:, 11] == 0.0) and len(v.run_seeds) == 6  # first observations, t = 0
