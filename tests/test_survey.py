"""Survey reader: header variants, sorting, dates, and every kind of bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cwa.errors import InputError
from cwa.survey import read_survey, read_surveys


def write(tmp_path, text: str, name: str = "s.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD = "year,position_m,avg_thickness_mm,min_thickness_mm\n" + "".join(
    f"{y},{x * 0.5},{11.5 - 0.1 * (y - 2020)},{11.3 - 0.1 * (y - 2020)}\n"
    for y in (2020, 2021)
    for x in range(10)
)


def test_reads_canonical_file_and_sorts(tmp_path):
    lines = GOOD.strip().split("\n")
    shuffled = [lines[0]] + lines[1:][::-1]
    df = read_survey(write(tmp_path, "\n".join(shuffled) + "\n"))
    assert list(df.columns) == [
        "section",
        "wire",
        "year",
        "epoch_year",
        "position_m",
        "avg_thickness_mm",
        "min_thickness_mm",
    ]
    assert df["year"].is_monotonic_increasing
    for _, g in df.groupby("year"):
        assert g["position_m"].is_monotonic_increasing
    assert len(df) == 20
    assert set(df["section"]) == {"all"}


def test_header_variants_case_insensitive(tmp_path):
    text = (
        "Campaign; Position ;Average Thickness;MIN-THICKNESS\n"
        "2020;0;11.5;11.2\n2020;0.5;11.4;11.4\n"
    )
    df = read_survey(write(tmp_path, text))
    assert df["avg_thickness_mm"].tolist() == [11.5, 11.4]
    assert df["min_thickness_mm"].tolist() == [11.2, 11.4]


def test_units_in_header_brackets_are_read_and_a_wrong_unit_is_refused(tmp_path):
    # Spreadsheets often state the unit in the header; the stated unit is checked
    # against the one cwa reads the column in, never converted silently.
    text = (
        "Year (campaign),Chainage [m],Avg. thickness (mm),Min thickness [millimetres]\n"
        "2020,0,11.5,11.2\n2020,0.5,11.4,11.4\n"
    )
    df = read_survey(write(tmp_path, text))
    assert df["position_m"].tolist() == [0.0, 0.5]
    assert df["min_thickness_mm"].tolist() == [11.2, 11.4]
    for header, unit in (("Chainage (km)", "km"), ("Position [cm]", "cm")):
        p = write(tmp_path, text.replace("Chainage [m]", header), "units.csv")
        with pytest.raises(InputError) as err:
            read_survey(p)
        assert str(err.value) == (
            f"{p}: column {header!r} is in {unit!r}; position_m is read in m "
            "(convert the column, or correct its header)"
        )
    # a bracket that is not a unit is a remark
    p = write(tmp_path, text.replace("Chainage [m]", "Chainage (from mast 1)"), "remark.csv")
    assert read_survey(p)["position_m"].tolist() == [0.0, 0.5]
    p = write(tmp_path, text.replace("(mm)", "(in)"), "inches.csv")
    with pytest.raises(InputError, match=r"'Avg. thickness \(in\)' is in 'in'; avg_thickness_mm"):
        read_survey(p)


@pytest.mark.parametrize("sep", [";", "\t"])
def test_semicolon_or_tab_files_with_decimal_commas_read_as_the_comma_file(tmp_path, sep):
    # A spreadsheet in a locale with a decimal comma exports "11,5" between semicolons.
    local = GOOD.replace(",", sep).replace(".", ",")
    assert "11,5" in local
    expected = read_survey(write(tmp_path, GOOD, "comma.csv"))
    df = read_survey(write(tmp_path, local, "local.csv"))
    pd.testing.assert_frame_equal(df, expected)
    # Decimal points are read there too, cell by cell.
    df = read_survey(write(tmp_path, GOOD.replace(",", sep), "points.csv"))
    pd.testing.assert_frame_equal(df, expected)


def test_a_thousands_separator_is_not_guessed(tmp_path):
    # "1.234,5" could be 1234.5 or a typo; the reader names the cell rather than guess.
    text = "year;position_m;avg_thickness_mm\n2020;1.234,5;11,5\n"
    with pytest.raises(InputError, match=r"line 2, column 'position_m': '1.234,5' is not a"):
        read_survey(write(tmp_path, text))


def test_iso_dates_give_year_and_decimal_epoch(tmp_path):
    text = "date,position_m,avg_thickness_mm\n2021-07-02,0,11.5\n2021-07-02,0.5,11.4\n"
    df = read_survey(write(tmp_path, text))
    assert df["year"].tolist() == [2021, 2021]
    # 2 July is day 182 of 365: the epoch is half-way through the year.
    assert df["epoch_year"].iloc[0] == pytest.approx(2021 + 182 / 365)


def test_only_one_thickness_kind_and_gaps_are_kept(tmp_path):
    text = "year,position_m,min_thickness_mm\n2020,0,11.1\n2020,0.5,\n2020,1.0,11.0\n"
    df = read_survey(write(tmp_path, text))
    assert df.attrs["kinds"] == ["min"]
    assert np.isnan(df["min_thickness_mm"].iloc[1])
    assert df["avg_thickness_mm"].isna().all()


def test_parquet_with_sections_and_wires(tmp_path):
    df0 = pd.DataFrame(
        {
            "Section": ["B", "B", "A", "A"],
            "wire": [2, 1, 1, 1],
            "year": 2020,
            "position_m": [0.0, 0.0, 0.0, 0.5],
            "avg_thickness_mm": [11.0, 11.1, 11.2, 11.3],
        }
    )
    p = tmp_path / "s.parquet"
    df0.to_parquet(p)
    df = read_survey(p)
    assert df[["section", "wire"]].drop_duplicates().values.tolist() == [
        ["A", "1"],
        ["B", "1"],
        ["B", "2"],
    ]


def test_input_file_is_not_modified(tmp_path):
    p = write(tmp_path, GOOD)
    before = p.read_bytes()
    read_survey(p)
    assert p.read_bytes() == before


BAD = {
    "missing position": ("year,pos1tion,avg_thickness_mm\n2020,0,11\n", "position_m"),
    "misspelt thickness": ("year,position_m,avg_thiknes_mm\n2020,0,11\n", "misspelling"),
    # a unit in the header's suffix rather than in brackets is named too, not misspelt
    "position in km by suffix": (
        "year,chainage_km,avg_thickness_mm\n2020,0,11\n",
        "'chainage_km' seems to give it in 'km', and position_m is read in m",
    ),
    "thickness in inches by suffix": (
        "year,position_m,avg_thickness_in\n2020,0,0.43\n",
        "'avg_thickness_in' seems to give it in 'in', and avg_thickness_mm is read in mm",
    ),
    "no thickness at all": ("year,position_m,height\n2020,0,11\n", "avg_thickness_mm"),
    "no year": ("position_m,avg_thickness_mm\n0,11\n", "'year'"),
    "non-numeric cell": ("year,position_m,avg_thickness_mm\n2020,0,11\n2020,0.5,abc\n", "line 3"),
    "negative thickness": ("year,position_m,avg_thickness_mm\n2020,0,-1.0\n", "plausible"),
    "absurd thickness": ("year,position_m,avg_thickness_mm\n2020,0,25\n", "plausible"),
    "thickness in metres": (
        "year,position_m,avg_thickness_mm\n2020,0,0.0112\n2020,0.5,0.0111\n",
        "metres",
    ),
    "min above avg": (
        "year,position_m,avg_thickness_mm,min_thickness_mm\n2020,0,11.0,11.2\n",
        "line 2",
    ),
    "duplicated rows": (
        "year,position_m,avg_thickness_mm\n2020,0,11\n2020,0.5,11\n2020,0,11.1\n",
        "line 2 and line 4",
    ),
    # 0.5 m bins with positions in kilometres and in millimetres
    "positions in km": (
        "year,position_m,avg_thickness_mm\n2020,12.3000,11\n2020,12.3005,11\n2020,12.3010,11\n",
        "2020 campaign's bins are 0.0005 apart: positions look like kilometres",
    ),
    "positions in mm": (
        "year,position_m,avg_thickness_mm\n2020,0,11\n2020,500,11\n2020,1000,11\n",
        "look like millimetres",
    ),
    # resampling would take the 1 m bins for 0.5 m ones with gaps between them
    "bins of different lengths": (
        "year,position_m,avg_thickness_mm\n"
        + "".join(f"2020,{0.5 * k},11\n" for k in range(8))
        + "".join(f"2021,{1.0 * k},11\n" for k in range(4)),
        "different lengths (2020: 0.5 m, 2021: 1 m)",
    ),
    "two campaigns in one year": (
        "date,position_m,avg_thickness_mm\n2022-03-12,0,11\n2022-10-01,0,10.9\n",
        "line 2 and line 3: two campaigns in 2022 (2022-03-12 and 2022-10-01)",
    ),
    # rows prepared for a campaign not yet run: listed as surveyed, aligned as a flat wire
    "a campaign of empty cells": (
        "year,position_m,avg_thickness_mm,min_thickness_mm\n2020,0,11,10.9\n2020,0.5,11,10.8\n"
        "2021,0,,\n2021,0.5,,\n",
        "the 2021 campaign has no thickness values (every cell empty, from line 4)",
    ),
    "empty file": ("", "empty"),
    "header only": ("year,position_m,avg_thickness_mm\n", "header only"),
    "empty position": ("year,position_m,avg_thickness_mm\n2020,,11\n", "empty cell"),
    "bad year": ("year,position_m,avg_thickness_mm\n20.5,0,11\n", "calendar year"),
    "bad date": ("date,position_m,avg_thickness_mm\n2020-13-45,0,11\n", "ISO date"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_names_file_and_place(tmp_path, case):
    text, fragment = BAD[case]
    p = write(tmp_path, text)
    with pytest.raises(InputError) as err:
        read_survey(p)
    msg = str(err.value)
    assert str(p) in msg
    assert fragment in msg
    assert "\n" not in msg


def test_neither_csv_nor_parquet(tmp_path):
    p = tmp_path / "s.parquet"
    p.write_bytes(b"\x00\x01\x02 not parquet")
    with pytest.raises(InputError, match="not a Parquet file"):
        read_survey(p)
    # A workbook (a zip archive) that is not one is named as unreadable; other binary
    # files as binary.
    q = tmp_path / "s.xlsx"
    q.write_bytes(b"PK\x03\x04\x00\x00binary")
    with pytest.raises(InputError, match="s.xlsx: unreadable workbook"):
        read_survey(q)
    o = tmp_path / "s.ods"
    o.write_bytes(b"PK\x03\x04\x00\x00binary")
    with pytest.raises(InputError, match="s.ods: unreadable workbook"):
        read_survey(o)
    x = tmp_path / "s.xls"  # Excel 97-2003: a compound file, named as such
    x.write_bytes(b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + bytes(504))
    with pytest.raises(InputError, match=r"s.xls: an Excel 97-2003 workbook \(.xls\); save"):
        read_survey(x)
    r = tmp_path / "s.csv"
    r.write_bytes(b"PK\x03\x04\x00\x00binary")
    with pytest.raises(InputError, match="binary"):
        read_survey(r)


def test_text_that_is_not_a_table(tmp_path):
    p = tmp_path / "notes.csv"
    p.write_text("# notes\nplain text\nsome text, with a comma\n")
    with pytest.raises(InputError, match="not a readable CSV file .*line 3") as err:
        read_survey(p)
    assert "\n" not in str(err.value)


def test_missing_path(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        read_survey(tmp_path / "nope.csv")
    with pytest.raises(InputError, match=r"is a folder, .* \(give the files in it, e.g. "):
        read_survey(tmp_path)


EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "example" / "thickness.csv"


def _example_frame():
    return pd.read_csv(EXAMPLE)


@pytest.mark.parametrize("suffix", [".xlsx", ".ods"])
def test_a_workbook_reads_as_its_csv(tmp_path, suffix):
    # One data sheet beside a sheet of notes, or one sheet per campaign named by its
    # year (without a year column): the same survey as the CSV, to the last bit, from
    # Excel and from LibreOffice (OpenDocument).
    frame = _example_frame()
    csv = EXAMPLE
    if suffix == ".ods":
        # odfpy reads some 2000 cells a second: the first 100 m of the line will do
        frame = frame[frame["position_m"] < 100.0]
        csv = tmp_path / "first_100_m.csv"
        frame.to_csv(csv, index=False)
    one, by_year = tmp_path / f"one{suffix}", tmp_path / f"by_year{suffix}"
    # named, since pandas 3.1 picks openpyxl for a Path ending .ods
    engine = {".xlsx": "openpyxl", ".ods": "odf"}[suffix]
    with pd.ExcelWriter(one, engine=engine) as book:
        notes = pd.DataFrame({"read me": ["coach runs 2021-2024"]})
        notes.to_excel(book, sheet_name="notes", index=False)
        frame.to_excel(book, sheet_name="data", index=False)
    with pd.ExcelWriter(by_year, engine=engine) as book:
        legend = pd.DataFrame({"legend": ["thickness in mm"]})
        legend.to_excel(book, sheet_name="legend", index=False)
        for year, campaign in frame.groupby("year"):
            campaign.drop(columns="year").to_excel(book, sheet_name=str(year), index=False)
    expected = read_survey(csv)
    for path in (one, by_year):
        pd.testing.assert_frame_equal(read_survey(path), expected)


def test_a_bad_workbook_cell_is_named_by_sheet_row_and_column(tmp_path):
    frame = _example_frame()
    path = tmp_path / "survey.xlsx"
    with pd.ExcelWriter(path) as book:
        for year, campaign in frame.groupby("year"):
            campaign = campaign.drop(columns="year").astype(object)
            if year == 2022:
                campaign.iloc[10, 1] = "#N/A"  # Excel's no-value marker is a gap
                campaign.iloc[11, 1] = "worn?"  # the 12th data row: row 13 of the sheet
            campaign.to_excel(book, sheet_name=str(year), index=False)
    with pytest.raises(InputError) as err:
        read_survey(path)
    assert str(err.value) == (
        f"{path}: sheet '2022', row 13, column 'avg_thickness_mm': 'worn?' is not a number "
        "(expected avg_thickness_mm [mm] as a number)"
    )


def test_workbook_sheets_of_different_columns_or_names_that_are_not_years(tmp_path):
    frame = _example_frame()
    different, named = tmp_path / "different.xlsx", tmp_path / "named.xlsx"
    with pd.ExcelWriter(different) as book, pd.ExcelWriter(named) as other:
        for year, campaign in frame.groupby("year"):
            campaign = campaign.drop(columns="year")
            campaign.to_excel(other, sheet_name=f"run {year}", index=False)
            if year == 2023:
                campaign = campaign.drop(columns="min_thickness_mm")
            campaign.to_excel(book, sheet_name=str(year), index=False)
    with pytest.raises(InputError, match="sheets '2021' and '2023' have different columns"):
        read_survey(different)
    with pytest.raises(InputError, match="no column 'year'.*or sheets named by their campaign"):
        read_survey(named)


def test_one_file_per_campaign_reads_as_the_whole_survey(tmp_path):
    # The measuring car's yearly exports, each named by its year and without a year
    # column (or with one), read together: the same survey as the single file.
    frame = _example_frame()
    paths = []
    for year, campaign in frame.groupby("year"):
        p = tmp_path / f"thickness_{year}.csv"
        (campaign.drop(columns="year") if year % 2 else campaign).to_csv(p, index=False)
        paths.append(p)
    expected = read_survey(EXAMPLE)
    df = read_surveys(paths[::-1])
    pd.testing.assert_frame_equal(df, expected)
    assert df.attrs["sources"] == [str(p) for p in paths[::-1]]
    # one campaign's file on its own takes its year from its name
    assert set(read_survey(paths[2])["year"]) == {2023}


def test_campaigns_across_files_are_checked_as_within_one(tmp_path):
    frame = _example_frame()
    a, b = tmp_path / "thickness_2021.csv", tmp_path / "later.csv"
    frame[frame["year"] == 2021].drop(columns="year").to_csv(a, index=False)
    frame[frame["year"] >= 2021].to_csv(b, index=False)
    with pytest.raises(InputError) as err:
        read_surveys([a, b])
    assert str(err.value) == (
        f"{b}: the 2021 campaign is also in {a}; give each campaign in one file only"
    )
    with pytest.raises(InputError, match=r"given twice"):
        read_surveys([a, tmp_path / "." / a.name])
    # bins of 1 m in one file against 0.5 m in the other
    coarse = frame[(frame["year"] == 2022) & (frame["position_m"] % 1 == 0)]
    c = tmp_path / "thickness_2022.csv"
    coarse.drop(columns="year").to_csv(c, index=False)
    with pytest.raises(InputError) as err:
        read_surveys([a, c])
    assert str(err.value).startswith(
        f"{c}: the 2022 campaign's bins are 1 m long, those of 2021 in {a} 0.5 m"
    )
    # a file without a year column whose name gives none either
    n = tmp_path / "thickness_2021_to_2022.csv"
    frame[frame["year"] == 2022].drop(columns="year").to_csv(n, index=False)
    with pytest.raises(InputError, match=r"no column 'year'.*named by its year"):
        read_surveys([a, n])
