"""``auvtrack reproduce [--out DIR] [--seeds N]``: the paper's claims beside the measured values."""

from __future__ import annotations

import sys
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("reproduce", help="measure the paper's claims over seeds and write a page",
                       description="Fly the paper scenario (adaptive LSSVM and DI + PD, with the "
                       "scenario's model errors and with a perfect nominal model) on seeds "
                       "1..N with the compiled engine, and write DIR/reproduction.md (each "
                       "claim of the paper beside the measured mean and min-max, and the "
                       "readings of the paper each depends on) and DIR/reproduction.json.")
    p.add_argument("--out", type=Path, default=Path("auvtrack-out/reproduction"),
                   help="output folder (default auvtrack-out/reproduction)")
    p.add_argument("--seeds", type=int, default=10, metavar="N",
                   help="number of seeds, 1..N (default 10)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=main)


def main(args) -> int:
    from auvtrack.analysis.reproduction import write_reproduction

    if not 1 <= args.seeds <= 1000:
        raise ValueError(f"--seeds must be 1 to 1000, got {args.seeds}")
    command = f"auvtrack reproduce --out {args.out} --seeds {args.seeds}"
    progress = None if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    paths = write_reproduction(args.out, tuple(range(1, args.seeds + 1)), command,
                               progress=progress)
    text = paths[1].read_text(encoding="utf-8")
    start = text.index("## Claims")
    print(text[start:text.index("## All measured values")].rstrip())
    print(f"written: {', '.join(str(p) for p in paths)}")
    return 0
