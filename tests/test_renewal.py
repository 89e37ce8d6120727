"""Renewed wire and campaigns read thicker (cwa.analysis.renewal) and what the analysis
does with them: the replaced wire's readings leave the trends and irregularities."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cwa.analysis.alignment import align_survey
from cwa.analysis.renewal import (
    MIN_LENGTH_M,
    RISE_MM,
    current_wire,
    find_renewals,
    series_renewals,
)
from cwa.analyze import AnalysisSettings, analyze_series
from cwa.cli import main
from cwa.example_data import make_example_survey
from cwa.survey import read_survey

DX = 0.5


def worn_campaigns(n_years: int = 4, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Four campaigns of a 300 m wire on one grid: a dropper-scale texture and random
    thin spots that deepen every year, 0.02 mm of coach noise, rounded to 0.1 mm."""
    rng = np.random.default_rng(seed)
    x = DX * np.arange(600)
    texture = 0.15 * np.sin(2 * np.pi * x / 5.5) + np.convolve(
        rng.normal(0.0, 0.1, x.size), np.ones(5) / 5, mode="same"
    )
    rows = []
    for k in range(n_years):
        worn = 11.2 - 0.09 * k - (1 + 0.3 * k) * np.abs(texture)
        rows.append(np.round(worn + rng.normal(0.0, 0.02, x.size), 1))
    return x, np.array(rows)


def test_a_renewed_stretch_is_found_where_and_when_it_was_renewed():
    x, thick = worn_campaigns()
    rng = np.random.default_rng(1)
    renewed = (x >= 100.0) & (x <= 130.0)
    # new wire from 2023 on, worn by a year's 0.05 mm in 2024
    thick[2, renewed] = np.round(12.0 + rng.normal(0.0, 0.02, renewed.sum()), 1)
    thick[3, renewed] = np.round(11.95 + rng.normal(0.0, 0.02, renewed.sum()), 1)
    years = np.arange(2021, 2025)
    (r,) = find_renewals(x, years, thick)
    # the running median keeps the step's edges: exact to the bin
    assert (r.start_m, r.end_m) == (100.0, 130.0)
    assert (r.year_before, r.year_after) == (2022, 2023)
    # the rise is the new 12.0 mm over the old wire's 2022 level there, to a 0.1 mm step
    assert r.rise_mm == pytest.approx(12.0 - np.median(thick[1, renewed]), abs=0.1)
    assert r.after_mm == pytest.approx(12.0, abs=0.05)
    assert not r.same_texture
    assert "wire renewed: 100.0–130.0 m" in r.note()


def test_new_wire_over_most_of_the_section_is_not_stretched_over_the_rest():
    # 0-180 m of the 300 m renewed: the median rise is above the threshold, yet the
    # old wire's 120 m keep their readings
    x, thick = worn_campaigns()
    renewed = x < 180.0
    thick[3, renewed] = 12.0
    (r,) = find_renewals(x, np.arange(2021, 2025), thick)
    assert (r.start_m, r.end_m) == (0.0, 179.5) and not r.same_texture
    # nor split by a dropout of 3 m inside it
    thick[3, (x >= 60.0) & (x < 63.0)] = np.nan
    (r,) = find_renewals(x, np.arange(2021, 2025), thick)
    assert (r.start_m, r.end_m) == (0.0, 179.5)


def test_a_thin_spot_misplaced_by_a_bin_or_a_stretch_shorter_than_the_minimum_is_not_new_wire():
    x, thick = worn_campaigns()
    years = np.arange(2021, 2025)
    assert find_renewals(x, years, thick) == []
    # the last campaign placed half a metre off: its thin spots read as rises next to dips
    shifted = thick.copy()
    shifted[3] = np.roll(thick[3], 1)
    assert find_renewals(x, years, shifted) == []
    # new wire over less than the shortest renewal is not a renewal either
    short = thick.copy()
    piece = (x >= 200.0) & (x < 200.0 + MIN_LENGTH_M)
    short[3, piece] = 12.0
    assert find_renewals(x, years, short) == []
    # a rise just under the threshold over the whole stretch is not one
    low = thick.copy()
    low[3] = thick[2] + RISE_MM - 0.1
    assert find_renewals(x, years, low) == []


