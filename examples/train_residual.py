"""Train a residual policy for the DI + PD controller with Stable-Baselines3 PPO.

The policy's action is the compensation ``v_ad`` added to DI + PD's two channel accelerations
(``auvtrack/Tracking-v0`` with ``action_mode="residual"``), the slot the paper's LSSVM element
fills, so the two learners are compared on the same structure. Training runs on the native
vector environment (one compiled call steps all the vehicles) through
:class:`auvtrack.envs.sb3.NativeVecEnv`, with ``VecNormalize`` on the observations and the
rewards; the run stops at ``--minutes`` of wall time or ``--timesteps`` steps.

    pip install "auvtrack[rl]"     # stable-baselines3 and torch; see the docs for a CPU torch
    python examples/train_residual.py --minutes 20 --out runs/residual
    python examples/train_residual.py --mode direct --scenario paper --minutes 10 --out runs/direct

Writes ``model.zip`` (the policy), ``vecnormalize.pkl`` (the observation statistics) and
``curve.json`` (the learning curve: steps, wall time, mean training return, validation
last-lap cruise RMS) to ``--out``; ``benchmarks/rl.py`` evaluates them on held-out seeds.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

# OpenMP workers that spin while they wait (the default) take a core from the learner on a
# machine with few cores: torch's and Numba's runtimes read this when they load
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

#: the hyper-parameters of the recipe (``--set name=value`` changes one)
HYPER = {
    "n_envs": 32, "n_steps": 256, "batch_size": 1024, "n_epochs": 5, "learning_rate": 3e-4,
    "gamma": 0.99, "gae_lambda": 0.95, "clip_range": 0.2, "ent_coef": 0.0, "vf_coef": 0.5,
    "max_grad_norm": 0.5, "log_std_init": -1.0, "net_arch": 64, "error_scale_m": 0.25,
    "reward_clip": 25.0, "actuator_penalty": 0.0, "torch_threads": 1, "target_kl": 0.02,
    "lr_decay": 1, "parallel": 0, "use_sde": 0, "sde_sample_freq": -1, "norm_obs": 1,
}
#: what differs in direct mode: errors of metres, not decimetres, and more exploration
DIRECT = {"error_scale_m": 1.0, "log_std_init": -0.5, "actuator_penalty": 0.01}


def hyper(mode: str, sets: dict | None = None) -> dict:
    """The recipe's hyper-parameters for ``mode``, with ``sets`` on top."""
    return {**HYPER, **(DIRECT if mode == "direct" else {}), **(sets or {})}


def _need(name: str):
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        raise SystemExit(f'error: {name} is missing; install it with: pip install "auvtrack[rl]" '
                         f"({exc})") from None


def env_kwargs(mode: str, hp: dict) -> dict:
    """The environment's reward options from the hyper-parameters."""
    out = {"action_mode": mode, "error_scale_m": hp["error_scale_m"],
           "reward_clip": hp["reward_clip"], "actuator_penalty": hp["actuator_penalty"]}
    return out


def make_training_env(scenario: str, mode: str, hp: dict, seed: int):
    """The native vector environment as SB3 trains on it: NativeVecEnv, VecMonitor (episode
    returns), VecNormalize (observations and rewards)."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from auvtrack.envs.sb3 import NativeVecEnv
    from auvtrack.envs.vector import TrackingVectorEnv

    venv = NativeVecEnv(TrackingVectorEnv(int(hp["n_envs"]), scenario=scenario,
                                          parallel=bool(hp["parallel"]), **env_kwargs(mode, hp)))
    venv.seed(seed)
    return VecNormalize(VecMonitor(venv), norm_obs=bool(hp["norm_obs"]), norm_reward=True,
                        clip_obs=10.0, gamma=hp["gamma"])


def policy_actions(model, vecnorm, obs: np.ndarray) -> np.ndarray:
    """The trained policy's deterministic actions for raw observations ``obs`` (N, n)."""
    act, _ = model.predict(vecnorm.normalize_obs(obs), deterministic=True)
    return np.asarray(act, dtype=np.float32)


def rollout(scenario: str, mode: str, seeds, actions_of, hp: dict | None = None):
    """One episode per seed, all at once on a native vector environment (record on):
    ``actions_of(obs) -> actions``. Returns per seed {return, old-style return (-sum e^2),
    metrics of ``analysis.runs.run_metrics``}."""
    from auvtrack.analysis.runs import run_metrics
    from auvtrack.envs.vector import TrackingVectorEnv

    hp = hyper(mode, hp)
    seeds = [int(s) for s in seeds]
    env = TrackingVectorEnv(len(seeds), scenario=scenario, record=True, **env_kwargs(mode, hp))
    obs, _ = env.reset(seed=seeds)
    n = len(seeds)
    total = np.zeros(n)
    total_e2 = np.zeros(n)
    alive = np.ones(n, dtype=bool)
    while alive.any():
        obs, reward, term, trunc, info = env.step(actions_of(obs))
        total[alive] += reward[alive]
        total_e2[alive] -= info["position_error_m"][alive] ** 2
        alive &= ~(term | trunc)
    out = []
    for i, seed in enumerate(seeds):
        res = env.result(i)
        m = run_metrics(res, env.trajectory, env.scenario)
        out.append({"seed": seed, "return": float(total[i]), "sum_neg_e2": float(total_e2[i]),
                    "status": res.status, "metrics": m})
    return out


def last_lap(metrics: dict) -> float:
    laps = metrics.get("per_lap_cruise_rms_m") or []
    return float(laps[-1]) if laps and laps[-1] is not None else float("nan")


