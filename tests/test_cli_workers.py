"""``--workers`` is checked alike by every command that runs in parallel."""

from __future__ import annotations

from pathlib import Path

import pytest

from cwa.cli import main

EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "example" / "thickness.csv"

TRAFFIC = ["--speed-kmh", "200", "--passes-per-day", "100"]
COMMANDS = {
    "analyze": ["analyze", str(EXAMPLE)],
    "compare": ["compare", str(EXAMPLE), "--preset", "dutch-1.5kv", *TRAFFIC],
    "report": ["report", str(EXAMPLE), "--preset", "dutch-1.5kv", *TRAFFIC],
    "evolve": [
        "evolve",
        "--preset",
        "c440-3kv",
        *TRAFFIC,
        "--current-a",
        "1000",
        "--interval-months",
        "2",
        "--months",
        "4",
    ],
    "synth": [
        "synth",
        "--truth-effects",
        "mechanical",
        "--preset",
        "dutch-1.5kv",
        *TRAFFIC,
        "--years",
        "2",
        "--seed",
        "1",
    ],
}


@pytest.mark.parametrize("workers", ["0", "-2"])
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_worker_count_below_one_exits_2_before_any_work(command, workers, tmp_path, capsys):
    out = tmp_path / ("survey.csv" if command == "synth" else "out")
    assert main([*COMMANDS[command], "--workers", workers, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == f"cwa {command}: error: --workers: must be a positive integer, got {workers}\n"
    assert not out.exists() and list(tmp_path.iterdir()) == []
