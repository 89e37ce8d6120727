"""Alignment (recovered GPS offsets), overlap resampling, box statistics and trends."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from cwa.analysis.alignment import align_survey, compared_length_m, texture_rms_mm
from cwa.analysis.alignment_notes import (
    LOW_CORRELATION,
    NEAR_FLAT_MM,
    SHORT_STRETCH_M,
    alignment_notes,
    doubtful_years,
)
from cwa.analysis.correlation import correlation_at_zero_lag, correlation_by_lag
from cwa.analysis.grid import resample_to_grid
from cwa.analysis.placement import (
    AMBIGUITY_EXCLUSION_M,
    AMBIGUITY_MARGIN,
    FAR_MATCH_MARGIN,
    GIVEN_DISTANCE_BASE_M,
    GIVEN_DISTANCE_M_PER_MM,
    GIVEN_MISMATCH_MARGIN,
    ORIGIN_MATCH,
)
from cwa.analysis.statistics import box_statistics, trend, yearly_statistics
from cwa.analyze import AnalysisSettings, analyze_series
from cwa.errors import InputError
from cwa.example_data import make_example_survey


def _tidy(df):
    df = df.copy()
    df["section"], df["wire"] = "all", "1"
    df["epoch_year"] = df["year"].astype(float)
    return df


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize(
    "shifts", [(0.0, 0.5, -0.5, 1.0), (0.0, -2.0, 2.0, 1.25), (0.0, 1.7, -1.3, -0.8)]
)
def test_offsets_recovered_within_quarter_metre(seed, shifts):
    # Issue 2 item 3: offsets of ±0.5…±2 m must come back within 0.25 m.
    df, truth = make_example_survey(seed=seed, shifts_m=shifts)
    series = align_survey(_tidy(df))[0]
    for year, true_shift in truth.shift_m.items():
        assert series.shift_m[year] == pytest.approx(true_shift, abs=0.25)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_an_offset_beyond_the_search_is_found_and_named_not_used(seed):
    # A GPS error of 12 m, beyond the ±10 m searched: the best match inside is poor and
    # would go unnoticed; the match over the whole line is reported with its offset.
    df, truth = make_example_survey(seed=seed, shifts_m=(0.0, 0.8, -12.0, 1.7))
    series = align_survey(_tidy(df))[0]
    assert set(series.far_match) == {2023}
    far_m, far_corr = series.far_match[2023]
    assert far_m == pytest.approx(truth.shift_m[2023], abs=0.25)
    assert far_corr >= series.correlation[2023] + FAR_MATCH_MARGIN
    assert abs(series.shift_m[2023]) <= 10.0 + 0.5  # what the search found is kept
    # given as the note suggests, the offset is used without a caution: the estimate
    # inside the search, 12 m from it, is no yardstick for an offset beyond it
    given = align_survey(_tidy(df), known_shift_m={2023: round(far_m, 2)})[0]
    assert alignment_notes(given) == [] and given.given_distance == {}
    (note,) = alignment_notes(series)
    assert note.startswith("alignment of 2023")
    suggested = float(note.split("--max-shift-m ")[1].split()[0])
    assert 12.0 < suggested <= 14.0
    # Searching as far as the note suggests places it, and nothing is left to report.
    wide = align_survey(_tidy(df), max_shift_m=suggested)[0]
    assert wide.shift_m[2023] == pytest.approx(truth.shift_m[2023], abs=0.25)
    assert wide.far_match == {} and alignment_notes(wide) == []


def test_the_offset_suggested_for_one_section_says_it_moves_every_section():
    # --campaign-offset applies to a year in every section; --max-shift-m only searches
    df, _ = make_example_survey(seed=1, shifts_m=(0.0, 0.8, -12.0, 1.7))
    for section, said in (("all", False), ("B", True)):
        (note,) = alignment_notes(align_survey(_tidy(df).assign(section=section))[0])
        assert "--campaign-offset 2023:" in note
        assert note.endswith("(which moves the 2023 campaign of every section)") == said


@pytest.mark.parametrize("seed", [1, 2])
def test_a_campaign_measured_the_other_way_is_named_with_its_reflection(seed):
    # The 2023 run counted its distance from the far end: reported = 599.5 − its usual
    # reported position, so the true position is 599.5 − shift(2023) − reported.
    df, truth = make_example_survey(seed=seed)
    back = df["year"] == 2023
    df.loc[back, "position_m"] = 599.5 - df.loc[back, "position_m"]
    df = df.sort_values(["year", "position_m"])  # as read_survey gives it
    series = align_survey(_tidy(df))[0]
    assert set(series.mirror_match) == {2023} and series.far_match == {}
    centre_m, corr = series.mirror_match[2023]
    assert centre_m == pytest.approx(599.5 + truth.shift_m[2023], abs=0.25)
    assert corr >= series.correlation[2023] + FAR_MATCH_MARGIN
    (note,) = alignment_notes(series)
    assert "run the other way" in note and f"{centre_m:.1f} − position_m" in note
    # Given as the note says, the campaign aligns and nothing is reported.
    df.loc[back, "position_m"] = round(centre_m, 1) - df.loc[back, "position_m"]
    fixed = align_survey(_tidy(df.sort_values(["year", "position_m"])))[0]
    assert fixed.shift_m[2023] == pytest.approx(0.0, abs=0.25)
    assert alignment_notes(fixed) == []


def _dropper_stretch(seed: int, shift_m: float, length_m: float = 60.0) -> pd.DataFrame:
    """Two campaigns of a short stretch whose wear is a dip every 5.5 m (the dropper
    spacing) over a faint texture: the second, 0.05 mm more worn, reported ``shift_m``
    short of its true position; coach noise 0.03 mm, 0.1 mm resolution."""
    rng = np.random.default_rng(seed)
    x = np.arange(0.0, length_m + 20.0, 0.05)
    wire = 11.0 - 0.3 * np.exp(-0.5 * ((np.mod(x, 5.5) - 2.75) / 0.4) ** 2)
    wire = wire + 0.02 * rng.standard_normal(x.size)
    rows = []
    reported = 5.0 + np.arange(0.0, length_m, 0.5)
    for k, (year, shift) in enumerate(((2021, 0.0), (2022, shift_m))):
        for r in reported:
            inside = wire[np.abs(x - (r + shift)) < 0.25] - 0.05 * k
            noise = 0.03 * rng.standard_normal()
            rows.append((year, r, round(inside.mean() + noise, 1), round(inside.min() + noise, 1)))
    columns = ["year", "position_m", "avg_thickness_mm", "min_thickness_mm"]
    return pd.DataFrame(rows, columns=columns)


@pytest.mark.parametrize("seed", range(4))
def test_an_offset_a_dropper_spacing_from_an_equal_match_is_named_ambiguous(seed):
    # On 60 m of wear that repeats every 5.5 m, the texture cannot tell the true 1.0 m
    # from 1.0 ± 5.5 m: the search keeps one of them (any may win, within the 0.25 m the
    # alignment is held to elsewhere) and names the next best, a dropper spacing away
    series = align_survey(_tidy(_dropper_stretch(seed, 1.0)))[0]
    used = series.shift_m[2022]
    assert abs((used - 1.0) / 5.5 - round((used - 1.0) / 5.5)) * 5.5 < 0.25
    (rival_m, rival_corr) = series.ambiguous_match[2022]
    assert abs(abs(rival_m - used) - 5.5) < 0.25
    assert abs(rival_m - used) > AMBIGUITY_EXCLUSION_M
    assert rival_corr >= series.correlation[2022] - AMBIGUITY_MARGIN
    (note,) = alignment_notes(series)
    assert note.startswith("alignment of 2022: ambiguous") and f"{rival_m:+.2f} m" in note
    # an ambiguous offset is named, not counted as a wrong one
    assert doubtful_years(series) == []


def _cut(seed: int, shift_m: float) -> pd.DataFrame:
    """20 m (100–120 m) of two example campaigns, the second reported ``shift_m`` short."""
    df, _ = make_example_survey(seed=seed, shifts_m=(0.0, shift_m, -1.3, 1.7))
    return _tidy(df[df["position_m"].between(100.0, 119.9) & (df["year"] <= 2022)])


@pytest.mark.parametrize("seed", range(4))
def test_an_offset_well_inside_the_search_of_a_short_stretch_is_not_named_at_its_edge(seed):
    series = align_survey(_cut(seed, 1.0))[0]
    assert series.shift_m[2022] == pytest.approx(1.0, abs=0.25)
    assert series.edge_match == {} and alignment_notes(series) == []


@pytest.mark.parametrize("seed", [0, 1, 3])
def test_a_best_match_at_the_end_of_a_search_a_short_stretch_caps_is_named(seed):
    # On 20 m the search reaches a quarter of the stretch, ±5 m, short of the 10 m asked
    # for: a campaign 4.6 m off peaks within a metre of its end, where a better match
    # beyond could not be seen. (On seed 2 the best match inside is -1.0 m, wrong, with
    # nothing to name it by: the limit of 20 m stretches the README states.)
    series = align_survey(_cut(seed, 4.6))[0]
    assert series.shift_m[2022] == pytest.approx(4.6, abs=0.25)
    assert series.edge_match == {2022: 5.0}
    (note,) = alignment_notes(series)
    assert note.startswith("alignment of 2022: at the edge of the search")
    assert "±5 m" in note and "--campaign-offset" in note
    assert doubtful_years(series) == []


def _2023_as_noise(mean_mm: float, sd_mm: float):
    """The example survey (seed 1) aligned with its 2023 campaign replaced by noise of
    ``sd_mm`` about ``mean_mm``, rounded to 0.1 mm (the minimum 0.1 mm below)."""
    df, _ = make_example_survey(seed=1)
    rng = np.random.default_rng(0)
    other = df["year"] == 2023
    noise = np.round(mean_mm + rng.normal(0.0, sd_mm, other.sum()), 1)
    df.loc[other, "avg_thickness_mm"] = noise
    df.loc[other, "min_thickness_mm"] = noise - 0.1
    return align_survey(_tidy(df))[0]


def test_a_campaign_unrelated_to_the_reference_is_doubtful():
    # 2023 replaced by rounded noise about the same mean: nothing in it matches.
    series = _2023_as_noise(10.9, 0.1)
    assert series.correlation[2023] < LOW_CORRELATION
    (note,) = alignment_notes(series)
    assert note.startswith("alignment of 2023") and "doubtful" in note
    # the campaigns of the wire itself correlate far above the limit
    assert min(series.correlation[y] for y in (2022, 2024)) > 2 * LOW_CORRELATION


def _2023_cut(keep, rolled_m: float = 0.0):
    """The example survey (seed 1) with its 2023 campaign kept where ``keep(position_m)``,
    its profile first rolled by ``rolled_m`` along the line (another stretch's texture)."""
    df, truth = make_example_survey(seed=1)
    other = df["year"] == 2023
    bins = int(round(rolled_m / 0.5))
    for column in ("avg_thickness_mm", "min_thickness_mm"):
        df.loc[other, column] = np.roll(df.loc[other, column].to_numpy(), bins)
    df = df[~other | keep(df["position_m"])]
    return align_survey(_tidy(df))[0], truth


@pytest.mark.parametrize("half", ["first", "second"])
def test_a_campaign_of_half_the_line_lies_right_and_is_not_doubtful(half):
    # The correlation counts the reference's texture where the campaign measured (and the
    # offsets searched about it), not over the whole line: by the whole reference, the
    # quieter second half of this survey correlated 0.27 at its right offset, and was
    # named doubtful as if it came from another stretch.
    series, truth = _2023_cut((lambda x: x < 300.0) if half == "first" else (lambda x: x >= 300.0))
    assert series.shift_m[2023] == pytest.approx(truth.shift_m[2023], abs=0.25)
    assert series.correlation[2023] > 1.5 * LOW_CORRELATION
    assert doubtful_years(series) == [] and alignment_notes(series) == []


def test_half_a_campaign_counted_from_another_origin_is_named_with_its_offset():
    # Its positions read 300 m long: half of it overlaps the reference, at the wrong
    # place, beyond the far search's reach (a quarter of the line); the match over the
    # overlap names the offset, and given, it places the campaign without a caution.
    df, truth = make_example_survey(seed=1)
    df.loc[df["year"] == 2023, "position_m"] += 300.0
    series = align_survey(_tidy(df))[0]
    assert series.correlation[2023] < LOW_CORRELATION and series.far_match == {}
    origin_m, origin_corr = series.origin_match[2023]
    assert origin_m == pytest.approx(truth.shift_m[2023] - 300.0, abs=0.25)
    assert origin_corr >= ORIGIN_MATCH
    (note,) = alignment_notes(series)
    assert note.endswith(f"--campaign-offset 2023:{origin_m:.2f}")
    given = align_survey(_tidy(df), known_shift_m={2023: round(origin_m, 2)})[0]
    assert alignment_notes(given) == [] and compared_length_m(given, 2023) > 290.0


def test_half_a_campaign_of_unrelated_texture_is_doubtful_and_not_placed():
    # The same half replaced by rounded noise: nothing in it matches anywhere.
    df, _ = make_example_survey(seed=1)
    other = (df["year"] == 2023) & (df["position_m"] >= 300.0)
    noise = np.round(10.9 + np.random.default_rng(0).normal(0.0, 0.1, other.sum()), 1)
    df.loc[other, "avg_thickness_mm"] = noise
    df.loc[other, "min_thickness_mm"] = noise - 0.1
    series = align_survey(_tidy(df[(df["year"] != 2023) | other]))[0]
    assert series.origin_match == {} and doubtful_years(series) == [2023]
    (note,) = alignment_notes(series)
    assert "correlates only" in note and "doubtful" in note


def test_a_campaign_of_a_few_metres_is_named_too_short_to_place():
    # 10.5 m of one campaign, searched ±10 m: stretches elsewhere correlate about as
    # well as its own, so whatever is found is a guess (here 0.59 at -6.3 m, 5 m off).
    series, _ = _2023_cut(lambda x: x >= 589.75)
    assert compared_length_m(series, 2023) < SHORT_STRETCH_M
    assert doubtful_years(series) == [2023]
    (note,) = alignment_notes(series)
    assert note.startswith("alignment of 2023: it shares only") and "is a guess" in note


def test_the_correlation_of_part_of_the_line_never_passes_one():
    # Cauchy–Schwarz over the stretch normalised: searched over a quarter of the line,
    # the reference's own part peaks where it lies and at no lag above 1. As it lies it
    # correlates nearly 1: within half the 15 m running median of its ends, the median
    # removed sees the part's edge, not the line beyond, so its texture there differs
    # (0.94 on the last 50 m of this line, 0.999 on the first 20 m, whose edge is the
    # line's own).
    df, _ = make_example_survey(seed=2, shifts_m=(0.0, 0.0, 0.0, 0.0))
    ref = df[df["year"] == 2021]["avg_thickness_mm"].to_numpy()
    for lo, hi in ((0, 40), (500, 700), (1100, 1200)):
        part = np.full_like(ref, np.nan)
        part[lo:hi] = ref[lo:hi]
        assert 0.9 < correlation_at_zero_lag(ref, part, 0.5) <= 1.0
        lags, curve = correlation_by_lag(ref, part, 0.5, np.inf)
        assert lags[np.argmax(curve)] == 0 and curve.max() <= 1.0


def test_a_campaign_off_the_reference_stretch_is_refused_with_the_offset_to_give():
    df, _ = make_example_survey(seed=1)
    df.loc[df["year"] == 2023, "position_m"] += 5000.0  # counted from another origin
    with pytest.raises(InputError, match=r"2023 campaign lies at 50\d\d\.\d to .* shares no bin"):
        align_survey(_tidy(df))
    try:
        align_survey(_tidy(df))
    except InputError as exc:
        offset = float(str(exc).split("--campaign-offset 2023:")[1].rstrip(")"))
    # given, it brings the campaign back onto the line (its own GPS error of -1.3 m left)
    shifted = align_survey(_tidy(df), known_shift_m={2023: offset})[0]
    assert compared_length_m(shifted, 2023) > 590.0
    # in one section of several the option would move every section's 2023: not offered
    two = pd.concat([_tidy(df).assign(section="B"), _tidy(_moved_back(df)).assign(section="A")])
    with pytest.raises(InputError, match=r"^section 'B', wire '1': .* add -5000 m to them in"):
        align_survey(two)


def _moved_back(df):
    out = df.copy()
    out.loc[out["year"] == 2023, "position_m"] -= 5000.0
    return out


def test_a_nearly_flat_campaign_is_not_estimated_rather_than_doubtful():
    # 2023 replaced by new wire, 12.0 mm with 0.03 mm of coach noise rounded to 0.1 mm:
    # it correlates with nothing, but misplaced it is still flat, so its losses are not
    # made wrong by its offset, and it is named as not estimated
    series = _2023_as_noise(12.0, 0.03)
    assert series.correlation[2023] < LOW_CORRELATION and 2023 not in series.flat_years
    assert texture_rms_mm(series, 2023) < NEAR_FLAT_MM < texture_rms_mm(series, 2022)
    assert doubtful_years(series) == []
    (note,) = alignment_notes(series)
    assert note.startswith("alignment of 2023: not estimated: the campaign is nearly flat")


def test_a_given_offset_with_the_wrong_sign_is_named():
    df, truth = make_example_survey(seed=2)
    right = {y: s for y, s in truth.shift_m.items() if y != 2021}
    series = align_survey(_tidy(df), known_shift_m=right)[0]
    assert series.given_mismatch == {} and alignment_notes(series) == []
    wrong = {**right, 2023: -truth.shift_m[2023]}  # 2023:1.3 for 2023:-1.3
    series = align_survey(_tidy(df), known_shift_m=wrong)[0]
    assert series.shift_m[2023] == -truth.shift_m[2023]  # used as given
    assert set(series.given_mismatch) == {2023}
    estimate_m, estimate_corr = series.given_mismatch[2023]
    assert estimate_m == pytest.approx(truth.shift_m[2023], abs=0.25)
    assert estimate_corr >= series.correlation[2023] + GIVEN_MISMATCH_MARGIN
    (note,) = alignment_notes(series)
    assert note.startswith("alignment of 2023: the offset given (2023:1.3)")
    assert doubtful_years(series) == [2023]


@pytest.mark.parametrize("seed", [0, 3])
def test_a_given_offset_half_a_bin_off_is_named_on_a_lightly_worn_wire(seed):
    # 0.25 m off costs the example surveys only 0.16-0.18 in correlation, below the
    # margin; but their pattern wears in place, so the estimate lands within 0.04 m of
    # the true offset, and 0.25 m is farther than a moving pattern explains at their
    # 0.09 mm of loss a year (0.1 + 0.5 × 0.09 = 0.145 m for 2022).
    df, truth = make_example_survey(seed=seed)
    right = {y: s for y, s in truth.shift_m.items() if y != 2021}
    assert alignment_notes(align_survey(_tidy(df), known_shift_m=right)[0]) == []
    series = align_survey(_tidy(df), known_shift_m={**right, 2022: right[2022] + 0.25})[0]
    assert series.shift_m[2022] == right[2022] + 0.25  # used as given
    assert series.given_mismatch == {} and set(series.given_distance) == {2022}
    estimate_m, _, allowed_m, loss_mm = series.given_distance[2022]
    assert estimate_m == pytest.approx(right[2022], abs=0.04)
    assert loss_mm == pytest.approx(0.09, abs=0.02)
    assert allowed_m == pytest.approx(GIVEN_DISTANCE_BASE_M + GIVEN_DISTANCE_M_PER_MM * loss_mm)
    (note,) = alignment_notes(series)
    assert note.startswith(f"alignment of 2022: the offset given (2022:{right[2022] + 0.25:g})")
    assert "check the value given" in note
    assert doubtful_years(series) == [2022]


def test_a_flat_reference_campaign_is_named_not_taken_for_an_alignment():
    # A new wire measured to 0.1 mm is one value everywhere: nothing to correlate, so
    # no offset is estimated; the note says why and what to do.
    df, _ = make_example_survey(seed=1)
    first = df["year"] == 2021
    df.loc[first, "avg_thickness_mm"] = 12.0
    df.loc[first, "min_thickness_mm"] = 12.0
    series = align_survey(_tidy(df))[0]
    assert series.flat_years == (2021,)
    assert all(series.shift_m[y] == 0.0 for y in (2022, 2023, 2024))
    (note,) = alignment_notes(series)
    assert note.startswith("alignment of 2022, 2023, 2024: not estimated")
    assert "reference campaign 2021 is flat" in note
    # aligned on a later campaign, the others are estimated and only the flat one named
    later = align_survey(_tidy(df), reference_year=2022)[0]
    assert later.shift_m[2024] == pytest.approx(1.7 - 0.8, abs=0.25)
    (note,) = alignment_notes(later)
    assert note.startswith("alignment of 2021: not estimated: the campaign is flat")
    # named, but not doubtful: a flat campaign's offset hardly changes its losses
    assert "hardly matters" in note and doubtful_years(later) == []
    assert doubtful_years(series) == [2022, 2023, 2024]


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("rate", [0.09, 0.5])
def test_no_far_match_where_the_offsets_are_within_the_search(seed, rate):
    # Offsets up to 9 m and wear at up to five times the field's rate: no false alarm.
    df, _ = make_example_survey(
        seed=seed, shifts_m=(0.0, 9.0, -6.0, 1.7), mean_loss_rate_mm_per_year=rate
    )
    series = align_survey(_tidy(df))[0]
    assert series.far_match == {} and series.mirror_match == {}
    assert alignment_notes(series) == []


def test_offsets_against_another_reference_year():
    shifts = (0.0, 1.0, -1.5, 0.5)
    df, truth = make_example_survey(seed=4, shifts_m=shifts)
    series = align_survey(_tidy(df), reference_year=2023)[0]
    # Relative to 2023: shift(year) - shift(2023).
    for year, s in truth.shift_m.items():
        assert series.shift_m[year] == pytest.approx(s - truth.shift_m[2023], abs=0.25)


def test_known_offsets_are_used_as_given():
    # Offsets known beforehand (support markers, a synthetic truth) place the campaigns
    # exactly; the correlation at them is that of the estimate, which lands within a
    # fraction of a bin of them.
    shifts = (0.0, 1.0, -1.5, 0.5)
    df, truth = make_example_survey(seed=4, shifts_m=shifts)
    estimated = align_survey(_tidy(df))[0]
    known = {y: s + 0.01 for y, s in truth.shift_m.items() if s != 0.0}
    given = align_survey(_tidy(df), known_shift_m=known)[0]
    for year, s in known.items():
        assert given.shift_m[year] == s
        assert given.correlation[year] == pytest.approx(estimated.correlation[year], abs=0.05)
    # a wrong offset correlates worse than the right one
    off = align_survey(_tidy(df), known_shift_m={2022: truth.shift_m[2022] + 2.0})[0]
    assert off.correlation[2022] < given.correlation[2022] - 0.3


def test_known_offsets_apply_to_the_series_that_have_the_year():
    df, truth = make_example_survey(seed=4, shifts_m=(0.0, 1.0, -1.5, 0.5))
    one = _tidy(df)
    two = one[one["year"] != 2024].assign(wire="2")
    series = align_survey(pd.concat([one, two]), known_shift_m={2024: truth.shift_m[2024]})
    assert series[0].shift_m[2024] == truth.shift_m[2024]
    assert 2024 not in series[1].shift_m


@pytest.mark.parametrize(
    "known", [{2021: 0.5}, {2030: 0.0}, {2022: float("nan")}, {2022: 700.0}, {2023: -650.0}]
)
def test_bad_known_offsets_are_refused(known):
    df, _ = make_example_survey(seed=4)
    with pytest.raises(InputError):
        align_survey(_tidy(df), known_shift_m=known)


def test_aligned_profiles_match_truth():
    df, truth = make_example_survey(seed=5)
    series = align_survey(_tidy(df))[0]
    k = np.searchsorted(series.position_m, truth.position_m[100])
    grid = series.position_m[k : k + 1000]
    for i in range(truth.years.size):
        t = np.interp(grid, truth.position_m, truth.avg_thickness_mm[i])
        got = series.avg_thickness_mm[i, k : k + 1000]
        ok = np.isfinite(got)
        # Rounding to 0.1 mm (RMS 0.029 mm) plus half a bin of smearing of the texture.
        assert np.sqrt(np.mean((got[ok] - t[ok]) ** 2)) < 0.06


def test_resampling_keeps_the_minimum_of_a_thin_spot():
    x = np.arange(0, 10, 0.5)
    avg = np.full(x.size, 11.0)
    mn = np.full(x.size, 10.9)
    mn[8] = 9.0
    grid = x + 0.25  # half a bin off
    a, m = resample_to_grid(x, avg, mn, grid, 0.5)
    # Both new bins that overlap the old thin bin see its minimum; averages are kept.
    assert np.sum(m == 9.0) == 2
    assert np.nanmax(np.abs(a[:-1] - 11.0)) < 1e-12
    # Overlap-weighted average: a step is shared half and half.
    avg2 = np.where(x < 5, 11.0, 10.0)
    a2, _ = resample_to_grid(x, avg2, mn, grid, 0.5)
    assert a2[9] == pytest.approx(10.5)


def test_resampling_never_invents_data_in_gaps():
    x = np.arange(0, 10, 0.5)
    avg = np.full(x.size, 11.0)
    avg[6:10] = np.nan
    a, _ = resample_to_grid(x, avg, avg.copy(), x, 0.5)
    assert np.isnan(a[6:10]).all()


def test_box_statistics_match_numpy():
    rng = np.random.default_rng(0)
    v = rng.normal(11.0, 0.2, 1000)
    v[[3, 50]] = [9.0, 12.5]
    v[7] = np.nan
    pos = np.arange(v.size) * 0.5
    s = box_statistics(v, pos, 2020, "avg")
    f = v[np.isfinite(v)]
    q1, med, q3 = np.percentile(f, [25, 50, 75])
    assert (s.q1_mm, s.median_mm, s.q3_mm) == (q1, med, q3)
    assert s.mean_mm == pytest.approx(f.mean())
    assert s.std_mm == pytest.approx(f.std(ddof=1))
    assert s.min_mm == f.min()
    iqr = q3 - q1
    outliers = (f < q1 - 1.5 * iqr) | (f > q3 + 1.5 * iqr)
    assert s.n_outliers == outliers.sum()
    assert 1.5 in s.outlier_positions_m and 25.0 in s.outlier_positions_m
    assert s.whisker_low_mm == f[~outliers].min()
    assert s.n_missing == 1


def test_trends_recover_planted_rates():
    # The generator loses 0.09 mm/year on average (seed §2, REFERENCE.md §1).
    df, truth = make_example_survey(seed=6)
    series = align_survey(_tidy(df))[0]
    t = trend(series, "avg")
    fit = t.mean_loss
    # The growing local spots add ~0.002 mm/year to the section mean: compare with the
    # noise-free truth's own mean loss rate, and that with the planted 0.09 mm/year.
    from cwa.analysis.trends import loss_rate

    true_rate = loss_rate(truth.years, truth.avg_thickness_mm.mean(axis=1)).rate_mm_per_year
    assert true_rate == pytest.approx(truth.mean_loss_rate_mm_per_year, abs=0.005)
    assert fit.rate_mm_per_year == pytest.approx(true_rate, abs=0.005)
    # The interval only reflects the scatter of four yearly means about their line
    # (here ±0.0006 mm/year), not the rounding bias of the campaigns; so it is checked
    # for being an interval around the estimate, and coverage is tested in test_trends.
    assert fit.ci95_low < fit.rate_mm_per_year < fit.ci95_high
    # The lowest value sits on the severe spot. Against the noise-free truth: rounding
    # to 0.1 mm (RMS 0.029 mm) over four campaigns gives the slope an SE of
    # 0.029/sqrt(5) = 0.013 mm/year; 0.03 is 2.3 SE. That holds for the bin minimum,
    # which sees the bottom of the spot whatever the bin phase. The bin average of a
    # 3 m spot depends on where the campaign's bins fall (the GPS offset moves them by
    # a fraction of a bin every year): up to 0.1 mm per campaign, so 0.06 mm/year.
    for kind, true, tol in (
        ("avg", truth.avg_thickness_mm, 0.06),
        ("min", truth.min_thickness_mm, 0.03),
    ):
        expected = loss_rate(truth.years, true.min(axis=1)).rate_mm_per_year
        low = trend(series, kind).lowest_value_loss
        assert low.rate_mm_per_year == pytest.approx(expected, abs=tol)
    # ... and the truth of the average is the seed's 0.27 mm/year (REFERENCE.md §1).
    expected = loss_rate(truth.years, truth.avg_thickness_mm.min(axis=1)).rate_mm_per_year
    assert expected == pytest.approx(0.27, abs=0.04)


def test_the_lowest_value_of_a_survey_whose_latest_campaign_measured_part_of_the_line():
    # The latest campaign left out 0–300 m, where the thinnest spot is: the lowest value
    # is taken on the stretch every campaign measured, so its rate is that of the
    # survey cut to 300–600 m in every campaign, not a "fall" of the lowest value from
    # the spot in 2023 to a thicker bin elsewhere in 2024.
    df, _ = make_example_survey(seed=6)
    part = df[(df["year"] < 2024) | (df["position_m"] >= 300.0)]
    cut = df[df["position_m"] >= 300.0]
    for kind in ("avg", "min"):
        on_part = trend(align_survey(_tidy(part))[0], kind)
        low = on_part.lowest_value_loss
        expected = trend(align_survey(_tidy(cut))[0], kind).lowest_value_loss
        assert low.rate_mm_per_year == pytest.approx(expected.rate_mm_per_year, abs=1e-9)
        assert low.rate_mm_per_year > 0.1
        # and the trend says which stretch (the campaigns' offsets move its ends by up
        # to 1.7 m); a survey whose campaigns each measured all of theirs names none,
        # though their offsets of up to 3 m apart move their ends
        lo, hi = on_part.lowest_stretch_m
        assert 298.0 < lo < 302.0 and 597.0 < hi < 602.0
        assert on_part.to_dict()["lowest_value_stretch_m"] == [lo, hi]
        assert trend(align_survey(_tidy(cut))[0], kind).lowest_stretch_m is None
        assert trend(align_survey(_tidy(df))[0], kind).to_dict()["lowest_value_stretch_m"] is None


def test_single_campaign_trend_is_undefined():
    df, _ = make_example_survey(seed=7)
    one = _tidy(df[df["year"] == 2022])
    series = align_survey(one)[0]
    assert series.years.tolist() == [2022]
    assert len(yearly_statistics(series)) == 2
    t = trend(series, "avg").to_dict()
    assert t["mean_loss_rate_mm_per_year"] is None
    assert t["mean_loss_rate_ci95"] is None


def test_a_campaign_without_the_kind_leaves_the_trend_to_the_others():
    # 2022 measured only the minimum: the mean-loss trend of the average thickness
    # comes from the three campaigns that measured it.
    df, truth = make_example_survey(seed=8)
    df.loc[df["year"] == 2022, "avg_thickness_mm"] = np.nan
    series = align_survey(_tidy(df))[0]
    t = trend(series, "avg")
    assert t.mean_loss.n_years == 3 and t.n_common_bins > 1000
    assert t.mean_loss.rate_mm_per_year == pytest.approx(truth.mean_loss_rate_mm_per_year, abs=0.01)


def test_a_reference_campaign_of_part_of_the_line_keeps_the_others_rest():
    # The first campaign, the reference, measured 0-300 m only. The others are aligned
    # on that stretch, but what they measured beyond it stays on the grid: the grid had
    # been cut to the reference's stretch and the search, and with it the
    # irregularities of 300-600 m, two of them to plan on the bundled example.
    df, _ = make_example_survey()
    part = df[(df["year"] > 2021) | (df["position_m"] < 300.0)]
    whole_series = align_survey(_tidy(df))[0]
    series = align_survey(_tidy(part))[0]
    assert series.position_m[-1] > 598.0
    # all but the example's dropouts (0.4 %), short of the end the offsets leave bare
    beyond_reference = (series.position_m > 310.0) & (series.position_m < 595.0)
    assert np.isfinite(series.avg_thickness_mm[1:, beyond_reference]).mean() > 0.99
    for y in (2022, 2023, 2024):  # placed as on the whole survey, from the first half
        assert series.shift_m[y] == pytest.approx(whole_series.shift_m[y], abs=0.05)
    settings = AnalysisSettings()
    on_part = analyze_series(series, ["avg", "min"], settings).irregularities
    on_whole = analyze_series(whole_series, ["avg", "min"], settings).irregularities
    beyond = sorted(round(i.position_m) for i in on_part if i.position_m > 305.0)
    assert beyond == sorted(round(i.position_m) for i in on_whole if i.position_m > 305.0)
    assert len(beyond) >= 2
