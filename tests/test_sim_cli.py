"""``cwa simulate`` end to end on a tiny line (fast, also without JIT)."""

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
"""

TINY_ARGS = [
    "--preset",
    "en50318-2002",
    "--speed-kmh",
    "150",
    "--element-length-m",
    "1.0",
    "--output-spacing-m",
    "0.25",
]


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def _run(capsys, argv):
    code = main(["simulate", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_keys(tiny, capsys):
    code, out, err = _run(capsys, ["--config", str(tiny), *TINY_ARGS, "--json"])
    assert code == 0, err
    data = json.loads(out)
    keys = {
        "mean_n",
        "std_n",
        "stat_max_n",
        "stat_min_n",
        "max_n",
        "min_n",
        "contact_loss_percent",
        "max_uplift_at_support_mm",
    }
    assert set(data["statistics"]) == keys
    assert set(data["statistics_raw"]) == keys
    assert set(data["timing"]) == {"wall_s", "compile_s", "simulated_s", "realtime_factor"}
    s = data["statistics"]
    # EN 50318 pantograph: 120 N static, no aerodynamic term; the mean stays close to it
    assert 100 < s["mean_n"] < 140
    assert s["stat_max_n"] == pytest.approx(s["mean_n"] + 3 * s["std_n"])
    # 60 m at 150 km/h
    assert data["timing"]["simulated_s"] == pytest.approx(60.0 / (150 / 3.6), rel=1e-3)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_forces_file(tiny, tmp_path, capsys, suffix):
    out_file = tmp_path / f"forces{suffix}"
    code, out, err = _run(capsys, ["--config", str(tiny), *TINY_ARGS, "--out", str(out_file)])
    assert code == 0, err
    df = pd.read_csv(out_file) if suffix == ".csv" else pd.read_parquet(out_file)
    for col in (
        "position_m",
        "time_s",
        "contact_force_n",
        "contact_force_n_strip1",
        "position_m_strip1",
        "contact_force_n_filtered",
        "contact_loss",
    ):
        assert col in df.columns
    assert len(df) == 240  # one row per 0.25 m over 60 m
    assert df["position_m"].diff().iloc[1:].round(9).eq(0.25).all()
    assert (df["contact_force_n"] - df["contact_force_n_strip1"]).abs().max() == 0


def test_two_pantographs_and_two_strips(tiny, tmp_path, capsys):
    cfg = tmp_path / "two.toml"
    cfg.write_text(TINY + '\n[pantograph]\nbase = "c440-3kv"\n')
    out_file = tmp_path / "f.csv"
    code, out, err = _run(
        capsys,
        [
            "--config",
            str(cfg),
            *TINY_ARGS,
            "--pantographs",
            "2",
            "--trailing-distance-m",
            "10",
            "--out",
            str(out_file),
            "--json",
        ],
    )
    assert code == 0, err
    df = pd.read_csv(out_file)
    total = df["contact_force_n_strip1"] + df["contact_force_n_strip2"]
    assert (total - df["contact_force_n"]).abs().max() < 1e-9
    assert (df["position_m"] - df["position_m_pan2"]).round(9).eq(10.0).all()
    assert (df["position_m_strip1"] - df["position_m_strip2"]).round(9).eq(0.5).all()
    assert len(json.loads(out)["pantographs"]) == 2


BAD_TOML = TINY + "cw_tension_n = -5.0\n"


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--preset", "no-such-line"], "known presets"),
        (["--speed-kmh", "500"], "wave speed"),
        (["--time-step-s", "0.01"], "cannot resolve the output"),
        (["--speed-kmh", "-3"], "positive"),
    ],
)
def test_bad_parameters_exit_2(tiny, tmp_path, capsys, extra, needle):
    out_file = tmp_path / "forces.csv"
    argv = ["--config", str(tiny), *TINY_ARGS, "--out", str(out_file), *extra]
    code, out, err = _run(capsys, argv)
    assert code == 2
    assert needle in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out_file.exists()


def test_non_positive_tension_in_toml(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(BAD_TOML)
    out_file = tmp_path / "forces.csv"
    code, out, err = _run(capsys, ["--config", str(cfg), *TINY_ARGS, "--out", str(out_file)])
    assert code == 2
    assert "cw_tension_n" in err and len(err.strip().splitlines()) == 1
    assert not out_file.exists()


def test_wear_survey_must_cover_the_section(tiny, tmp_path, capsys):
    survey = tmp_path / "survey.csv"
    rows = ["year,position_m,avg_thickness_mm,min_thickness_mm"]
    rows += [f"2020,{0.5 * k:.1f},11.8,11.6" for k in range(20)]  # 0–9.5 m only
    survey.write_text("\n".join(rows) + "\n")
    out_file = tmp_path / "forces.csv"
    code, out, err = _run(
        capsys,
        [
            "--config",
            str(tiny),
            *TINY_ARGS,
            "--wear",
            str(survey),
            "--year",
            "2020",
            "--out",
            str(out_file),
        ],
    )
    assert code == 2
    assert f"{survey}: campaign 2020: the wear survey covers" in err and "analysed section" in err
    assert "--year" not in err  # no campaign covers it
    assert len(err.strip().splitlines()) == 1
    assert not out_file.exists()
    # the latest campaign measured part of the line; an earlier one covers the section
    rows += [f"2019,{0.5 * k:.1f},11.9,11.8" for k in range(41)]
    survey.write_text("\n".join(rows) + "\n")
    argv = ["--config", str(tiny), *TINY_ARGS, "--wear", str(survey), "--out", str(out_file)]
    code, out, err = _run(capsys, argv)
    assert code == 2 and "campaign 2020: the wear survey covers" in err
    assert err.strip().endswith("; --year 2019 covers it") and not out_file.exists()
    # a campaign the file does not hold is named with the file
    argv = ["--config", str(tiny), *TINY_ARGS, "--wear", str(survey), "--year", "2021"]
    code, out, err = _run(capsys, [*argv, "--out", str(out_file)])
    assert code == 2 and f"{survey}: the survey has no campaign 2021; it has [2019, 2020]" in err
    assert not out_file.exists()


def test_wear_survey_is_held_beyond_its_ends(tiny, tmp_path, capsys):
    """A survey of the analysed span only (20–40 m of the tiny line) with a uniform 0.2 mm
    loss. The wire goes on beyond the survey, so its end values are held out to the
    line's ends (as cwa compare and cwa evolve take the wire) and the force is that of a
    0.2 mm loss along the whole line. Dropping the loss to zero where the survey stops
    would put a 0.2 mm step, 10 N through K_c = 50 kN/m, into the force at the analysed
    section's end (7 N measured at 40 m on this line)."""
    from cwa.sim import ContactOffset, RunSettings, get_preset, read_case_toml, simulate

    survey = tmp_path / "survey.csv"
    rows = ["year,position_m,avg_thickness_mm,min_thickness_mm"]
    rows += [f"2020,{0.5 * k:.1f},11.8,11.6" for k in range(41)]  # 0–20 m: model 20–40 m
    survey.write_text("\n".join(rows) + "\n")
    worn, plain = tmp_path / "worn.csv", tmp_path / "plain.csv"
    args = ["--config", str(tiny), *TINY_ARGS]
    assert (
        _run(capsys, [*args, "--wear", str(survey), "--year", "2020", "--out", str(worn)])[0] == 0
    )
    assert _run(capsys, [*args, "--out", str(plain)])[0] == 0
    a, b = pd.read_csv(worn), pd.read_csv(plain)
    # the worn run gives the survey's positions too: its 0 m is the section's start (20 m)
    np.testing.assert_allclose(a["survey_position_m"], a["position_m"] - 20.0)
    assert "survey_position_m" not in b.columns

    catenary, _ = read_case_toml(tiny)
    pantograph = get_preset("en50318-2002").pantograph
    settings = RunSettings(speed_kmh=150.0, output_spacing_m=0.25, element_length_m=1.0)
    held = ContactOffset(np.array([0.0, catenary.length_m]), np.array([0.2, 0.2]))
    np.testing.assert_allclose(
        a["contact_force_n"],
        simulate(catenary, pantograph, settings, held).contact_force_n(),
        atol=1e-6,
    )

    # across the survey's end the force moves by no more than elsewhere in the span,
    # where the survey stopping at 40 m with the loss dropped to zero makes a step
    survey_only = ContactOffset(np.arange(20.0, 40.01, 0.5), np.full(41, 0.2))
    stepped = simulate(catenary, pantograph, settings, survey_only).contact_force_n()
    near_end = (a["position_m"] > 39.5) & (a["position_m"] < 42.0)
    held_jump = (a["contact_force_n"] - b["contact_force_n"])[near_end].abs().max()
    stepped_jump = np.abs(stepped - b["contact_force_n"].to_numpy())[near_end.to_numpy()].max()
    assert held_jump < 2.0, held_jump
    assert stepped_jump > 5.0, stepped_jump


