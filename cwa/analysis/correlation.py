"""Offsets between two thickness profiles by cross-correlating their texture.

A campaign's offset against the reference is the lag at which their local texture
(each profile less its running median, so that the slow wear trend, which differs from
year to year, does not count) correlates best, refined below a bin by a parabola
through the peak. :mod:`cwa.analysis.alignment` decides which lags to search and what
to make of the curve; this module holds the curve itself.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import median_filter

#: Running-median window [m] removed before correlating: keeps the local texture,
#: drops the slow wear trend that differs from year to year.
DETREND_WINDOW_M = 15.0


def detrended(values: np.ndarray, sampling_interval_m: float) -> np.ndarray:
    """Mean-free local texture: the profile minus its running median, gaps as 0."""
    filled = values.copy()
    ok = np.isfinite(filled)
    if not ok.any():
        return np.zeros_like(values)
    filled[~ok] = np.interp(np.flatnonzero(~ok), np.flatnonzero(ok), filled[ok])
    size = max(3, int(round(DETREND_WINDOW_M / sampling_interval_m)) | 1)
    out = filled - median_filter(filled, size=size, mode="nearest")
    out[~ok] = 0.0
    return out


def _reference_energy(ref: np.ndarray, other_mm: np.ndarray, reach_bins: int) -> float:
    """Sum of squares of the detrended reference over the stretch ``other_mm`` measured
    (its first to its last bin with a value, gaps inside included), widened by
    ``reach_bins`` either side and cut to the grid.

    A campaign that measured part of the line is compared with the reference's texture
    where it can lie, not with all of it: normalised by the whole reference, a campaign
    of the quieter half of the example survey that lies right correlated 0.27 (0.81 for
    the other half). Widened by the lags searched, the stretch holds every lag's overlap,
    so no lag correlates above 1, and a campaign that spans the grid but for the ends its
    offset leaves bare is normalised by the whole reference as before. One constant per
    campaign, so the lag of the peak does not change.
    """
    measured = np.flatnonzero(np.isfinite(other_mm))
    if measured.size == 0:
        return 0.0
    lo = max(int(measured[0]) - reach_bins, 0)
    part = ref[lo : int(measured[-1]) + reach_bins + 1]
    return float(np.sum(part * part))


def correlation_at_zero_lag(
    reference_mm: np.ndarray, other_mm: np.ndarray, sampling_interval_m: float
) -> float:
    """Normalised correlation of two detrended profiles on one grid, as they lie, over
    the stretch ``other_mm`` measured.

    Gaps are 0 after detrending, so they add nothing to either sum.
    """
    a = detrended(reference_mm, sampling_interval_m)
    b = detrended(other_mm, sampling_interval_m)
    norm = np.sqrt(_reference_energy(a, other_mm, 0) * np.sum(b * b))
    return float(np.sum(a * b) / norm) if norm > 0 else float("nan")


def estimate_shift(
    reference_mm: np.ndarray,
    other_mm: np.ndarray,
    sampling_interval_m: float,
    max_shift_m: float,
) -> tuple[float, float]:
    """Offset of one profile against a reference on the same uniform grid.

    Parameters
    ----------
    reference_mm, other_mm : ndarray
        Thickness profiles on the same grid (NaN for gaps) [mm].
    sampling_interval_m : float
        Grid spacing [m].
    max_shift_m : float
        Largest offset searched [m].

    Returns
    -------
    shift_m : float
        Distance [m] to add to ``other``'s positions so that it lines up with the
        reference: ``other(x) ≈ reference(x + shift_m)``.
    peak_correlation : float
        Normalised correlation at the peak (1 = identical texture).
    """
    lags, corr = correlation_by_lag(reference_mm, other_mm, sampling_interval_m, max_shift_m)
    return peak_shift(lags, corr, sampling_interval_m)


def peak_shift(
    lags: np.ndarray, corr: np.ndarray | None, sampling_interval_m: float
) -> tuple[float, float]:
    """The offset [m] and correlation of the peak of a correlation-by-lag curve, refined
    below a bin by a parabola through it; (0, 0) where there is no texture."""
    if corr is None:
        return 0.0, 0.0
    k = int(np.argmax(corr))
    frac = 0.0
    if 0 < k < corr.size - 1:
        c0, c1, c2 = corr[k - 1], corr[k], corr[k + 1]
        denom = c0 - 2.0 * c1 + c2
        if denom < 0.0:
            frac = 0.5 * (c0 - c2) / denom
    # A feature at reference position x appears in `other` at x - L: adding L aligns.
    return float((lags[k] + frac) * sampling_interval_m), float(corr[k])


def _sums_by_lag(a: np.ndarray, b: np.ndarray, lags: np.ndarray) -> np.ndarray:
    """sum_i a[i + L] * b[i] over the overlap, for every lag L of ``lags`` [bins] (FFT
    cross-correlation, padded so that no lag wraps round)."""
    size = 1 << int(np.ceil(np.log2(2 * a.size)))
    full = np.fft.irfft(np.fft.rfft(a, size) * np.conj(np.fft.rfft(b, size)), size)
    return full[lags % size]


def correlation_by_lag(
    reference_mm: np.ndarray, other_mm: np.ndarray, sampling_interval_m: float, max_shift_m: float
) -> tuple[np.ndarray, np.ndarray | None]:
    """Lags [bins] within ``max_shift_m`` (and a quarter of the grid) and the normalised
    correlation of the detrended profiles at each (None if either has no texture), the
    reference's texture counted over the stretch ``other_mm`` measured and the lags
    searched either side of it."""
    ref = detrended(reference_mm, sampling_interval_m)
    oth = detrended(other_mm, sampling_interval_m)
    n = ref.size
    max_lag = n // 4
    if np.isfinite(max_shift_m):
        max_lag = min(int(np.ceil(max_shift_m / sampling_interval_m)), max_lag)
    lags = np.arange(-max_lag, max_lag + 1)
    norm = np.sqrt(_reference_energy(ref, other_mm, max_lag) * np.sum(oth * oth))
    if norm <= 0.0:
        return lags, None
    return lags, _sums_by_lag(ref, oth, lags) / norm


def overlap_correlation_by_lag(
    reference_mm: np.ndarray,
    other_mm: np.ndarray,
    sampling_interval_m: float,
    min_overlap_m: float,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Every lag [bins] of the grid and the correlation of the detrended profiles there,
    normalised over that lag's overlap of their measured bins alone; -1 at lags whose
    overlap is shorter than ``min_overlap_m`` [m] (None if either has no texture).

    :func:`correlation_by_lag` normalises every lag by one constant, so that of two
    near-equal matches the smaller offset, as GPS errors are, wins. This one weighs lags
    of any overlap alike: it is for a campaign whose positions count from another
    origin, hundreds of metres off, which overlaps the reference in part.
    """
    ref = detrended(reference_mm, sampling_interval_m)
    oth = detrended(other_mm, sampling_interval_m)
    has_ref = np.isfinite(reference_mm).astype(float)
    has_oth = np.isfinite(other_mm).astype(float)
    n = ref.size
    lags = np.arange(-(n - 1), n)
    if not (np.any(ref) and np.any(oth)):
        return lags, None
    products = _sums_by_lag(ref, oth, lags)
    ref_energy = _sums_by_lag(ref * ref, has_oth, lags)
    oth_energy = _sums_by_lag(has_ref, oth * oth, lags)
    overlap_m = _sums_by_lag(has_ref, has_oth, lags) * sampling_interval_m
    # FFT round-off leaves tiny energies where a window holds none
    ok = (overlap_m >= min_overlap_m - 0.5 * sampling_interval_m) & (ref_energy > 1e-12)
    ok &= oth_energy > 1e-12
    corr = np.full(lags.size, -1.0)
    corr[ok] = products[ok] / np.sqrt(ref_energy[ok] * oth_energy[ok])
    return lags, corr


def runner_up(
    lags: np.ndarray, corr: np.ndarray | None, sampling_interval_m: float, exclusion_m: float
) -> tuple[float, float, float] | None:
    """The best correlation of a correlation-by-lag curve, and the best offset farther
    than ``exclusion_m`` [m] from it (in the convention of ``shift_m`` of
    :class:`cwa.analysis.alignment.AlignedSeries`) with its correlation; None where there
    is no texture or no such offset inside the search."""
    if corr is None:
        return None
    lag_m = lags * sampling_interval_m
    k = int(np.argmax(corr))
    away = np.abs(lag_m - lag_m[k]) > exclusion_m
    if not away.any():
        return None
    j = int(np.argmax(np.where(away, corr, -np.inf)))
    return float(corr[k]), float(lag_m[j]), float(corr[j])
