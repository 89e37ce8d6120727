"""The error of resampling a campaign onto the survey's grid, estimated from its own bins.

The alignment (:func:`cwa.analysis.grid.resample_to_grid`) puts each campaign on
the reference campaign's grid by bin overlap: a grid bin that sits a fraction f of a
bin after one of the campaign's bins gets (1 − f)·B_j + f·B_{j+1}. What the grid bin
should hold is the wire's average over that bin. For a profile band-limited below the
bins' Nyquist wavenumber that average is the band-limited interpolation of the
campaign's bins at the grid bin's centre, so the resampling error of the campaign is,
bin by bin,

    E = (overlap average) − (band-limited interpolation of the campaign's bins).

Its transfer function at θ = k·dx is (1 − f)·e^(−iθf) + f·e^(iθ(1 − f)) − 1: the
second-order term −f(1 − f)θ²/2 is the curvature c(f)·δ²t of a smooth profile, but
near the Nyquist wavenumber the error is up to twice that, and the narrow worn spots
and arc pits of heavy wear carry most of their variance there. On the hidden-effect
trial surveys (:mod:`cwa.trials`) placed at their true offsets, the curvature term
alone left the whole survey's error at up to 1.95× the floor (the arc pits; 1.32 with a
campaign half a bin off the grid, whose pair was at 1.72); with this estimate the
ratios are 0.83–1.06 on 20 of 21 surveys (docs/noise-floor.md).

The interpolation is a Fourier shift of the campaign's bins (gaps bridged by straight
lines, the record reflected through its end values). The same operator carries the
campaign's white bin error into the estimate, :func:`white_gain` times its variance;
part 1 of the floor counts that error already, so part 2 takes its rounding share off
(:mod:`cwa.compare.noise_floor`).
"""

from __future__ import annotations

import numpy as np

from cwa.analysis.alignment import AlignedSeries

#: Bins of reflected record added at each end before the Fourier shift, so that the
#: shift does not wrap one end of the record onto the other.
_MIRROR_BINS = 64


def _fourier_shift(values: np.ndarray, fraction: float) -> np.ndarray:
    """Band-limited values at ``fraction`` of a bin after each sample [same unit]."""
    pad = min(_MIRROR_BINS, values.size - 1)
    # point reflection about each end value keeps the record and its slope continuous
    # there; a plain mirror would leave a kink whose ringing reaches far inside
    head = 2.0 * values[0] - values[pad:0:-1]
    tail = 2.0 * values[-1] - values[-2 : -pad - 2 : -1]
    extended = np.concatenate([head, values, tail])
    theta = 2.0 * np.pi * np.fft.fftfreq(extended.size)
    shifted = np.fft.ifft(np.fft.fft(extended) * np.exp(1j * theta * fraction)).real
    return shifted[pad : pad + values.size]


def white_gain(fraction: float) -> float:
    """Variance gain of the resampling-error estimate on white bin error [-].

    ``fraction`` is where the grid bin sits between two of the campaign's bins [bins];
    0 at the same phase.
    """
    n = 4097  # odd: no Nyquist bin, whose shift a real signal cannot hold
    impulse = np.zeros(n)
    impulse[n // 2] = 1.0
    overlap = np.zeros(n)
    overlap[n // 2] = 1.0 - fraction
    overlap[n // 2 - 1] = fraction
    return float(np.sum((overlap - _fourier_shift(impulse, fraction)) ** 2))


def resampling_error_mm(series: AlignedSeries, year: int) -> tuple[np.ndarray, float]:
    """Estimated resampling error of one campaign's average thickness on the grid.

    Returns
    -------
    error_mm : ndarray, shape (n_bins,)
        Overlap average minus band-limited interpolation [mm]; NaN where the campaign
        does not cover the grid bin or one of the two bins it averages is a gap.
    fraction : float
        Where the grid bins sit between the campaign's bins [bins], in [0, 1).
    """
    k = [int(y) for y in series.years].index(int(year))
    positions, average, _ = series.reported[int(year)]
    dx = series.sampling_interval_m
    grid = series.position_m
    out = np.full(grid.shape, np.nan)
    measured = np.isfinite(average)
    if measured.sum() < 4:
        return out, 0.0
    start = float(positions[0])
    n = int(round((float(positions[-1]) - start) / dx)) + 1
    lattice = start + dx * np.arange(n)
    values = np.interp(lattice, positions[measured], average[measured])
    on_lattice = np.zeros(n, dtype=bool)
    index = np.round((positions[measured] - start) / dx).astype(int)
    on_lattice[index[(index >= 0) & (index < n)]] = True
    r = (grid - start) / dx
    below = np.floor(r + 1e-9).astype(int)
    fraction = float(np.median(r - below)) % 1.0
    shifted = _fourier_shift(values, fraction)
    inside = (below >= 0) & (below + 1 < n)
    j = below[inside]
    usable = on_lattice[j] & on_lattice[j + 1]
    estimate = series.avg_thickness_mm[k][inside] - shifted[j]
    out[np.flatnonzero(inside)[usable]] = estimate[usable]
    return out, fraction
