"""Warnings on the campaign offsets of an aligned series, and which campaigns they doubt.

:func:`cwa.analysis.alignment.align_series` places every campaign; where its texture
matches the reference far better elsewhere (beyond the search, with its positions
reversed), almost as well elsewhere inside it, best at the end of a search a short
stretch caps, hardly at all, or nowhere near a given offset, it records that on the
:class:`~cwa.analysis.alignment.AlignedSeries` instead of moving the campaign. This
module turns those records into one-line warnings (``alignment of YEAR: ...``) that say
what to do, and names the campaigns whose losses are then doubtful.
"""

from __future__ import annotations

import math

from cwa.analysis.alignment import AlignedSeries, compared_length_m, texture_rms_mm
from cwa.analysis.placement import EDGE_M

#: Below this correlation at the offset used, a campaign's offset is reported as
#: doubtful: campaigns of one wire correlate 0.72–0.98 on the trial surveys and
#: 0.70–0.89 on 32 example ones; unrelated profiles of 600 m reach about 0.1–0.2.
LOW_CORRELATION = 0.3
#: A campaign whose texture is this small [mm RMS] is nearly flat: a new wire measured to
#: 0.1 mm with 0.02–0.05 mm of coach noise has 0.01–0.06 mm, the worn campaigns of the
#: example survey 0.12–0.15 mm. Where it also correlates below LOW_CORRELATION its offset
#: is a guess, but one that hardly matters, as a flat campaign's does not.
NEAR_FLAT_MM = 0.05
#: A campaign that shares less than this [m] with the reference campaign, where the
#: reference covers more, is too short to place: the offsets searched reach past a
#: quarter of it (the limit the search of a whole short stretch keeps to, README), and
#: other stretches correlate about as well as its own: on 20 and 50 m cut from six
#: example surveys (±10 m searched) the right campaign correlated 0.42 and 0.48 at the
#: median, campaigns of elsewhere on the line 0.49 and 0.56 at their 95th percentile.
SHORT_STRETCH_M = 40.0


def _too_short(series: AlignedSeries, year: int) -> bool:
    length_m = compared_length_m(series, year)
    reference_m = compared_length_m(series, series.reference_year)
    # a whole short stretch loses at most the offset searched at either end
    return length_m < SHORT_STRETCH_M and length_m < reference_m - 2.0 * series.max_shift_m


def _is_low(series: AlignedSeries, year: int) -> bool:
    return series.correlation[year] < LOW_CORRELATION or _too_short(series, year)


def doubtful_years(series: AlignedSeries) -> list[int]:
    """Campaigns :func:`alignment_notes` warns of: probably placed at a wrong offset.

    A flat campaign other than the reference is not among them: with no texture, its
    offset hardly changes the losses it enters (its note says it was not estimated).
    """
    unplaced = set(series.flat_years) - {series.reference_year}
    low = {
        y
        for y in series.correlation
        if y != series.reference_year
        and y not in series.given_years
        and y not in unplaced
        and _is_low(series, y)
    }
    low -= set(_nearly_flat(series, low))
    named = set(series.far_match) | set(series.mirror_match) | set(series.given_mismatch)
    named |= set(series.origin_match)
    return sorted(named | set(series.given_distance) | low)


def _nearly_flat(series: AlignedSeries, years) -> list[int]:
    """Those of ``years`` (not the reference) whose texture is below :data:`NEAR_FLAT_MM`."""
    return [
        y
        for y in sorted(years)
        if y != series.reference_year and texture_rms_mm(series, y) < NEAR_FLAT_MM
    ]


