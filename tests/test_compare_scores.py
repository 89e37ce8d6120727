"""The model-measurement error and the noise floor of the yearly loss."""

import numpy as np
import pytest
from test_resampling_error import binned_pair

from cwa.analysis.alignment import align_series
from cwa.compare.noise_floor import yearly_loss_noise_floor
from cwa.compare.scores import block_means, loss_coverage_notes, loss_scores, yearly_loss_mm
from cwa.errors import InputError
from cwa.example_data import make_example_survey


def test_rmse_r2_bias_match_numpy():
    rng = np.random.default_rng(3)
    measured = rng.normal(0.1, 0.05, (3, 200))
    predicted = measured + rng.normal(0.01, 0.02, measured.shape)
    measured[1, 5] = np.nan
    predicted[2, 7] = np.nan
    scores = loss_scores(measured, predicted, noise_floor_mm=0.04)
    ok = np.isfinite(measured) & np.isfinite(predicted)
    r = measured[ok] - predicted[ok]
    ss_tot = np.sum((measured[ok] - measured[ok].mean()) ** 2)
    assert scores.n_bins == ok.sum() == 598
    assert scores.rmse_mm == pytest.approx(np.sqrt(np.mean(r**2)), rel=1e-12)
    assert scores.r2 == pytest.approx(1.0 - np.sum(r**2) / ss_tot, rel=1e-12)
    assert scores.bias_mm == pytest.approx(r.mean(), rel=1e-12)
    assert scores.rmse_over_noise == pytest.approx(scores.rmse_mm / 0.04)


def test_perfect_prediction_scores_zero_error_and_unit_r2():
    measured = np.linspace(0.0, 0.3, 50)
    scores = loss_scores(measured, measured)
    assert scores.rmse_mm == 0.0
    assert scores.r2 == 1.0


def test_loss_scores_rejects_mismatched_shapes():
    with pytest.raises(InputError, match="one shape"):
        loss_scores(np.zeros(4), np.zeros(5))


def _aligned(survey, reference_year=None):
    pos, avg, mn = {}, {}, {}
    for year, g in survey.groupby("year"):
        pos[int(year)] = g["position_m"].to_numpy(float)
        avg[int(year)] = g["avg_thickness_mm"].to_numpy(float)
        mn[int(year)] = g["min_thickness_mm"].to_numpy(float)
    return align_series(pos, avg, mn, reference_year=reference_year)


def aligned_example(seed, shifts_m=(0.0, 0.8, -1.3, 1.7), reference_year=None):
    """An example survey aligned, and its true average thickness on the aligned grid.

    The reference campaign's grid must be the truth's: the first campaign's, or a later
    one given no offset against it. Also used by the other compare tests.
    """
    survey, truth = make_example_survey(seed=seed, shifts_m=shifts_m)
    series = _aligned(survey, reference_year)
    index = np.searchsorted(series.position_m, truth.position_m - 1e-6)
    assert np.allclose(series.position_m[index], truth.position_m)
    true = np.full(series.avg_thickness_mm.shape, np.nan)
    true[:, index] = truth.avg_thickness_mm
    return series, true


@pytest.mark.parametrize(
    "seed, shifts",
    [
        (0, (0.0, 0.8, -1.3, 1.7)),
        (1, (0.0, 0.5, -1.0, 1.25)),
        (2, (0.0, 0.1, -0.2, 0.3)),
        (3, (0.0, 2.0, -1.9, 0.75)),
        (7, (0.0, -0.6, 1.1, -1.45)),
        (3, (0.0, 0.25, 0.5, 0.75)),
    ],
)
def test_noise_floor_matches_true_measurement_error(seed, shifts):
    # issue 5 item 1b: on synthetic data the noise floor must match the RMS of
    # (measured - true) yearly loss within 20 %, for every pair and in total.
    series, true = aligned_example(seed, shifts)
    floor = yearly_loss_noise_floor(series)
    errors = yearly_loss_mm(series) - (true[:-1] - true[1:])
    pair_rms = np.sqrt(np.nanmean(errors**2, axis=1))
    total_rms = np.sqrt(np.nanmean(errors**2))
    assert floor.pair_mm == pytest.approx(pair_rms, rel=0.2)
    assert floor.total_mm == pytest.approx(total_rms, rel=0.2)
    # the white part can never fall below rounding alone, 0.1/sqrt(12) per campaign
    assert np.all(floor.white_mm >= 0.1 / np.sqrt(12.0) - 1e-12)


