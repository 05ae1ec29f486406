"""The ``strive`` command line (contracts in DESIGN.md §7).

Each subcommand lives in its own module exposing ``add_parser(subparsers)`` and
``run(args) -> int``. Bad input exits 2 with one line on stderr, never a traceback.

:func:`main` imports only the module of the command it runs (``strive rooms`` loads nothing of
``strive demo``); ``strive``, ``strive --help`` and anything that is not plainly one command
build the parser of every command.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import re
import sys
from collections.abc import Sequence

from strive.core.errors import InputError, StriveError

__all__ = ["build_parser", "command_of", "main"]

_COMMANDS = ("demo", "eval", "rooms", "build", "bench")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(2)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The top-level parser with every subcommand registered, or only ``command``'s.

    Parameters
    ----------
    command : str, optional
        One of the command names: register only that subcommand (and import only its module).
        None registers them all.
    """
    if command is not None and command not in _COMMANDS:
        raise InputError(f"command: expected one of {', '.join(_COMMANDS)}; got {command!r}")
    parser = _Parser(
        prog="strive",
        description="STRIVE scene graphs and zero-shot object navigation: run an episode, "
        "evaluate policies, segment a robot map into rooms, build a scene graph from a "
        "recording, or benchmark.",
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="more logging on stderr (-vv for debug)"
    )
    sub = parser.add_subparsers(
        dest="command",
        parser_class=_Parser,
        title="commands",
        metavar="COMMAND",
        help="run 'strive COMMAND --help' for its options",
    )
    for name in _COMMANDS if command is None else (command,):
        module = importlib.import_module(f"strive.cli.{name}")
        module.add_parser(sub)
    return parser


#: Top-level options that take no value and may stand before the command.
_PLAIN_OPTIONS = re.compile(r"-v+|--verbose|--version")


def command_of(argv: Sequence[str]) -> str | None:
    """The command ``argv`` runs when that is plain to see, else None.

    It is the first argument that is not an option, when it names a command and every argument
    before it is ``-v``, ``-vv``..., ``--verbose`` or ``--version`` (a ``--help``, an
    abbreviated or unknown option, or no command at all give None: the full parser then reads
    ``argv`` and prints the help or the error it always did).

    >>> command_of(["-v", "rooms", "map.png", "--out", "x"]), command_of(["--help", "rooms"])
    ('rooms', None)
    """
    for arg in argv:
        if not arg.startswith("-"):
            return arg if arg in _COMMANDS else None
        if not _PLAIN_OPTIONS.fullmatch(arg):
            return None
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``strive`` script; returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(command_of(argv))
    args = parser.parse_args(argv)
    if args.version:
        from strive import __version__

        print(__version__)
        return 0
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="%(levelname)s %(name)s: %(message)s",
    )
    module = importlib.import_module(f"strive.cli.{args.command}")
    try:
        code: int = module.run(args)
    except (StriveError, OSError) as exc:
        msg = " ".join(str(exc).split())
        sys.stderr.write(f"strive {args.command}: error: {msg}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"strive {args.command}: interrupted\n")
        return 130
    return code


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
