"""``auvtrack scenarios``: the shipped scenarios and campaigns with their descriptions."""

from __future__ import annotations

import tomllib
from importlib import resources


def shipped(package: str, folder: str = "") -> list[tuple[str, str]]:
    """``(name, description)`` of every ``*.toml`` shipped in ``package`` (/``folder``), sorted.

    Read straight from the package data, so the listing (and ``--help``) costs no model import.

    Examples
    --------
    >>> ("paper" in dict(shipped("auvtrack.scenarios")), "paper-mc" in
    ...  dict(shipped("auvtrack.campaigns", "examples")))
    (True, True)
    """
    root = resources.files(package)
    if folder:
        root = root.joinpath(folder)
    out = []
    for p in root.iterdir():
        if p.name.endswith(".toml"):
            try:
                desc = str(tomllib.loads(p.read_text(encoding="utf-8")).get("description", ""))
            except (tomllib.TOMLDecodeError, UnicodeDecodeError):  # pragma: no cover - shipped data
                desc = "(unreadable)"
            out.append((p.name[:-5], desc))
    return sorted(out)


def scenario_names() -> list[str]:
    """Names of the shipped scenarios (for ``--help`` texts).

    Examples
    --------
    >>> "paper" in scenario_names()
    True
    """
    return [n for n, _ in shipped("auvtrack.scenarios")]


def register(sub) -> None:
    p = sub.add_parser("scenarios", help="list the shipped scenarios and campaigns",
                       description="List the scenarios (for run, compare, budget, reproduce) and "
                       "the campaigns (for campaign) shipped with auvtrack, with their "
                       "descriptions. Copy one (see the path printed) and edit it.")
    p.set_defaults(func=main)


def main(args) -> int:
    import textwrap

    for title, package, folder, cmd in (("scenarios", "auvtrack.scenarios", "", "auvtrack run NAME"),
                                        ("campaigns", "auvtrack.campaigns", "examples",
                                         "auvtrack campaign NAME")):
        root = resources.files(package)
        if folder:
            root = root.joinpath(folder)
        print(f"{title} ({cmd}; files in {root}):")
        for name, desc in shipped(package, folder):
            print(f"  {name}")
            for line in textwrap.wrap(desc, 92):
                print(f"      {line}")
    return 0
