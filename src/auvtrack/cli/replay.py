"""``auvtrack replay DIR --run K``: re-run one campaign run exactly and write its full output."""

from __future__ import annotations

import sys
from pathlib import Path

from auvtrack._safe import one_line
from auvtrack.cli._trust import add_allow_code


def register(sub) -> None:
    p = sub.add_parser("replay", help="re-run one run of a campaign and write its time series",
                       description="Re-run run K of the campaign in DIR (same sampled scenario, "
                       "same run seed, all campaign controllers), write its time series and "
                       "figures as `auvtrack run` does, and check its metrics against the "
                       "campaign's rows.")
    p.add_argument("dir", type=Path, help="a campaign folder (holds campaign.json)")
    p.add_argument("--run", type=int, required=True, metavar="K", help="run index")
    p.add_argument("--out", type=Path, default=None, help="output folder (default DIR/replay-K)")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    add_allow_code(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from auvtrack.campaigns.replay import load_replay, replay_run
    from auvtrack.campaigns.spec import campaign_code
    from auvtrack.cli._trust import refuse_code

    spec, base, _ = load_replay(args.dir)  # regular files inside DIR only; nothing imported
    refuse_code(campaign_code(spec, base), f"campaign folder {str(args.dir)!r}", args.allow_code)
    out = args.out if args.out is not None else args.dir / f"replay-{args.run}"
    rep = replay_run(args.dir, args.run, args.out, figures=not args.no_figures)
    print(f"auvtrack replay: run {args.run} (run seed {rep.plan.run_seed}) of {args.dir} -> {out}")
    for key, value in rep.plan.parameters.items():
        print(f"  {key} = {value!r}")
    if rep.status == "invalid":
        print(f"error: run {args.run} is not a valid scenario: {one_line(rep.error)}",
              file=sys.stderr)
        return 1
    if rep.campaign_row_missing:
        print("the campaign has no row for this run yet: nothing to compare")
        return 0
    if rep.mismatches:
        print("metrics DIFFER from the campaign's rows: " + "; ".join(rep.mismatches[:5]))
        print(f"error: run {args.run} replayed differs from the campaign's rows in "
              f"{len(rep.mismatches)} value(s)", file=sys.stderr)
        return 1
    print(f"metrics equal the campaign's rows exactly ({len(rep.rows)} controllers, "
          f"{rep.n_compared} values)")
    return 0
