"""``cwa evolve`` end to end on a tiny line (fast, also without JIT)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from cwa.cli import main

TINY = """
[catenary]
base = "en50318-2002"
n_spans = 3
span_m = 20.0
dropper_positions_m = [4.0, 10.0, 16.0]
analysed_spans = [2, 2]
max_presag_m = 0.01

[pantograph]
base = "c440-3kv"
static_force_n = 150.0
"""

ARGS = [
    "--speed-kmh",
    "170",
    "--current-a",
    "1000",
    "--passes-per-day",
    "100",
    "--interval-months",
    "2",
    "--months",
    "6",
    "--element-length-m",
    "1.0",
    "--output-spacing-m",
    "0.25",
    "--workers",
    "1",
]


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def _run(capsys, argv):
    code = main(["evolve", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_end_to_end_outputs(tiny, tmp_path, capsys):
    out = tmp_path / "evo"
    code, stdout, err = _run(
        capsys, ["--config", str(tiny), *ARGS, "--speed-spread-kmh", "5", "--out", str(out)]
    )
    assert code == 0, err
    files = {p.name for p in out.iterdir()}
    assert {"summary.json", "history.csv", "profiles.csv", "worn_area.png"} <= files
    assert "thickness_profiles.png" in files and "cwa-manifest.json" in files
    summary = json.loads((out / "summary.json").read_text())
    history = pd.read_csv(out / "history.csv")
    profiles = pd.read_csv(out / "profiles.csv")
    assert summary["speeds_kmh"] == [165.0, 170.0, 175.0]
    assert history["months"].tolist() == [0.0, 2.0, 4.0, 6.0]
    assert history["passes"].iloc[-1] == pytest.approx(18000.0)  # 100 a day, 30-day months
    last = history.iloc[-1]
    assert summary["worn_area_mm2"]["suspension"] == pytest.approx(last["worn_area_mm2_suspension"])
    assert summary["worn_area_mm2"]["midspan"] == pytest.approx(last["worn_area_mm2_midspan"])
    assert summary["min_thickness_mm"] == pytest.approx(last["min_thickness_mm"])
    assert summary["months_to_threshold"] is None
    assert 0 < summary["worn_area_mm2"]["suspension"] < 5
    # the section's profile at the horizon: its support bins average to the summary value
    final = profiles[profiles["months"] == 6.0]
    assert final["position_m"].between(20.0, 40.0).all()
    support = final.loc[final["location"] == "support", "worn_area_mm2"].mean()
    assert support == pytest.approx(summary["worn_area_mm2"]["suspension"])
    assert final["thickness_mm"].min() == pytest.approx(summary["min_thickness_mm"])
    assert "under suspension" in stdout


def test_parquet_tables(tiny, tmp_path, capsys):
    out = tmp_path / "evo"
    argv = ["--config", str(tiny), *ARGS, "--format", "parquet", "--out", str(out)]
    code, _, err = _run(capsys, argv)
    assert code == 0, err
    assert len(pd.read_parquet(out / "history.parquet")) == 4


def test_survey_gives_the_initial_state(tiny, tmp_path, capsys):
    survey = tmp_path / "survey.csv"
    rows = ["year,position_m,avg_thickness_mm,min_thickness_mm"]
    rows += [f"2020,{x:.1f},11.5,11.4" for x in np.arange(0.0, 20.5, 0.5)]
    survey.write_text("\n".join(rows) + "\n")
    out = tmp_path / "evo"
    argv = ["--config", str(tiny), *ARGS, "--survey", str(survey), "--year", "2020"]
    code, _, err = _run(capsys, [*argv, "--out", str(out)])
    assert code == 0, err
    profiles = pd.read_csv(out / "profiles.csv")
    start = profiles[profiles["months"] == 0.0]
    # survey 0 m at the start of the analysed section (20 m); loss = 12 − 11.5 mm
    np.testing.assert_allclose(start["thickness_mm"], 11.5)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["initial_state"]["year"] == 2020
    # and the outputs give the survey's positions beside the model's
    assert summary["initial_state"]["survey_origin_m"] == 20.0
    np.testing.assert_allclose(profiles["survey_position_m"], profiles["position_m"] - 20.0)
    assert start["survey_position_m"].between(0.0, 20.0).all()
    assert summary["min_thickness_survey_position_m"] == summary["min_thickness_position_m"] - 20


def test_a_wire_measured_below_the_threshold_is_named_so_where_the_survey_has_it(
    tiny, tmp_path, capsys
):
    survey = tmp_path / "survey.csv"
    rows = ["year,position_m,avg_thickness_mm,min_thickness_mm"]
    rows += [
        f"2020,{x:.1f},{9.0 if x == 12.0 else 11.5},{8.9 if x == 12.0 else 11.4}"
        for x in np.arange(0.0, 20.5, 0.5)
    ]
    survey.write_text("\n".join(rows) + "\n")
    out = tmp_path / "evo"
    argv = ["--config", str(tiny), *ARGS, "--survey", str(survey), "--out", str(out)]
    code, stdout, err = _run(capsys, argv)
    assert code == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["months_to_threshold"] == 0.0
    # the wear bins are the survey's own: its thin bin at 12 m (the model's 32 m) starts
    # at 9.0 mm, not averaged with a neighbour half a bin away (10.25 mm)
    history = pd.read_csv(out / "history.csv")
    assert history["min_thickness_mm"].iloc[0] == pytest.approx(9.0)
    assert summary["min_thickness_survey_position_m"] == pytest.approx(12.0)
    assert summary["min_thickness_position_m"] == pytest.approx(32.0)
    assert "already reached by the wire as measured" in stdout
    assert f"at {summary['min_thickness_survey_position_m']:.1f} m of the survey" in stdout


def test_height_irregularity_level_is_recorded(tiny, tmp_path, capsys):
    out = tmp_path / "evo"
    argv = ["--config", str(tiny), *ARGS, "--height-irregularity", "low", "--out", str(out)]
    code, _, err = _run(capsys, argv)
    assert code == 0, err
    info = json.loads((out / "summary.json").read_text())["height_irregularity"]
    assert info == {"kind": "low", "rms_mm": 1.0, "seed": 0}


def test_outside_fitted_range_warns_but_runs(tiny, tmp_path, capsys):
    out = tmp_path / "evo"
    argv = ["--config", str(tiny), *ARGS, "--out", str(out)]
    argv[argv.index("170")] = "150"
    code, _, err = _run(capsys, argv)
    assert code == 0, err
    assert "warning" in err and "160–200 km/h" in err
    summary = json.loads((out / "summary.json").read_text())
    assert any("160–200 km/h" in w for w in summary["warnings"])
    # --quiet: nothing on the terminal, the warning still in summary.json
    quiet = tmp_path / "quiet"
    argv[argv.index(str(out))] = str(quiet)
    code, stdout, err = _run(capsys, [*argv, "--quiet"])
    assert code == 0 and stdout == "" and err == ""
    again = json.loads((quiet / "summary.json").read_text())
    assert again["warnings"] == summary["warnings"]
    assert again["worn_area_mm2"] == summary["worn_area_mm2"]


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"--current-a": "-5"}, "current"),
        ({"--passes-per-day": "0"}, "passes per day"),
        ({"--interval-months": "12"}, "longer than the horizon"),
        ({"--height-irregularity": "medium"}, "neither none, low, high"),
        (
            {"--height-irregularity": "low", "--irregularity-seed": "-3"},
            "--irregularity-seed: must be a whole number >= 0, got -3",
        ),
        ({"--speed-kmh": "-10"}, "speed"),
        ({"--speed-count": "2"}, "--speed-count"),
        ({"--contact-wires": "0"}, "--contact-wires"),
    ],
)
def test_bad_input_exits_2_without_output(tiny, tmp_path, capsys, change, needle):
    argv = ["--config", str(tiny), *ARGS]
    for flag, value in change.items():
        if flag in argv:
            argv[argv.index(flag) + 1] = value
        else:
            argv += [flag, value]
    out = tmp_path / "evo"
    code, _, err = _run(capsys, [*argv, "--out", str(out)])
    assert code == 2
    assert needle in err and err.count("\n") == 1
    assert not out.exists()


def test_survey_without_year_starts_from_its_latest_campaign(tiny, tmp_path, capsys):
    """Without --year the wire as last measured is the initial state, and the note says so."""
    survey = tmp_path / "survey.csv"
    rows = ["year,position_m,avg_thickness_mm,min_thickness_mm"]
    for year, avg in ((2020, 11.8), (2022, 11.5), (2021, 11.6)):  # rows in any order
        rows += [f"{year},{x:.1f},{avg},{avg - 0.1:.1f}" for x in np.arange(0.0, 20.5, 0.5)]
    survey.write_text("\n".join(rows) + "\n")
    out = tmp_path / "evo"
    argv = ["--config", str(tiny), *ARGS, "--survey", str(survey), "--out", str(out)]
    code, _, err = _run(capsys, argv)
    assert code == 0, err
    assert f"--survey {survey}: campaign 2022, the latest" in err
    profiles = pd.read_csv(out / "profiles.csv")
    np.testing.assert_allclose(profiles[profiles["months"] == 0.0]["thickness_mm"], 11.5)
    assert json.loads((out / "summary.json").read_text())["initial_state"]["year"] == 2022
