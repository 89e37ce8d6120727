"""The wire a comparison simulates on: bin averages and minima back into a profile."""

import numpy as np
import pytest

from cwa.analysis.alignment import AlignedSeries
from cwa.compare.wire_profile import (
    PIT_MIN_DEPTH_MM,
    average_profile,
    campaign_profile,
    pit_profile,
    pit_threshold_mm,
)
from cwa.errors import InputError

BIN_M = 0.5
FINE_M = 0.025  # 20 points a bin, the reconstruction's own resolution


def _binned(fine_x, fine_loss, n_bins):
    """Bin centres, averages and maxima of a fine loss profile on 0.5 m bins."""
    per_bin = int(round(BIN_M / FINE_M))
    loss = fine_loss[: n_bins * per_bin].reshape(n_bins, per_bin)
    centres = BIN_M * (np.arange(n_bins) + 0.5)
    return centres, loss.mean(axis=1), loss.max(axis=1)


def _on_bins(x, y, n_bins):
    """Mean of profile points per bin (pit bins have 20 equally spaced points)."""
    index = np.floor(x / BIN_M).astype(int)
    return np.array([y[index == j].mean() for j in range(n_bins)])


def _box_wire(start_m, end_m, depth_mm, n_bins=20, background_mm=0.2):
    fine_x = FINE_M * (np.arange(n_bins * int(BIN_M / FINE_M)) + 0.5)
    loss = np.where((fine_x >= start_m) & (fine_x < end_m), depth_mm, background_mm)
    return fine_x, loss


def test_every_bin_keeps_its_measured_average():
    # The offsets are the measured average loss: the profile may move material
    # inside a bin but must not change any bin's mean.
    fine_x, loss = _box_wire(4.15, 5.8, 2.0)
    centres, avg, high = _binned(fine_x, loss, 20)
    x, y = pit_profile(centres, avg, high, BIN_M)
    np.testing.assert_allclose(_on_bins(x, y, 20), avg, atol=1e-12)


def test_a_box_pit_gets_its_edges_back_to_a_twentieth_of_a_bin():
    # A 1.65 m pit starting 0.15 m into a bin and ending 0.3 m into another: straight
    # lines between bin averages start its slope half a bin early; the profile puts
    # each edge where the bin's average and minimum say it is.
    start, end, depth = 4.15, 5.8, 2.0
    fine_x, loss = _box_wire(start, end, depth)
    centres, avg, high = _binned(fine_x, loss, 20)
    x, y = pit_profile(centres, avg, high, BIN_M)
    deep = x[y > 0.5 * (depth + 0.2)]
    # the points sit at sub-bin centres, so an edge is known to one point (1/20 bin)
    assert deep.min() == pytest.approx(start, abs=BIN_M / 20)
    assert deep.max() == pytest.approx(end, abs=BIN_M / 20)
    # the linear join of the averages has risen by a fifth of the depth half a bin
    # before the pit starts; the profile is still on the background there
    assert np.interp(start - 0.25, centres, avg) > 0.2 + 0.2 * (depth - 0.2)
    assert np.interp(start - 0.25, x, y) == pytest.approx(0.2, abs=1e-9)


def test_a_narrow_pit_between_shallow_neighbours_is_centred_and_as_deep_as_measured():
    fine_x, loss = _box_wire(5.2, 5.3, 3.0)  # 0.1 m deep pit inside the bin 5.0–5.5 m
    centres, avg, high = _binned(fine_x, loss, 20)
    x, y = pit_profile(centres, avg, high, BIN_M)
    in_bin = (x > 5.0) & (x < 5.5)
    assert y[in_bin].max() == pytest.approx(3.0, abs=1e-9)
    deep = x[in_bin][y[in_bin] > 1.0]
    assert deep.size == 4  # 0.1 m of 2.5 cm points
    assert deep.mean() == pytest.approx(5.25, abs=1e-9)


def test_a_smooth_rounded_wire_is_left_as_bin_averages():
    # Wear that varies from bin to bin, rounded to the survey's 0.1 mm with a minimum
    # one or two steps below the average: nothing here is a pit.
    rng = np.random.default_rng(3)
    centres = BIN_M * (np.arange(200) + 0.5)
    avg = np.round(0.8 + 0.3 * np.sin(centres / 9.0) + rng.normal(0, 0.03, 200), 1)
    high = avg + 0.1 * rng.integers(0, 3, 200)
    x, y = pit_profile(centres, avg, high, BIN_M)
    np.testing.assert_array_equal(x, centres)
    np.testing.assert_array_equal(y, avg)


def test_the_pit_threshold_follows_the_campaign_spread_above_its_floor():
    assert pit_threshold_mm(np.zeros(100)) == PIT_MIN_DEPTH_MM
    rng = np.random.default_rng(1)
    noisy = rng.normal(0.5, 0.2, 5000)
    # median + 5 robust SD of a 0.2 mm spread
    assert pit_threshold_mm(noisy) == pytest.approx(0.5 + 5 * 0.2, rel=0.05)


def test_bad_profiles_are_refused():
    with pytest.raises(InputError, match="increase"):
        pit_profile([1.0, 0.5], [0.1, 0.1], [0.1, 0.1], BIN_M)
    with pytest.raises(InputError, match="finite"):
        pit_profile([0.5, 1.0], [0.1, np.nan], [0.1, 0.1], BIN_M)


def _shifted_series():
    """Two campaigns on a 0.5 m grid; the second was reported 0.2 m off and moved back."""
    x = BIN_M * (np.arange(20) + 0.5)
    avg = np.full((2, 20), 11.8)
    avg[1, 8] = 10.6  # a pit the second campaign measured in one of its own bins
    low = avg - 0.05
    low[1, 8] = 9.6
    own = x + 0.2  # its bins, moved onto the reference positions by the alignment
    return AlignedSeries(
        section="S",
        wire="W",
        position_m=x,
        years=np.array([2020, 2021]),
        epoch_years=np.array([2020.0, 2021.0]),
        avg_thickness_mm=avg,  # (a real series would hold the resampled values here)
        min_thickness_mm=low,
        shift_m={2020: 0.0, 2021: 0.2},
        correlation={2020: 1.0, 2021: 1.0},
        reference_year=2020,
        sampling_interval_m=BIN_M,
        reported={2020: (x, avg[0], low[0]), 2021: (own, avg[1], low[1])},
    )


def test_a_campaign_is_simulated_on_its_own_bins_with_its_pits():
    series = _shifted_series()
    x, loss = campaign_profile(series, 1, 12.0)
    # the pit bin (own centre 4.45 m) keeps its average and reaches the minimum's depth
    in_pit_bin = np.abs(x - 4.45) < BIN_M / 2
    assert loss[in_pit_bin].mean() == pytest.approx(12.0 - 10.6)
    assert loss[in_pit_bin].max() == pytest.approx(12.0 - 9.6)
    # elsewhere the own bin centres, not the reference grid
    assert np.any(np.isclose(x, 0.45)) and not np.any(np.isclose(x, 0.25))
    grid_x, grid_loss = average_profile(series, 1, 12.0)
    np.testing.assert_array_equal(grid_x, series.position_m)
    assert grid_loss.max() == pytest.approx(12.0 - 10.6)
