"""Aligning survey campaigns and resampling them onto one grid.

Campaign positions come from GPS, so the bins of different years are not at the same
place (REFERENCE.md §1). Each year's offset against a reference year is estimated by
cross-correlating the thickness profiles, with sub-bin precision from a parabola
through the correlation peak. The offset is reported as ``shift_m[year]``: the
distance added to that year's reported positions to bring them onto the reference
grid. All years are then resampled onto the reference grid by bin overlap before any
differencing (:mod:`cwa.analysis.grid`); the correlation itself is in
:mod:`cwa.analysis.correlation`.

The search covers a few metres of GPS error. A campaign that matches the reference far
better beyond it, or with its positions reversed, or hardly at all, is not moved but
recorded (:mod:`cwa.analysis.placement` places each campaign and notes what makes its
offset doubtful), and :mod:`cwa.analysis.alignment_notes` names it: each of those places
it wrongly, and a misplaced campaign shows in the results only as ghost irregularities
and odd losses.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from cwa.analysis.correlation import detrended
from cwa.analysis.grid import resample_to_grid, sampling_interval
from cwa.analysis.placement import (
    Placement,
    Reference,
    campaign_of,
    given_distances,
    is_flat,
    placed_as_given,
    placed_by_estimate,
)
from cwa.errors import InputError

#: Offsets beyond this are not searched [m] (GPS errors of a few metres).
DEFAULT_MAX_SHIFT_M = 10.0


@dataclass(frozen=True)
class AlignedSeries:
    """One (section, wire) series with all campaigns on a common grid.

    The thresholds named below (``FAR_MATCH_MARGIN`` …) are those of
    :mod:`cwa.analysis.placement`, each with what it was measured on.

    Attributes
    ----------
    section, wire : str
    position_m : ndarray, shape (n_bins,)
        Bin centres of the common grid [m]: the reference year's bins, continued over
        what the other campaigns measured beyond them.
    years : ndarray of int, shape (n_years,)
    epoch_years : ndarray of float, shape (n_years,)
        Decimal campaign dates [year] (equal to ``years`` when only years are given).
    avg_thickness_mm, min_thickness_mm : ndarray, shape (n_years, n_bins)
        Resampled thickness [mm]; NaN where the campaign has no data (never filled).
    shift_m : dict of int to float
        Distance [m] added to each year's reported positions to bring it onto the
        reference grid (0 for the reference year).
    correlation : dict of int to float
        Peak normalised cross-correlation of each year with the reference (quality).
    reference_year : int
    sampling_interval_m : float
        Bin length [m].
    given_years : tuple of int
        Campaigns placed with a known offset instead of an estimated one (see
        ``known_shift_m`` of :func:`align_series`).
    reported : dict of int to (ndarray, ndarray, ndarray)
        Each campaign's own bins as measured: positions moved onto the reference
        coordinates (reported + shift) [m], average and minimum thickness [mm]. Yearly
        statistics use these, since resampling smooths narrow spots.
    far_match : dict of int to (float, float)
        Estimated campaigns whose texture matches the reference far better outside the
        offsets searched (by ``FAR_MATCH_MARGIN``): that offset [m] and its
        correlation. Their ``shift_m`` is then probably wrong (a GPS error beyond the
        search); they are reported, not moved.
    mirror_match : dict of int to (float, float)
        Estimated campaigns whose texture matches far better (by
        ``FAR_MATCH_MARGIN``) with their positions reversed: the ``C`` [m] for which
        ``C − position`` puts them on the reference grid, and its correlation (a run
        measured the other way, its distance counted from the far end).
    origin_match : dict of int to (float, float)
        Estimated campaigns correlating below ``ORIGIN_SEARCH_BELOW`` that match the
        reference by ``ORIGIN_MATCH`` or more (normalised over the overlap) at an
        offset beyond the reach of the far search, a quarter of the grid: that offset
        [m] and its correlation (positions counted from another origin).
    given_mismatch : dict of int to (float, float)
        Campaigns of ``given_years`` whose estimated offset correlates better than the
        given one by ``GIVEN_MISMATCH_MARGIN``: the estimate [m] and its correlation.
    given_distance : dict of int to (float, float, float, float)
        Other campaigns of ``given_years`` whose given offset, within the search, lies
        farther from the estimate than a worn pattern moving along the wire explains
        (``GIVEN_DISTANCE_M_PER_MM``): the estimate [m], its correlation, the
        distance allowed [m] and the campaign's mean loss since the reference [mm].
    ambiguous_match : dict of int to (float, float)
        Estimated campaigns whose texture matches the reference almost as well (within
        ``AMBIGUITY_MARGIN``) at an offset more than ``AMBIGUITY_EXCLUSION_M``
        from the one used, inside the search: that offset [m] and its correlation (a
        short stretch whose wear repeats every dropper spacing, say). The one used is
        the search's choice, whose overlap weighting favours the smaller offset, even
        where the other refines a little higher; it is reported as uncertain, not moved.
    edge_match : dict of int to float
        Estimated campaigns whose best match lies within ``EDGE_M`` of the end of a
        search that the stretch's length caps (a quarter of it) below ``max_shift_m``:
        the search's reach [m]. Their offset may be wrong; it is reported, not moved.
    flat_years : tuple of int
        Campaigns with no texture to correlate on the grid (a new wire measured to the
        coach's resolution, say): no offset could be estimated against or for them.
    replaced_years : tuple of int
        Campaigns of the survey left out of the series because they measured a wire
        since renewed over the whole section (:mod:`cwa.analysis.renewal`).
    max_shift_m : float
        Largest offset searched [m].
    """

    section: str
    wire: str
    position_m: np.ndarray
    years: np.ndarray
    epoch_years: np.ndarray
    avg_thickness_mm: np.ndarray
    min_thickness_mm: np.ndarray
    shift_m: dict[int, float]
    correlation: dict[int, float]
    reference_year: int
    sampling_interval_m: float
    reported: dict = field(default_factory=dict, repr=False)
    given_years: tuple[int, ...] = ()
    far_match: dict = field(default_factory=dict)
    mirror_match: dict = field(default_factory=dict)
    origin_match: dict = field(default_factory=dict)
    flat_years: tuple[int, ...] = ()
    given_mismatch: dict = field(default_factory=dict)
    given_distance: dict = field(default_factory=dict)
    ambiguous_match: dict = field(default_factory=dict)
    edge_match: dict = field(default_factory=dict)
    max_shift_m: float = DEFAULT_MAX_SHIFT_M
    replaced_years: tuple[int, ...] = ()

    def thickness(self, kind: str) -> np.ndarray:
        """The (n_years, n_bins) array of ``kind`` ``"avg"`` or ``"min"`` [mm]."""
        return {"avg": self.avg_thickness_mm, "min": self.min_thickness_mm}[kind]


def texture_rms_mm(series: AlignedSeries, year: int) -> float:
    """RMS [mm] of a campaign's texture on the grid, as the alignment correlates it (the
    profile less its running median; the average thickness, else the minimum)."""
    i = int(np.flatnonzero(series.years == year)[0])
    values = series.avg_thickness_mm[i]
    if not np.isfinite(values).any():
        values = series.min_thickness_mm[i]
    ok = np.isfinite(values)
    if not ok.any():
        return 0.0
    texture = detrended(values, series.sampling_interval_m)
    return float(np.sqrt(np.mean(texture[ok] ** 2)))


def measured_extent_m(series: AlignedSeries, year: int) -> tuple[float, float] | None:
    """Centres [m] of a campaign's first and last measured bins on the grid (average
    or minimum), None where it has none."""
    i = int(np.flatnonzero(series.years == year)[0])
    ok = np.isfinite(series.avg_thickness_mm[i]) | np.isfinite(series.min_thickness_mm[i])
    bins = np.flatnonzero(ok)
    if bins.size == 0:
        return None
    return float(series.position_m[bins[0]]), float(series.position_m[bins[-1]])


def compared_length_m(series: AlignedSeries, year: int) -> float:
    """Length [m] of the stretch a campaign shares with the reference campaign on the
    grid: from the later of their first measured bins to the earlier of their last
    (gaps inside included); 0 where they share none."""
    a = measured_extent_m(series, year)
    b = measured_extent_m(series, series.reference_year)
    if a is None or b is None:
        return 0.0
    shared_m = min(a[1], b[1]) - max(a[0], b[0]) + series.sampling_interval_m
    return max(round(shared_m / series.sampling_interval_m), 0) * series.sampling_interval_m


def _grid(lo_m: float, hi_m: float, phase_m: float, sampling_interval_m: float) -> np.ndarray:
    """Bin centres [m] at ``phase_m`` + k·Δx covering ``lo_m``…``hi_m``."""
    k0 = int(np.floor((lo_m - phase_m) / sampling_interval_m + 1e-6))
    k1 = int(np.ceil((hi_m - phase_m) / sampling_interval_m - 1e-6))
    return phase_m + sampling_interval_m * np.arange(k0, k1 + 1)


def _checked_given(
    known_shift_m: Mapping[int, float] | None, surveyed: Mapping[int, np.ndarray], ref_year: int
) -> dict[int, float]:
    known = {int(y): float(v) for y, v in (known_shift_m or {}).items()}
    for y, v in known.items():
        if y not in surveyed or not np.isfinite(v):
            raise InputError(
                f"known offset for year {y}: {v} m; expected a finite offset [m] for a "
                "surveyed year"
            )
        if y == ref_year and v != 0.0:
            raise InputError(f"the reference year {y} has offset 0 m by definition, not {v} m")
    return known


def one_stretch(extents_m, series: AlignedSeries) -> bool:
    """Whether stretches (first, last position [m]) are one stretch of the line as the
    campaigns' offsets place it: their starts, and their ends, lie within the spread of
    the offsets and two bins of each other. A campaign, a spectrum or a yearly loss of
    part of the line is not one stretch with the whole."""
    spread_m = max(series.shift_m.values()) - min(series.shift_m.values())
    allowed_m = spread_m + 2.0 * series.sampling_interval_m + 1e-9
    starts, ends = [a for a, _ in extents_m], [b for _, b in extents_m]
    return max(starts) - min(starts) <= allowed_m and max(ends) - min(ends) <= allowed_m


def align_series(
    positions_by_year: dict[int, np.ndarray],
    avg_by_year: dict[int, np.ndarray],
    min_by_year: dict[int, np.ndarray],
    epoch_by_year: dict[int, float] | None = None,
    reference_year: int | None = None,
    section: str = "all",
    wire: str = "1",
    max_shift_m: float = DEFAULT_MAX_SHIFT_M,
    sampling_interval_m: float | None = None,
    known_shift_m: Mapping[int, float] | None = None,
) -> AlignedSeries:
    """Estimate each campaign's offset and resample all campaigns onto one grid.

    Parameters
    ----------
    positions_by_year : dict of int to ndarray
        Reported bin centres of each campaign [m], sorted.
    avg_by_year, min_by_year : dict of int to ndarray
        Average and minimum thickness of each campaign [mm], NaN for gaps (an
        all-NaN array when the kind was not measured).
    epoch_by_year : dict of int to float, optional
        Decimal date of each campaign [year].
    reference_year : int, optional
        Year whose grid is the common grid (default: the first).
    max_shift_m : float
        Largest offset searched [m].
    sampling_interval_m : float, optional
        Bin length [m]; by default the median spacing of the reported positions.
    known_shift_m : mapping of int to float, optional
        Offsets [m] already known for some campaigns (e.g. from support positions the
        measuring car logged, or a synthetic survey's truth), in the convention of
        ``shift_m``; those campaigns are placed with them instead of estimated. Their
        ``correlation`` is the normalised correlation at the given offset.

    Returns
    -------
    AlignedSeries

    Raises
    ------
    InputError
        A known offset for the reference or an unsurveyed year, not finite, or one that
        puts its campaign wholly off the reference campaign (a value in mm, say); a
        campaign that shares no bin with the reference campaign.
    """
    years = np.array(sorted(positions_by_year), dtype=int)
    ref_year = int(years[0]) if reference_year is None else int(reference_year)
    if ref_year not in positions_by_year:
        raise ValueError(f"reference year {ref_year} is not in the survey")
    try:
        dx = sampling_interval_m or sampling_interval(list(positions_by_year.values()))
    except InputError as exc:
        raise InputError(f"section {section!r}, wire {wire!r}: {exc}") from None

    campaigns = {
        int(y): campaign_of(int(y), positions_by_year[y], avg_by_year[y], min_by_year[y])
        for y in years
    }
    ref_pos = positions_by_year[ref_year]
    phase = float(np.median(np.mod(ref_pos - ref_pos[0], dx))) + ref_pos[0]
    ref_grid = _grid(ref_pos.min(), ref_pos.max(), phase, dx)
    ref_profile, _ = resample_to_grid(
        ref_pos, campaigns[ref_year].profile_mm, min_by_year[ref_year], ref_grid, dx
    )
    reference = Reference(ref_year, ref_pos, ref_grid, ref_profile, dx)
    known = _checked_given(known_shift_m, positions_by_year, ref_year)
    placed: dict[int, Placement] = {}
    for y in (int(y) for y in years):
        if y == ref_year:
            placed[y] = Placement(0.0, 1.0)
        elif y in known:
            placed[y] = placed_as_given(reference, campaigns[y], known[y], max_shift_m)
        else:
            placed[y] = placed_by_estimate(reference, campaigns[y], max_shift_m, section, wire)
    shift = {y: p.shift_m for y, p in placed.items()}
    flat = [ref_year] if is_flat(ref_profile, dx) else []
    flat += [y for y, p in placed.items() if p.flat]

    # The grid is the reference's stretch with the offsets searched either side, as far as
    # the campaigns reach; and beyond it where a campaign placed with trust measured more
    # of the line (a reference campaign of part of it had cut the others' rest off, and
    # their irregularities with it). One named misplaced (a far, mirrored or other-origin
    # match, not moved; a given offset its texture contradicts) does not stretch it, nor
    # does an estimate refined a fraction of a bin past the search.
    lo = max(min(positions_by_year[y].min() + shift[y] for y in shift), ref_pos.min() - max_shift_m)
    hi = min(max(positions_by_year[y].max() + shift[y] for y in shift), ref_pos.max() + max_shift_m)
    for y, p in placed.items():
        if (p.far, p.mirror, p.origin, p.mismatch) == (None,) * 4:
            moved = shift[y] if y in known else min(max(shift[y], -max_shift_m), max_shift_m)
            lo = min(lo, positions_by_year[y].min() + moved)
            hi = max(hi, positions_by_year[y].max() + moved)
    grid = _grid(lo, hi, phase, dx)
    avg = np.full((years.size, grid.size), np.nan)
    mn = np.full((years.size, grid.size), np.nan)
    for i, y in enumerate(years):
        y = int(y)
        avg[i], mn[i] = resample_to_grid(
            positions_by_year[y] + shift[y], avg_by_year[y], min_by_year[y], grid, dx
        )
    epochs = np.array([float(epoch_by_year[int(y)]) if epoch_by_year else float(y) for y in years])
    distance = {} if ref_year in flat else given_distances(years, placed, avg, mn, ref_year)

    def noted(name: str) -> dict:
        found = {y: getattr(p, name) for y, p in placed.items()}
        return {y: (float(v[0]), float(v[1])) for y, v in found.items() if v is not None}

    return AlignedSeries(
        section=section,
        wire=wire,
        position_m=grid,
        years=years,
        epoch_years=epochs,
        avg_thickness_mm=avg,
        min_thickness_mm=mn,
        shift_m={y: float(s) for y, s in shift.items()},
        correlation={y: float(p.correlation) for y, p in placed.items()},
        reference_year=ref_year,
        sampling_interval_m=dx,
        given_years=tuple(sorted(y for y in known if y != ref_year)),
        far_match=noted("far"),
        mirror_match=noted("mirror"),
        origin_match=noted("origin"),
        flat_years=tuple(sorted(flat)),
        given_mismatch=noted("mismatch"),
        given_distance=distance,
        ambiguous_match=noted("ambiguous"),
        edge_match={y: p.edge_m for y, p in placed.items() if p.edge_m is not None},
        max_shift_m=float(max_shift_m),
        reported={
            int(y): (
                positions_by_year[int(y)] + shift[int(y)],
                avg_by_year[int(y)],
                min_by_year[int(y)],
            )
            for y in years
        },
    )


def align_survey(
    survey,
    reference_year: int | None = None,
    max_shift_m: float = DEFAULT_MAX_SHIFT_M,
    known_shift_m: Mapping[int, float] | None = None,
) -> list[AlignedSeries]:
    """Align every (section, wire) series of a survey table.

    Parameters
    ----------
    survey : pandas.DataFrame
        As returned by :func:`cwa.survey.read_survey`.
    reference_year : int, optional
        Reference campaign (default: the first year of each series).
    max_shift_m : float
        Largest offset searched [m].
    known_shift_m : mapping of int to float, optional
        Offsets [m] known per campaign year, used for every series that has that year
        (see :func:`align_series`); a year no campaign of the survey has is an error.

    Returns
    -------
    list of AlignedSeries
        In order of first appearance of the (section, wire) pairs.
    """
    surveyed = {int(y) for y in survey["year"].unique()}
    missing = sorted(int(y) for y in (known_shift_m or {}) if int(y) not in surveyed)
    if missing:
        raise InputError(f"known offsets given for {missing}, years the survey does not have")
    out = []
    for (section, wire), part in survey.groupby(["section", "wire"], sort=False):
        pos, avg, mn, epoch = {}, {}, {}, {}
        for year, g in part.groupby("year"):
            y = int(year)
            pos[y] = g["position_m"].to_numpy(dtype=float)
            avg[y] = g["avg_thickness_mm"].to_numpy(dtype=float)
            mn[y] = g["min_thickness_mm"].to_numpy(dtype=float)
            epoch[y] = float(g["epoch_year"].mean())
        ref = reference_year if reference_year is not None and reference_year in pos else None
        known = {y: v for y, v in (known_shift_m or {}).items() if int(y) in pos}
        out.append(
            align_series(
                pos,
                avg,
                mn,
                epoch,
                ref,
                str(section),
                str(wire),
                max_shift_m,
                known_shift_m=known,
            )
        )
    return out


def loss_induced_shift_m(series: AlignedSeries, yearly_loss_mm: np.ndarray) -> dict[int, float]:
    """Offsets the alignment gives campaigns that differ from the reference only by a loss.

    Each later campaign is built as the reference campaign's aligned profile less the
    cumulative loss since the reference, on the wire (no offset of its own), and aligned
    against the reference as :func:`align_series` aligns a survey. What comes out is
    the alignment's error due to the loss alone: a worn pattern that moves along the
    wire from year to year (under heavy wear a worn spot raises the force just after
    it, so it grows downstream) drags the correlation with it. Given the noise-free
    loss of a synthetic survey it reproduces the campaigns' actual offset errors (on
    the null trials of :mod:`cwa.trials`, seeds 601–605, 0.07–0.20 m, within 0.01 m).
    Given a model's loss it is that model's estimate of the error.

    The reference campaign's own noise is in every built campaign, where a measured
    campaign has noise of its own; it holds the correlation peak a little nearer zero
    (by up to 0.014 m on the sparse worn spots of tests/test_alignment_loss_shift.py
    with 0.03 mm of noise; not at all without noise).

    Parameters
    ----------
    series : AlignedSeries
    yearly_loss_mm : ndarray, shape (campaigns − 1, bins)
        Loss of average thickness between consecutive campaigns on the aligned grid
        [mm] (NaN where unknown: those bins become gaps of every later campaign).

    Returns
    -------
    dict of int to float
        By year, the distance [m] the alignment adds to the campaign's positions
        (the convention of ``shift_m``); 0 for the reference.

    Raises
    ------
    InputError
        A loss of the wrong shape.
    """
    loss = np.asarray(yearly_loss_mm, dtype=float)
    years = [int(y) for y in series.years]
    expected = (len(years) - 1, series.position_m.size)
    if loss.shape != expected:
        raise InputError(f"yearly_loss_mm has shape {loss.shape}, expected {expected}")
    k_ref = years.index(int(series.reference_year))
    # cumulative loss from the reference to each campaign (NaN propagates: a gap)
    steps = np.vstack([np.zeros((1, loss.shape[1])), np.cumsum(loss, axis=0)])
    cumulative = steps - steps[k_ref]
    reference = series.avg_thickness_mm[k_ref]
    built = {y: reference - cumulative[k] for k, y in enumerate(years)}
    positions = {y: series.position_m for y in years}
    aligned = align_series(
        positions,
        built,
        built,
        reference_year=int(series.reference_year),
        max_shift_m=4.0 * series.sampling_interval_m,
        sampling_interval_m=series.sampling_interval_m,
    )
    return {y: float(aligned.shift_m[y]) for y in years}
