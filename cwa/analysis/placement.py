"""Placing one campaign against the reference campaign, and what is noticed on the way.

:func:`cwa.analysis.alignment.align_series` places every campaign with
:func:`placed_by_estimate` (its offset from the texture correlation of
:mod:`cwa.analysis.correlation`, refined below a bin) or, where the offset is given,
with :func:`placed_as_given`. Either also records what makes the offset doubtful: a far
better match beyond the search, with the positions reversed or from another origin; a
rival match inside it; a search the stretch caps; a given offset that the texture
contradicts. The thresholds below were set on the example and trial surveys; each says
what it was measured on.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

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
from cwa.analysis.grid import resample_to_grid
from cwa.errors import InputError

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


class Campaign(NamedTuple):
    """A campaign as the alignment sees it: reported bin centres [m], the profile it is
    correlated on (average thickness where measured, else the minimum) and the minimum
    thickness [mm]."""

    year: int
    positions_m: np.ndarray
    profile_mm: np.ndarray
    min_mm: np.ndarray

    def mirrored(self) -> Campaign:
        """The campaign with its positions reversed about its own centre."""
        centre_sum = float(self.positions_m.min() + self.positions_m.max())
        return self._replace(
            positions_m=centre_sum - self.positions_m[::-1],
            profile_mm=self.profile_mm[::-1],
            min_mm=self.min_mm[::-1],
        )


def campaign_of(
    year: int, positions_m: np.ndarray, avg_mm: np.ndarray, min_mm: np.ndarray
) -> Campaign:
    """A campaign from its reported positions [m], average and minimum [mm]."""
    # The average drives the correlation where measured (less outlier-prone).
    enough = np.isfinite(avg_mm).sum() >= 0.5 * avg_mm.size
    return Campaign(year, positions_m, avg_mm if enough else min_mm, min_mm)


@dataclass(frozen=True)
class Reference:
    """The reference campaign on its own grid, against which each other is placed."""

    year: int
    positions_m: np.ndarray
    grid_m: np.ndarray
    profile_mm: np.ndarray
    sampling_interval_m: float

    def resampled(self, campaign: Campaign, offset_m: float = 0.0):
        """The campaign's profile and minimum [mm] on the reference grid, its positions
        moved by ``offset_m`` [m]."""
        return resample_to_grid(
            campaign.positions_m + offset_m,
            campaign.profile_mm,
            campaign.min_mm,
            self.grid_m,
            self.sampling_interval_m,
        )

    def refined_at(self, campaign: Campaign, coarse_m: float) -> tuple[float, float]:
        """Offset [m] and correlation refined about a coarse offset ``coarse_m`` [m]."""
        # Once, on the shifted grid: resampling at the coarse offset removes most of the
        # sub-bin smearing that biased the first estimate.
        dx = self.sampling_interval_m
        profile, _ = self.resampled(campaign, coarse_m)
        extra, peak = estimate_shift(self.profile_mm, profile, dx, 2.0 * dx)
        return coarse_m + extra, peak

    def searched(
        self, campaign: Campaign, profile_mm: np.ndarray, search_m: float
    ) -> tuple[float, float]:
        """Offset [m] and correlation of the best match within ``search_m`` [m] of the
        campaign's resampled ``profile_mm``, refined."""
        coarse_m = estimate_shift(self.profile_mm, profile_mm, self.sampling_interval_m, search_m)
        return self.refined_at(campaign, coarse_m[0])


@dataclass(frozen=True)
class Placement:
    """Where one campaign was put, and what was noticed on the way: for one campaign,
    the fields of like names of :class:`~cwa.analysis.alignment.AlignedSeries` (None
    where nothing was noticed)."""

    shift_m: float
    correlation: float
    flat: bool = False
    far: tuple[float, float] | None = None
    mirror: tuple[float, float] | None = None
    origin: tuple[float, float] | None = None
    ambiguous: tuple[float, float] | None = None
    edge_m: float | None = None
    mismatch: tuple[float, float] | None = None
    #: a given offset's estimate, to weigh its distance once the loss is known
    estimate: tuple[float, float] | None = None


def is_flat(profile_mm: np.ndarray, sampling_interval_m: float) -> bool:
    """True where a profile has no texture to correlate (a new wire measured to the
    coach's resolution, say)."""
    return not np.any(detrended(profile_mm, sampling_interval_m))


