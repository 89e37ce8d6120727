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
recorded, and :mod:`cwa.analysis.alignment_notes` names it: each of those places it
wrongly, and a misplaced campaign shows in the results only as ghost irregularities and
odd losses.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from cwa.analysis.correlation import (
    correlation_at_zero_lag,
    correlation_by_lag,
    detrended,
    estimate_shift,
    overlap_correlation_by_lag,
    peak_shift,
    runner_up,
)
from cwa.analysis.grid import resample_to_grid, sampling_interval
from cwa.errors import InputError

#: Offsets beyond this are not searched [m] (GPS errors of a few metres).
DEFAULT_MAX_SHIFT_M = 10.0
#: A match outside the search must beat the best one inside by this much (normalised
#: correlation) to be reported: the bundled example survey's campaigns correlate
#: 0.85–0.89 at their offsets (0.70–0.89 on 32 example surveys: eight seeds, four sets
#: of offsets), and one moved 12 m beyond a ±10 m search only 0.10 inside it.
FAR_MATCH_MARGIN = 0.2
#: A campaign that correlates below this at the offset found is searched for over every
#: offset at which it shares ORIGIN_MIN_OVERLAP_M [m] or more with the reference (its
#: positions may count from another origin, hundreds of metres off) ...
ORIGIN_SEARCH_BELOW = 0.3
ORIGIN_MIN_OVERLAP_M = 150.0
#: ... and named where it correlates this well, normalised over the overlap: campaigns of
#: ten example surveys moved by 150, 250 and 350 m correlate 0.87–0.92 at their offset;
#: campaigns of other example surveys (other irregularities) reach at most 0.68 at any
#: offset with 150 m or more in common.
ORIGIN_MATCH = 0.75
#: A given offset whose correlation is this much below the estimate's is named (a typo,
#: a sign): on the fifteen trial surveys the estimate beats the true offsets by at most
#: 0.145, where heavy one-way wear moves the pattern (docs/noise-floor.md §1).
GIVEN_MISMATCH_MARGIN = 0.3
#: A given offset is also named when it lies farther from the estimate than
#: GIVEN_DISTANCE_BASE_M + GIVEN_DISTANCE_M_PER_MM × the campaign's mean loss since the
#: reference campaign [m], [m/mm]. Where the pattern wears in place the estimate lands
#: within 0.04 m of the true offset (example surveys; both-ways trial surveys within
#: 0.033 m); heavy one-way wear moves the pattern, and the estimate with it, by up to
#: 0.42 m per mm of that loss (0.08–0.10 on the null line, 0.19–0.42 on the other
#: one-way trial surveys, measured 2026-12-24). On the example surveys this catches an
#: offset half a bin off, which the correlation margin above does not (it costs them
#: 0.16–0.18 in correlation): 11 of 12 such typos (seeds 0–5, 2022 and 2024). The 21
#: trial surveys placed at their true offsets give no note; of their campaigns given
#: 0.25 or 0.5 m off, the two rules name 13 and 49 of 63.
GIVEN_DISTANCE_BASE_M = 0.1
GIVEN_DISTANCE_M_PER_MM = 0.5
#: An estimated offset is ambiguous where the texture matches the reference almost as
#: well (within AMBIGUITY_MARGIN in normalised correlation, both refined below a bin) at
#: an offset more than AMBIGUITY_EXCLUSION_M away, outside the main peak: wear that
#: repeats every dropper spacing matches itself a dropper spacing away, and on a short
#: stretch there is too little other texture to tell the two apart. Measured on four
#: example surveys of 1200 m cut at random places into stretches (2026-12-24; 180
#: offsets per length): the estimate was off by more than 1 m (by 4–10 m, mostly a
#: dropper spacing) on 17 offsets of 20 m stretches, 13 of 40 m, 2 of 60 m, 1 of 100 m,
#: 1 of 150 m and none of 300 m, and this names 7, 11, 2, 1 and 1 of them; it names
#: 9 %, 10 %, 8 %, 1 % and 2 % of the right ones, none of 300 m or more, nor any of
#: the 72 on the 600 m example surveys or of the trial surveys. On 20 m the search
#: itself is too short (a quarter of the stretch): most misses sit at its edge.
AMBIGUITY_MARGIN = 0.1
AMBIGUITY_EXCLUSION_M = 1.5
#: On a stretch short enough that a quarter of it caps the search below ``max_shift_m``,
#: a best match within EDGE_M of the search's end may be the edge of a better one beyond
#: it, which the stretch is too short to see. Measured on stretches cut as above
#: (2026-12-25, another draw: 180 offsets per length): of the offsets off by more than
#: 1 m this names 16 of 21 on 20 m (search ±5 m; with the ambiguity 18) and 4 of 19 on
#: 30 m (±7.5 m; with the ambiguity 11), and none of the right ones. From 42 m on the
#: search reaches the ±10 m asked for and is not capped.
EDGE_M = 1.0


