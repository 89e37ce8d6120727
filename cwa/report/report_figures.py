"""Figures that only the yearly report shows (the analysis figures are in :mod:`.figures`).

* :func:`profile_comparison`: this year's thickness profile drawn over the earlier ones;
* :func:`wear_trends`: yearly mean and lowest thickness with their fitted loss rates,
  projected to the replacement threshold;
* :func:`band_power_trend`: power of the structural spectral bands per campaign;
* :func:`irregularity_multiples`: small multiples of the minimum thickness around each
  irregularity, one curve per campaign.

Every figure is made at A4 text width (:data:`cwa.report.figures.A4_WIDTH_IN`).
"""

from __future__ import annotations

import numpy as np

from cwa.analysis.irregularities import Irregularity
from cwa.analyze import SeriesFindings
from cwa.report.figures import (
    A4_WIDTH_IN,
    ACTION_COLOUR,
    KIND_LABEL,
    envelope,
    plt,
    series_title,
    subplots,
)

#: Half width of the window drawn around an irregularity [m].
IRREGULARITY_HALF_WINDOW_M = 8.0
#: Panels per small-multiples figure (4 columns).
PANELS_PER_FIGURE = 16
MULTIPLES_COLUMNS = 4


def _year_colours(n: int) -> list:
    """Earlier campaigns in light-to-mid blues, the latest in black."""
    if n == 1:
        return ["black"]
    blues = plt.get_cmap("Blues")(np.linspace(0.3, 0.75, n - 1))
    return [*blues, "black"]


def profile_comparison(f: SeriesFindings) -> plt.Figure:
    """Thickness along the wire: the latest campaign (black) over the earlier ones.

    One panel per kind; the replacement threshold dashed, the irregularities that need
    action shaded (red: replace now, orange: plan), renewed wire in green. Long sections
    are drawn as the envelope (lowest value per drawing bin) so the figure stays light.
    """
    a = f.aligned
    colours = _year_colours(a.years.size)
    fig, axes = subplots(
        len(f.kinds), 1, figsize=(A4_WIDTH_IN, 1.0 + 2.0 * len(f.kinds)), sharex=True, squeeze=False
    )
    for ax, kind in zip(axes[:, 0], f.kinds, strict=True):
        values = a.thickness(kind)
        for i, year in enumerate(a.years):
            latest = i == a.years.size - 1
            x, lo, _ = envelope(a.position_m, values[i])
            ax.plot(
                x, lo, lw=0.9 if latest else 0.6, color=colours[i], label=str(year), zorder=3 + i
            )
        ax.axhline(f.threshold_mm, color="#c0392b", lw=0.9, ls="--", label="limit")
        for irr in f.irregularities:
            if irr.action != "monitor":
                ax.axvspan(
                    irr.start_m - 0.5,
                    irr.end_m + 0.5,
                    color=ACTION_COLOUR[irr.action],
                    alpha=0.3,
                    lw=0,
                )
        for r in f.renewals:
            if not r.same_texture:
                ax.axvspan(
                    r.start_m - 0.25,
                    r.end_m + 0.25,
                    color="#27ae60",
                    alpha=0.12,
                    lw=0,
                    label=f"renewed by {r.year_after}" if ax is axes[0, 0] else None,
                )
        ax.set_ylabel(f"{KIND_LABEL[kind]} [mm]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3, lw=0.5)
    axes[0, 0].legend(fontsize=7, ncol=min(a.years.size + 2, 6), loc="lower right")
    axes[-1, 0].set_xlabel("position [m]", fontsize=8)
    fig.suptitle(
        series_title(f, f"thickness {int(a.years[-1])} (black) against the earlier campaigns"),
        fontsize=9,
    )
    fig.tight_layout()
    return fig


def wear_trends(f: SeriesFindings, planning_horizon_years: float) -> plt.Figure:
    """Yearly mean and lowest thickness with the fitted loss rates and the threshold.

    Points: the values fitted, per campaign (the mean over the bins measured in every
    campaign; the lowest value over all bins, or over the stretch every campaign
    measured where some measured part of the line; renewed wire's predecessor left
    out).
    Lines: the fitted trends, extended ``planning_horizon_years`` beyond the latest
    campaign.
    """
    fig, axes = subplots(1, 2, figsize=(A4_WIDTH_IN, 2.9), squeeze=False)
    years = f.aligned.epoch_years
    future = np.array([years[0], years[-1] + planning_horizon_years])
    panels = (
        ("mean_mm", "mean_loss", "mean thickness"),
        ("lowest_mm", "lowest_value_loss", "lowest"),
    )
    for ax, (stat, fit_name, what) in zip(axes[0], panels, strict=True):
        for k, kind in enumerate(f.kinds):
            ax.plot(
                years,
                getattr(f.trends[kind], stat),
                "o",
                ms=4,
                color=f"C{k}",
                label=KIND_LABEL[kind],
            )
            fit = getattr(f.trends[kind], fit_name)
            if np.isfinite(fit.rate_mm_per_year):
                ax.plot(
                    future,
                    [fit.fitted_mm(y) for y in future],
                    lw=0.9,
                    color=f"C{k}",
                    ls="-",
                    label=f"{fit.rate_mm_per_year:.3f} mm/year",
                )
        ax.axhline(f.threshold_mm, color="#c0392b", lw=0.9, ls="--", label="limit")
        title = f"{what} per campaign"
        if fit_name == "lowest_value_loss" and any(
            f.trends[kind].lowest_stretch_m is not None for kind in f.kinds
        ):
            title = "lowest on the stretch every campaign measured"
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("year", fontsize=8)
        ax.set_ylabel("thickness [mm]", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3, lw=0.5)
        ax.legend(fontsize=6)
        ax.xaxis.get_major_locator().set_params(integer=True)
    fig.suptitle(series_title(f, "wear trends (lines: fitted loss rates, extended)"), fontsize=9)
    fig.tight_layout()
    return fig


def band_power_trend(
    f: SeriesFindings, kind: str, years: list[int], power_by_band_mm2: dict[str, list[float]]
) -> plt.Figure:
    """Power of each structural band of the AR spectrum per campaign (log scale).

    Parameters
    ----------
    f : SeriesFindings
        For the title.
    kind : {"avg", "min"}
    years : list of int
        Campaigns with a spectrum.
    power_by_band_mm2 : dict
        Band name -> power per campaign [mm²] (the PSD integrated over the band).
    """
    fig, ax = subplots(figsize=(A4_WIDTH_IN, 2.6))
    markers = "osd^v<>"
    for k, (name, powers) in enumerate(power_by_band_mm2.items()):
        ax.semilogy(years, powers, marker=markers[k % len(markers)], ms=4, lw=0.9, label=name)
    ax.set_xlabel("year", fontsize=8)
    ax.set_ylabel("band power [mm²]", fontsize=8)
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3, lw=0.5, which="both")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title(series_title(f, f"power of the structural bands, {KIND_LABEL[kind]}"), fontsize=9)
    fig.tight_layout()
    return fig