@pytest.mark.parametrize(
    "seed, shifts, reference_year",
    [
        (0, (0.0, 0.8, 0.0, 1.7), 2023),
        (3, (0.0, 0.0, -1.9, 0.75), 2022),
        (7, (0.0, -0.6, 1.1, 0.0), 2024),
    ],
)
def test_noise_floor_holds_with_a_later_reference_campaign(seed, shifts, reference_year):
    # Aligned on a later campaign (cwa compare --reference-year), the first campaign is
    # resampled and the reference's pairs are not: the floor must follow, within the
    # issue's 20 % (measured 0.92-1.00 per pair). The later reference is given the
    # first campaign's grid so that the truth's bins are the grid's.
    series, true = aligned_example(seed, shifts, reference_year)
    assert series.reference_year == reference_year
    floor = yearly_loss_noise_floor(series)
    errors = yearly_loss_mm(series) - (true[:-1] - true[1:])
    assert floor.pair_mm == pytest.approx(np.sqrt(np.nanmean(errors**2, axis=1)), rel=0.2)
    assert floor.total_mm == pytest.approx(np.sqrt(np.nanmean(errors**2)), rel=0.2)


@pytest.mark.parametrize(
    "seed, shifts",
    [(0, (0.0, 0.8, -1.3, 1.7)), (3, (0.0, 2.0, -1.9, 0.75)), (7, (0.0, -0.6, 1.1, -1.45))],
)
@pytest.mark.parametrize("block", [2, 3, 4, 8])
def test_noise_floor_of_block_means_matches_their_true_measurement_error(seed, shifts, block):
    # the floor of the mean loss over blocks of bins (cwa compare --score-block-m) is the
    # RMS of the blocks' actual error within the issue's 20 %, in total and per pair:
    # measured 0.90-1.00 on these surveys for blocks of 1-4 m. The error averages down:
    # a bin's coherent part cancels partly over a block, so the floor must fall faster
    # than the window mean of the failure list, which keeps the RMS of it.
    series, true = aligned_example(seed, shifts)
    floor = yearly_loss_noise_floor(series)
    errors = block_means(yearly_loss_mm(series) - (true[:-1] - true[1:]), block)
    assert floor.block_pair_mm(block) == pytest.approx(
        np.sqrt(np.nanmean(errors**2, axis=1)), rel=0.2
    )
    assert floor.block_total_mm(block) == pytest.approx(np.sqrt(np.nanmean(errors**2)), rel=0.2)
    assert floor.block_total_mm(block) < floor.total_mm


def test_noise_floor_of_one_bin_blocks_is_the_floor_of_bins():
    series, _ = aligned_example(1, (0.0, 0.5, -1.0, 1.25))
    floor = yearly_loss_noise_floor(series, relative_shift_m={2021: 0.1, 2022: -0.05})
    # the same parts, bin by bin: equal to round-off
    for pair in floor.pairs:
        own = np.sqrt(pair.white_mm**2 * sum(pair.variance_gains) + pair.coherent_mm**2)
        np.testing.assert_allclose(pair.block_mean_mm(1), own, rtol=1e-12)
    assert floor.block_pair_mm(1) == pytest.approx(floor.pair_mm, rel=1e-12)
    assert floor.block_total_mm(1) == pytest.approx(floor.total_mm, rel=1e-12)


