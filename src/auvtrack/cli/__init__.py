"""The ``auvtrack`` command line.

Each sub-command lives in its own module of this package and exposes ``register(subparsers)``,
which adds its parser and sets ``func`` to a callable ``func(args) -> int``.  A user error
(``ValueError``, ``FileNotFoundError``, ``UserError``, a damaged CSV file) prints one line on
stderr beginning ``error:`` and exits with status 2; no traceback. A run that failed exits
with status 1 and one ``error:`` line per failed controller.

Everything the command prints goes through :func:`auvtrack._safe.printable`: a name read from a
file cannot send terminal control sequences (``docs/trust.md``).
"""

from __future__ import annotations

import argparse
import csv
import importlib
import sys

from auvtrack import __version__
from auvtrack._optional import MissingExtraError
from auvtrack._safe import one_line, printable

SUBCOMMAND_MODULES = ("maneuver", "envelope", "run", "compare", "budget", "campaign", "replay",
                      "example")
SUBCOMMAND_MODULES += ("scenarios", "reproduce", "report", "trim")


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
        self.exit(2, f"error: {one_line(message)}\n")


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


class _Printable:
    """A text stream that writes :func:`~auvtrack._safe.printable` text (newlines and tabs
    pass; on stderr carriage returns too, for the progress bar) and passes everything else on."""

    def __init__(self, stream, keep: str):
        self._stream, self._keep = stream, keep

    def write(self, text):
        return self._stream.write(printable(text, self._keep))

    def __getattr__(self, name):
        return getattr(self._stream, name)


def main(argv: list[str] | None = None) -> int:
    out, err = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = _Printable(out, "\n\t"), _Printable(err, "\n\t\r")
    try:
        return _main(argv)
    finally:
        sys.stdout, sys.stderr = out, err


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except (UserError, ValueError, FileNotFoundError, IsADirectoryError, NotADirectoryError,
            PermissionError, MissingExtraError) as exc:
        print(f"error: {one_line(exc) or type(exc).__name__}", file=sys.stderr)
        return 2
    except csv.Error as exc:  # a hand-made or damaged CSV file (a field over the size limit)
        print(f"error: a CSV file cannot be read: {one_line(exc)}", file=sys.stderr)
        return 2
    except (OSError, KeyError, OverflowError, RecursionError, MemoryError) as exc:
        # the remaining ways bad input can surface (file system, absurd sizes, nesting)
        print(f"error: {type(exc).__name__}: {one_line(exc) or type(exc).__name__}",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
