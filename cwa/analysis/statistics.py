"""Yearly statistics and wear trends of a thickness series.

Per campaign and kind (average, minimum): the box-plot statistics the seed shows in
its Fig. 2 (quartiles by linear interpolation as :func:`numpy.percentile`, whiskers at
the last data within 1.5 IQR of the box, outliers beyond). Trends (positive = thickness
lost), each with a 95 % interval (thickness-analysis-wang §2; REFERENCE.md §1: about
0.09 mm/year for the mean, 0.27 mm/year for the lowest value):

* mean loss rate: the loss rate of the yearly mean over the bins measured in every
  campaign (so that a dropout in one year cannot move the mean);
* lowest-value loss rate: the loss rate of the yearly minimum over the stretch every
  campaign measured (each campaign's own bins there).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from cwa.analysis.alignment import AlignedSeries, one_stretch
from cwa.analysis.irregularities import ROUNDING_NOISE_MM
from cwa.analysis.trends import RateFit, loss_rate

WHISKER_IQR = 1.5


@dataclass(frozen=True)
class BoxStatistics:
    """Box-plot statistics of one campaign and kind; every value in [mm]."""

    year: int
    kind: str
    n_bins: int
    n_missing: int
    mean_mm: float
    std_mm: float
    min_mm: float
    q1_mm: float
    median_mm: float
    q3_mm: float
    max_mm: float
    whisker_low_mm: float
    whisker_high_mm: float
    n_outliers: int
    outlier_positions_m: tuple[float, ...]

    def to_dict(self) -> dict:
        d = asdict(self)
        d["outlier_positions_m"] = list(self.outlier_positions_m)
        return d


def box_statistics(
    values_mm: np.ndarray, position_m: np.ndarray, year: int, kind: str
) -> BoxStatistics:
    """Box-plot statistics of one thickness profile.

    Parameters
    ----------
    values_mm : ndarray
        Thickness per bin [mm], NaN for gaps (ignored).
    position_m : ndarray
        Bin centres [m], for the outlier positions.
    year : int
    kind : {"avg", "min"}

    Returns
    -------
    BoxStatistics
        ``std_mm`` is the sample standard deviation (ddof = 1).
    """
    ok = np.isfinite(values_mm)
    v = values_mm[ok]
    if v.size == 0:
        nan = float("nan")
        return BoxStatistics(year, kind, 0, int(values_mm.size), *([nan] * 10), 0, ())
    q1, med, q3 = np.percentile(v, [25.0, 50.0, 75.0])
    iqr = q3 - q1
    lo_fence, hi_fence = q1 - WHISKER_IQR * iqr, q3 + WHISKER_IQR * iqr
    inside = v[(v >= lo_fence) & (v <= hi_fence)]
    out_mask = ok & ((values_mm < lo_fence) | (values_mm > hi_fence))
    return BoxStatistics(
        year=int(year),
        kind=kind,
        n_bins=int(v.size),
        n_missing=int((~ok).sum()),
        mean_mm=float(v.mean()),
        std_mm=float(v.std(ddof=1)) if v.size > 1 else 0.0,
        min_mm=float(v.min()),
        q1_mm=float(q1),
        median_mm=float(med),
        q3_mm=float(q3),
        max_mm=float(v.max()),
        whisker_low_mm=float(inside.min()),
        whisker_high_mm=float(inside.max()),
        n_outliers=int(out_mask.sum()),
        outlier_positions_m=tuple(float(p) for p in position_m[out_mask]),
    )


@dataclass(frozen=True)
class Trend:
    """Wear trends of one kind of thickness; rates in [mm/year], positive = lost.

    ``mean_mm`` and ``lowest_mm`` are the values fitted, one per campaign [mm] (NaN
    where a campaign has none): the mean over the common bins and the lowest value.
    ``lowest_stretch_m`` is the stretch [m] the lowest values are taken on where some
    campaign measured only part of the line (the stretch every campaign measured); None
    where they are each campaign's over all its bins (each measured the whole line, or
    the campaigns share no stretch).
    """

    kind: str
    mean_loss: RateFit
    lowest_value_loss: RateFit
    n_common_bins: int
    mean_mm: tuple[float, ...] = ()
    lowest_mm: tuple[float, ...] = ()
    lowest_stretch_m: tuple[float, float] | None = None

    def to_dict(self) -> dict:
        def ci(fit: RateFit):
            if not fit.ci_defined:
                return None
            return [round(fit.ci95_low, 6), round(fit.ci95_high, 6)]

        def rate(fit: RateFit):
            return None if not np.isfinite(fit.rate_mm_per_year) else fit.rate_mm_per_year

        return {
            "mean_loss_rate_mm_per_year": rate(self.mean_loss),
            "mean_loss_rate_ci95": ci(self.mean_loss),
            "lowest_value_loss_rate_mm_per_year": rate(self.lowest_value_loss),
            "lowest_value_loss_rate_ci95": ci(self.lowest_value_loss),
            "n_common_bins": self.n_common_bins,
            "lowest_value_stretch_m": (
                None if self.lowest_stretch_m is None else list(self.lowest_stretch_m)
            ),
            "note": self.mean_loss.note,
        }


def _reported(series: AlignedSeries, year: int, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """A campaign's own bins (positions on the reference coordinates), else the grid."""
    if year in series.reported:
        pos, avg, mn = series.reported[year]
        return pos, (avg if kind == "avg" else mn)
    i = int(np.flatnonzero(series.years == year)[0])
    return series.position_m, series.thickness(kind)[i]