def test_block_means_average_the_finite_bins_of_whole_blocks():
    values = np.array([[1.0, 3.0, np.nan, np.nan, 5.0, 6.0, 7.0], [0, 1, 2, 3, 4, 5, 6.0]])
    np.testing.assert_allclose(block_means(values, 2), [[2.0, np.nan, 5.5], [0.5, 2.5, 4.5]])
    np.testing.assert_array_equal(block_means(values, 1), values)
    with pytest.raises(InputError, match="n_bins"):
        block_means(values, 0)


def test_a_misplaced_campaign_of_a_stepped_profile_errs_by_the_one_sided_step():
    # Steps of 0.4 mm on bin edges, every 5 m. The second campaign was measured 0.1 m
    # further on than it says and the alignment is not allowed to see it: each bin
    # then takes 0.1/0.5 of its right-hand neighbour, an error of 0.2 × the step in the
    # bins before a step, none elsewhere. The floor told of the 0.1 m takes the error
    # to first order from the misplaced campaign's own steps, which the misplacement
    # has already smeared by 0.1/0.5: it must carry (1 − 0.2) of the error (a central
    # gradient would give half of that).
    dx = 0.5
    x = np.arange(400) * dx
    fine = np.arange(-0.25, 200.5, 0.01) + 0.005  # 1 cm cells over the whole line
    level = 11.0 + 0.4 * (np.floor((fine + 0.25) / 5.0) % 2)

    def measured_at(centres):
        return np.array([level[np.abs(fine - c) < dx / 2].mean() for c in centres])

    first, second = measured_at(x), measured_at(x + 0.1)
    series = align_series(
        {2020: x, 2021: x},
        {2020: first, 2021: second},
        {2020: first, 2021: second},
        max_shift_m=0.0,
        sampling_interval_m=dx,
    )
    error = yearly_loss_mm(series)[0]  # the true loss is zero
    assert np.sqrt(np.mean(error**2)) > 0.01
    base = yearly_loss_noise_floor(series).pairs[0]
    told = yearly_loss_noise_floor(series, relative_shift_m={2021: 0.1}).pairs[0]
    unseen = np.sqrt(told.alignment_mm**2 - base.alignment_mm**2)
    assert unseen == pytest.approx((1.0 - 0.1 / dx) * np.sqrt(np.mean(error**2)), rel=0.01)


def test_rounding_alone_gives_the_textbook_floor():
    # Two unshifted campaigns of a smooth profile rounded to 0.1 mm: the error of their
    # difference is the difference of two uniform rounding errors, 0.1/sqrt(6) mm
    # (REFERENCE.md §5). 4000 bins give the RMS to about 1 %; 5 % allows for that.
    x = np.arange(4000) * 0.5
    rng = np.random.default_rng(11)
    smooth = 11.0 + 0.3 * np.sin(2 * np.pi * x / 60.0) + rng.uniform(0, 0.1)
    # a yearly loss that sweeps more than one rounding step along the line, so the two
    # campaigns' rounding errors are independent
    loss = 0.09 + 0.15 * np.sin(2 * np.pi * x / 5.5)
    true = np.vstack([smooth, smooth - loss])
    rounded = np.round(true / 0.1) * 0.1
    series = align_series(
        {2020: x, 2021: x},
        {2020: rounded[0], 2021: rounded[1]},
        {2020: rounded[0], 2021: rounded[1]},
        max_shift_m=0.0,
        sampling_interval_m=0.5,
    )
    floor = yearly_loss_noise_floor(series, shift_uncertainty_m=0.0)
    actual = np.sqrt(np.mean(((rounded[0] - rounded[1]) - (true[0] - true[1])) ** 2))
    assert actual == pytest.approx(0.1 / np.sqrt(6.0), rel=0.05)
    assert floor.total_mm == pytest.approx(0.1 / np.sqrt(6.0), rel=0.05)
    # unshifted campaigns: no resampling or alignment error, so the error of a mean over
    # n bins is the white one averaged down, s * sqrt(2 / n), away from the ends where
    # the window holds fewer bins
    pair = floor.pairs[0]
    assert np.allclose(pair.coherent_mm, 0.0)
    assert np.allclose(pair.window_mean_mm(1), pair.total_mm)
    window = pair.window_mean_mm(16)
    assert np.allclose(window[8:-8], pair.white_mm * np.sqrt(2.0 / 16.0))
    assert window[0] == pytest.approx(pair.white_mm * np.sqrt(2.0 / 8.0))


