"""Stretches of wire renewed between two campaigns, and campaigns that read thicker.

Without maintenance a contact wire only loses thickness, and the trends and the
tracking of irregularities assume so (thickness-analysis-wang §2 takes a section whose
wire "had never been replaced nor maintained"). A maintained line breaks that: a
stretch replaced after the last campaign shows up in the next one as new, thicker wire
without the old wear's texture. Left in, the old wire's readings make the new wire's
loss rate negative or absurd, and a new stretch is planned for replacement from the
trend of the wire it replaced.

A stretch is taken as renewed between two campaigns where the average thickness rose
by at least :data:`RISE_MM` (a running median over :data:`MEDIAN_WINDOW_M`, which keeps
the step's edges and ignores a single misplaced thin spot) over at least
:data:`MIN_LENGTH_M`; where most of a section reads thicker, the whole section is one
stretch. A campaign that reads thicker but keeps the texture of the one before
(correlation at least :data:`SAME_TEXTURE_CORRELATION`, amplitude at least
:data:`SAME_TEXTURE_AMPLITUDE` of it) is the same wire read with an offset (a
calibration of the measuring system): it is reported, and nothing is left out.

Where new wire covers :data:`WHOLE_SECTION_SHARE` of what its campaign measured, the
older campaigns measured another wire, and one of them as the alignment's reference
leaves the new campaigns nothing to match: :func:`realigned_on_new_wire` then aligns the
series again from the renewal on and names the campaigns left out.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from cwa.analysis.alignment import AlignedSeries, align_survey

#: Rise of the average thickness [mm] that counts as new wire: three steps of the
#: surveys' 0.1 mm resolution, and several years of the seed's 0.09 mm/year mean loss.
RISE_MM = 0.3
#: Running median [m] over which the rise is taken.
MEDIAN_WINDOW_M = 2.5
#: Shortest renewed stretch [m]: a spliced piece is longer, a misaligned spot shorter.
MIN_LENGTH_M = 5.0
#: A thicker reading with a texture correlating this well with the campaign before ...
SAME_TEXTURE_CORRELATION = 0.5
#: ... and at least this share of its amplitude (RMS) is the same wire, read with an offset.
SAME_TEXTURE_AMPLITUDE = 0.5
#: New wire over this share of the bins its campaign measured renews the whole section.
WHOLE_SECTION_SHARE = 0.8


@dataclass(frozen=True)
class Renewal:
    """A stretch whose average thickness rose between two campaigns.

    Attributes
    ----------
    start_m, end_m : float
        First and last bin centre of the stretch, in survey coordinates [m].
    year_before, year_after : int
        The last campaign before the rise (on each bin, the latest that measured it)
        and the first after it.
    rise_mm : float
        Median rise of the average thickness over the stretch [mm].
    after_mm : float
        Median average thickness of ``year_after`` over the stretch [mm].
    texture_correlation : float
        Correlation of the two campaigns' detrended average thickness over the stretch
        (NaN where either is flat).
    amplitude_ratio : float
        RMS of ``year_after``'s detrended thickness over that of ``year_before``'s.
    same_texture : bool
        True where the texture is kept: the same wire read thicker (a calibration
        offset), not new wire. Such stretches are not left out of the trends.
    """

    start_m: float
    end_m: float
    year_before: int
    year_after: int
    rise_mm: float
    after_mm: float
    texture_correlation: float
    amplitude_ratio: float
    same_texture: bool

    @property
    def length_m(self) -> float:
        return self.end_m - self.start_m

    def to_dict(self) -> dict:
        def num(x, digits=4):
            return None if not np.isfinite(x) else round(float(x), digits)

        return {
            "start_m": num(self.start_m, 3),
            "end_m": num(self.end_m, 3),
            "year_before": self.year_before,
            "year_after": self.year_after,
            "rise_mm": num(self.rise_mm),
            "after_mm": num(self.after_mm),
            "texture_correlation": num(self.texture_correlation),
            "amplitude_ratio": num(self.amplitude_ratio),
            "same_texture": self.same_texture,
        }

    def note(self) -> str:
        """One line for the warnings of ``cwa analyze`` and the report."""
        where = (
            f"{self.start_m:.1f}–{self.end_m:.1f} m reads {self.rise_mm:.2f} mm thicker in "
            f"{self.year_after} than in {self.year_before}"
        )
        if self.same_texture:
            return (
                f"thicker reading: {where} with the same texture (correlation "
                f"{self.texture_correlation:.2f}): the same wire read with an offset (a "
                "calibration of the measuring system?); loss rates over it are biased"
            )
        return (
            f"wire renewed: {where} (now {self.after_mm:.1f} mm), without the old wear's "
            f"texture: new wire; there the campaigns before {self.year_after}, which "
            "measured the wire replaced, are left out"
        )


def _detrended(values: np.ndarray) -> np.ndarray:
    """Values less their least-squares straight line over their finite bins."""
    ok = np.isfinite(values)
    out = np.full(values.shape, np.nan)
    if ok.sum() < 3:
        return out
    idx = np.flatnonzero(ok)
    line = np.polyval(np.polyfit(idx, values[ok], 1), idx)
    out[ok] = values[ok] - line
    return out


def _texture(before: np.ndarray, after: np.ndarray) -> tuple[float, float]:
    """Correlation and RMS ratio (after over before) of two stretches' detrended texture."""
    b, a = _detrended(before), _detrended(after)
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3:
        return float("nan"), float("nan")
    sb, sa = np.sqrt(np.mean(b[ok] ** 2)), np.sqrt(np.mean(a[ok] ** 2))
    ratio = sa / sb if sb > 0 else float("nan")
    if sb == 0 or sa == 0:
        return float("nan"), ratio
    return float(np.corrcoef(b[ok], a[ok])[0, 1]), float(ratio)


