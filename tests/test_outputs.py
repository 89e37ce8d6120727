"""Output folders: manifest, refusal of foreign folders, nested outputs, nothing left on failure."""

from __future__ import annotations

import json
import os
import stat

import pytest

from cwa.errors import InputError
from cwa.outputs import MANIFEST_NAME, output_folder


def _write(out, name="a.txt", command="analyze"):
    with output_folder(out, command) as tmp:
        (tmp / name).write_text("x")


def test_manifest_lists_files_and_folder_is_readable(tmp_path):
    out = tmp_path / "o"
    _write(out)
    manifest = json.loads((out / MANIFEST_NAME).read_text())
    assert manifest["files"] == ["a.txt"] and manifest["command"] == "analyze"
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o777 & ~umask


def test_failure_leaves_nothing(tmp_path):
    out = tmp_path / "new" / "deeper" / "o"
    with pytest.raises(RuntimeError), output_folder(out, "analyze") as tmp:
        (tmp / "partial.txt").write_text("x")
        raise RuntimeError("boom")
    assert not (tmp_path / "new").exists()


def test_nested_report_survives_a_new_analysis(tmp_path):
    out = tmp_path / "o"
    _write(out / "report-2024", "report.html", "report")  # a report first, before any analysis
    _write(out)  # the analysis accepts the folder holding only a cwa output ...
    assert (out / "report-2024" / "report.html").exists()
    _write(out, "b.txt")  # ... and a rerun keeps the report but replaces its own files
    assert (out / "report-2024" / "report.html").exists()
    assert (out / "b.txt").exists() and not (out / "a.txt").exists()


def test_foreign_folder_is_refused(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    with pytest.raises(InputError, match="not made by cwa"):
        _write(out)
    assert (out / "mine.txt").read_text() == "keep"


def test_output_may_not_contain_the_input(tmp_path):
    inp = tmp_path / "o" / "survey.csv"
    inp.parent.mkdir()
    (inp.parent / MANIFEST_NAME).write_text("{}")
    inp.write_text("year\n")
    with (
        pytest.raises(InputError, match="inputs are never overwritten"),
        output_folder(tmp_path / "o", "analyze", [inp]),
    ):
        pass
    assert inp.read_text() == "year\n"


EXAMPLE = "data/example/thickness.csv"
CASE = ["--preset", "dutch-1.5kv", "--speed-kmh", "120", "--passes-per-day", "100"]


@pytest.mark.parametrize(
    "argv",
    [
        ["analyze", EXAMPLE, "--out", "{blocked}/analysis"],
        ["report", EXAMPLE, "--out", "{blocked}/report"],
        ["compare", EXAMPLE, *CASE, "--out", "{blocked}/compare"],
        ["evolve", *CASE, "--current-a", "400", "--months", "2", "--out", "{blocked}/evolve"],
        ["simulate", "--preset", "dutch-1.5kv", "--speed-kmh", "120", "--out", "{blocked}/f.csv"],
        [
            "synth",
            "--truth-effects",
            "mechanical",
            *CASE,
            "--years",
            "2",
            "--seed",
            "1",
            "--out",
            "{blocked}/deeper/s.csv",
        ],
    ],
    ids=lambda argv: argv[0],
)
def test_an_output_path_through_a_file_is_refused_in_one_line(tmp_path, capsys, argv):
    # mkdir would raise FileExistsError deep in the write; every command names the file
    # in the way before it runs anything
    from pathlib import Path

    from cwa.cli import main

    blocked = tmp_path / "notes.txt"
    blocked.write_text("mine\n")
    root = Path(__file__).resolve().parents[1]
    argv = [str(root / a) if a == EXAMPLE else a.format(blocked=blocked) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"{blocked} is a file, not a folder" in err and err.count("\n") == 1, err
    assert blocked.read_text() == "mine\n" and sorted(tmp_path.iterdir()) == [blocked]
