"""Evaluate a random and a PD policy on ``auvtrack/Tracking-v0`` and print their returns.

    python examples/gym_policies.py                 # the paper scenario, seeds 1-3, full episodes
    python examples/gym_policies.py --max-steps 200 --episodes 1

The PD policy steers toward a point just ahead of the reference point (its bearing in the body
frame, damped by the yaw-rate error) and sets the shaft speed from the reference speed plus a
term on the along-track distance. It is a baseline to beat, not a tuned controller.
Needs the ``gym`` extra: ``pip install "auvtrack[gym]"``.
"""

from __future__ import annotations

import argparse
import importlib
import math
import sys

import numpy as np


def pd_policy(obs: np.ndarray, cruise_fraction: float, lead_s: float = 1.0) -> np.ndarray:
    """(shaft, rudder) in [-1, 1] from one observation of ``auvtrack/Tracking-v0`` in physical
    units (the observation times the environment's ``obs_scale``).

    Steers toward the reference point moved ``lead_s`` ahead along its velocity (its bearing in
    the body frame, damped by the yaw-rate error); the shaft follows the reference speed plus a
    term on the along-track distance. Gains set by hand on seeds 1-2, not optimised.
    """
    ahead, starboard, u, r = obs[0], obs[1], obs[3], obs[5]
    u_ref, v_ref, r_ref = obs[6], obs[7], obs[8]
    bearing = math.atan2(starboard + lead_s * v_ref, max(ahead + lead_s * u_ref, 0.5))
    rudder = -(3.0 * bearing - 0.6 * (r - r_ref))  # a positive rudder turns to port
    shaft = cruise_fraction * (u_ref + 2.0 * ahead) / 1.4 + 0.3 * (u_ref - u)
    return np.clip(np.array([shaft, rudder], dtype=np.float32), -1.0, 1.0)


def evaluate(env, policy, seeds, rng=None) -> list[float]:
    """Return of ``policy(obs)`` (or of uniform random actions from ``rng``) per seed."""
    returns = []
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            a = rng.uniform(-1.0, 1.0, 2).astype(np.float32) if policy is None else policy(obs)
            obs, reward, terminated, truncated, _ = env.step(a)
            total += reward
            done = terminated or truncated
        returns.append(total)
    return returns


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="paper", help="scenario name or TOML file")
    p.add_argument("--episodes", type=int, default=3, help="episodes per policy (seeds 1..N)")
    p.add_argument("--max-steps", type=int, default=None, help="cut episodes at N steps")
    args = p.parse_args(argv)
    try:
        envs = importlib.import_module("auvtrack.envs")  # registers the env, or names the extra
        gymnasium = importlib.import_module("gymnasium")
    except ImportError as exc:  # auvtrack._optional.MissingExtraError names the extra
        print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    if args.episodes < 1:
        print(f"error: --episodes must be >= 1, got {args.episodes}", file=sys.stderr)
        return 2
    kwargs = {} if args.max_steps is None else {"max_episode_steps": args.max_steps}
    env = gymnasium.make(envs.ENV_ID, scenario=args.scenario, **kwargs)
    base = env.unwrapped
    # shaft fraction for the cruise speed: thrust ~ n^2 and drag ~ u^2, so n/n_max ~ u/u_top
    cruise = 1.4 / base.scenario.vehicle.top_speed_m_s
    seeds = range(1, args.episodes + 1)
    rand = evaluate(env, None, seeds, np.random.default_rng(0))
    pd = evaluate(env, lambda o: pd_policy(o * base.obs_scale, cruise), seeds)
    print(f"random policy: mean return {np.mean(rand):.1f} over {len(rand)} episodes "
          f"({', '.join(f'{r:.1f}' for r in rand)})")
    print(f"PD policy:     mean return {np.mean(pd):.1f} over {len(pd)} episodes "
          f"({', '.join(f'{r:.1f}' for r in pd)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
