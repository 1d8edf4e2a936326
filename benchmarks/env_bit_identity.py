"""``auvtrack/Tracking-v0`` rollouts digested bit for bit, for refactors of the environments.

Flies fixed rollouts (seeded random actions, autoresets, a divergence, path following, the
native vector environment on both loops, a recorded episode's log) in both action modes on
``paper``, ``paper-faults``, ``learning``, ``survey-los`` and, where the code supports it, the
6-DOF ``paper-6dof``, and records a SHA-256 of every observation, reward, flag, error and log
array (raw bytes). ``--write FILE`` stores the digests; ``--check FILE`` compares a new run with
them and prints each difference (exit 1); a case the stored run refused (older code without
6-DOF support) is listed as new.

Usage::

    PYTHONPATH=<old checkout>/src python benchmarks/env_bit_identity.py --write before.json
    python benchmarks/env_bit_identity.py --check before.json
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys

import numpy as np


def _digest(a) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def _single(scenario, overrides, mode, seed, steps, dim):
    from auvtrack.envs import TrackingEnv

    env = TrackingEnv(scenario, overrides, action_mode=mode)
    rng = np.random.default_rng(seed)
    o, _ = env.reset(seed=seed)
    obs, rew, flags, errs = [o], [], [], []
    for _ in range(steps):
        a = rng.uniform(-1.2, 1.2, dim).astype(np.float32) * (0.3 if mode == "residual" else 1)
        o, r, te, tr, info = env.step(a)
        obs.append(o)
        rew.append(r)
        flags.append((te, tr))
        errs.append([info["position_error_m"], info.get("depth_error_m", 0.0)])
        if te or tr:
            o, _ = env.reset()
            obs.append(o)
    log = env.result().data
    return {"obs": np.array(obs), "reward": np.array(rew), "flags": np.array(flags),
            "errors": np.array(errs), "last_log": log}


def _vector(scenario, mode, n, steps, dim, parallel, max_steps):
    import gymnasium

    import auvtrack.envs as envs

    venv = gymnasium.make_vec(envs.ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                              scenario=scenario, action_mode=mode, max_episode_steps=max_steps,
                              parallel=parallel)
    rng = np.random.default_rng(5)
    o, _ = venv.reset(seed=11)
    obs, rew, flags = [o], [], []
    for _ in range(steps):
        o, r, te, tr, info = venv.step(rng.uniform(-1, 1, (n, dim)).astype(np.float32))
        obs.append(o)
        rew.append(r)
        flags.append(np.stack([te, tr]))
    return {"obs": np.array(obs), "reward": np.array(rew), "flags": np.array(flags),
            "run_seed": info["run_seed"]}


CASES = {
    "paper/direct": lambda: _single("paper", [], "direct", 3, 700, 2),
    "paper/residual": lambda: _single("paper", [], "residual", 4, 700, 2),
    "paper-faults/residual": lambda: _single("paper-faults", [], "residual", 5, 450, 2),
    "paper-faults/direct": lambda: _single("paper-faults", [], "direct", 6, 450, 2),
    "paper/diverging": lambda: _single("paper", ["simulation.divergence_bound_m=1.5"], "direct",
                                       1, 300, 2),
    "survey-los/residual": lambda: _single(
        "survey-los", ["trajectory.lanes=1", "trajectory.time_limit_factor=1",
                       "simulation.settle_s=0"], "residual", 5, 900, 2),
    "paper-faults/native-9-parallel": lambda: _vector("paper-faults", "direct", 9, 160, 2, True,
                                                      50),
    "learning/native-3-residual": lambda: _vector("learning", "residual", 3, 120, 2, False, 40),
    "paper-6dof/direct": lambda: _single("paper-6dof", [], "direct", 3, 700, 3),
    "paper-6dof/residual": lambda: _single("paper-6dof", [], "residual", 4, 700, 3),
    "paper-6dof/native-9-parallel": lambda: _vector("paper-6dof", "residual", 9, 120, 3, True,
                                                    50),
}


def digests() -> dict:
    out = {}
    for name, case in CASES.items():
        try:
            arrays = case()
        except ValueError as exc:  # e.g. older code refusing a 6-DOF scenario
            out[name] = {"refused": str(exc)}
            print(f"{name}: refused ({exc})", flush=True)
            continue
        out[name] = {k: _digest(v) for k, v in arrays.items()}
        print(f"{name}: {len(arrays)} arrays", flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", metavar="FILE")
    g.add_argument("--check", metavar="FILE")
    args = ap.parse_args(argv)
    new = digests()
    if args.write:
        with open(args.write, "w") as f:
            json.dump(new, f, indent=1)
        print(f"wrote {args.write}")
        return 0
    with open(args.check) as f:
        old = json.load(f)
    bad = 0
    for name, d in new.items():
        before = old.get(name)
        if before is None or "refused" in before:
            print(f"new: {name}" + (" (the stored run refused it)" if before else ""))
            continue
        for k, v in d.items():
            if before.get(k) != v:
                print(f"DIFFERENT: {name} {k}")
                bad += 1
    print(f"{len(new)} cases compared, {bad} differences")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
