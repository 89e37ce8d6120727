"""Contact offsets from a thickness survey (REFERENCE.md §5 conventions)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from cwa.errors import InputError
from cwa.sim.model import ContactOffset


def spans_hint(spans: int, catenary) -> str:
    """The ``--config`` keys that give ``catenary`` an analysed section of ``spans`` spans.

    The lead-in and lead-out spans before and after the analysed section are kept, so
    the pantograph still settles before it and the wave reflected at the line's end
    stays out of it.
    """
    lead_in = catenary.analysed_spans[0] - 1
    lead_out = catenary.n_spans - catenary.analysed_spans[1]
    return (
        f"n_spans = {lead_in + spans + lead_out} and analysed_spans = "
        f"[{lead_in + 1}, {lead_in + spans}] in the [catenary] table of a --config TOML"
    )


def _one_series(survey: pd.DataFrame, section: str | None, wire: str | None) -> pd.DataFrame:
    """The rows of the chosen section and wire; InputError when a choice is needed or wrong."""
    df = survey
    for column, chosen in (("section", section), ("wire", wire)):
        present = df[column].unique().tolist()
        if chosen is not None:
            if chosen not in present:
                raise InputError(f"the survey has no {column} {chosen!r}; it has {present}")
            df = df[df[column] == chosen]
        elif len(present) > 1:
            raise InputError(
                f"the survey holds several {column}s {present}; choose one with --{column}"
            )
    return df


def latest_campaign(
    survey: pd.DataFrame, section: str | None = None, wire: str | None = None
) -> int:
    """The latest campaign with an average thickness in the chosen series.

    The wire as it is now is the usual starting point of a simulation or an evolution,
    so it is the campaign used when none is named.

    Raises
    ------
    InputError
        No campaign of the series has an average thickness, or a section or wire must be
        chosen (as :func:`wear_offset_from_survey`).
    """
    df = _one_series(survey, section, wire).dropna(subset=["avg_thickness_mm"])
    if df.empty:
        raise InputError("the survey has no campaign with an average thickness")
    return int(df["year"].max())


def wear_offset(position_m: np.ndarray, loss_mm: np.ndarray, line_length_m: float) -> ContactOffset:
    """A measured thickness loss as the simulator's wear offset over the whole line.

    Gaps are interpolated, the end values held beyond the survey and a negative loss
    (noise on a new wire) taken as 0. The wire goes on where the survey stops, worn much
    as it was there: dropping the offset to zero would put a step of the whole loss
    (about 1 mm on the example survey, 50 N through K_c) into the force just where the
    survey ends, which is also where the analysed section ends. ``cwa compare``,
    ``cwa evolve --survey`` and ``cwa simulate --wear`` all take the wire this way.

    Parameters
    ----------
    position_m : model positions of the bins [m], increasing.
    loss_mm : thickness loss of the bins [mm] (NaN for gaps).
    line_length_m : length of the modelled line [m].
    """
    finite = np.isfinite(loss_mm)
    if finite.sum() < 2:
        raise InputError("a campaign needs at least two measured bins")
    grid = np.union1d(np.array([0.0, line_length_m]), position_m[finite])
    grid = grid[(grid >= 0.0) & (grid <= line_length_m)]
    values = np.interp(grid, position_m[finite], loss_mm[finite])
    return ContactOffset(grid, np.maximum(values, 0.0))


def wear_offset_from_survey(
    survey: pd.DataFrame,
    year: int,
    nominal_thickness_mm: float,
    survey_offset_m: float,
    section: str | None = None,
    wire: str | None = None,
) -> ContactOffset:
    """Thickness loss z_w(x) = nominal − average thickness of one campaign, in model positions.

    Parameters
    ----------
    survey : tidy survey table (:func:`cwa.survey.read_survey`).
    year : campaign to use (:func:`latest_campaign` gives the wire as it is now).
    nominal_thickness_mm : thickness of the new wire [mm].
    survey_offset_m : model position of the survey's 0 m [m].
    section, wire : which series, needed only when the survey holds several.

    Returns
    -------
    ContactOffset : loss [mm] at the bins' model positions [m]; bins without data are
        dropped (the offset is interpolated linearly across them). Zero beyond the
        survey, as :func:`check_coverage` needs it; :func:`wear_offset` holds the ends
        for a simulation.
    """
    df = survey[survey["year"] == year]
    if df.empty:
        years = sorted(survey["year"].unique().tolist())
        raise InputError(f"the survey has no campaign {year}; it has {years}")
    df = _one_series(df, section, wire)
    df = df.dropna(subset=["avg_thickness_mm"]).sort_values("position_m")
    if len(df) < 2:
        raise InputError(f"campaign {year} has fewer than two bins with an average thickness")
    position = survey_offset_m + df["position_m"].to_numpy(float)
    loss = nominal_thickness_mm - df["avg_thickness_mm"].to_numpy(float)
    return ContactOffset(position, loss)


def check_coverage(
    offset: ContactOffset,
    section_m: tuple[float, float],
    max_gap_m: float = 2.0,
    survey_offset_m: float | None = None,
    catenary=None,
) -> None:
    """Raise InputError unless the offset's samples cover the section without long gaps.

    Parameters
    ----------
    offset : the contact offset.
    section_m : start and end of the analysed section [m].
    max_gap_m : longest tolerated gap [m]: the length of missing bins between two
        samples (their distance less one bin, as the analysis counts gaps it may bridge),
        and the distance from the section ends to the first/last sample. Inside such a
        gap the offset is interpolated linearly.
    survey_offset_m : the model position of the survey's 0 m that placed it [m]; given,
        a survey that misses the section is told the ``--survey-offset-m`` that would
        place its first bin at the section's start (a survey in line chainage, say).
    catenary : the line, :class:`cwa.sim.model.Catenary`; given, a survey shorter than
        the section is told the analysed spans it would cover.
    """
    start, end = section_m
    x = offset.position_m
    if x[0] > start + max_gap_m or x[-1] < end - max_gap_m:
        hint = "adjust --survey-offset-m"
        if x[-1] - x[0] < end - start - 2.0 * max_gap_m:
            hint = f"the survey spans {x[-1] - x[0]:.1f} m, less than the section"
            if catenary is not None:
                spans = math.floor((x[-1] - x[0] + 2.0 * max_gap_m) / catenary.span_m)
                hint += (
                    f"; {spans_hint(spans, catenary)} makes a section it covers"
                    if spans
                    else f", less than a span ({catenary.span_m:g} m)"
                )
        elif survey_offset_m is not None:
            placed = survey_offset_m + start - x[0]
            # positional: a chainage of 1 000 km is not written 1e+06
            hint = (
                f"--survey-offset-m {np.format_float_positional(round(placed, 3), trim='-')} "
                "puts its first bin at the section's start"
            )
        raise InputError(
            f"the wear survey covers {x[0]:.1f}–{x[-1]:.1f} m of the model but the analysed "
            f"section is {start:.1f}–{end:.1f} m; {hint}"
        )
    inside = x[(x >= start) & (x <= end)]
    if inside.size > 2:
        step = np.diff(inside)
        missing = step - np.median(step)
        if missing.max() > max_gap_m + 1e-9:
            k = int(np.argmax(missing))
            raise InputError(
                f"the wear survey misses {missing[k]:.1f} m after {inside[k]:.1f} m of the "
                f"model (at most {max_gap_m:g} m of missing bins is bridged)"
            )
