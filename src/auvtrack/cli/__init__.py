"""The ``auvtrack`` command line.

Each sub-command lives in its own module of this package and exposes ``register(subparsers)``,
which adds its parser and sets ``func`` to a callable ``func(args) -> int``.  A user error
(``ValueError``, ``FileNotFoundError``, ``UserError``) prints one line on stderr beginning
``error:`` and exits with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from auvtrack import __version__
from auvtrack._optional import MissingExtraError

SUBCOMMAND_MODULES = ("maneuver", "envelope", "run", "compare", "budget", "campaign", "replay",
                      "example")
SUBCOMMAND_MODULES += ("scenarios", "reproduce", "report")  # issue 14
SUBCOMMAND_MODULES += ("trim",)


class UserError(Exception):
    """An error in what the user asked for; reported as one line, exit status 2."""


class _Formatter(argparse.HelpFormatter):
    """Help lines wrapped at spaces only: names like ``paper-faults`` stay whole."""

    def _split_lines(self, text, width):
        import textwrap

        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Formatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # one line, status 2 (argparse's own convention)
        self.exit(2, f"error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="auvtrack", description="AUV trajectory tracking with an adaptive LSSVM "
                     "controller: the REMUS 100 plant, disturbances, baselines and campaigns.")
    parser.add_argument("--version", action="version", version=f"auvtrack {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in SUBCOMMAND_MODULES:
        try:
            mod = importlib.import_module(f"auvtrack.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"auvtrack.cli.{name}":
                continue
            raise
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except (UserError, ValueError, FileNotFoundError, IsADirectoryError, NotADirectoryError,
            PermissionError, MissingExtraError) as exc:
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(f"error: {msg}", file=sys.stderr)
        return 2
    except (OSError, KeyError, OverflowError, RecursionError, MemoryError) as exc:
        # issue 7: the remaining ways bad input can surface (file system, absurd sizes, nesting)
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(f"error: {type(exc).__name__}: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
