"""Reinforcement learning on ``auvtrack/Tracking-v0``: train, then evaluate on held-out seeds.

    python benchmarks/rl.py --out runs/rl --json runs/rl/results.json --figure docs/img/rl_learning_curve.png
    python benchmarks/rl.py --minutes 2 --direct-minutes 1 --seeds 101-102   # a quick look

Needs the ``rl`` extra (stable-baselines3, torch). Two experiments, each trained with
``examples/train_residual.py``'s recipe (PPO on the native vector environment):

* residual: the policy adds v_ad to DI + PD's channel accelerations on ``learning`` for
  ``--minutes`` of wall time, validated on seeds 201-202 while it trains; evaluated on
  ``--seeds`` (default 101-105, never met in training) by the last-lap cruise RMS position
  error, beside DI + PD (the zero residual, which is DI + PD bit for bit) and the adaptive
  LSSVM (``auvtrack compare``'s, trained offline on each seed's own collection run);
* direct: the policy commands shaft and rudder on ``paper`` for ``--direct-minutes``;
  evaluated by its return on the same seeds beside uniform random actions and the PD policy
  of ``examples/gym_policies.py`` (and, as the issue measured, the sum of -e^2).

The ratios are ratios of means over the seeds, as ``benchmarks/learning_targets.py`` states
its targets.
"""

from __future__ import annotations

import argparse
import json
import os
import runpy
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def seeds_of(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b) + 1)) if b else [int(a)]
    return out


def _example(name: str) -> dict:
    return runpy.run_path(str(ROOT / "examples" / name), run_name=name.removesuffix(".py"))


def residual_experiment(tr, minutes: float, seeds, out: Path, train_seed: int,
                        sets: dict | None = None) -> dict:
    hp = tr["hyper"]("residual", sets)
    t0 = time.time()
    model, vecnorm, meta = tr["train"]("learning", "residual", minutes, 50_000_000, train_seed,
                                       hp, out / "residual")
    train_s = time.time() - t0
    vecnorm.training = False
    held = set(seeds) | {201, 202}
    met = held & set(vecnorm.venv.venv.run_seeds)
    rl = tr["rollout"]("learning", "residual", seeds,
                       lambda o: tr["policy_actions"](model, vecnorm, o), hp)
    zero = tr["rollout"]("learning", "residual", seeds,
                         lambda o: np.zeros((o.shape[0], 2), np.float32), hp)
    zero_val = tr["rollout"]("learning", "residual", (201, 202),
                             lambda o: np.zeros((o.shape[0], 2), np.float32), hp)
    from auvtrack.analysis.runs import run_scenario
    from auvtrack.scenarios.config import load_scenario

    sc = load_scenario("learning")
    adaptive, di_pd = [], []
    for s in seeds:
        outc = run_scenario(sc, s, ("di-pd", "adaptive-lssvm"))
        adaptive.append(tr["last_lap"](outc.metrics["adaptive-lssvm"]))
        di_pd.append(tr["last_lap"](outc.metrics["di-pd"]))
    # the zero residual is DI + PD: the same last-lap RMS as auvtrack's own DI + PD run
    zero_ll = [tr["last_lap"](r["metrics"]) for r in zero]
    rl_ll = [tr["last_lap"](r["metrics"]) for r in rl]
    return {"train_wall_s": train_s, "timesteps": meta["timesteps"],
            "episodes": meta["episodes_started"], "held_out_seeds_met_in_training": sorted(met),
            "seeds": list(seeds), "rl_last_lap_m": rl_ll, "di_pd_last_lap_m": zero_ll,
            "di_pd_compare_last_lap_m": di_pd, "adaptive_last_lap_m": adaptive,
            "rl_per_lap_m": [r["metrics"]["per_lap_cruise_rms_m"] for r in rl],
            "rl_status": [r["status"] for r in rl],
            "rl/di_pd": float(np.mean(rl_ll) / np.mean(zero_ll)),
            "adaptive/di_pd": float(np.mean(adaptive) / np.mean(zero_ll)),
            "rl_return": [r["return"] for r in rl], "di_pd_return": [r["return"] for r in zero],
            "di_pd_validation_last_lap_m": [tr["last_lap"](r["metrics"]) for r in zero_val],
            "curve": meta["curve"], "hyper": hp}


def direct_experiment(tr, minutes: float, seeds, out: Path, train_seed: int,
                      sets: dict | None = None) -> dict:
    hp = tr["hyper"]("direct", sets)
    t0 = time.time()
    model, vecnorm, meta = tr["train"]("paper", "direct", minutes, 50_000_000, train_seed, hp,
                                       out / "direct", validation_seeds=(201, 202))
    train_s = time.time() - t0
    vecnorm.training = False
    import auvtrack.envs as envs

    scale = envs.TrackingEnv("paper").obs_scale
    pd = _example("gym_policies.py")["pd_policy"]
    cruise = 1.4 / 2.6
    rng = np.random.default_rng(0)
    policies = {
        "ppo": lambda o: tr["policy_actions"](model, vecnorm, o),
        "random": lambda o: rng.uniform(-1, 1, (o.shape[0], 2)).astype(np.float32),
        "pd": lambda o: np.array([pd(row * scale, cruise) for row in o], np.float32),
    }
    res = {name: tr["rollout"]("paper", "direct", seeds, f, hp) for name, f in policies.items()}
    return {"train_wall_s": train_s, "timesteps": meta["timesteps"],
            "episodes": meta["episodes_started"], "seeds": list(seeds),
            **{f"{n}_return": [r["return"] for r in v] for n, v in res.items()},
            **{f"{n}_sum_neg_e2": [r["sum_neg_e2"] for r in v] for n, v in res.items()},
            **{f"{n}_status": [r["status"] for r in v] for n, v in res.items()},
            "curve": meta["curve"], "hyper": hp}