def irregularity_multiples(
    f: SeriesFindings,
    irregularities: list[Irregularity],
    labels: list[str],
    half_window_m: float = IRREGULARITY_HALF_WINDOW_M,
) -> plt.Figure:
    """Minimum thickness (average where no minimum exists) around each irregularity.

    One panel per irregularity (at most :data:`PANELS_PER_FIGURE`), one curve per
    campaign (latest black), the threshold dashed and the flagged extent shaded.

    Parameters
    ----------
    f : SeriesFindings
        The series the irregularities belong to.
    irregularities : list of Irregularity
    labels : list of str
        Panel titles (e.g. the irregularity's number in the report's table).
    half_window_m : float
        Half width of the window drawn around each irregularity's lowest point [m].
    """
    if len(irregularities) > PANELS_PER_FIGURE:
        raise ValueError(f"at most {PANELS_PER_FIGURE} panels per figure")
    a = f.aligned
    kind = "min" if "min" in f.kinds else "avg"
    values = a.thickness(kind)
    colours = _year_colours(a.years.size)
    ncols = MULTIPLES_COLUMNS
    nrows = max(1, -(-len(irregularities) // ncols))
    fig, axes = subplots(nrows, ncols, figsize=(A4_WIDTH_IN, 0.6 + 1.75 * nrows), squeeze=False)
    for ax in axes.flat[len(irregularities) :]:
        ax.set_visible(False)
    for ax, irr, label in zip(axes.flat, irregularities, labels, strict=False):
        window = np.abs(a.position_m - irr.position_m) <= half_window_m
        x = a.position_m[window]
        for i, year in enumerate(a.years):
            ax.plot(x, values[i, window], lw=0.8, color=colours[i], label=str(year))
        ax.axhline(irr.threshold_mm, color="#c0392b", lw=0.8, ls="--")
        ax.axvspan(
            irr.start_m - 0.25, irr.end_m + 0.25, color=ACTION_COLOUR[irr.action], alpha=0.2, lw=0
        )
        ax.set_title(f"{label}: {irr.position_m:.1f} m, {irr.action}", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.grid(alpha=0.3, lw=0.5)
    for ax in axes[:, 0]:
        ax.set_ylabel(f"{kind}. thickness [mm]", fontsize=7)
    for ax in axes[-1, :]:
        ax.set_xlabel("position [m]", fontsize=7)
    # Axes of the last row may be hidden; label the lowest visible one in each column.
    for j in range(ncols):
        visible = [axes[i, j] for i in range(nrows) if axes[i, j].get_visible()]
        if visible:
            visible[-1].set_xlabel("position [m]", fontsize=7)
    handles, names = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, names, fontsize=7, ncol=min(len(names), 8), loc="lower center")
    fig.suptitle(
        series_title(f, f"{KIND_LABEL[kind]} around each irregularity, per campaign"), fontsize=9
    )
    fig.tight_layout(rect=(0, 0.06 if nrows > 1 else 0.1, 1, 1))
    return fig
