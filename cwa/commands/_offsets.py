"""``--campaign-offset YEAR:M``: campaign offsets the user knows, for analyze, report and compare.

Not a sub-command. Campaign positions come from GPS, so each campaign's offset is
normally estimated by correlating its profile with the reference campaign's
(:mod:`cwa.analysis.alignment`). Where an offset is known instead, say from the support
positions the measuring car logged, it should be used: under heavy one-way wear the
worn pattern moves along the wire from year to year and the correlation follows the
pattern, not the wire (docs/noise-floor.md).
"""

from __future__ import annotations

import math

from cwa.errors import InputError

OPTION = "--campaign-offset"
UNCERTAINTY_OPTION = "--campaign-offset-uncertainty-m"


def add_campaign_offset_argument(p) -> None:
    p.add_argument(
        OPTION,
        action="append",
        default=None,
        metavar="YEAR:M",
        help="known offset of a campaign [m] (e.g. from logged support positions): the "
        "distance added to its reported positions to bring it onto the reference "
        "campaign's, used instead of the estimated one; repeat for several campaigns",
    )


MAX_SHIFT_OPTION = "--max-shift-m"


def add_max_shift_argument(p) -> None:
    from cwa.analysis.alignment import DEFAULT_MAX_SHIFT_M

    p.add_argument(
        MAX_SHIFT_OPTION,
        type=float,
        default=DEFAULT_MAX_SHIFT_M,
        metavar="M",
        help="largest campaign offset the alignment searches [m] (default "
        f"{DEFAULT_MAX_SHIFT_M:g}: GPS errors of a few metres); a campaign that matches far "
        "better beyond it is named in a warning",
    )


def max_shift_from_args(args) -> float:
    """``--max-shift-m``, checked: a positive finite distance."""
    value = args.max_shift_m
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{MAX_SHIFT_OPTION}: expected a positive distance [m], got {value:g}")
    return float(value)


def add_offset_uncertainty_argument(p) -> None:
    p.add_argument(
        UNCERTAINTY_OPTION,
        type=float,
        default=None,
        metavar="M",
        help=f"uncertainty [m] of the offsets given with {OPTION}, for the noise floor "
        "(default that of an estimated offset, a twentieth of the bin)",
    )


def offset_uncertainty_from_args(args) -> float | None:
    """``--campaign-offset-uncertainty-m``, checked: finite, >= 0, with offsets given."""
    value = args.campaign_offset_uncertainty_m
    if value is None:
        return None
    if not args.campaign_offset:
        raise InputError(f"{UNCERTAINTY_OPTION}: give the offsets it describes ({OPTION})")
    if not (math.isfinite(value) and value >= 0):
        raise InputError(f"{UNCERTAINTY_OPTION}: expected an uncertainty >= 0 m, got {value:g}")
    return float(value)


def parse_campaign_offsets(values: list[str] | None) -> dict[int, float] | None:
    """The ``{year: offset_m}`` of the repeated option, None when it was not given.

    Raises
    ------
    InputError
        A value that is not ``YEAR:METRES`` with a finite offset, or a year given twice.
    """
    if not values:
        return None
    offsets: dict[int, float] = {}
    for text in values:
        year_text, sep, metres_text = text.partition(":")
        try:
            year, metres = int(year_text), float(metres_text)
        except ValueError:
            year, metres = None, math.nan
        if not sep or year is None or not math.isfinite(metres):
            raise InputError(
                f"{OPTION} {text!r}: expected YEAR:METRES, e.g. 2022:0.4 (metres added to "
                "that campaign's reported positions)"
            )
        if year in offsets:
            raise InputError(f"{OPTION}: campaign {year} is given twice")
        offsets[year] = metres
    return offsets


def check_campaign_offsets(
    offsets: dict[int, float] | None, years: set[int], reference_year: int | None
) -> None:
    """Refuse offsets for campaigns the survey does not have, or a moved reference.

    Parameters
    ----------
    offsets : dict of int to float or None
        As :func:`parse_campaign_offsets` returns.
    years : set of int
        Campaign years of the survey (as far as it is used).
    reference_year : int or None
        ``--reference-year``; by default the first campaign is the reference.
    """
    if not offsets:
        return
    missing = sorted(y for y in offsets if y not in years)
    if missing:
        listed = ", ".join(str(y) for y in sorted(years))
        raise InputError(
            f"{OPTION}: no campaign {', '.join(map(str, missing))} in the survey ({listed})"
        )
    reference = min(years) if reference_year is None else reference_year
    if offsets.get(reference, 0.0) != 0.0:
        raise InputError(
            f"{OPTION} {reference}:{offsets[reference]:g}: {reference} is the reference "
            "campaign, whose offset is 0 m by definition; give the others relative to it"
        )