def test_height_irregularity_enters_like_wear(tiny, tmp_path, capsys):
    """An installation offset of 0.3 mm over 22–30 m acts exactly as a 0.3 mm thickness
    loss there (both enter the penetration, seed eq. 14)."""
    from cwa.sim import ContactOffset, RunSettings, get_preset, read_case_toml, simulate

    irr = tmp_path / "irr.csv"
    irr.write_text("position_m,offset_mm\n22.0,0.3\n30.0,0.3\n")
    out = tmp_path / "a.csv"
    args = ["--config", str(tiny), *TINY_ARGS]
    assert _run(capsys, [*args, "--height-irregularity", str(irr), "--out", str(out)])[0] == 0
    cli = pd.read_csv(out)
    catenary, _ = read_case_toml(tiny)
    settings = RunSettings(speed_kmh=150.0, output_spacing_m=0.25, element_length_m=1.0)
    worn = simulate(
        catenary,
        get_preset("en50318-2002").pantograph,
        settings,
        wear_offset=ContactOffset(np.array([22.0, 30.0]), np.array([0.3, 0.3])),
    )
    np.testing.assert_allclose(cli["contact_force_n"], worn.contact_force_n(), atol=1e-6)
    plain = simulate(catenary, get_preset("en50318-2002").pantograph, settings)
    assert np.abs(worn.contact_force_n() - plain.contact_force_n()).max() > 1.0

    bad = tmp_path / "bad.csv"
    bad.write_text("x,offset_mm\n1,2\n")
    code, _, err = _run(capsys, [*args, "--height-irregularity", str(bad)])
    assert code == 2 and "position_m" in err


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("position_m,offset_mm\n22,0.3\n26,\n30,0.3\n", "line 3, column 'offset_mm': empty cell"),
        ("position_m,offset_mm\n22,0.3\n26,high\n", "line 3, column 'offset_mm': 'high'"),
        ("position_m,offset_mm\n22,0.3\n26,1\n26,2\n", "line 3 and line 4: position 26 m twice"),
        ("position_m,offset_mm\n22,0.3\n30,800\n", "line 3, column 'offset_mm': 800 mm"),
        ("position_m,offset_mm\n22,0.003\n30,0.004\n", "look like metres"),
        ("position_m,offset_mm\n500,1\n600,2\n", "miss the modelled line (0 to 60 m)"),
        ("position_m,offset_mm\n22,0.3\n", "1 row(s)"),
        ("position_m;offset_mm\n22;0,3\n30;0,3;7\n", "not a readable CSV"),
        ("Position (km),Offset (mm)\n0.022,0.3\n0.030,0.3\n", "'Position (km)' is in 'km'"),
        ("position_m,offset_mm,Offset (mm)\n22,0.3,0.3\n30,0.3,0.3\n", "both give"),
        ("position_m,ofset_mm\n22,0.3\n30,0.3\n", "is 'ofset_mm' a misspelling?"),
        ("position_m,offset_um\n22,300\n30,300\n", "'offset_um' seems to give it in 'um'"),
    ],
)
def test_bad_height_irregularity_file_exit_2(tiny, tmp_path, capsys, text, needle):
    irr = tmp_path / "irr.csv"
    irr.write_text(text)
    out_file = tmp_path / "forces.csv"
    argv = ["--config", str(tiny), *TINY_ARGS, "--height-irregularity", str(irr)]
    code, out, err = _run(capsys, [*argv, "--out", str(out_file)])
    assert code == 2, err
    assert str(irr) in err and needle in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out_file.exists()
    assert irr.read_text() == text


