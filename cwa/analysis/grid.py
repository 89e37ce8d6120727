"""The bins of a campaign onto a common grid.

Campaigns of different years report their 0.5 m bins at different places (GPS,
REFERENCE.md §1). Before any two are differenced, each is resampled onto the reference
campaign's grid by bin overlap, which keeps decisions conservative: a new bin's
average is the overlap-weighted mean of the old bins it covers, and its minimum the
lowest minimum of the old bins it overlaps, so a thin spot is never diluted.
"""

from __future__ import annotations

import numpy as np

from cwa.errors import InputError

#: An old bin must cover at least this share of a new bin to give it a minimum
#: (slivers from floating-point edges do not count).
MIN_OVERLAP_FRACTION = 0.05


def sampling_interval(positions_by_year: list[np.ndarray]) -> float:
    """Bin length [m]: the median spacing of consecutive reported positions."""
    diffs = [np.diff(np.sort(p)) for p in positions_by_year if p.size > 1]
    steps = np.concatenate(diffs) if diffs else np.empty(0)
    steps = steps[steps > 1e-9]
    if steps.size == 0:
        raise InputError("a campaign needs at least two bins to tell the bin length")
    return float(np.round(np.median(steps), 6))


def resample_to_grid(
    position_m: np.ndarray,
    avg_mm: np.ndarray,
    min_mm: np.ndarray,
    grid_m: np.ndarray,
    sampling_interval_m: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Resample bins of length ``sampling_interval_m`` onto ``grid_m`` by overlap.

    Parameters
    ----------
    position_m : ndarray
        Sorted centres of the original bins [m] (already shifted).
    avg_mm, min_mm : ndarray
        Average and minimum thickness of the original bins [mm], NaN for gaps.
    grid_m : ndarray
        Uniformly spaced centres of the new bins [m].
    sampling_interval_m : float
        Length of both the original and the new bins [m].

    Returns
    -------
    avg_mm, min_mm : ndarray
        On ``grid_m``. The average is the overlap-weighted mean of the original bins
        that have a value, NaN when they cover less than half the new bin; the
        minimum is the lowest minimum of the original bins that overlap it.
    """
    dx = sampling_interval_m
    n = grid_m.size
    w_sum = np.zeros(n)
    a_sum = np.zeros(n)
    m_low = np.full(n, np.inf)
    # Each new bin overlaps at most three original bins of the same length (plus
    # irregular spacing); scan neighbours around the insertion point.
    base = np.searchsorted(position_m, grid_m)
    for off in range(-2, 3):
        j = base + off
        valid = (j >= 0) & (j < position_m.size)
        jj = np.clip(j, 0, position_m.size - 1)
        overlap = np.clip(dx - np.abs(position_m[jj] - grid_m), 0.0, None) / dx
        overlap = np.where(valid, overlap, 0.0)
        a = avg_mm[jj]
        m = min_mm[jj]
        has_a = (overlap > 0) & np.isfinite(a)
        w_sum += np.where(has_a, overlap, 0.0)
        a_sum += np.where(has_a, overlap * np.where(np.isfinite(a), a, 0.0), 0.0)
        has_m = (overlap > MIN_OVERLAP_FRACTION) & np.isfinite(m)
        m_low = np.where(has_m, np.minimum(m_low, np.where(np.isfinite(m), m, np.inf)), m_low)
    avg_out = np.where(w_sum >= 0.5, a_sum / np.maximum(w_sum, 1e-12), np.nan)
    min_out = np.where(np.isfinite(m_low), m_low, np.nan)
    return avg_out, min_out
