"""The resampling-error estimate of part 2 of the noise floor (cwa.compare.resampling_error)."""

from __future__ import annotations

import numpy as np
import pytest

from cwa.analysis.alignment import align_series
from cwa.compare.resampling_error import resampling_error_mm, white_gain

DX = 0.5


def binned_pair(profile, offset_m, length_m=300.0):
    """A flat reference campaign and one of ``profile`` binned ``offset_m`` off its grid.

    Returns the aligned series and the profile's true bin averages on its grid [mm].
    Also used by tests/test_compare_scores.py.
    """
    fine = 0.005
    xf = np.arange(0.0, length_m, fine) + fine / 2

    def bins(offset):
        edges = np.arange(offset, length_m - DX, DX)
        index = np.floor((xf - offset) / DX).astype(int)
        ok = (index >= 0) & (index < edges.size)
        counts = np.bincount(index[ok], None, edges.size)
        return edges + DX / 2, np.bincount(index[ok], profile(xf)[ok], edges.size) / counts

    grid, on_grid = bins(0.0)
    moved, measured = bins(offset_m)
    flat = np.full(grid.size, 12.0)
    series = align_series(
        {2020: grid, 2021: moved},
        {2020: flat, 2021: measured},
        {2020: flat, 2021: measured},
        max_shift_m=0.0,
        sampling_interval_m=DX,
    )
    index = np.searchsorted(grid, series.position_m - 1e-9)
    on = (index < grid.size) & np.isclose(grid[np.minimum(index, grid.size - 1)], series.position_m)
    truth = np.full(series.position_m.shape, np.nan)
    truth[on] = on_grid[index[on]]
    return series, truth


@pytest.mark.parametrize("wavelength_m", [1.2, 2.0, 5.0])
@pytest.mark.parametrize("offset_m", [0.1, 0.25, 0.4])
def test_the_estimate_is_the_resampling_error_of_a_profile_below_the_bins_nyquist(
    wavelength_m, offset_m
):
    # a sinusoid longer than two bins is band-limited below the bins' Nyquist
    # wavenumber: its band-limited interpolation is the true bin average, so the
    # estimate must be the actual error (overlap average minus true bin average), away
    # from the record's reflected ends. At 1.2 m (θ = 2.6 rad) the curvature term
    # f(1 − f)/2·δ²t gives 0.6 of it. Measured: RMS within 0.4 %, correlation ≥ 0.997;
    # what is left is the harness's own binning on a 5 mm grid (a bin of 99 or 101
    # samples where floating point puts an edge), 1 % of the error at most.
    series, truth = binned_pair(
        lambda x: 12.0 - 0.3 * np.sin(2 * np.pi * x / wavelength_m), offset_m
    )
    error, _ = resampling_error_mm(series, 2021)
    actual = series.avg_thickness_mm[1] - truth
    middle = (series.position_m > 40.0) & (series.position_m < 260.0)
    rms = np.sqrt(np.mean(actual[middle] ** 2))
    assert rms > 0.002  # there is an error to find
    assert np.sqrt(np.mean(error[middle] ** 2)) == pytest.approx(rms, rel=0.01)
    assert np.corrcoef(error[middle], actual[middle])[0, 1] > 0.99


def test_a_campaign_on_the_grid_has_no_resampling_error():
    series, _ = binned_pair(lambda x: 12.0 - 0.3 * np.sin(2 * np.pi * x / 3.7), 0.0)
    error, fraction = resampling_error_mm(series, 2021)
    assert fraction == pytest.approx(0.0, abs=1e-9) or fraction == pytest.approx(1.0)
    assert np.nanmax(np.abs(error)) < 1e-9
    assert white_gain(0.0) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("fraction", [0.1, 0.3, 0.5, 0.8])
def test_white_gain_is_the_integral_of_the_error_transfer_function(fraction):
    # the error operator's transfer (1 − f)·e^(−iθf) + f·e^(iθ(1 − f)) − 1 over the
    # band (Parseval): its mean square over θ is the variance gain on white error
    theta = np.linspace(-np.pi, np.pi, 200001)
    transfer = (
        (1 - fraction) * np.exp(-1j * theta * fraction)
        + fraction * np.exp(1j * theta * (1 - fraction))
        - 1.0
    )
    # (the kernel on 4097 bins loses the sinc tail beyond, ~1e-4 of the gain)
    assert white_gain(fraction) == pytest.approx(np.mean(np.abs(transfer) ** 2), rel=1e-3)