def alignment_notes(series: AlignedSeries) -> list[str]:
    """Warnings on the campaign offsets of ``series``, one line each (``alignment of``)."""
    notes = []
    for year, (estimate_m, estimate_corr) in sorted(series.given_mismatch.items()):
        notes.append(
            f"alignment of {year}: the offset given ({year}:{series.shift_m[year]:g}) "
            f"correlates only {series.correlation[year]:.2f} with the "
            f"{series.reference_year} campaign's texture, where {estimate_m:+.2f} m would "
            f"correlate {estimate_corr:.2f}: check the value given (a typo, or the sign?)"
        )
    for year, (estimate_m, estimate_corr, allowed_m, loss_mm) in sorted(
        series.given_distance.items()
    ):
        notes.append(
            f"alignment of {year}: the offset given ({year}:{series.shift_m[year]:g}) lies "
            f"{abs(series.shift_m[year] - estimate_m):.2f} m from where its texture matches "
            f"the {series.reference_year} campaign's best ({estimate_m:+.2f} m, correlation "
            f"{estimate_corr:.2f} against {series.correlation[year]:.2f}); a worn pattern "
            f"moving along the wire explains at most {allowed_m:.2f} m at its "
            f"{loss_mm:.2f} mm mean loss since {series.reference_year}: check the value "
            "given (a typo?)"
        )
    for year, (centre_m, back_corr) in sorted(series.mirror_match.items()):
        notes.append(
            f"alignment of {year}: its positions seem to run the other way: with "
            f"{centre_m:.1f} m − position its texture matches the {series.reference_year} "
            f"campaign with correlation {back_corr:.2f}, against {series.correlation[year]:.2f}"
            f" at the {series.shift_m[year]:+.2f} m used; its losses and irregularities are "
            f"then wrong. Give that campaign's positions as {centre_m:.1f} − position_m"
        )
    for year, (far_m, far_corr) in sorted(series.far_match.items()):
        if year in series.mirror_match:
            continue
        notes.append(
            f"alignment of {year}: its texture matches the {series.reference_year} campaign "
            f"far better {far_m:+.2f} m away (correlation {far_corr:.2f}) than anywhere "
            f"within the ±{series.max_shift_m:g} m searched (best {series.correlation[year]:.2f}"
            f" at {series.shift_m[year]:+.2f} m, which is used): its positions are probably "
            f"off by more than the search; its losses and irregularities are then wrong. "
            f"Rerun with --max-shift-m {math.ceil(abs(far_m) + 1.0)} or --campaign-offset "
            f"{year}:{far_m:.2f}"
            # the option moves that year's campaign of every section, the search does not
            + (
                ""
                if series.section == "all"
                else f" (which moves the {year} campaign of every section)"
            )
        )
    for year, (origin_m, origin_corr) in sorted(series.origin_match.items()):
        notes.append(
            f"alignment of {year}: its texture matches the {series.reference_year} campaign "
            f"{origin_m:+.2f} m away (correlation {origin_corr:.2f} over the stretch they "
            f"then share), where the ±{series.max_shift_m:g} m searched found at best "
            f"{series.correlation[year]:.2f}: its positions probably count from another "
            "origin; its losses and irregularities are then wrong. Rerun with "
            f"--campaign-offset {year}:{origin_m:.2f}"
            + (
                ""
                if series.section == "all"
                else f" (which moves the {year} campaign of every section)"
            )
        )
    named = set(series.far_match) | set(series.mirror_match) | set(series.given_mismatch)
    named |= set(series.given_distance) | set(series.origin_match)
    doubtful = doubtful_years(series)
    if series.reference_year in series.flat_years:
        estimated = [y for y in doubtful if y not in named]
        if estimated:
            notes.append(
                f"alignment of {', '.join(map(str, estimated))}: not estimated: the reference "
                f"campaign {series.reference_year} is flat (no texture to correlate, as a new "
                "wire measured to the coach's resolution), so the offsets stay 0 m; give "
                "--campaign-offset, or align on a later campaign (--reference-year)"
            )
        named |= set(estimated)
    for year in series.flat_years:
        if year != series.reference_year and year not in named and year not in series.given_years:
            notes.append(
                f"alignment of {year}: not estimated: the campaign is flat (no texture to "
                "correlate), so its offset stays 0 m, which hardly matters to its losses; "
                "give --campaign-offset if it is known"
            )
            named.add(year)
    low = [
        y
        for y in series.correlation
        if y != series.reference_year
        and y not in series.given_years
        and y not in named
        and _is_low(series, y)
    ]
    for year in _nearly_flat(series, set(low) - set(series.flat_years)):
        notes.append(
            f"alignment of {year}: not estimated: the campaign is nearly flat (texture "
            f"{texture_rms_mm(series, year):.3f} mm RMS, as a new wire measured to 0.1 mm), "
            f"so the {series.shift_m[year]:+.2f} m found is a guess, which hardly matters to "
            "its losses; give --campaign-offset if it is known"
        )
        named.add(year)
    for year, (other_m, other_corr) in sorted(series.ambiguous_match.items()):
        if year in named or year in doubtful:
            continue
        notes.append(
            f"alignment of {year}: ambiguous: its texture matches the "
            f"{series.reference_year} campaign's about as well at {other_m:+.2f} m "
            f"(correlation {other_corr:.2f}) as at the {series.shift_m[year]:+.2f} m used "
            f"({series.correlation[year]:.2f}); on a short stretch, wear that repeats every "
            "dropper spacing matches itself a dropper spacing away. If the other offset is "
            "right, the campaign's losses and irregularities are wrong: give "
            "--campaign-offset if it is known"
        )
        named.add(year)
    for year, reach_m in sorted(series.edge_match.items()):
        if year in named or year in doubtful:
            continue
        notes.append(
            f"alignment of {year}: at the edge of the search: its best match, "
            f"{series.shift_m[year]:+.2f} m, lies within {EDGE_M:g} m of the ±{reach_m:g} m "
            "searched, a quarter of this short stretch; a better match may lie beyond, so "
            "the offset may be wrong: give --campaign-offset if it is known"
        )
        named.add(year)
    for year in doubtful:
        if year not in named:
            notes.append(_low_note(series, year))
    return notes


def _low_note(series: AlignedSeries, year: int) -> str:
    peak, ref = series.correlation[year], series.reference_year
    if _too_short(series, year):
        return (
            f"alignment of {year}: it shares only {compared_length_m(series, year):g} m with "
            f"the {ref} campaign, too short (under {SHORT_STRETCH_M:g} m) for its texture to "
            f"place it, so the {series.shift_m[year]:+.2f} m found (correlation {peak:.2f}) "
            "is a guess, and its losses and irregularities are wrong if it is: give "
            "--campaign-offset if it is known"
        )
    return (
        f"alignment of {year}: its texture correlates only {peak:.2f} with the {ref} "
        f"campaign's at the {series.shift_m[year]:+.2f} m found, so that offset is doubtful "
        "(was the wire replaced, or do the positions come from another stretch?)"
    )