def test_noise_floor_needs_two_campaigns():
    survey, _ = make_example_survey(seed=1, n_years=2)
    series = _aligned(survey[survey["year"] == survey["year"].min()])
    with pytest.raises(InputError, match="two campaigns"):
        yearly_loss_noise_floor(series)


def test_an_unseen_misalignment_adds_its_gradient_error_to_the_floor():
    # A wire whose thickness falls linearly along the line (gradient g) and loses the
    # same everywhere: a campaign off by δ that the alignment cannot see carries a loss
    # error of δ·g in every bin (the loss itself has no gradient), so the alignment part
    # of the floor must grow to exactly sqrt(base² + (δ·g)²).
    x = np.arange(400) * 0.5
    g = -0.004  # [mm/m]
    first = 11.5 + g * x
    series = align_series(
        {2020: x, 2021: x},
        {2020: first, 2021: first - 0.1},
        {2020: first, 2021: first - 0.1},
        max_shift_m=0.0,
        sampling_interval_m=0.5,
    )
    base = yearly_loss_noise_floor(series).pairs[0]
    moved = yearly_loss_noise_floor(series, relative_shift_m={2021: 0.3}).pairs[0]
    assert moved.alignment_mm == pytest.approx(np.hypot(base.alignment_mm, 0.3 * abs(g)))
    assert moved.total_mm > base.total_mm


def _campaigns(profiles_mm, epochs, dx=0.5):
    """Campaigns on one grid, placed as given (no offset search)."""
    x = np.arange(profiles_mm[0].size) * dx
    years = [2020 + i for i in range(len(profiles_mm))]
    return align_series(
        {y: x for y in years},
        dict(zip(years, profiles_mm, strict=True)),
        dict(zip(years, profiles_mm, strict=True)),
        epoch_by_year=dict(zip(years, epochs, strict=True)),
        max_shift_m=0.0,
        sampling_interval_m=dx,
    )


def test_white_error_is_found_under_sharp_wear_that_grows_steadily():
    # Every bin wears at its own rate, drawn independently (wear as sharp along the line
    # as it can be), for campaigns unevenly spaced in time, plus a white coach error of
    # 0.04 mm. The second difference along the grid sees the sharp wear as noise
    # (≈ 0.25 mm a year here); the one in time, with the dates' weights, cancels it.
    rng = np.random.default_rng(5)
    n, s = 1200, 0.04
    rate = np.abs(rng.normal(0.0, 0.3, n))  # [mm/year]
    epochs = [2020.0, 2021.0, 2021.5, 2023.0]
    profiles = [12.0 - rate * (t - epochs[0]) + rng.normal(0.0, s, n) for t in epochs]
    floor = yearly_loss_noise_floor(_campaigns(profiles, epochs), resolution_mm=1e-3)
    # 1200 bins give the variance to ≈ 5 %, the standard deviation to ≈ 3 %
    assert floor.white_mm == pytest.approx(s, rel=0.1)