def placed_as_given(
    reference: Reference, campaign: Campaign, given_m: float, max_shift_m: float
) -> Placement:
    """A campaign placed with a given offset [m], checked against what the estimate
    would give, to catch a mistyped one."""
    y, pos, ref_pos = campaign.year, campaign.positions_m, reference.positions_m
    lo, hi = pos.min() + given_m, pos.max() + given_m
    half_bin = 0.5 * reference.sampling_interval_m
    if hi < ref_pos.min() - half_bin or lo > ref_pos.max() + half_bin:
        raise InputError(
            f"offset given for {y} ({y}:{given_m:g}) puts that campaign at "
            f"{lo:.1f} to {hi:.1f} m, off the reference campaign {reference.year} "
            f"({ref_pos.min():.1f} to {ref_pos.max():.1f} m); expected the metres to add "
            "to its reported positions (an offset in mm?)"
        )
    dx = reference.sampling_interval_m
    placed, _ = reference.resampled(campaign, given_m)
    corr = correlation_at_zero_lag(reference.profile_mm, placed, dx)
    as_reported, _ = reference.resampled(campaign)
    estimate = reference.searched(campaign, as_reported, max_shift_m)
    if estimate[1] >= corr + GIVEN_MISMATCH_MARGIN:
        return Placement(given_m, corr, mismatch=estimate)
    if not is_flat(as_reported, dx) and abs(given_m) <= max_shift_m:
        # Beyond the search the estimate is no yardstick: such an offset is one a far
        # or origin match suggests, and a typo is caught above.
        return Placement(given_m, corr, estimate=estimate)
    return Placement(given_m, corr)


def _off_stretch_error(
    reference: Reference, campaign: Campaign, section: str, wire: str
) -> InputError:
    """A campaign that shares no bin with the reference: nothing to align on, nor any
    loss to measure."""
    y, pos, ref_pos = campaign.year, campaign.positions_m, reference.positions_m
    add_m = ref_pos.min() - pos.min()
    if (section, wire) == ("all", "1"):
        where, fix = "", f"give the metres to add, e.g. --campaign-offset {y}:{add_m:g}"
    else:
        # the option moves that year's campaign of every series, not of this one
        where = f"section {section!r}, wire {wire!r}: "
        fix = (
            f"add {add_m:g} m to them in the file; "
            f"--campaign-offset {y}:{add_m:g} would move the {y} campaign of every section"
        )
    return InputError(
        f"{where}the {y} campaign lies at {pos.min():.1f} to {pos.max():.1f} m and "
        f"shares no bin with the reference campaign {reference.year} ({ref_pos.min():.1f} "
        f"to {ref_pos.max():.1f} m); expected campaigns of one stretch (if its "
        f"positions count from another origin, {fix})"
    )


def _edge_reach_m(
    lags: np.ndarray, curve: np.ndarray | None, max_shift_m: float, sampling_interval_m: float
) -> float | None:
    """The search's reach [m] where the stretch caps it below ``max_shift_m`` and the
    best match lies within EDGE_M of its end: the peak may be the edge of a better one
    beyond it."""
    if curve is None or lags[-1] >= np.ceil(max_shift_m / sampling_interval_m):
        return None
    reach = int(lags[-1]) - abs(int(lags[int(np.argmax(curve))]))
    return float(lags[-1] * sampling_interval_m) if reach * sampling_interval_m <= EDGE_M else None


def _rival_match(
    reference: Reference,
    campaign: Campaign,
    lags: np.ndarray,
    curve: np.ndarray | None,
    placed: tuple[float, float],
) -> tuple[float, float] | None:
    """An offset [m] more than AMBIGUITY_EXCLUSION_M from the one ``placed`` (offset,
    correlation) that matches almost as well, and its correlation; None if none."""
    other = runner_up(lags, curve, reference.sampling_interval_m, AMBIGUITY_EXCLUSION_M)
    if other is None or other[2] < other[0] - AMBIGUITY_MARGIN:
        return None
    # refined as the offset used is, so that the two correlations compare
    rival_m, rival_corr = reference.refined_at(campaign, other[1])
    if (
        abs(rival_m - placed[0]) > AMBIGUITY_EXCLUSION_M
        and rival_corr >= placed[1] - AMBIGUITY_MARGIN
    ):
        # kept even where the rival refines a little higher: swapping to it put more
        # offsets a dropper spacing off on the stretches measured above (the search's
        # overlap weighting favours the smaller offset, as GPS errors are)
        return rival_m, rival_corr
    return None


