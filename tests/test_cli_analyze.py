"""`cwa analyze` end to end: the example survey, one campaign, sections, bad input."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cwa.cli import main
from cwa.example_data import make_example_survey

EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "example" / "thickness.csv"


@pytest.fixture(scope="module")
def example_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "example"
    code = main(
        [
            "analyze",
            str(EXAMPLE),
            "--out",
            str(out),
            "--span-m",
            "60",
            "--dropper-spacing-m",
            "5.5",
            "--quiet",
        ]
    )
    assert code == 0
    return out, json.loads((out / "findings.json").read_text())


def test_findings_json_has_the_documented_keys(example_run):
    _, f = example_run
    (sec,) = f["sections"]
    for key in (
        "section",
        "sampling_interval_m",
        "years",
        "alignment",
        "yearly",
        "trend",
        "spectra",
        "irregularities",
    ):
        assert key in sec
    assert set(sec["alignment"]) >= {"reference_year", "shift_m"}
    assert set(sec["alignment"]["shift_m"]) == {"2021", "2022", "2023", "2024"}
    for row in sec["yearly"]:
        assert set(row) >= {
            "year",
            "kind",
            "mean_mm",
            "std_mm",
            "min_mm",
            "q1_mm",
            "median_mm",
            "q3_mm",
            "n_outliers",
        }
    for kind in ("avg", "min"):
        assert set(sec["trend"][kind]) >= {
            "mean_loss_rate_mm_per_year",
            "mean_loss_rate_ci95",
            "lowest_value_loss_rate_mm_per_year",
            "lowest_value_loss_rate_ci95",
        }
    for s in sec["spectra"]:
        assert set(s) >= {"year", "kind", "ar_order", "peaks"}
    for irr in sec["irregularities"]:
        assert set(irr) >= {
            "position_m",
            "start_m",
            "end_m",
            "min_thickness_mm",
            "loss_rate_mm_per_year",
            "year_reaching_threshold",
            "action",
        }


def test_example_results_recover_the_generator_truth(example_run):
    _, f = example_run
    _, truth = make_example_survey()  # the bundled file is this survey (seed 2018)
    sec = f["sections"][0]
    assert sec["sampling_interval_m"] == 0.5
    for year, shift in truth.shift_m.items():
        assert sec["alignment"]["shift_m"][str(year)] == pytest.approx(shift, abs=0.25)
    # Seed-like wear: ~0.09 mm/year on average (REFERENCE.md §1); 0.01 covers the
    # contribution of the growing local spots and the 0.1 mm rounding.
    assert sec["trend"]["avg"]["mean_loss_rate_mm_per_year"] == pytest.approx(0.09, abs=0.01)
    # The dropper-spacing peak (5.5 m) is found and labelled in most spectra.
    labelled = [s for s in sec["spectra"] if any(p["structure"] == "dropper" for p in s["peaks"])]
    assert len(labelled) >= len(sec["spectra"]) // 2
    # The severe spot near the start is below the AC-100 limit: replace now.
    first = min(sec["irregularities"], key=lambda i: i["position_m"])
    assert abs(first["position_m"] - 12.0) <= 2.0 and first["action"] == "replace_now"
    # Every planted irregularity is found within ±2 m.
    found = np.array([i["position_m"] for i in sec["irregularities"]])
    for p in truth.irregularities:
        assert np.min(np.abs(found - p.position_m)) <= 2.0


def test_outputs_written_with_manifest(example_run):
    out, _ = example_run
    table = pd.read_csv(out / "irregularities.csv")
    assert {"section", "position_m", "action"} <= set(table.columns)
    manifest = json.loads((out / "cwa-manifest.json").read_text())
    assert manifest["command"] == "analyze"
    assert "findings.json" in manifest["files"]
    pngs = sorted((out / "figures").glob("*.png"))
    names = {p.name for p in pngs}
    assert {
        "all_thickness_profiles.png",
        "all_box_plots.png",
        "all_naic.png",
        "all_psd.png",
        "all_scalogram_avg.png",
        "all_scalogram_min.png",
    } <= names
    for p in pngs:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_rerun_into_own_folder_and_refuse_foreign_folder(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["analyze", str(EXAMPLE), "--out", str(out), "--figures", "0", "--quiet"]) == 0
    assert main(["analyze", str(EXAMPLE), "--out", str(out), "--figures", "0", "--quiet"]) == 0
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    assert main(["analyze", str(EXAMPLE), "--out", str(foreign), "--quiet"]) == 2
    assert "not made by cwa" in capsys.readouterr().err
    assert (foreign / "notes.txt").read_text() == "keep me"


def test_single_campaign_is_valid(tmp_path, capsys):
    df, _ = make_example_survey(n_years=1)
    p = tmp_path / "one.csv"
    df.to_csv(p, index=False)
    out = tmp_path / "o"
    assert main(["analyze", str(p), "--out", str(out), "--figures", "1"]) == 0
    captured = capsys.readouterr()
    assert "single campaign" in captured.err
    f = json.loads((out / "findings.json").read_text())
    sec = f["sections"][0]
    assert sec["trend"]["avg"]["mean_loss_rate_mm_per_year"] is None
    assert sec["spectra"] and sec["yearly"]
    assert all(i["loss_rate_mm_per_year"] is None for i in sec["irregularities"])
    assert {i["action"] for i in sec["irregularities"]} <= {"replace_now", "monitor"}


def test_a_spot_the_latest_campaign_left_out_is_named_with_the_year_measured(tmp_path, capsys):
    df, _ = make_example_survey(seed=3)
    part = df[(df["year"] < 2024) | (df["position_m"] >= 100.0)]
    p = tmp_path / "part.csv"
    part.to_csv(p, index=False)
    out = tmp_path / "o"
    assert main(["analyze", str(p), "--out", str(out), "--figures", "0"]) == 0
    lines = capsys.readouterr().out.splitlines()
    (spot,) = [line for line in lines if " at     11." in line or " at     12." in line]
    assert "in 2023, not measured in 2024" in spot
    # and the lowest value's trend names the stretch it is taken on
    (rates,) = [line for line in lines if "mean loss" in line]
    stretch = re.search(r"on ([\d.]+) to ([\d.]+) m, the stretch every campaign", rates)
    lo_m, hi_m = map(float, stretch.groups())
    assert 98.0 < lo_m < 102.0 and hi_m > 597.0
    irregularities = json.loads((out / "findings.json").read_text())["sections"][0][
        "irregularities"
    ]
    years = {round(i["position_m"]): i["measured_year"] for i in irregularities}
    assert all(y == (2023 if x < 100 else 2024) for x, y in years.items())
    table = pd.read_csv(out / "irregularities.csv")
    assert table["measured_year"].tolist() == [i["measured_year"] for i in irregularities]


def test_a_reader_that_stops_early_gets_no_traceback(tmp_path):
    # `cwa analyze … | head -1`: the summary's reader goes away before it is printed.
    proc = subprocess.Popen(
        [sys.executable, "-m", "cwa.cli", "analyze", str(EXAMPLE), "--out", str(tmp_path / "o")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        cwd=tmp_path,
    )
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait() == 141 and "Traceback" not in err
    assert (tmp_path / "o" / "findings.json").exists()  # the work was done and kept


def test_sections_and_wires_are_analysed_separately(tmp_path):
    a, _ = make_example_survey(seed=1, length_m=300.0)
    b, _ = make_example_survey(seed=2, length_m=300.0)
    a["section"], b["section"] = "north", "south"
    c = b.copy()
    c["wire"] = 2
    b["wire"] = 1
    a["wire"] = 1
    p = tmp_path / "multi.parquet"
    pd.concat([b, a, c]).to_parquet(p)
    out = tmp_path / "o"
    assert main(["analyze", str(p), "--out", str(out), "--figures", "0", "--quiet"]) == 0
    f = json.loads((out / "findings.json").read_text())
    keys = [(s["section"], s["wire"]) for s in f["sections"]]
    assert sorted(keys) == [("north", "1"), ("south", "1"), ("south", "2")]


BAD_FILES = {
    "misspelt.csv": "year,positon_m,avg_thickness_mm\n2020,0,11\n",
    "text.csv": "year,position_m,avg_thickness_mm\n2020,0,eleven\n",
    "metres.csv": "year,position_m,avg_thickness_mm\n2020,0,0.011\n2020,0.5,0.011\n",
    "minavg.csv": "year,position_m,avg_thickness_mm,min_thickness_mm\n2020,0,11,11.5\n",
    "dup.csv": "year,position_m,avg_thickness_mm\n2020,0,11\n2020,0,11\n",
    "empty.csv": "",
    "header.csv": "year,position_m,avg_thickness_mm\n",
    "onebin.csv": "year,position_m,avg_thickness_mm\n2020,0,11\n",
    # a campaign counted from another origin: no bin in common with the reference
    "elsewhere.csv": (
        "year,position_m,avg_thickness_mm\n2020,0,11\n2020,0.5,11\n2021,900,11\n2021,900.5,11\n"
    ),
}


@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_bad_input_exit_2_one_line_nothing_written(tmp_path, capsys, name):
    p = tmp_path / name
    p.write_text(BAD_FILES[name])
    out = tmp_path / "out" / "deeper"
    assert main(["analyze", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(p) in err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_console_script_bad_input_has_no_traceback(tmp_path):
    missing = tmp_path / "nope.csv"
    r = subprocess.run(
        [sys.executable, "-m", "cwa.cli", "analyze", str(missing)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "does not exist" in r.stderr
    assert not (tmp_path / "reports").exists()


def test_bad_options(tmp_path, capsys):
    assert (
        main(["analyze", str(EXAMPLE), "--wire-type", "AC-999", "--out", str(tmp_path / "o")]) == 2
    )
    assert "AC-999" in capsys.readouterr().err
    assert (
        main(["analyze", str(EXAMPLE), "--reference-year", "1999", "--out", str(tmp_path / "o")])
        == 2
    )
    assert "2021, 2022, 2023, 2024" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "options, message",
    [
        # a limit at or above the new wire would flag every bin for replacement
        (["--threshold-mm", "12"], "--threshold-mm: 12 mm is not below the nominal thickness"),
        (["--span-m", "60", "--dropper-spacing-m", "80"], "80 m is not shorter than the span"),
        (["--preset", "c440-3kv", "--dropper-spacing-m", "60"], "not shorter than the span"),
        (["--span-m", "inf"], "--span-m: must be positive"),
        (["--figures", "-1"], "--figures: expected 0 or more, got -1"),
    ],
)
def test_implausible_line_options_exit_2(tmp_path, capsys, options, message):
    out = tmp_path / "o"
    assert main(["analyze", str(EXAMPLE), *options, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_a_campaign_off_by_more_than_the_search_is_named(tmp_path, capsys):
    """A 12 m GPS error in one campaign, beyond the ±10 m searched, doubles the
    irregularities (ghosts 12 m from the real ones); the summary says so and names the
    offset, and rerunning as it suggests gives the irregularities of the plain survey."""
    plain, truth = make_example_survey(seed=3)
    moved = plain.copy()
    moved.loc[moved["year"] == 2023, "position_m"] += 12.0  # its GPS reads 12 m long
    paths = {}
    for name, df in (("plain", plain), ("moved", moved)):
        paths[name] = tmp_path / f"{name}.csv"
        df.to_csv(paths[name], index=False)
    assert (
        main(["analyze", str(paths["plain"]), "--out", str(tmp_path / "p"), "--figures", "0"]) == 0
    )
    assert "alignment of" not in capsys.readouterr().err
    assert (
        main(["analyze", str(paths["moved"]), "--out", str(tmp_path / "m"), "--figures", "0"]) == 0
    )
    err = capsys.readouterr().err
    (line,) = [w for w in err.splitlines() if "alignment of 2023" in w]
    sec = json.loads((tmp_path / "m" / "findings.json").read_text())["sections"][0]
    far = sec["alignment"]["far_match"]["2023"]["shift_m"]
    assert far == pytest.approx(truth.shift_m[2023] - 12.0, abs=0.25)
    assert f"--campaign-offset 2023:{far:.2f}" in line
    suggested = line.split("--max-shift-m ")[1].split()[0]
    argv = ["analyze", str(paths["moved"]), "--out", str(tmp_path / "w"), "--figures", "0"]
    assert main([*argv, "--max-shift-m", suggested]) == 0
    assert "alignment of" not in capsys.readouterr().err

    def positions(folder):
        sec = json.loads((tmp_path / folder / "findings.json").read_text())["sections"][0]
        return [round(i["position_m"]) for i in sec["irregularities"]]

    assert len(positions("m")) > len(positions("p"))
    assert positions("w") == positions("p")
    assert main([*argv, "--max-shift-m", "0"]) == 2
    assert "--max-shift-m" in capsys.readouterr().err


def test_one_file_per_campaign_gives_the_findings_of_the_single_file(
    example_run, tmp_path, monkeypatch
):
    # Yearly exports named by their year, given together: the same findings as the
    # one-file survey, into reports/<the name they share>/ by default.
    frame = pd.read_csv(EXAMPLE)
    names = []
    for year, campaign in frame.groupby("year"):
        name = f"thickness_{year}.csv"
        campaign.drop(columns="year").to_csv(tmp_path / name, index=False)
        names.append(name)
    monkeypatch.chdir(tmp_path)
    argv = ["analyze", *names, "--span-m", "60", "--dropper-spacing-m", "5.5", "--quiet"]
    assert main(argv) == 0
    out = tmp_path / "reports" / "thickness"
    findings = json.loads((out / "findings.json").read_text())
    assert findings["input"]["paths"] == names
    _, expected = example_run
    for key in ("sections", "settings"):
        assert findings[key] == expected[key]
    manifest = json.loads((out / "cwa-manifest.json").read_text())
    assert len(manifest["inputs"]) == 4
