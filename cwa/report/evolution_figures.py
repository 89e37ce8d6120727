"""Figures of a wear evolution (seed wear-model-bucca Figs 13–15).

Each function takes an :class:`cwa.wear.evolution.EvolutionResult` and returns a
:class:`matplotlib.figure.Figure`; saving is the caller's job
(:func:`cwa.report.figures.save_figures`).
"""

from __future__ import annotations

import numpy as np

from cwa.report.figures import A4_WIDTH_IN, plt, subplots
from cwa.wear.evolution import EvolutionResult

MAX_PROFILES = 7
_COLOURS = {"suspension": "#c0392b", "midspan": "#2471a3"}


def worn_area_history(result: EvolutionResult) -> plt.Figure:
    """Worn area and thickness under suspension and at midspan against time."""
    h = result.history()
    fig, (ax_area, ax_thick) = subplots(1, 2, figsize=(A4_WIDTH_IN, 3.0), constrained_layout=True)
    for where, colour in _COLOURS.items():
        label = "under suspension" if where == "suspension" else "at midspan"
        ax_area.plot(
            h["months"], h[f"worn_area_mm2_{where}"], "o-", ms=3, color=colour, label=label
        )
        ax_thick.plot(
            h["months"], h[f"thickness_mm_{where}"], "o-", ms=3, color=colour, label=label
        )
    ax_thick.plot(h["months"], h["min_thickness_mm"], "--", color="0.3", label="thinnest bin")
    if h["min_thickness_mm"].min() < result.threshold_mm + 0.5:
        ax_thick.axhline(result.threshold_mm, color="k", lw=0.8, label="threshold")
    ax_area.set(xlabel="months", ylabel="worn area [mm²]", title="Worn area of one wire")
    ax_thick.set(xlabel="months", ylabel="thickness [mm]", title="Residual thickness")
    ax_area.legend(fontsize=8)
    ax_thick.legend(fontsize=8)
    return fig


def thickness_profiles(
    result: EvolutionResult,
    max_profiles: int = MAX_PROFILES,
    survey_origin_m: float | None = None,
) -> plt.Figure:
    """Residual thickness along the analysed section at up to ``max_profiles`` states.

    Positions are the model's, or the survey's when ``survey_origin_m`` (the model
    position of the survey's 0 m [m]) is given: a wire started from a survey is drawn
    where the survey has it.
    """
    sel = result.in_section
    x = result.position_m[sel] - (0.0 if survey_origin_m is None else survey_origin_m)
    n = result.months.size
    states = np.unique(np.linspace(0, n - 1, min(max_profiles, n)).round().astype(int))
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, states.size))
    fig, ax = subplots(figsize=(A4_WIDTH_IN, 3.0), constrained_layout=True)
    for where, shade in (("support", "#f5b7b1"), ("midspan", "#aed6f1")):
        ax.fill_between(
            x,
            0,
            1,
            where=result.location_class[sel] == where,
            color=shade,
            alpha=0.5,
            transform=ax.get_xaxis_transform(),
            lw=0,
            label="under suspension" if where == "support" else "at midspan",
        )
    for colour, k in zip(colours, states, strict=True):
        ax.plot(
            x,
            result.thickness_mm[k, sel],
            lw=0.9,
            color=colour,
            label=f"{result.months[k]:g} months",
        )
    if result.thickness_mm[:, sel].min() < result.threshold_mm + 0.5:
        ax.axhline(result.threshold_mm, color="k", lw=0.8, label="threshold")
    ax.set(
        xlabel="position [m]" if survey_origin_m is None else "survey position [m]",
        ylabel="thickness [mm]",
        title="Thickness along the analysed section",
    )
    # beside the axes: inside, it hid the thinnest bins of the later states
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return fig


def evolution_figures(
    result: EvolutionResult, survey_origin_m: float | None = None
) -> dict[str, plt.Figure]:
    """The evolution figures by file stem: ``worn_area``, ``thickness_profiles`` (in the
    survey's positions when ``survey_origin_m`` [m] is given)."""
    return {
        "worn_area": worn_area_history(result),
        "thickness_profiles": thickness_profiles(result, survey_origin_m=survey_origin_m),
    }
