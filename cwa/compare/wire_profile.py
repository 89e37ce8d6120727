"""The wire a comparison simulates on: a campaign's measured bins as a height profile.

The simulator needs the underside of the wire at any point, the survey gives an
average and a minimum thickness per bin (0.5 m). Joining the bin averages by straight
lines (:func:`average_profile`) is right for wear that varies smoothly from bin to bin,
but it smears a narrow deep pit (arc pits at contact-loss spots, pits at heavy steady
arms) into a shallow wide dip whose edges start a bin early. Contact loss is a
threshold effect set by those edges, so on such a wire the model loses contact in the
wrong places. :func:`pit_profile` keeps the bin averages and uses the bin minimum to
put the pit back: in a bin whose minimum lies well below its average, a pit as deep as
the minimum fills the share of the bin that gives the measured average, on the side
of the deeper neighbour; the rest of the bin sits at the shallower neighbour's level.

Each campaign's own bins are used (reported positions moved by the alignment shift),
not the bins resampled onto the reference grid: resampling at a fractional offset
smooths a pit as well.
"""

from __future__ import annotations

import numpy as np

from cwa.analysis.alignment import AlignedSeries
from cwa.errors import InputError

#: A bin is reconstructed as a pit when its minimum lies this far below its average
#: [mm], beyond the campaign's usual spread: three steps of the survey's 0.1 mm
#: resolution (REFERENCE.md §5), so rounding alone never makes a pit.
PIT_MIN_DEPTH_MM = 0.3
#: Robust standard deviations of the campaign's (average − minimum) above its median
#: that a pit bin must also exceed, so a noisy survey does not turn into a staircase.
PIT_SPREAD_FACTOR = 5.0
#: Points per pit bin: the edge of a pit is placed to 1/20 of a bin (2.5 cm).
POINTS_PER_PIT_BIN = 20


def pit_threshold_mm(depth_mm: np.ndarray) -> float:
    """Excess of (max loss − average loss) [mm] above which a bin holds a pit.

    The larger of :data:`PIT_MIN_DEPTH_MM` and the median plus
    :data:`PIT_SPREAD_FACTOR` robust standard deviations (1.4826 · MAD) of the
    campaign's own excesses.
    """
    d = np.asarray(depth_mm, dtype=float)
    d = d[np.isfinite(d)]
    if d.size == 0:
        return PIT_MIN_DEPTH_MM
    median = float(np.median(d))
    spread = 1.4826 * float(np.median(np.abs(d - median)))
    return max(PIT_MIN_DEPTH_MM, median + PIT_SPREAD_FACTOR * spread)


def pit_profile(
    position_m, avg_loss_mm, max_loss_mm, bin_length_m: float, threshold_mm: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """A height profile that keeps every bin's average loss and puts pits back.

    Parameters
    ----------
    position_m : array_like, shape (n,)
        Increasing bin centres [m], NaN-free.
    avg_loss_mm, max_loss_mm : array_like, shape (n,)
        Average thickness loss of each bin and its largest loss (nominal − minimum
        thickness) [mm], finite.
    bin_length_m : float
        Bin length [m].
    threshold_mm : float, optional
        Excess of max over average loss that marks a pit; :func:`pit_threshold_mm` of
        the bins by default.

    Returns
    -------
    position_m, loss_mm : ndarray
        Points of the profile [m], [mm], to be joined by straight lines: the centre of
        each ordinary bin, and :data:`POINTS_PER_PIT_BIN` points across each pit bin,
        whose mean is the bin's average loss and whose largest is its largest loss.
    """
    x = np.asarray(position_m, dtype=float)
    avg = np.asarray(avg_loss_mm, dtype=float)
    high = np.maximum(np.asarray(max_loss_mm, dtype=float), avg)
    if not (x.shape == avg.shape == high.shape and x.ndim == 1):
        raise InputError("position_m, avg_loss_mm and max_loss_mm must be 1-D of one length")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(avg)) and np.all(np.isfinite(high))):
        raise InputError("pit_profile needs finite positions and losses (gaps removed)")
    if x.size > 1 and np.any(np.diff(x) <= 0):
        raise InputError("position_m must increase")
    if threshold_mm is None:
        threshold_mm = pit_threshold_mm(high - avg)
    left = np.r_[avg[:1], avg[:-1]]
    right = np.r_[avg[1:], avg[-1:]]
    u = (np.arange(POINTS_PER_PIT_BIN) + 0.5) / POINTS_PER_PIT_BIN  # across the bin, 0 → 1
    xs, ys = [], []
    for j in range(x.size):
        if high[j] - avg[j] <= threshold_mm:
            xs.append(x[j : j + 1])
            ys.append(avg[j : j + 1])
            continue
        floor = min(left[j], right[j], avg[j])
        share = float(np.clip((avg[j] - floor) / (high[j] - floor), 0.0, 1.0))
        if right[j] > left[j] + threshold_mm:
            pit = u >= 1.0 - share  # the pit runs on into the deeper bin after it
        elif left[j] > right[j] + threshold_mm:
            pit = u <= share
        else:
            pit = np.abs(u - 0.5) <= share / 2.0
        y = np.where(pit, high[j], floor)
        if not pit.all():
            # the share is rounded to whole points: the floor absorbs the rest, so the
            # points keep the bin average and the pit the measured depth
            y[~pit] += (avg[j] - y.mean()) * pit.size / (~pit).sum()
        xs.append(x[j] + (u - 0.5) * bin_length_m)
        ys.append(y)
    return np.concatenate(xs), np.concatenate(ys)


def average_profile(series: AlignedSeries, k: int, nominal_mm: float):
    """Campaign ``k``'s average loss on the common grid [m], [mm] (NaN for gaps)."""
    return series.position_m, nominal_mm - series.avg_thickness_mm[k]


def campaign_profile(series: AlignedSeries, k: int, nominal_mm: float):
    """Campaign ``k`` as a wire profile in survey coordinates [m], [mm] (:func:`pit_profile`).

    Built from the campaign's own bins; a campaign without them (a series built by
    hand) falls back to :func:`average_profile`. Gaps are left out (the wear offset
    bridges them).
    """
    year = int(series.years[k])
    if year not in series.reported:
        return average_profile(series, k, nominal_mm)
    position, avg, low = (np.asarray(a, dtype=float) for a in series.reported[year])
    ok = np.isfinite(position) & np.isfinite(avg) & np.isfinite(low)
    order = np.argsort(position[ok], kind="stable")
    x = position[ok][order]
    if x.size < 2:
        return average_profile(series, k, nominal_mm)
    return pit_profile(
        x,
        nominal_mm - avg[ok][order],
        nominal_mm - low[ok][order],
        series.sampling_interval_m,
    )


#: The ways a campaign becomes the simulated wire, by the name a comparison is given.
WIRE_PROFILES = {"pits": campaign_profile, "average": average_profile}