def test_height_irregularity_rows_in_any_order_and_with_decimal_commas(tiny, tmp_path):
    """A profile exported by a spreadsheet (semicolons, decimal commas, rows unsorted,
    headers with their units in brackets) is the same profile as the sorted
    comma-separated one."""
    from cwa.commands._case import read_height_irregularity
    from cwa.sim import read_case_toml

    catenary, _ = read_case_toml(tiny)
    plain = tmp_path / "plain.csv"
    plain.write_text("position_m,offset_mm\n22.0,0.3\n26.5,-1.25\n30.0,0.3\n")
    local = tmp_path / "local.csv"
    local.write_text("Chainage (m);Height offset [mm]\n30;0,3\n22,0;0,3\n26,5;-1,25\n")
    a = read_height_irregularity(plain, catenary)
    b = read_height_irregularity(local, catenary)
    np.testing.assert_array_equal(a.position_m, [22.0, 26.5, 30.0])
    np.testing.assert_array_equal(b.position_m, a.position_m)
    np.testing.assert_array_equal(b.offset_mm, a.offset_mm)


def test_forces_file_may_not_overwrite_an_input(tiny, tmp_path, capsys):
    survey = tmp_path / "survey.csv"
    rows = ["year,position_m,avg_thickness_mm,min_thickness_mm"]
    rows += [f"2020,{0.5 * k:.1f},11.8,11.6" for k in range(41)]
    survey.write_text("\n".join(rows) + "\n")
    before = survey.read_bytes()
    args = ["--config", str(tiny), *TINY_ARGS, "--wear", str(survey), "--year", "2020"]
    for out in (survey, tmp_path / "sub" / ".." / "survey.csv"):
        code, _, err = _run(capsys, [*args, "--out", str(out)])
        assert code == 2 and "inputs are never overwritten" in err, err
        assert len(err.strip().splitlines()) == 1
    assert survey.read_bytes() == before