def figure(result: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    r = result["residual"]
    c = [row for row in r["curve"] if "validation_last_lap_m" in row]
    ax = axes[0]
    ax.plot([row["wall_s"] / 60 for row in c], [row["validation_last_lap_m"] for row in c],
            "o-", label="PPO residual (validation seeds 201-202)")
    ax.axhline(np.mean(r["di_pd_validation_last_lap_m"]), color="0.5", ls=":",
               label="DI + PD, validation seeds")
    ax.axhline(np.mean(r["di_pd_last_lap_m"]), color="k", ls="--",
               label=f"DI + PD, seeds {r['seeds'][0]}-{r['seeds'][-1]}")
    ax.axhline(np.mean(r["adaptive_last_lap_m"]), color="tab:green", ls="--",
               label="adaptive LSSVM, same seeds")
    ax.axhline(np.mean(r["rl_last_lap_m"]), color="tab:blue", ls="--",
               label="PPO residual, same seeds")
    ax.set_xlabel("training wall time [min]")
    ax.set_ylabel("last-lap cruise RMS [m]")
    ax.set_title("learning, residual mode")
    ax.legend(fontsize=7)
    d = result.get("direct")
    ax = axes[1]
    if d:
        c = [row for row in d["curve"] if "validation_return" in row]
        ax.plot([row["wall_s"] / 60 for row in c], [row["validation_return"] for row in c], "o-",
                label="PPO direct (validation seeds)")
        for name, style in (("random", "tab:red"), ("pd", "k")):
            ax.axhline(np.mean(d[f"{name}_return"]), ls="--", color=style,
                       label=f"{name}, seeds {d['seeds'][0]}-{d['seeds'][-1]}")
        ax.set_xlabel("training wall time [min]")
        ax.set_ylabel("return")
        ax.set_title("paper, direct mode")
        ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def _sets(hp: dict, items: list[str]) -> dict:
    out = {}
    for item in items:
        key, _, value = item.partition("=")
        if key not in hp:
            raise SystemExit(f"error: unknown hyper-parameter {key!r}; one of {sorted(hp)}")
        out[key] = type(hp[key])(float(value))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=20.0, help="residual training budget")
    ap.add_argument("--direct-minutes", type=float, default=10.0, help="direct training budget")
    ap.add_argument("--seeds", default="101-105", help="held-out evaluation seeds")
    ap.add_argument("--train-seed", type=int, default=0)
    ap.add_argument("--out", default="runs/rl")
    ap.add_argument("--only", default="both", choices=("both", "residual", "direct"),
                    help="run one experiment (the other's results from --merge, if given)")
    ap.add_argument("--merge", default=None, help="a results JSON to take the other from")
    ap.add_argument("--set", dest="sets", action="append", default=[],
                    help="residual hyper-parameter name=value (examples/train_residual.py)")
    ap.add_argument("--direct-set", dest="direct_sets", action="append", default=[],
                    help="direct hyper-parameter name=value")
    ap.add_argument("--json", default=None)
    ap.add_argument("--figure", default=None)
    args = ap.parse_args(argv)
    tr = _example("train_residual.py")
    sets = {m: _sets(tr["hyper"](m), items)
            for m, items in (("residual", args.sets), ("direct", args.direct_sets))}
    seeds = seeds_of(args.seeds)
    out = Path(args.out)
    load0 = os.getloadavg()
    print(f"load average {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} on {os.cpu_count()} cores",
          flush=True)
    result = {"load_before": load0}
    if args.merge:
        old = json.loads(Path(args.merge).read_text())
        result.update({k: old[k] for k in ("residual", "direct") if k in old})
        result["merged_from"] = args.merge
    if args.only != "direct":
        result["residual"] = residual_experiment(tr, args.minutes, seeds, out, args.train_seed,
                                                 sets["residual"])
    r = result.get("residual")
    if r:
        print(f"residual: {r['timesteps']} steps in {r['train_wall_s']:.0f} s; last-lap cruise "
              f"RMS over seeds {r['seeds']}: PPO {np.mean(r['rl_last_lap_m']):.4f} m, DI + PD "
              f"{np.mean(r['di_pd_last_lap_m']):.4f} m, adaptive LSSVM "
              f"{np.mean(r['adaptive_last_lap_m']):.4f} m; PPO / DI + PD {r['rl/di_pd']:.3f}, "
              f"adaptive / DI + PD {r['adaptive/di_pd']:.3f}", flush=True)
    if args.direct_minutes > 0 and args.only != "residual":
        result["direct"] = direct_experiment(tr, args.direct_minutes, seeds, out,
                                             args.train_seed, sets["direct"])
    if "direct" in result:
        d = result["direct"]
        print(f"direct: {d['timesteps']} steps in {d['train_wall_s']:.0f} s; mean return "
              f"(sum of -e^2) over seeds {seeds}: PPO {np.mean(d['ppo_return']):.1f} "
              f"({np.mean(d['ppo_sum_neg_e2']):.1f}), random {np.mean(d['random_return']):.1f} "
              f"({np.mean(d['random_sum_neg_e2']):.1f}), PD {np.mean(d['pd_return']):.1f} "
              f"({np.mean(d['pd_sum_neg_e2']):.1f})", flush=True)
    result["load_after"] = os.getloadavg()
    print(f"load average after: {result['load_after']}")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(result, indent=1, default=float))
    if args.figure:
        figure(result, Path(args.figure))
    return 0


if __name__ == "__main__":
    sys.exit(main())