def yearly_statistics(series: AlignedSeries, kinds=("avg", "min")) -> list[BoxStatistics]:
    """Box statistics per campaign and kind, on each campaign's own bins.

    Resampling onto the common grid averages neighbouring bins when the offset is a
    fraction of a bin, which would make a narrow thin spot look thicker; a campaign's
    statistics need no common grid, so they use the bins as measured.
    """
    out = []
    for kind in kinds:
        for year in series.years:
            pos, values = _reported(series, int(year), kind)
            if np.isfinite(values).any():
                out.append(box_statistics(values, pos, int(year), kind))
    return out


def _shared_stretch_m(reported, series: AlignedSeries) -> tuple[tuple[float, float], bool]:
    """The stretch [m] every campaign with values measured: from the latest of their
    first bins to the earliest of their last (bin edges), the whole line where they
    share none; and whether some campaign measured more than it
    (:func:`cwa.analysis.alignment.one_stretch`)."""
    spans = [(p[ok].min(), p[ok].max()) for p, v in reported if (ok := np.isfinite(v)).any()]
    half = 0.5 * series.sampling_interval_m
    if spans:
        lo, hi = max(a for a, _ in spans) - half, min(b for _, b in spans) + half
        if lo <= hi:
            return (float(lo), float(hi)), not one_stretch(spans, series)
    return (-np.inf, np.inf), False


def trend(series: AlignedSeries, kind: str) -> Trend:
    """Mean and lowest-value loss rates of one kind with 95 % intervals.

    With one campaign both rates are NaN (``note`` says why); with two the rates
    exist but their intervals do not.
    """
    values = series.thickness(kind)
    has_year = np.isfinite(values).any(axis=1)
    # Bins measured in every campaign that measured this kind at all (a campaign
    # without the kind does not empty the common set).
    common = np.isfinite(values[has_year]).all(axis=0) & has_year.any()
    means = np.full(series.years.size, np.nan)
    if common.any():
        means[has_year] = values[has_year][:, common].mean(axis=1)
    # The lowest value from each campaign's own bins (see yearly_statistics), on the
    # stretch every campaign with the kind measured: a campaign of part of the line has
    # its own lowest value, not the line's (with the 8.3 mm spot left out of the latest,
    # the lowest value of the example survey "fell" by -0.09 mm/year).
    reported = [_reported(series, int(y), kind) for y in series.years]
    (lo, hi), partial = _shared_stretch_m(reported, series)
    lows = np.full(len(reported), np.nan)
    for k, (pos, values) in enumerate(reported):
        there = values[(pos >= lo) & (pos <= hi)]
        if np.isfinite(there).any():
            lows[k] = np.nanmin(there)
    return Trend(
        kind=kind,
        mean_loss=loss_rate(series.epoch_years, means),
        # A lowest value is one rounded reading: its error is at least the rounding's.
        lowest_value_loss=loss_rate(series.epoch_years, lows, noise_floor_mm=ROUNDING_NOISE_MM),
        n_common_bins=int(common.sum()),
        mean_mm=tuple(float(m) for m in means),
        lowest_mm=tuple(float(v) for v in lows),
        lowest_stretch_m=(lo, hi) if partial else None,
    )
