"""The command line's trust rule (``docs/trust.md``): a controller named by a file (a scenario,
a campaign, a results folder) is code someone else may have written, so it is flown only with
``--allow-code``; a controller named on the command line (``--controllers``,
``--set controller.name=...``) is the user's own choice."""

from __future__ import annotations

ALLOW_HELP = ("fly a user controller (Python code) that the scenario, campaign or folder names; "
              "without it such a file is refused, naming the code it would run")


def add_allow_code(p) -> None:
    p.add_argument("--allow-code", action="store_true", help=ALLOW_HELP)


def refuse_code(names, source: str, allow: bool, hint: str = "") -> None:
    """``UserError`` (one line) if ``names`` hold a user controller and ``allow`` is false:
    what code it would run and how to allow it. Nothing is imported.

    Examples
    --------
    >>> refuse_code(["di-pd"], "scenario 'x.toml'", allow=False)
    >>> refuse_code(["/tmp/x/ctl.py:C"], "scenario 'x.toml'", allow=False)
    Traceback (most recent call last):
    ...
    auvtrack.cli.UserError: scenario 'x.toml' names code: controller '/tmp/x/ctl.py:C' would run ...
    """
    from auvtrack.cli import UserError
    from auvtrack.control.user import describe_code, is_user_spec

    code = [n for n in names if is_user_spec(n)]
    if not code or allow:
        return
    more = f" (and {len(code) - 1} more)" if len(code) > 1 else ""
    raise UserError(f"{source} names code: controller {code[0]!r}{more} would run "
                    f"{describe_code(code[0])}; if you trust it, pass --allow-code{hint}")


def names_controller(overrides: list[str]) -> bool:
    """Whether the ``--set`` items name ``controller.name`` (the user's own choice).

    Examples
    --------
    >>> names_controller(["controller.name=my.py:C"]), names_controller(["seed=2"])
    (True, False)
    """
    from auvtrack.scenarios.config import ScenarioError, parse_override

    for item in overrides or []:
        try:
            parts, value = parse_override(item)
        except ScenarioError:
            continue  # reported by the loader
        if parts == ["controller", "name"] or (parts == ["controller"] and isinstance(value, dict)
                                              and "name" in value):
            return True
    return False