@pytest.mark.parametrize(
    "width_m, offset_m, tolerance",
    [
        # exact below the bins' Nyquist wavenumber (measured 1.00 and 1.00)
        (0.8, 0.25, 0.02),
        (0.8, 0.1, 0.02),
        # σ = 0.3 m dips (1.2 m across) reach near that wavenumber: measured 1.04, 1.00
        (0.3, 0.25, 0.1),
        (0.3, 0.1, 0.1),
    ],
)
def test_resampling_error_of_a_worn_spot_that_deepens_between_campaigns(
    width_m, offset_m, tolerance
):
    # A new flat wire, then worn dips at random places, measured by bins off the grid:
    # resampling the second campaign by overlap misses the dips' shape. The first
    # profile is flat, so a floor built on its shape alone would see no resampling
    # error at all; the floor's resampling part must match the actual error (the only
    # error here: no noise, no rounding, no misalignment). The curvature term c·δ²t that
    # part 2 used before gave 0.82 of it at σ = 0.8 m and 0.74 at 0.6 m. Narrower dips
    # put variance above the bins' Nyquist wavenumber, which no estimate from the bins
    # sees: measured 0.94–1.04 at σ = 0.2 m, 0.79–0.91 at 0.1 m on these dips (0.69–0.98
    # on other random draws).
    centres = np.random.default_rng(3).uniform(10.0, 290.0, 40)

    def worn(x):
        return 12.0 - sum(0.4 * np.exp(-0.5 * ((x - c) / width_m) ** 2) for c in centres)

    series, truth = binned_pair(worn, offset_m)
    pair = yearly_loss_noise_floor(series, resolution_mm=1e-4, shift_uncertainty_m=0.0).pairs[0]
    error = yearly_loss_mm(series)[0] - (12.0 - truth)
    actual = float(np.sqrt(np.nanmean(error**2)))
    assert actual > 0.003  # the resampling error is there to be found
    assert pair.resampling_mm == pytest.approx(actual, rel=tolerance)


def test_a_campaign_offset_uncertainty_given_by_year_changes_only_the_pairs_of_that_year():
    # an offset the user gave (e.g. from logged supports) can be more precise than the
    # estimate's assumed 0.025 m: only the pairs that contain that campaign change
    series, _ = aligned_example(1, (0.0, 0.5, -1.0, 1.25))
    years = [int(y) for y in series.years]
    default = yearly_loss_noise_floor(series)
    exact_last = yearly_loss_noise_floor(series, shift_uncertainty_m={years[-1]: 0.0})
    assert exact_last.pair_mm[:-1] == pytest.approx(default.pair_mm[:-1], rel=1e-12)
    assert exact_last.pairs[-1].alignment_mm < default.pairs[-1].alignment_mm
    # the reference campaign carries none, so with every other one exact there is none
    exact = yearly_loss_noise_floor(series, shift_uncertainty_m=dict.fromkeys(years, 0.0))
    assert all(p.alignment_mm == 0.0 for p in exact.pairs)
    assert exact.pair_mm == pytest.approx(yearly_loss_noise_floor(series, 0.1, 0.0).pair_mm)
    with pytest.raises(InputError, match="2022"):
        yearly_loss_noise_floor(series, shift_uncertainty_m={2022: -0.1})


def _series_of(df):
    pos, avg, mn = {}, {}, {}
    for y, g in df.groupby("year"):
        pos[int(y)] = g["position_m"].to_numpy(float)
        avg[int(y)] = g["avg_thickness_mm"].to_numpy(float)
        mn[int(y)] = g["min_thickness_mm"].to_numpy(float)
    return align_series(pos, avg, mn)


def test_a_loss_of_part_of_the_line_is_named_with_its_stretch():
    # 2024 measured 300-600 m only: the held-out loss 2023->2024 is of that stretch. With
    # 2022 cut instead, both losses it enters are named, for the calibration. The
    # campaigns' offsets alone (up to 3 m apart) name none.
    df, _ = make_example_survey(seed=2)
    whole = _series_of(df)
    assert loss_coverage_notes(whole, yearly_loss_mm(whole)) == []
    late = _series_of(df[(df["year"] < 2024) | (df["position_m"] >= 300.0)])
    (note,) = loss_coverage_notes(late, yearly_loss_mm(late))
    assert note.startswith("the 2023→2024 loss is measured on 30") and "held-out" in note
    middle = _series_of(df[(df["year"] != 2022) | (df["position_m"] < 250.0)])
    notes = loss_coverage_notes(middle, yearly_loss_mm(middle))
    assert [n.split(" loss")[0] for n in notes] == ["the 2021→2022", "the 2022→2023"]
    for n in notes:
        end_m = float(n.split(" m only")[0].split(" to ")[-1])
        assert "calibration" in n and 248.0 < end_m < 253.0  # 2022 moved by +0.8 m
