"""The command line's trust rule (``docs/trust.md``): a controller named by a file (a scenario,
a campaign, a results folder; a plug-in label ``[controller.plugins.LABEL]`` defined there) is
code someone else may have written, so it is flown only with ``--allow-code``; a controller
whose code the command line names itself (``--controllers path/to/file.py:Class``,
``--set controller.name=...``, ``--set controller.plugins.LABEL.class=...``) is the user's own
choice."""

from __future__ import annotations

ALLOW_HELP = ("fly a user controller (Python code) that the scenario, campaign or folder names; "
              "without it such a file is refused, naming the code it would run")


def add_allow_code(p, help: str = ALLOW_HELP) -> None:
    p.add_argument("--allow-code", action="store_true", help=help)


def refuse_code(names, source: str, allow: bool, hint: str = "",
                trusted: set[str] | frozenset[str] = frozenset()) -> None:
    """``UserError`` (one line) if ``names`` hold a user controller whose code is not in
    ``trusted`` (the code the command line names itself) and ``allow`` is false: what code it
    would run and how to allow it. An item is a spec (``file.py:Class``, ``module:Class``), a
    built-in name, or a ``(label, spec)`` pair of a plug-in entry. Nothing is imported.

    Examples
    --------
    >>> refuse_code(["di-pd"], "scenario 'x.toml'", allow=False)
    >>> refuse_code(["/tmp/x/ctl.py:C"], "scenario 'x.toml'", allow=False)
    Traceback (most recent call last):
    ...
    auvtrack.cli.UserError: scenario 'x.toml' names code: controller '/tmp/x/ctl.py:C' would run ...
    >>> refuse_code([("soft", "/tmp/x/ctl.py:C")], "scenario 'x.toml'", allow=False)
    Traceback (most recent call last):
    ...
    auvtrack.cli.UserError: scenario 'x.toml' names code: controller 'soft' (/tmp/x/ctl.py:C) would ...
    >>> refuse_code([("soft", "/tmp/x/ctl.py:C")], "x", allow=False, trusted={"/tmp/x/ctl.py:C"})
    """
    from auvtrack.cli import UserError
    from auvtrack.control.user import describe_code, is_user_spec

    items = [n if isinstance(n, tuple) else (None, n) for n in names]
    code = [(label, spec) for label, spec in items if is_user_spec(spec) and spec not in trusted]
    if not code or allow:
        return
    more = f" (and {len(code) - 1} more)" if len(code) > 1 else ""
    label, spec = code[0]
    who = repr(spec) if label is None else f"{label!r} ({spec})"
    raise UserError(f"{source} names code: controller {who}{more} would run "
                    f"{describe_code(spec)}; if you trust it, pass --allow-code{hint}")


def command_line_code(overrides: list[str]) -> set[str]:
    """The user controllers' code the ``--set`` items name themselves (``controller.name``,
    ``controller.plugins.LABEL.class``, or the tables holding them), each resolved as the
    scenario resolves it (a relative file against the working directory).

    Examples
    --------
    >>> import os
    >>> sorted(command_line_code(["controller.name=my.py:C", "seed=2",
    ...                           "controller.plugins.b.class='pkg.m:D'"])) == sorted(
    ...     [os.path.join(os.getcwd(), "my.py") + ":C", "pkg.m:D"])
    True
    >>> command_line_code(["controller.name=di-pd"])
    set()
    """
    from pathlib import Path

    from auvtrack.control.user import is_user_spec, resolve_controller_spec
    from auvtrack.scenarios.config import ScenarioError, parse_override

    found = set()
    for item in overrides or []:
        try:
            parts, value = parse_override(item)
        except ScenarioError:
            continue  # reported by the loader
        for p in reversed(parts):  # the item as a nested table from the top
            value = {p: value}
        ctrl = value.get("controller") if isinstance(value, dict) else None
        if not isinstance(ctrl, dict):
            continue
        specs = [ctrl.get("name")]
        plugins = ctrl.get("plugins")
        if isinstance(plugins, dict):
            specs += [e.get("class") for e in plugins.values() if isinstance(e, dict)]
        found |= {resolve_controller_spec(s, Path.cwd()) for s in specs
                  if isinstance(s, str) and is_user_spec(s)}
    return found


def plugin_code(names, plugins) -> list:
    """The items :func:`refuse_code` checks for the controllers ``names`` would fly:
    ``(label, class)`` for a label of ``plugins`` (a ``controller.plugins`` table of
    :class:`~auvtrack.scenarios.config.PluginConfig`), the name itself otherwise.

    Examples
    --------
    >>> from auvtrack.scenarios.config import PluginConfig
    >>> plugin_code(["di-pd", "open"], {"open": PluginConfig.model_validate(
    ...     {"class": "auvtrack.simulation.loop:OpenLoop"})})
    ['di-pd', ('open', 'auvtrack.simulation.loop:OpenLoop')]
    """
    return [(n, plugins[n].class_) if n in plugins else n for n in names]
