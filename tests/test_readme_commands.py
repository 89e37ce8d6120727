"""Every ``cwa`` command in the README's code blocks is one the CLI accepts.

A renamed or removed option would otherwise leave the README's walk-throughs failing
for the first user who copies them. The commands are parsed, not run (running them
takes minutes); the files they read from the repository must exist.
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from cwa.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    commands = []
    for block in re.findall(r"```bash\n(.*?)```", text, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            commands += [s.strip() for s in line.split("&&") if s.strip().startswith("cwa ")]
    return commands


COMMANDS = _readme_commands()


def test_the_readme_has_its_walk_throughs():
    # the main job, an evolution, comparisons and the hidden-effect example
    names = {shlex.split(c)[1] for c in COMMANDS}
    assert {"analyze", "evolve", "compare", "synth"} <= names, names


@pytest.mark.parametrize("command", COMMANDS, ids=[c[:60] for c in COMMANDS])
def test_readme_command_parses(command, capsys):
    argv = shlex.split(command)[1:]
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:
        pytest.fail(f"the CLI refuses {command!r}: {capsys.readouterr().err.strip()} ({exc})")
    assert args.command == argv[0]
    for token in argv:
        if token.startswith(("data/", "examples/")):
            assert (ROOT / token).exists(), (
                f"{command!r} reads {token}, which is not in the repository"
            )
