"""``auvtrack example``: the LSSVM regressor fitted by ``tune`` on a shipped data file."""

from __future__ import annotations

from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("example", help="fit the LSSVM regressor on the shipped example data",
                       description="Fit an RBF LSSVM regressor (tuned by leave-one-out on 75 % "
                       "of the samples) to the shipped Munk sound-speed profile, print its test "
                       "error on the other 25 % and draw the fit (lssvm_munk_fit.png).")
    p.add_argument("--out", type=Path, default=Path("auvtrack-out/lssvm-example"),
                   help="folder for the figure (default auvtrack-out/lssvm-example)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the train/test split (default 0)")
    p.set_defaults(func=main)


def main(args) -> int:
    from auvtrack.learning.example import run_example

    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    run_example(args.out, seed=args.seed)
    return 0