@dataclass(frozen=True)
class AlignedSeries:
    """One (section, wire) series with all campaigns on a common grid.

    Attributes
    ----------
    section, wire : str
    position_m : ndarray, shape (n_bins,)
        Bin centres of the common (reference-year) grid [m].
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
        offsets searched (by :data:`FAR_MATCH_MARGIN`): that offset [m] and its
        correlation. Their ``shift_m`` is then probably wrong (a GPS error beyond the
        search); they are reported, not moved.
    mirror_match : dict of int to (float, float)
        Estimated campaigns whose texture matches far better (by
        :data:`FAR_MATCH_MARGIN`) with their positions reversed: the ``C`` [m] for which
        ``C − position`` puts them on the reference grid, and its correlation (a run
        measured the other way, its distance counted from the far end).
    origin_match : dict of int to (float, float)
        Estimated campaigns correlating below :data:`ORIGIN_SEARCH_BELOW` that match the
        reference by :data:`ORIGIN_MATCH` or more (normalised over the overlap) at an
        offset beyond the reach of the far search, a quarter of the grid: that offset
        [m] and its correlation (positions counted from another origin).
    given_mismatch : dict of int to (float, float)
        Campaigns of ``given_years`` whose estimated offset correlates better than the
        given one by :data:`GIVEN_MISMATCH_MARGIN`: the estimate [m] and its correlation.
    given_distance : dict of int to (float, float, float, float)
        Other campaigns of ``given_years`` whose given offset, within the search, lies
        farther from the estimate than a worn pattern moving along the wire explains
        (:data:`GIVEN_DISTANCE_M_PER_MM`): the estimate [m], its correlation, the
        distance allowed [m] and the campaign's mean loss since the reference [mm].
    ambiguous_match : dict of int to (float, float)
        Estimated campaigns whose texture matches the reference almost as well (within
        :data:`AMBIGUITY_MARGIN`) at an offset more than :data:`AMBIGUITY_EXCLUSION_M`
        from the one used, inside the search: that offset [m] and its correlation (a
        short stretch whose wear repeats every dropper spacing, say). The one used is
        the search's choice, whose overlap weighting favours the smaller offset, even
        where the other refines a little higher; it is reported as uncertain, not moved.
    edge_match : dict of int to float
        Estimated campaigns whose best match lies within :data:`EDGE_M` of the end of a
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
        puts its campaign wholly off the reference campaign (a value in mm, say).
    """
    years = np.array(sorted(positions_by_year), dtype=int)
    ref_year = int(years[0]) if reference_year is None else int(reference_year)
    if ref_year not in positions_by_year:
        raise ValueError(f"reference year {ref_year} is not in the survey")
    try:
        dx = sampling_interval_m or sampling_interval(list(positions_by_year.values()))
    except InputError as exc:
        raise InputError(f"section {section!r}, wire {wire!r}: {exc}") from None

    ref_pos = positions_by_year[ref_year]
    phase = float(np.median(np.mod(ref_pos - ref_pos[0], dx))) + ref_pos[0]

    def grid_for(lo: float, hi: float) -> np.ndarray:
        k0 = int(np.floor((lo - phase) / dx + 1e-6))
        k1 = int(np.ceil((hi - phase) / dx - 1e-6))
        return phase + dx * np.arange(k0, k1 + 1)

    # Which thickness kind drives the correlation: the average where measured (less
    # outlier-prone), else the minimum.
    def profile(year: int) -> np.ndarray:
        a = avg_by_year[year]
        return a if np.isfinite(a).sum() >= 0.5 * a.size else min_by_year[year]

    ref_grid = grid_for(ref_pos.min(), ref_pos.max())
    ref_profile, _ = resample_to_grid(
        ref_pos, profile(ref_year), min_by_year[ref_year], ref_grid, dx
    )
    known = {int(y): float(v) for y, v in (known_shift_m or {}).items()}
    for y, v in known.items():
        if y not in positions_by_year or not np.isfinite(v):
            raise InputError(
                f"known offset for year {y}: {v} m; expected a finite offset [m] for a "
                "surveyed year"
            )
        if y == ref_year and v != 0.0:
            raise InputError(f"the reference year {y} has offset 0 m by definition, not {v} m")

    def _refined_at(pos, y, coarse):
        # Refine once on the shifted grid: resampling at the coarse offset removes
        # most of the sub-bin smearing that biased the first estimate.
        prof2, _ = resample_to_grid(pos + coarse, profile(y), min_by_year[y], ref_grid, dx)
        extra, peak = estimate_shift(ref_profile, prof2, dx, 2.0 * dx)
        return coarse + extra, peak

    def _refined_shift(prof, pos, y, search_m):
        return _refined_at(pos, y, estimate_shift(ref_profile, prof, dx, search_m)[0])

    def _flat(prof):
        return not np.any(detrended(prof, dx))

    flat = [ref_year] if _flat(ref_profile) else []
    shift: dict[int, float] = {}
    corr: dict[int, float] = {}
    far: dict[int, tuple[float, float]] = {}
    mirror: dict[int, tuple[float, float]] = {}
    origin: dict[int, tuple[float, float]] = {}
    mismatch: dict[int, tuple[float, float]] = {}
    given_estimate: dict[int, tuple[float, float]] = {}
    ambiguous: dict[int, tuple[float, float]] = {}
    edge: dict[int, float] = {}
    for y in years:
        y = int(y)
        if y == ref_year:
            shift[y], corr[y] = 0.0, 1.0
            continue
        pos = positions_by_year[y]
        if y in known:
            lo, hi = pos.min() + known[y], pos.max() + known[y]
            if hi < ref_pos.min() - 0.5 * dx or lo > ref_pos.max() + 0.5 * dx:
                raise InputError(
                    f"offset given for {y} ({y}:{known[y]:g}) puts that campaign at "
                    f"{lo:.1f} to {hi:.1f} m, off the reference campaign {ref_year} "
                    f"({ref_pos.min():.1f} to {ref_pos.max():.1f} m); expected the metres to add "
                    "to its reported positions (an offset in mm?)"
                )
            shift[y] = known[y]
            prof, _ = resample_to_grid(pos + shift[y], profile(y), min_by_year[y], ref_grid, dx)
            corr[y] = correlation_at_zero_lag(ref_profile, prof, dx)
            # What the estimate would give, to catch a mistyped offset.
            prof, _ = resample_to_grid(pos, profile(y), min_by_year[y], ref_grid, dx)
            estimate = _refined_shift(prof, pos, y, max_shift_m)
            if estimate[1] >= corr[y] + GIVEN_MISMATCH_MARGIN:
                mismatch[y] = estimate
            elif not _flat(prof) and abs(known[y]) <= max_shift_m:
                # Beyond the search the estimate is no yardstick: such an offset is
                # one a far or origin match suggests, and a typo is caught above.
                given_estimate[y] = estimate
            continue
        prof, prof_min = resample_to_grid(pos, profile(y), min_by_year[y], ref_grid, dx)
        if not (np.isfinite(prof).any() or np.isfinite(prof_min).any()):
            # Off the reference's stretch: nothing to align on, nor any loss to measure.
            add = f"{y}:{ref_pos.min() - pos.min():g}"
            if (section, wire) == ("all", "1"):
                where, fix = "", f"give the metres to add, e.g. --campaign-offset {add}"
            else:
                # the option moves that year's campaign of every series, not of this one
                where = f"section {section!r}, wire {wire!r}: "
                fix = (
                    f"add {ref_pos.min() - pos.min():g} m to them in the file; "
                    f"--campaign-offset {add} would move the {y} campaign of every section"
                )
            raise InputError(
                f"{where}the {y} campaign lies at {pos.min():.1f} to {pos.max():.1f} m and "
                f"shares no bin with the reference campaign {ref_year} ({ref_pos.min():.1f} "
                f"to {ref_pos.max():.1f} m); expected campaigns of one stretch (if its "
                f"positions count from another origin, {fix})"
            )
        if _flat(prof):
            flat.append(y)
        lags, curve = correlation_by_lag(ref_profile, prof, dx, max_shift_m)
        shift[y], corr[y] = _refined_at(pos, y, peak_shift(lags, curve, dx)[0])
        if curve is not None and lags[-1] < np.ceil(max_shift_m / dx):
            # a search capped by the stretch: a peak at its end may not be the peak
            reach = int(lags[-1]) - abs(int(lags[int(np.argmax(curve))]))
            if reach * dx <= EDGE_M:
                edge[y] = float(lags[-1] * dx)
        other = runner_up(lags, curve, dx, AMBIGUITY_EXCLUSION_M)
        if other is not None and other[2] >= other[0] - AMBIGUITY_MARGIN:
            # refined as the offset used is, so that the two correlations compare
            rival_m, rival_corr = _refined_at(pos, y, other[1])
            if (
                abs(rival_m - shift[y]) > AMBIGUITY_EXCLUSION_M
                and rival_corr >= corr[y] - AMBIGUITY_MARGIN
            ):
                # kept even where the rival refines a little higher: swapping to it put
                # more offsets a dropper spacing off on the stretches measured above (the
                # search's overlap weighting favours the smaller offset, as GPS errors are)
                ambiguous[y] = (rival_m, rival_corr)
        # The same over every offset the line allows: a campaign whose GPS is off by
        # more than the search finds a poor match inside it and gives no other sign.
        wide, wide_corr = estimate_shift(ref_profile, prof, dx, np.inf)
        if abs(wide) > max_shift_m and wide_corr >= corr[y] + FAR_MATCH_MARGIN:
            far[y] = _refined_shift(prof, pos, y, abs(wide) + dx)
        # And with the positions reversed, about the campaign's own centre.
        centre_sum = float(pos.min() + pos.max())
        mirrored, _ = resample_to_grid(
            centre_sum - pos[::-1], profile(y)[::-1], min_by_year[y][::-1], ref_grid, dx
        )
        back, back_corr = estimate_shift(ref_profile, mirrored, dx, np.inf)
        if back_corr >= max(corr[y], far.get(y, (0.0, -1.0))[1]) + FAR_MATCH_MARGIN:
            mirror[y] = (centre_sum + back, back_corr)
        elif y not in far and corr[y] < ORIGIN_SEARCH_BELOW:
            lags, curve = overlap_correlation_by_lag(ref_profile, prof, dx, ORIGIN_MIN_OVERLAP_M)
            origin_m, origin_corr = peak_shift(lags, curve, dx)
            beyond = abs(origin_m) > (ref_profile.size // 4) * dx  # the far search's reach
            if beyond and origin_corr >= max(ORIGIN_MATCH, corr[y] + FAR_MATCH_MARGIN):
                origin[y] = (origin_m, origin_corr)

    lo = min(positions_by_year[int(y)].min() + shift[int(y)] for y in years)
    hi = max(positions_by_year[int(y)].max() + shift[int(y)] for y in years)
    grid = grid_for(max(lo, ref_pos.min() - max_shift_m), min(hi, ref_pos.max() + max_shift_m))
    avg = np.full((years.size, grid.size), np.nan)
    mn = np.full((years.size, grid.size), np.nan)
    for i, y in enumerate(years):
        y = int(y)
        avg[i], mn[i] = resample_to_grid(
            positions_by_year[y] + shift[y], avg_by_year[y], min_by_year[y], grid, dx
        )
    epochs = np.array([float(epoch_by_year[int(y)]) if epoch_by_year else float(y) for y in years])
    distance: dict[int, tuple[float, float, float, float]] = {}
    if ref_year not in flat:
        row = {int(y): i for i, y in enumerate(years)}
        for y, (estimate_m, estimate_corr) in given_estimate.items():
            i, i_ref = row[y], row[ref_year]
            kind = avg if np.isfinite(avg[i] - avg[i_ref]).any() else mn
            since = kind[i_ref] - kind[i]
            if not np.isfinite(since).any():
                continue  # no bin measured in both: nothing to weigh the distance by
            loss_mm = max(float(np.nanmean(since)), 0.0)
            allowed_m = GIVEN_DISTANCE_BASE_M + GIVEN_DISTANCE_M_PER_MM * loss_mm
            if abs(shift[y] - estimate_m) > allowed_m:
                distance[y] = (estimate_m, estimate_corr, allowed_m, loss_mm)
    return AlignedSeries(
        section=section,
        wire=wire,
        position_m=grid,
        years=years,
        epoch_years=epochs,
        avg_thickness_mm=avg,
        min_thickness_mm=mn,
        shift_m={int(y): float(s) for y, s in shift.items()},
        correlation={int(y): float(c) for y, c in corr.items()},
        reference_year=ref_year,
        sampling_interval_m=dx,
        given_years=tuple(sorted(y for y in known if y != ref_year)),
        far_match={y: (float(a), float(c)) for y, (a, c) in far.items()},
        mirror_match={y: (float(a), float(c)) for y, (a, c) in mirror.items()},
        origin_match={y: (float(a), float(c)) for y, (a, c) in origin.items()},
        flat_years=tuple(sorted(flat)),
        given_mismatch={y: (float(a), float(c)) for y, (a, c) in mismatch.items()},
        given_distance={y: tuple(float(v) for v in d) for y, d in distance.items()},
        ambiguous_match={y: (float(a), float(c)) for y, (a, c) in ambiguous.items()},
        edge_match=edge,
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
