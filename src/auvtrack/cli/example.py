"""``auvtrack example``: the LSSVM regressor fitted by ``tune`` on a shipped data file."""

from __future__ import annotations

from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("example", help="fit the LSSVM regressor on the shipped example data")
    p.add_argument("--out", type=Path, default=Path("auvtrack-out/lssvm-example"))
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=main)


def main(args) -> int:
    from auvtrack.learning.example import run_example

    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    run_example(args.out, seed=args.seed)
    return 0