def test_a_campaign_read_thicker_with_its_texture_is_an_offset_not_new_wire():
    x, thick = worn_campaigns()
    thick[3] += 0.5
    years = np.arange(2021, 2025)
    (r,) = find_renewals(x, years, thick)
    # one stretch for the whole section, though worn spots lose more than 0.3 mm
    assert (r.start_m, r.end_m) == (x[0], x[-1])
    # the thin spots deepen from year to year, so the campaigns correlate below 1
    assert r.same_texture and r.texture_correlation > 0.8
    assert r.rise_mm == pytest.approx(0.5 - 0.09, abs=0.05)
    assert r.note().startswith("thicker reading:")


def example_file(tmp_path, **kwargs):
    """An example survey written as a user's file would be, and read back."""
    survey, _ = make_example_survey(**kwargs)
    path = tmp_path / "survey.csv"
    survey.to_csv(path, index=False)
    return path, read_survey(path)


@pytest.mark.parametrize("seed", [0, 3, 7])
def test_the_example_surveys_have_no_renewal(tmp_path, seed):
    _, survey = example_file(tmp_path, seed=seed, shifts_m=(0.0, -2.1, 0.6, 3.2))
    (series,) = align_survey(survey)
    assert find_renewals(series.position_m, series.years, series.avg_thickness_mm) == []


def renewed_example(tmp_path, start_m=0.0, end_m=40.0):
    """The example survey with its reported 0–40 m (the thinnest spot, 8.3 mm at
    11.5 m) renewed before the 2024 campaign; the file and the unrenewed survey."""
    _, survey = example_file(tmp_path)
    renewed = survey.copy()
    rng = np.random.default_rng(5)
    mask = (renewed["year"] == 2024) & renewed["position_m"].between(start_m, end_m)
    new = np.round(12.0 + rng.normal(0.0, 0.03, mask.sum()), 1)
    renewed.loc[mask, "avg_thickness_mm"] = new
    renewed.loc[mask, "min_thickness_mm"] = new - 0.1
    path = tmp_path / "renewed.csv"
    renewed[["year", "position_m", "avg_thickness_mm", "min_thickness_mm"]].to_csv(
        path, index=False
    )
    return path, survey, read_survey(path)


def test_the_analysis_leaves_the_replaced_wire_out_of_trends_and_decisions(tmp_path):
    _, survey, renewed = renewed_example(tmp_path)
    (before,) = align_survey(survey)
    (after,) = align_survey(renewed)
    (r,) = find_renewals(after.position_m, after.years, after.avg_thickness_mm)
    # the reported 0–40 m of 2024 lie at 1.7–41.7 m on the 2021 grid
    assert r.start_m == pytest.approx(1.7, abs=0.5) and r.end_m == pytest.approx(41.7, abs=0.5)
    wire = current_wire(after, [r])
    inside = (after.position_m >= r.start_m) & (after.position_m <= r.end_m)
    old = after.years < 2024
    assert np.isnan(wire.avg_thickness_mm[np.ix_(old, inside)]).all()
    assert np.isnan(wire.min_thickness_mm[np.ix_(old, inside)]).all()
    # everything else as measured
    np.testing.assert_array_equal(wire.avg_thickness_mm[~old], after.avg_thickness_mm[~old])
    np.testing.assert_array_equal(
        wire.avg_thickness_mm[:, ~inside], after.avg_thickness_mm[:, ~inside]
    )
    pos, avg, _ = wire.reported[2021]
    stretch = (pos >= r.start_m - 0.25) & (pos <= r.end_m + 0.25)
    assert np.isnan(avg[stretch]).all()
    np.testing.assert_array_equal(avg[~stretch], after.reported[2021][1][~stretch])

    settings = AnalysisSettings()
    plain = analyze_series(before, ["avg", "min"], settings)
    found = analyze_series(after, ["avg", "min"], settings)
    assert found.renewals == [r]
    assert any(w.startswith("wire renewed: ") for w in found.warnings)
    # the 8.3 mm spot was replaced: no decision there, and none on the new wire
    assert any(i.action == "replace_now" and i.position_m < 20 for i in plain.irregularities)
    assert not [i for i in found.irregularities if r.start_m <= i.position_m <= r.end_m]
    # the rest of the wire wears as before: the mean loss rate over the bins left
    # (93 % of the section) is that of the whole within its 95 % interval's half width
    rate = plain.trends["avg"].mean_loss
    half = 0.5 * (rate.ci95_high - rate.ci95_low)
    assert found.trends["avg"].mean_loss.rate_mm_per_year == pytest.approx(
        rate.rate_mm_per_year, abs=half
    )
    # the campaigns as measured: 2024's statistics hold the new wire
    (stats_2024,) = [s for s in found.yearly if s.year == 2024 and s.kind == "avg"]
    assert stats_2024.max_mm >= 11.9


