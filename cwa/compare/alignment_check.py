"""A check of the survey's alignment against the base model's forecast of each campaign.

Under heavy one-way wear the worn pattern moves downstream from year to year and the
correlation alignment follows it (:mod:`cwa.compare.noise_floor`). The base model's
forecast of each campaign carries that movement as the model sees it; where a
campaign lines up away from where the alignment put it, the comparison says so, and
reports the noise floor with those offsets beside the survey's own
(:func:`check_alignment` runs the check as the comparison does).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from cwa.analysis.alignment import AlignedSeries
from cwa.analysis.correlation import estimate_shift
from cwa.analysis.grid import resample_to_grid
from cwa.compare.noise_floor import NoiseFloor, offsets_since_reference, yearly_loss_noise_floor

#: Gap between the alignment and the model's forecast worth a warning [m]: a fifth of
#: the 0.5 m bin, twice what the correlation alignment achieves on a lightly worn wire.
ALIGNMENT_CHECK_M = 0.1
#: Ratio of the floor with the alignment check to the survey's own floor worth a note
#: [-]: the 20 % issue 5 allows the floor against the actual measurement error.
CHECKED_FLOOR_RATIO = 1.2
#: What a user can do about it: campaign offsets known from outside the thickness
#: (logged support positions) keep the alignment on the wire (docs/noise-floor.md).
OFFSET_REMEDY = (
    "if the measuring car logged support positions, give each campaign's offset: "
    "--campaign-offset YEAR:M, or align_survey(..., known_shift_m=...) in Python"
)


def misplaced_campaigns(
    alignment_check_m: Mapping[int, float], series: AlignedSeries
) -> dict[int, float]:
    """Campaigns the alignment check puts more than :data:`ALIGNMENT_CHECK_M` off [m].

    The check holds each campaign against the one before; a campaign's offset from where
    the alignment put it is their sum since the series' reference campaign, by year
    (:func:`cwa.compare.noise_floor.offsets_since_reference`). A flat campaign is left out:
    with no texture, where it sits hardly changes its losses, and the check cannot
    place it either.
    """
    if not alignment_check_m:
        return {}
    years = [int(y) for y in series.years]
    total = offsets_since_reference(alignment_check_m, years, series.reference_year)
    skip = {series.reference_year, *series.flat_years}
    return {y: g for y, g in total.items() if y not in skip and abs(g) > ALIGNMENT_CHECK_M}


def checked_floor_notes(noise: NoiseFloor, checked: NoiseFloor) -> list[str]:
    """Notes for the pairs whose floor with the alignment check is well above their own.

    Small gaps of :func:`forecast_alignment_check` (below :data:`ALIGNMENT_CHECK_M`)
    add up over the campaigns: a pair whose campaigns sit 0.1–0.2 m off the wire has a
    larger error than its floor says although no single gap is worth a warning. On the
    null trial of seed 601 (:mod:`cwa.trials`) the last pair's floor is 0.101 mm against
    an actual error of 0.175 mm, its checked floor 0.139 mm (a note); on seed 603 two
    pairs get a note, one of them (checked 0.135 mm, actual 0.125 mm) an over-estimate.
    When the base model misses an effect its forecast is biased too, so the note says
    both.
    """
    notes = []
    for own, with_check in zip(noise.pairs, checked.pairs, strict=True):
        ratio = with_check.total_mm / own.total_mm
        if ratio > CHECKED_FLOOR_RATIO:
            y0, y1 = own.years
            notes.append(
                f"pair {y0}–{y1}: with the base model's alignment check the noise floor is "
                f"{with_check.total_mm:.3f} mm, {ratio:.1f}× the survey's own "
                f"{own.total_mm:.3f} mm: the worn pattern probably moved along the wire and "
                "the alignment followed it (heavy one-way wear), or the base model misses an "
                "effect; residuals near the survey's floor may be measurement error "
                f"({OFFSET_REMEDY})"
            )
    return notes


def forecast_alignment_check(
    series: AlignedSeries, measured_mm: np.ndarray, modelled_mm: np.ndarray
) -> dict[int, float]:
    """Where each later campaign lines up against the base model's forecast of it [m].

    Campaigns are aligned by correlating thickness profiles (:mod:`cwa.analysis.
    alignment`). Under heavy wear the worn pattern moves downstream from year to year
    (a worn spot raises the force just after it), and the correlation follows the
    pattern rather than the wire. The forecast of campaign k+1 is campaign k minus the
    modelled loss of the interval (``modelled_mm``, the fitted base model's prediction in
    the comparison, scaled to the measured mean loss); it carries the pattern's movement
    as the model sees it. The forecasts are chained from the reference campaign (on the
    wire by definition), forward in time and, where a later campaign is the reference,
    backward too (campaign k is then forecast as k+1 plus the loss between them):
    campaign k enters the forecast of its neighbour at the place its own forecast put
    it, since a misplaced campaign would pass its error on as half-relative,
    half-absolute (on the null trial of seed 601, :mod:`cwa.trials`, the noise-free
    loss as forecast finds the campaigns' true offset errors of 0.081, 0.135 and 0.188 m
    as 0.065, 0.133 and 0.203 m chained, and as 0.060, 0.149 and 0.244 m summed from
    unchained forecasts). A link without a usable forecast (fewer than ten bins, or no
    modelled loss) ends the chain in that direction. The returned offsets are a check
    on the alignment, not a correction: a model missing an effect forecasts a biased
    pattern too.

    Parameters
    ----------
    series : AlignedSeries
    measured_mm : ndarray, shape (intervals, bins)
        Measured yearly loss [mm] (:func:`cwa.compare.scores.yearly_loss_mm`).
    modelled_mm : ndarray, shape (intervals, bins)
        The model's loss of each interval [mm]; only its shape matters.

    Returns
    -------
    dict of int to float
        Offset [m] of each campaign (the second on) against the one before, both placed
        by the chain: the distance to add to its aligned positions, less the previous
        campaign's; their sum since the reference is the campaign's own offset
        (:func:`cwa.compare.noise_floor.offsets_since_reference`). Years the chain did not
        reach are left out.
    """
    dx = float(series.sampling_interval_m)
    years = [int(y) for y in series.years]
    modelled_mm = np.asarray(modelled_mm, dtype=float)

    def interval_loss(k):
        """The modelled loss of interval k scaled to the measured mean, or None."""
        ok = np.isfinite(measured_mm[k]) & np.isfinite(modelled_mm[k])
        if ok.sum() < 10 or not np.nanmean(modelled_mm[k][ok]) > 0:
            return None
        return float(np.mean(measured_mm[k][ok]) / np.mean(modelled_mm[k][ok])) * modelled_mm[k]

    def place(k, forecast):
        """Where campaign k lines up against its forecast: offset [m] and its profile."""
        position, avg, low = series.reported[years[k]]
        profile, _ = resample_to_grid(position, avg, low, series.position_m, dx)
        gap, _ = estimate_shift(forecast, profile, dx, 4.0 * dx)
        # once more on the moved profile, as the alignment itself refines its offset
        moved, _ = resample_to_grid(position + gap, avg, low, series.position_m, dx)
        extra, _ = estimate_shift(forecast, moved, dx, 2.0 * dx)
        gap += extra
        placed, _ = resample_to_grid(position + gap, avg, low, series.position_m, dx)
        return float(gap), placed

    ref = years.index(int(series.reference_year))
    offset = {years[ref]: 0.0}
    placed = series.avg_thickness_mm[ref]
    for k in range(ref, len(modelled_mm)):  # forward: campaign k+1 from k
        loss = interval_loss(k)
        if loss is None:
            break  # the chain needs every link
        offset[years[k + 1]], placed = place(k + 1, placed - loss)
    placed = series.avg_thickness_mm[ref]
    for k in range(ref - 1, -1, -1):  # backward: campaign k from k+1
        loss = interval_loss(k)
        if loss is None:
            break
        offset[years[k]], placed = place(k, placed + loss)
    return {
        years[k]: offset[years[k]] - offset[years[k - 1]]
        for k in range(1, len(years))
        if years[k] in offset and years[k - 1] in offset
    }


def check_alignment(
    series: AlignedSeries,
    measured: np.ndarray,
    forecast_mm: np.ndarray,
    noise: NoiseFloor,
    given_sigma_m: float,
) -> tuple[dict[int, float], dict[int, float], NoiseFloor | None, list[str]]:
    """The alignment check against the base model's forecast [mm] of every interval
    (:mod:`cwa.compare.alignment_check`): each campaign's offset from it [m], the
    campaigns it would place elsewhere [m], the noise floor with its offsets, and
    notes. Not run where campaign offsets were given (``given_sigma_m``: their
    uncertainty [m], which the notes state)."""
    notes: list[str] = []
    given = [int(y) for y in series.given_years]
    alignment_check: dict[int, float] = {}
    misplaced: dict[int, float] = {}
    noise_checked = None
    if given:
        # The check looks for an alignment that followed a moving pattern; a campaign
        # placed where the user says is on the wire, and would show the pattern's own
        # movement as an offset.
        notes.append(
            f"campaign offsets given for {', '.join(map(str, given))}: the alignment check "
            "against the base model's forecast is not run; the noise floor takes each "
            f"given offset as uncertain by {given_sigma_m:g} m"
        )
    else:
        alignment_check = forecast_alignment_check(series, measured, forecast_mm)
        noise_checked = yearly_loss_noise_floor(series, relative_shift_m=alignment_check)
        misplaced = misplaced_campaigns(alignment_check, series)
        for year, gap in misplaced.items():
            notes.append(
                f"campaign {year}: the base model's forecast of it lines up {gap:+.2f} m from "
                "where the alignment put it; the wear pattern may have moved along the wire "
                "(heavy wear grows downstream) and the alignment followed it, an error the "
                f"noise floor does not include ({OFFSET_REMEDY})"
            )
        notes.extend(checked_floor_notes(noise, noise_checked))
    return alignment_check, misplaced, noise_checked, notes
