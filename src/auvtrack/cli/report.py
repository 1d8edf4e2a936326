"""``auvtrack report DIR``: DIR/report.html, one self-contained page of a run, compare or campaign."""

from __future__ import annotations

from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("report", help="write DIR/report.html for a run, compare or campaign folder",
                       description="Write DIR/report.html: the metrics as tables (metrics.json; "
                       "summary.json and results.csv of a campaign), every figure embedded, "
                       "the scenario as TOML and the versions of auvtrack and its "
                       "dependencies. The page needs no network access.")
    p.add_argument("dir", type=Path, help="a folder written by auvtrack run, compare or campaign")
    p.set_defaults(func=main)


def main(args) -> int:
    from auvtrack.analysis.html_report import detect_kind, write_report

    kind = detect_kind(args.dir)
    path = write_report(args.dir)
    print(f"auvtrack report: {kind} {args.dir} -> {path}")
    return 0
