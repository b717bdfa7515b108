"""Command-line interface: a thin layer over the public Python API.

Each subcommand lives in its own module ``cmtools/cli/_<name>.py`` exposing
``register(subparsers)``, which adds a parser whose ``func(args) -> int`` does the work.
User errors (:class:`cmtools.errors.InputError`) print one line on stderr and exit with
status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from cmtools import __version__
from cmtools.errors import InputError

__all__ = ["main", "build_parser"]

#: subcommand modules, in the order ``cmtools --help`` lists them
SUBCOMMANDS = ("demo", "presets", "frequencies", "modes", "campbell", "simulate", "identify",
               "oma", "runup", "indicators", "report", "batch", "datasets", "fleet")


class _Parser(argparse.ArgumentParser):
    """argparse that exits with status 2 and one line for usage errors (its default too)."""

    def error(self, message: str):  # pragma: no cover - exercised through the CLI tests
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """Build the ``cmtools`` argument parser with every registered subcommand."""
    parser = _Parser(
        prog="cmtools",
        description="Condition monitoring of wind-turbine drivetrains.",
    )
    parser.add_argument("--version", action="version", version=f"cmtools {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in SUBCOMMANDS:
        importlib.import_module(f"cmtools.cli._{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; return the exit status (0 ok, 1 failure reported, 2 bad input, 130
    interrupted by Ctrl-C, 143 terminated by SIGTERM)."""
    from cmtools.guard import Terminated, handle_sigterm, library_messages

    parser = build_parser()
    args = parser.parse_args(argv)
    previous = handle_sigterm()
    try:
        with library_messages() as messages:
            status = int(args.func(args) or 0)
        for m in dict.fromkeys(messages):   # library warnings, once each, after the output
            print(f"cmtools {args.command}: warning: {m}", file=sys.stderr)
        return status
    except InputError as exc:
        line = " ".join(str(exc).split())
        print(f"cmtools {args.command}: error: {line}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"cmtools {args.command}: terminated (SIGTERM)", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"cmtools {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `cmtools frequencies ... | head`
        return 0
    finally:
        if previous is not None:
            import signal

            signal.signal(signal.SIGTERM, previous)