def test_a_survey_of_the_minimum_thickness_alone_shows_its_renewal_too(tmp_path):
    path, _, both = renewed_example(tmp_path)
    only_min = tmp_path / "min.csv"
    read_survey(path)[["year", "position_m", "min_thickness_mm"]].to_csv(only_min, index=False)
    (series,) = align_survey(read_survey(only_min))
    (r,) = series_renewals(series)
    (expected,) = series_renewals(align_survey(both)[0])
    assert r.year_after == 2024 and not r.same_texture
    # the minimum places the campaigns a little differently: the same stretch to a bin
    assert r.start_m == pytest.approx(expected.start_m, abs=DX)
    assert r.end_m == pytest.approx(expected.end_m, abs=DX)


def test_cwa_analyze_says_where_the_wire_was_renewed(tmp_path, capsys):
    path, _, _ = renewed_example(tmp_path)
    out = tmp_path / "out"
    assert main(["analyze", str(path), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "warning: wire renewed: " in err and "in 2024 than in 2023" in err
    (section,) = json.loads((out / "findings.json").read_text())["sections"]
    (renewal,) = section["renewals"]
    assert renewal["year_after"] == 2024 and renewal["same_texture"] is False
    assert renewal["after_mm"] == pytest.approx(12.0, abs=0.1)


def renewed_as_a_whole_file(tmp_path, years_new=(2023, 2024)):
    """The example survey with new wire everywhere from the first of ``years_new`` on:
    12.0 mm, then wearing in the old wire's pattern (the same catenary), 0.15 of its
    2021 wear a year."""
    _, survey = example_file(tmp_path)
    rng = np.random.default_rng(2)
    worn = survey[survey["year"] == 2021].set_index("position_m")["avg_thickness_mm"]
    for k, year in enumerate(years_new):
        rows = survey["year"] == year
        base = worn.reindex(survey.loc[rows, "position_m"]).to_numpy()
        new = 12.0 - 0.15 * k * (11.6 - base) + rng.normal(0.0, 0.02, rows.sum())
        survey.loc[rows, "avg_thickness_mm"] = np.round(new, 1)
        survey.loc[rows, "min_thickness_mm"] = np.round(new, 1) - 0.1
    path = tmp_path / "renewed_whole.csv"
    survey[["year", "position_m", "avg_thickness_mm", "min_thickness_mm"]].to_csv(path, index=False)
    return path


def test_a_section_renewed_as_a_whole_is_analysed_from_the_renewal_on(tmp_path, capsys):
    path = renewed_as_a_whole_file(tmp_path)
    out = tmp_path / "out"
    assert main(["analyze", str(path), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "wire renewed over the whole section before 2023" in err
    # the new wire of 2023, rounding noise about 12.0 mm, is not placed and not doubted
    assert "alignment of 2023: not estimated: the campaign is nearly flat" in err
    assert "doubtful" not in err
    (section,) = json.loads((out / "findings.json").read_text())["sections"]
    assert section["years"] == [2023, 2024]
    assert section["alignment"]["replaced_years"] == [2021, 2022]
    # aligned on the worn new wire of 2024, not on the old wire of 2021
    assert section["alignment"]["reference_year"] == 2024
    # the loss of 2023-2024 is the new wire's: the file's mean 2023 less its mean 2024
    # (0.085 mm; 0.074 before rounding a profile that hardly spans one 0.1 mm step), to
    # 0.005 mm/year, the bins the two campaigns do not share
    means = read_survey(path).groupby("year")["avg_thickness_mm"].mean()
    rate = section["trend"]["avg"]["mean_loss_rate_mm_per_year"]
    assert rate == pytest.approx(means[2023] - means[2024], abs=0.005)


def test_compare_names_the_renewal_that_leaves_it_one_campaign(tmp_path, capsys):
    path = renewed_as_a_whole_file(tmp_path, years_new=(2024,))
    code = main(
        ["compare", str(path), "--preset", "dutch-1.5kv", "--speed-kmh", "120"]
        + ["--passes-per-day", "100", "--out", str(tmp_path / "cmp")]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert "renewed over the whole section before 2024 (2021, 2022, 2023" in err
    assert "Traceback" not in err and not (tmp_path / "cmp").exists()