def test_wear_without_year_takes_the_latest_campaign(tiny, tmp_path, capsys):
    """The wire as last measured is the default offset; the note and the JSON say which."""
    survey = tmp_path / "survey.csv"
    rows = ["year,position_m,avg_thickness_mm,min_thickness_mm"]
    rows += [f"2021,{0.5 * k:.1f},11.5,11.4" for k in range(41)]
    rows += [f"2020,{0.5 * k:.1f},11.9,11.8" for k in range(41)]
    survey.write_text("\n".join(rows) + "\n")
    args = ["--config", str(tiny), *TINY_ARGS, "--wear", str(survey)]
    forces = {}
    for label, extra in (
        ("default", []),
        ("2021", ["--year", "2021"]),
        ("2020", ["--year", "2020"]),
    ):
        forces[label] = tmp_path / f"{label}.csv"
        code, out, err = _run(capsys, [*args, *extra, "--out", str(forces[label]), "--json"])
        assert code == 0, err
        year = int(extra[1]) if extra else 2021
        wear = {"survey": str(survey), "year": year, "survey_origin_m": 20.0}
        assert json.loads(out)["wear"] == wear
        assert (f"--wear {survey}: campaign 2021, the latest" in err) == (not extra)
    default, latest, first = (pd.read_csv(forces[k])["contact_force_n"] for k in forces)
    np.testing.assert_array_equal(default, latest)
    assert (default - first).abs().max() > 1.0