def _same_texture(corr: float, ratio: float) -> bool:
    return bool(
        np.isfinite(corr) and corr >= SAME_TEXTURE_CORRELATION and ratio >= SAME_TEXTURE_AMPLITUDE
    )


def _runs(flag: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) indices of the runs of True in a boolean array."""
    edges = np.diff(np.concatenate(([0], flag.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def find_renewals(position_m, years, avg_thickness_mm) -> list[Renewal]:
    """Stretches whose average thickness rose between consecutive campaigns.

    Parameters
    ----------
    position_m : array_like, shape (n_bins,)
        Common uniform grid of bin centres [m].
    years : array_like of int, shape (n_years,)
        Campaign years, increasing.
    avg_thickness_mm : array_like, shape (n_years, n_bins)
        Average thickness per bin [mm] on that grid, NaN where missing.

    Returns
    -------
    list of Renewal
        In order of campaign, then position. Each bin's "before" is the latest
        campaign that measured it, so a dropout does not hide a renewal.
    """
    pos = np.asarray(position_m, dtype=float)
    yrs = np.asarray(years, dtype=int)
    thick = np.asarray(avg_thickness_mm, dtype=float)
    if pos.size < 2 or yrs.size < 2:
        return []
    dx = float(np.median(np.diff(pos)))
    window = max(int(round(MEDIAN_WINDOW_M / dx)) | 1, 1)
    min_bins = int(round(MIN_LENGTH_M / dx)) + 1
    latest = pd.DataFrame(thick).ffill(axis=0).to_numpy()
    # The campaign each bin's latest reading comes from.
    measured = np.where(np.isfinite(thick), np.arange(yrs.size)[:, None], -1)
    source = np.maximum.accumulate(measured, axis=0)
    found = []
    for k in range(1, yrs.size):
        before, after = latest[k - 1], thick[k]
        rise = pd.Series(after - before)
        smooth = rise.rolling(window, center=True, min_periods=(window + 1) // 2).median()
        # A bin's own rise must be new wire's too: at the grid's ends the median sees
        # fewer bins and would carry the stretch one bin past its end.
        flag = ((smooth >= RISE_MM) & ~(rise < 0.5 * RISE_MM)).to_numpy()
        # A dropout inside new wire does not split it: bins without a rise take the
        # flag of the measured bins on both sides when those agree.
        state = pd.Series(np.where(rise.notna(), flag, np.nan))
        flag = (state.ffill() == 1).to_numpy() & (state.bfill() == 1).to_numpy()
        runs = _runs(flag)
        both = np.flatnonzero(np.isfinite(rise.to_numpy()))
        if both.size and np.median(rise.to_numpy()[both]) >= RISE_MM:
            # Most of the section reads thicker. Read with an offset, it is one stretch
            # (not one per stretch between worn spots, where the rise dips below the
            # threshold); new wire over most of it keeps its own runs.
            whole = slice(int(both[0]), int(both[-1]) + 1)
            if _same_texture(*_texture(before[whole], after[whole])):
                runs = [(int(both[0]), int(both[-1]))]
        for first, last in runs:
            if last - first + 1 < min_bins:
                continue
            sl = slice(first, last + 1)
            corr, ratio = _texture(before[sl], after[sl])
            same = _same_texture(corr, ratio)
            src = source[k - 1, sl]
            year_before = int(yrs[np.bincount(src[src >= 0]).argmax()])
            found.append(
                Renewal(
                    start_m=float(pos[first]),
                    end_m=float(pos[last]),
                    year_before=year_before,
                    year_after=int(yrs[k]),
                    rise_mm=float(np.nanmedian(rise.to_numpy()[sl])),
                    after_mm=float(np.nanmedian(after[sl])),
                    texture_correlation=corr,
                    amplitude_ratio=ratio,
                    same_texture=same,
                )
            )
    return found


def series_renewals(series: AlignedSeries) -> list[Renewal]:
    """:func:`find_renewals` of a series, on its average thickness, or on its minimum
    where it has no average."""
    thickness = series.avg_thickness_mm
    if not np.isfinite(thickness).any():
        thickness = series.min_thickness_mm
    return find_renewals(series.position_m, series.years, thickness)


def current_wire(series: AlignedSeries, renewals: list[Renewal]) -> AlignedSeries:
    """The series with the readings of replaced wire left out.

    On each renewed stretch (``same_texture`` False) the campaigns before
    ``year_after`` become NaN, on the common grid and in each campaign's own bins, so
    that trends and irregularities there see only the wire in place now.
    """
    new = [r for r in renewals if not r.same_texture]
    if not new:
        return series
    half = 0.5 * series.sampling_interval_m
    avg = series.avg_thickness_mm.copy()
    mn = series.min_thickness_mm.copy()
    reported = dict(series.reported)
    for r in new:
        on_grid = (series.position_m >= r.start_m - 1e-9) & (series.position_m <= r.end_m + 1e-9)
        old = series.years < r.year_after
        avg[np.ix_(old, on_grid)] = np.nan
        mn[np.ix_(old, on_grid)] = np.nan
        for year in series.years[old]:
            if int(year) not in reported:
                continue
            p, a, m = reported[int(year)]
            inside = (p >= r.start_m - half) & (p <= r.end_m + half)
            reported[int(year)] = (p, np.where(inside, np.nan, a), np.where(inside, np.nan, m))
    return replace(series, avg_thickness_mm=avg, min_thickness_mm=mn, reported=reported)


def renewed_as_a_whole(series: AlignedSeries, renewals: list[Renewal]) -> Renewal | None:
    """The latest renewal (new wire) over :data:`WHOLE_SECTION_SHARE` of the bins its
    campaign measured, or None."""
    for r in reversed(renewals):
        if r.same_texture:
            continue
        k = int(np.flatnonzero(series.years == r.year_after)[0])
        measured = np.isfinite(series.avg_thickness_mm[k]) | np.isfinite(series.min_thickness_mm[k])
        inside = measured & (series.position_m >= r.start_m) & (series.position_m <= r.end_m)
        if inside.sum() >= WHOLE_SECTION_SHARE * measured.sum():
            return r
    return None


def realigned_on_new_wire(part: pd.DataFrame, series: AlignedSeries) -> AlignedSeries:
    """The series aligned again from a renewal of the whole section on, if it had one.

    Parameters
    ----------
    part : pandas.DataFrame
        The survey rows of the series (one section and wire, as
        :func:`cwa.analysis.alignment.align_survey` takes them).
    series : AlignedSeries
        Their alignment.

    Returns
    -------
    AlignedSeries
        ``series`` itself unless it was aligned on a campaign older than a renewal of
        the whole section and without given offsets (which place every campaign
        whatever the reference measured). Else the campaigns from the renewal on,
        aligned on the latest of them, with the older ones in ``replaced_years``.
    """
    whole = renewed_as_a_whole(series, series_renewals(series))
    if whole is None or series.reference_year >= whole.year_after or series.given_years:
        return series
    later = part[part["year"] >= whole.year_after]
    # On the latest campaign: a new wire's texture is its wear, which grows each year.
    latest = int(later["year"].max())
    (again,) = align_survey(later, reference_year=latest, max_shift_m=series.max_shift_m)
    older = tuple(int(y) for y in series.years if y < whole.year_after)
    return replace(again, replaced_years=tuple(series.replaced_years) + older)


def replaced_note(series: AlignedSeries) -> list[str]:
    """The warning for campaigns left out as measuring a wire since renewed, if any."""
    if not series.replaced_years:
        return []
    first = int(series.years[0])
    old = ", ".join(str(y) for y in series.replaced_years)
    verb = "is" if len(series.replaced_years) == 1 else "are"
    return [
        f"wire renewed over the whole section before {first}: analysed from {first} on "
        f"(aligned on {series.reference_year}); {old} measured the wire replaced and "
        f"{verb} left out"
    ]
