"""The catenary structure along a survey: supports, droppers, midspans, location classes.

Survey positions become model positions by adding ``survey_offset_m``, the model
position of the survey's 0 m; by default the start of the catenary's analysed section
(REFERENCE.md §5, as ``cwa simulate --wear``). The location classes are those of the
wear results (:func:`cwa.wear.locations.location_classes`): ``support`` within ±1 m of
a support, ``midspan`` within ±1 m of midspan, ``dropper`` within ±0.5 m of a dropper,
``other`` elsewhere, in that order of precedence where windows overlap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cwa.errors import InputError
from cwa.sim.model import Catenary
from cwa.sim.offsets import spans_hint
from cwa.wear.locations import LOCATION_CLASSES, distance_to_nearest_m, location_classes

__all__ = [
    "LOCATION_CLASSES",
    "StructurePositions",
    "distance_to_nearest_m",
    "model_position_m",
    "structure_positions",
    "survey_location_classes",
]


@dataclass(frozen=True)
class StructurePositions:
    """Positions of the catenary's structure in survey coordinates.

    Attributes
    ----------
    support_m, dropper_m, midspan_m : ndarray
        Supports (steady arms), droppers and midspans of the whole line [m], in survey
        coordinates (so those before the survey's 0 m are negative).
    span_m : float
        Span length [m].
    dropper_spacing_m : float
        Median distance between neighbouring droppers of a span [m] (NaN with fewer
        than two droppers a span).
    survey_offset_m : float
        Model position of the survey's 0 m [m].
    """

    support_m: np.ndarray
    dropper_m: np.ndarray
    midspan_m: np.ndarray
    span_m: float
    dropper_spacing_m: float
    survey_offset_m: float


def _offset(catenary: Catenary, survey_offset_m: float | None) -> float:
    offset = catenary.analysed_section_m[0] if survey_offset_m is None else survey_offset_m
    if not np.isfinite(offset):
        raise InputError(f"survey_offset_m must be finite, got {survey_offset_m}")
    return float(offset)


def model_position_m(
    position_m, catenary: Catenary, survey_offset_m: float | None = None
) -> np.ndarray:
    """Model positions [m] of survey positions ``position_m`` [m].

    Raises
    ------
    InputError
        A position outside the simulated line (first to last support).
    """
    x = np.asarray(position_m, dtype=float) + _offset(catenary, survey_offset_m)
    if not np.all(np.isfinite(x)):
        raise InputError("survey positions must be finite")
    if x.size and (x.min() < 0.0 or x.max() > catenary.length_m):
        raise InputError(
            f"the survey covers model positions {x.min():.1f}–{x.max():.1f} m, outside the "
            f"simulated line 0–{catenary.length_m:.1f} m of {catenary.name}; "
            + _placement_hint(x - _offset(catenary, survey_offset_m), catenary)
        )
    return x


def _placement_hint(position_m: np.ndarray, catenary: Catenary) -> str:
    """What ``--survey-offset-m`` would place survey positions ``position_m`` on the line.

    A survey in line chainage (45 000 m …) lands far off the model by default; the
    hint puts its first bin where a survey starting at 0 m goes by default, the start
    of the analysed section, or as near as the line's end allows.
    """
    first, last = float(position_m.min()), float(position_m.max())
    if last - first > catenary.length_m:
        spans = math.ceil((last - first) / catenary.span_m - 1e-9)
        return (
            f"the survey spans {last - first:.1f} m, more than the simulated line; "
            f"{spans_hint(spans, catenary)} makes a line that holds it"
        )
    start = catenary.analysed_section_m[0]
    offset = min(start - first, catenary.length_m - last)
    where = (
        "the start of the analysed section"
        if offset == start - first
        else "its last bin at the line's end"
    )
    return (
        # positional: a chainage of 1 000 km is not written 1e+06
        f"--survey-offset-m {np.format_float_positional(round(offset, 3), trim='-')} puts "
        "its first bin at model position "
        f"{first + offset:.1f} m ({where})"
    )


def structure_positions(
    catenary: Catenary, survey_offset_m: float | None = None
) -> StructurePositions:
    """Supports, droppers and midspans of a catenary in survey coordinates [m]."""
    offset = _offset(catenary, survey_offset_m)
    starts = catenary.span_m * np.arange(catenary.n_spans)
    droppers_in_span = np.asarray(catenary.dropper_positions_m, dtype=float)
    droppers = (starts[:, None] + droppers_in_span[None, :]).ravel()
    spacing = float(np.median(np.diff(droppers_in_span))) if droppers_in_span.size > 1 else np.nan
    return StructurePositions(
        support_m=catenary.span_m * np.arange(catenary.n_spans + 1) - offset,
        dropper_m=droppers - offset,
        midspan_m=starts + 0.5 * catenary.span_m - offset,
        span_m=float(catenary.span_m),
        dropper_spacing_m=spacing,
        survey_offset_m=offset,
    )


def survey_location_classes(
    position_m, catenary: Catenary, survey_offset_m: float | None = None
) -> np.ndarray:
    """Location class (:data:`LOCATION_CLASSES`) of every survey position [m]."""
    return location_classes(
        model_position_m(position_m, catenary, survey_offset_m),
        catenary.span_m,
        catenary.n_spans,
        catenary.dropper_positions_m,
    )
