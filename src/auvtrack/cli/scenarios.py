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


def scenario_toml(sc, command: str = "") -> str:
    """The validated scenario ``sc`` as the TOML text of one file: its ``extends`` chain merged,
    ``--set`` applied and every default filled in; loading it back gives ``sc`` again.

    Examples
    --------
    >>> from auvtrack.scenarios.config import load_scenario
    >>> text = scenario_toml(load_scenario("line"))
    >>> "extends =" in text, 'kind = "line"' in text, "rudder_limit_deg = 13.6" in text
    (False, True, True)
    """
    from auvtrack._toml import dumps_toml

    head = f"# {command}\n" if command else ""
    return (head + "# the scenario resolved: extends merged, --set applied, every default filled "
            "in\n# (save it and run it with: auvtrack run THIS_FILE)\n"
            + dumps_toml(sc.model_dump(mode="json")))


def register(sub) -> None:
    p = sub.add_parser("scenarios", help="list the shipped scenarios and campaigns",
                       description="List the scenarios (for run, compare, budget, reproduce) and "
                       "the campaigns (for campaign) shipped with auvtrack, with their "
                       "descriptions. Copy one (see the path printed) and edit it, or write "
                       "a file that says extends = \"NAME\" and only what differs.")
    p.add_argument("--show", metavar="SCENARIO", default=None,
                   help="print this scenario (a shipped name or a TOML file) fully resolved, "
                   "as TOML: its extends chain merged, --set applied, every default filled in")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="with --show: override a scenario field by its dotted path (repeatable)")
    p.set_defaults(func=main)


def main(args) -> int:
    import textwrap

    if args.show is not None:
        from auvtrack.scenarios.config import load_scenario

        sc = load_scenario(args.show, args.overrides)
        print(scenario_toml(sc, f"auvtrack scenarios --show {args.show}"), end="")
        return 0
    if args.overrides:
        raise ValueError("--set applies to --show SCENARIO; without --show there is nothing "
                         "to override")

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
