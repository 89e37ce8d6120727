"""Command line: argument parsing and dispatch only.

Each sub-command lives in ``cwa/commands/<name>.py`` and exposes
``add_arguments(parser)``, ``run(args) -> int`` and a one-line ``HELP``. Bad input
(:class:`cwa.errors.InputError`) becomes one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import os
import sys

from cwa import __version__
from cwa.errors import InputError

# The order in which commands are listed in --help; a command exists once its module does.
_COMMANDS = ("analyze", "simulate", "evolve", "synth", "compare", "report")


class _Parser(argparse.ArgumentParser):
    """Usage errors: exit status 2 with argparse's one-line message and no usage block."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _available_commands() -> list[str]:
    return [c for c in _COMMANDS if importlib.util.find_spec(f"cwa.commands.{c}") is not None]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cwa", description="Contact-wire analytics.")
    parser.add_argument("--version", action="version", version=f"cwa {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in _available_commands():
        module = importlib.import_module(f"cwa.commands.{name}")
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except InputError as exc:
        print(f"cwa {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"cwa {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of the terminal summary stopped (`cwa analyze … | head`): no
        # traceback, and none when Python flushes stdout on the way out.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141  # as a shell reports a process ended by SIGPIPE


if __name__ == "__main__":
    sys.exit(main())