def train(scenario: str, mode: str, minutes: float, timesteps: int, seed: int, hp: dict,
          out: Path, validation_seeds=(201, 202), log=print):
    """PPO on the native vector environment until ``minutes`` or ``timesteps``; returns
    (model, VecNormalize, curve rows)."""
    torch = _need("torch")
    sb3 = _need("stable_baselines3")
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(int(hp["torch_threads"]))
    env = make_training_env(scenario, mode, hp, seed)
    w = int(hp["net_arch"])
    t0 = time.time()
    lr0 = float(hp["learning_rate"])

    def learning_rate(_progress: float) -> float:  # linear to 5 % over the wall-time budget
        if not hp["lr_decay"]:
            return lr0
        return lr0 * max(0.05, 1.0 - (time.time() - t0) / (minutes * 60))

    model = sb3.PPO("MlpPolicy", env, n_steps=int(hp["n_steps"]), batch_size=int(hp["batch_size"]),
                    n_epochs=int(hp["n_epochs"]), learning_rate=learning_rate,
                    target_kl=float(hp["target_kl"]) or None, use_sde=bool(hp["use_sde"]),
                    sde_sample_freq=int(hp["sde_sample_freq"]),
                    gamma=hp["gamma"], gae_lambda=hp["gae_lambda"], clip_range=hp["clip_range"],
                    ent_coef=hp["ent_coef"], vf_coef=hp["vf_coef"],
                    max_grad_norm=hp["max_grad_norm"], seed=seed, verbose=0, device="cpu",
                    policy_kwargs={"log_std_init": hp["log_std_init"],
                                   "net_arch": {"pi": [w, w], "vf": [w, w]}})
    curve: list[dict] = []
    every = max(1, int(minutes * 60 / 12))  # about 12 validation points over the budget [s]

    class Budget(BaseCallback):
        last_eval = 0.0

        def _on_step(self) -> bool:
            return time.time() - t0 < minutes * 60

        def _on_rollout_end(self) -> None:
            elapsed = time.time() - t0
            buf = [e["r"] for e in self.model.ep_info_buffer]
            row = {"timesteps": int(self.num_timesteps), "wall_s": elapsed,
                   "train_return": float(np.mean(buf)) if buf else None}
            if elapsed - self.last_eval >= every or not curve:
                self.last_eval = elapsed
                stats = env  # the VecNormalize, frozen copies of its statistics are used
                res = rollout(scenario, mode, validation_seeds,
                              lambda o: policy_actions(self.model, stats, o), hp)
                row["validation_last_lap_m"] = float(np.mean([last_lap(r["metrics"])
                                                              for r in res]))
                row["validation_return"] = float(np.mean([r["return"] for r in res]))
                tr = row["train_return"]
                std = self.model.policy.log_std.exp().detach().numpy().reshape(-1)[:4]
                row["action_std"] = [float(v) for v in std]
                log(f"{elapsed:7.0f} s {row['timesteps']:>9d} steps  train return "
                    f"{float('nan') if tr is None else tr:10.1f}  validation: last-lap RMS "
                    f"{row['validation_last_lap_m']:.4f} m, return "
                    f"{row['validation_return']:.1f}  action std "
                    f"{' '.join(f'{v:.3f}' for v in std)}", flush=True)
            curve.append(row)

    model.learn(total_timesteps=int(timesteps), callback=Budget())
    env.training = False
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    env.save(str(out / "vecnormalize.pkl"))
    train_seeds = sorted(set(env.venv.venv.run_seeds))
    meta = {"scenario": scenario, "mode": mode, "seed": seed, "hyper": hp,
            "wall_s": time.time() - t0, "timesteps": int(model.num_timesteps),
            "episodes_started": len(env.venv.venv.run_seeds), "curve": curve,
            "validation_seeds": list(validation_seeds),
            "training_run_seeds_min_max": [train_seeds[0], train_seeds[-1]]}
    (out / "curve.json").write_text(json.dumps(meta, indent=1))
    return model, env, meta


def load(out: Path, scenario: str, mode: str, hp: dict):
    """The saved policy and its VecNormalize statistics (frozen)."""
    sb3 = _need("stable_baselines3")
    from stable_baselines3.common.vec_env import VecNormalize

    model = sb3.PPO.load(out / "model.zip", device="cpu")
    from auvtrack.envs.sb3 import NativeVecEnv
    from auvtrack.envs.vector import TrackingVectorEnv

    dummy = NativeVecEnv(TrackingVectorEnv(1, scenario=scenario, **env_kwargs(mode, hp)))
    vecnorm = VecNormalize.load(str(out / "vecnormalize.pkl"), dummy)
    vecnorm.training = False
    return model, vecnorm


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="learning")
    p.add_argument("--mode", default="residual", choices=("residual", "direct"))
    p.add_argument("--minutes", type=float, default=20.0, help="wall-time budget")
    p.add_argument("--timesteps", type=int, default=50_000_000, help="step budget")
    p.add_argument("--seed", type=int, default=0, help="training seed (envs 0..n-1 first)")
    p.add_argument("--out", default="runs/residual")
    p.add_argument("--set", dest="sets", action="append", default=[],
                   help="hyper-parameter name=value (see HYPER)")
    args = p.parse_args(argv)
    hp = hyper(args.mode)
    for item in args.sets:
        key, _, value = item.partition("=")
        if key not in hp:
            print(f"error: unknown hyper-parameter {key!r}; one of {sorted(hp)}", file=sys.stderr)
            return 2
        hp[key] = type(hp[key])(float(value))
    import auvtrack.envs  # noqa: F401 - registers the environment, or names the gym extra

    _, _, meta = train(args.scenario, args.mode, args.minutes, args.timesteps, args.seed, hp,
                       Path(args.out))
    print(f"trained {meta['timesteps']} steps in {meta['wall_s']:.0f} s; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