def _matches_beyond(
    reference: Reference,
    campaign: Campaign,
    profile_mm: np.ndarray,
    correlation: float,
    max_shift_m: float,
) -> tuple[tuple[float, float] | None, ...]:
    """The far, mirrored and other-origin matches (offset [m], correlation) of a
    campaign whose resampled ``profile_mm`` correlates ``correlation`` at the offset
    found inside the search; None for each not found."""
    dx = reference.sampling_interval_m
    # The same over every offset the line allows: a campaign whose GPS is off by more
    # than the search finds a poor match inside it and gives no other sign.
    far = None
    wide_m, wide_corr = estimate_shift(reference.profile_mm, profile_mm, dx, np.inf)
    if abs(wide_m) > max_shift_m and wide_corr >= correlation + FAR_MATCH_MARGIN:
        far = reference.searched(campaign, profile_mm, abs(wide_m) + dx)
    # And with the positions reversed, about the campaign's own centre.
    centre_sum = float(campaign.positions_m.min() + campaign.positions_m.max())
    mirrored, _ = reference.resampled(campaign.mirrored())
    back_m, back_corr = estimate_shift(reference.profile_mm, mirrored, dx, np.inf)
    if back_corr >= max(correlation, far[1] if far else -1.0) + FAR_MATCH_MARGIN:
        return far, (centre_sum + back_m, back_corr), None
    if far is not None or correlation >= ORIGIN_SEARCH_BELOW:
        return far, None, None
    # Positions counted from another origin, overlapping the reference in part.
    lags, curve = overlap_correlation_by_lag(
        reference.profile_mm, profile_mm, dx, ORIGIN_MIN_OVERLAP_M
    )
    origin_m, origin_corr = peak_shift(lags, curve, dx)
    beyond = abs(origin_m) > (reference.profile_mm.size // 4) * dx  # the far search's reach
    if beyond and origin_corr >= max(ORIGIN_MATCH, correlation + FAR_MATCH_MARGIN):
        return None, None, (origin_m, origin_corr)
    return None, None, None


def placed_by_estimate(
    reference: Reference, campaign: Campaign, max_shift_m: float, section: str, wire: str
) -> Placement:
    """A campaign placed at its estimated offset, with the better matches beyond the
    search (far, mirrored, from another origin) and the doubts inside it noted."""
    dx = reference.sampling_interval_m
    profile, profile_min = reference.resampled(campaign)
    if not (np.isfinite(profile).any() or np.isfinite(profile_min).any()):
        raise _off_stretch_error(reference, campaign, section, wire)
    lags, curve = correlation_by_lag(reference.profile_mm, profile, dx, max_shift_m)
    shift_m, corr = reference.refined_at(campaign, peak_shift(lags, curve, dx)[0])
    far, mirror, origin = _matches_beyond(reference, campaign, profile, corr, max_shift_m)
    return Placement(
        shift_m,
        corr,
        flat=is_flat(profile, dx),
        far=far,
        mirror=mirror,
        origin=origin,
        ambiguous=_rival_match(reference, campaign, lags, curve, (shift_m, corr)),
        edge_m=_edge_reach_m(lags, curve, max_shift_m, dx),
    )


def given_distances(
    years: np.ndarray,
    placed: Mapping[int, Placement],
    avg_mm: np.ndarray,
    min_mm: np.ndarray,
    ref_year: int,
) -> dict[int, tuple[float, float, float, float]]:
    """Given offsets within the search that lie farther from the estimate than a worn
    pattern moving along the wire explains (the ``given_distance`` of
    :class:`~cwa.analysis.alignment.AlignedSeries`), the loss weighed on ``avg_mm``
    (else ``min_mm``), the campaigns of ``years`` resampled at their offsets, shape
    (n_years, n_bins) [mm]."""
    row = {int(y): i for i, y in enumerate(years)}
    distance = {}
    for y, p in placed.items():
        if p.estimate is None:
            continue
        i, i_ref = row[y], row[ref_year]
        kind = avg_mm if np.isfinite(avg_mm[i] - avg_mm[i_ref]).any() else min_mm
        since = kind[i_ref] - kind[i]
        if not np.isfinite(since).any():
            continue  # no bin measured in both: nothing to weigh the distance by
        loss_mm = max(float(np.nanmean(since)), 0.0)
        allowed_m = GIVEN_DISTANCE_BASE_M + GIVEN_DISTANCE_M_PER_MM * loss_mm
        estimate_m, estimate_corr = p.estimate
        if abs(p.shift_m - estimate_m) > allowed_m:
            distance[y] = (float(estimate_m), float(estimate_corr), allowed_m, loss_mm)
    return distance
