"""Figures of the survey analysis, in the manner of the seed (Wang et al. 2018, Figs 1–5).

The only place besides the HTML report that imports matplotlib. Each function takes
the findings of one series and returns a :class:`matplotlib.figure.Figure`; saving is
the caller's job. Long sections are drawn as an envelope (lowest and highest value per
drawing bin) so that a figure never carries more than a few thousand points.
"""

from __future__ import annotations

import warnings

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap, LogNorm  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from cwa.analyze import SeriesFindings  # noqa: E402

#: A4 text width in inches; figures are made at this width so they stay legible.
A4_WIDTH_IN = 7.5
MAX_POINTS = 3000
MAX_IMAGE_COLUMNS = 800
KIND_LABEL = {"avg": "average thickness", "min": "minimum thickness"}
ACTION_COLOUR = {"replace_now": "#c0392b", "plan": "#e67e22", "monitor": "#7f8c8d"}
#: Scalogram positions a campaign did not measure.
NOT_MEASURED_COLOUR = "#dddddd"


def subplots(nrows: int = 1, ncols: int = 1, **kwargs):
    """A figure and its axes, as :func:`matplotlib.pyplot.subplots` makes them, but not
    held by pyplot.

    A report holds every figure until its HTML and PDF are written (six series of a
    dozen figures by default); pyplot would keep each until closed by hand and warn from
    the twenty-first. These are freed with the report. ``figsize``, ``dpi`` and
    ``constrained_layout`` go to the figure, the rest to its subplots.
    """
    figure_kw = {k: kwargs.pop(k) for k in ("figsize", "dpi") if k in kwargs}
    if kwargs.pop("constrained_layout", False):
        figure_kw["layout"] = "constrained"
    fig = Figure(**figure_kw)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def envelope(x: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS):
    """Decimate to at most ``max_points`` drawing bins, keeping each bin's min and max."""
    if x.size <= max_points:
        return x, y, y
    n = int(np.ceil(x.size / max_points))
    m = x.size // n * n
    xs = x[:m].reshape(-1, n).mean(axis=1)
    with warnings.catch_warnings():
        # Drawing bins that fall entirely into a gap stay NaN (drawn as gaps).
        warnings.simplefilter("ignore", RuntimeWarning)
        lo = np.nanmin(y[:m].reshape(-1, n), axis=1)
        hi = np.nanmax(y[:m].reshape(-1, n), axis=1)
    return xs, lo, hi


def _layout(fig: plt.Figure, n_rows: int = 1) -> None:
    """Fixed margins: tight_layout measures every tick label and costs more than the plot."""
    height = fig.get_size_inches()[1]
    fig.subplots_adjust(
        left=0.09,
        right=0.98,
        top=1 - 0.5 / height,
        bottom=0.5 / height,
        wspace=0.12,
        hspace=0.25 if n_rows > 1 else 0.2,
    )


def series_title(f: SeriesFindings, what: str) -> str:
    wire = f" wire {f.wire}" if f.wire != "1" else ""
    return f"Section {f.section}{wire}: {what}"


def thickness_profiles(f: SeriesFindings) -> plt.Figure:
    """Thickness along the wire per campaign (rows) for each kind (columns)."""
    a = f.aligned
    n = a.years.size
    fig, axes = subplots(
        n,
        len(f.kinds),
        figsize=(A4_WIDTH_IN, 1.3 + 1.1 * n),
        sharex=True,
        sharey=True,
        squeeze=False,
    )
    for j, kind in enumerate(f.kinds):
        values = a.thickness(kind)
        for i, year in enumerate(a.years):
            ax = axes[i, j]
            x, lo, hi = envelope(a.position_m, values[i])
            if lo is hi:
                ax.plot(x, lo, lw=0.6, color="C0")
            else:
                ax.fill_between(x, lo, hi, color="C0", lw=0, alpha=0.8)
            ax.axhline(f.threshold_mm, color="#c0392b", lw=0.8, ls="--")
            for irr in f.irregularities:
                if irr.action != "monitor":
                    ax.axvspan(
                        irr.start_m - 0.5,
                        irr.end_m + 0.5,
                        color=ACTION_COLOUR[irr.action],
                        alpha=0.25,
                        lw=0,
                    )
            if i == 0:
                ax.set_title(KIND_LABEL[kind], fontsize=9)
            if j == 0:
                # the year by the axis, not in the panel: the thinnest spots dip to the
                # bottom of it, and a label there would hide one near the line's start
                ax.set_ylabel(f"{year}\n[mm]", fontsize=8)
            ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("position [m]", fontsize=8)
    fig.suptitle(
        series_title(f, f"thickness per campaign (dashed: limit {f.threshold_mm:.2f} mm)"),
        fontsize=9,
    )
    _layout(fig, n_rows=n)
    return fig


def box_plots(f: SeriesFindings) -> plt.Figure:
    """Box plots of each kind per campaign (seed Fig. 2), whiskers at 1.5 IQR."""
    a = f.aligned
    fig, axes = subplots(1, len(f.kinds), figsize=(A4_WIDTH_IN, 3.0), sharey=True, squeeze=False)
    for ax, kind in zip(axes[0], f.kinds, strict=True):
        values = a.thickness(kind)
        data = [v[np.isfinite(v)] for v in values]
        ax.boxplot(data, whis=1.5, flierprops={"markersize": 2, "alpha": 0.5})
        ax.set_xticks(range(1, a.years.size + 1), [str(y) for y in a.years])
        ax.axhline(f.threshold_mm, color="#c0392b", lw=0.8, ls="--")
        ax.set_title(KIND_LABEL[kind], fontsize=9)
        ax.set_xlabel("campaign", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0, 0].set_ylabel("thickness [mm]", fontsize=8)
    fig.suptitle(series_title(f, "thickness by campaign"), fontsize=9)
    _layout(fig)
    return fig


def naic_curves(f: SeriesFindings) -> plt.Figure:
    """Normalised AIC against AR order per campaign (seed Fig. 3), chosen order marked."""
    fig, axes = subplots(1, len(f.kinds), figsize=(A4_WIDTH_IN, 2.8), sharey=True, squeeze=False)
    for ax, kind in zip(axes[0], f.kinds, strict=True):
        for k, s in enumerate(x for x in f.spectra if x.kind == kind):
            ax.plot(
                s.ar.orders, s.ar.naic, lw=0.9, color=f"C{k}", label=f"{s.year} (p = {s.ar.order})"
            )
            ax.plot([s.ar.order], [0.0], "v", color=f"C{k}", ms=4)
        ax.set_title(KIND_LABEL[kind], fontsize=9)
        ax.set_xlabel("AR order p", fontsize=8)
        ax.legend(fontsize=7)
        ax.tick_params(labelsize=7)
    axes[0, 0].set_ylabel("normalised AIC [-]", fontsize=8)
    fig.suptitle(series_title(f, "AR order selection"), fontsize=9)
    _layout(fig)
    return fig


#: Upper end of the spectra's frequency axis [1/m], half the Nyquist frequency of 0.5 m
#: bins: the span, the dropper spacing and its first harmonics lie below it.
PSD_MAX_FREQUENCY_PER_M = 0.5
#: Rows of peak labels at the top of a spectrum, as a share of the axes' height each.
_LABEL_ROW_HEIGHT = 0.13
#: Labels closer than this share of the axes' width go on different rows.
_LABEL_MIN_GAP = 0.14


def _label_rows(peaks, max_frequency_per_m: float) -> list[tuple[object, int]]:
    """Each peak with the row of its label, peaks by frequency.

    Peaks of neighbouring structures (span and half span lie 0.017 /m apart on a 60 m
    span) would print their labels over each other, so a label that comes too close
    to the one before it in a row takes the next row.
    """
    row_ends: list[float] = []
    placed = []
    for p in sorted(peaks, key=lambda p: p.frequency_per_m):
        x = p.frequency_per_m / max_frequency_per_m
        row = next((r for r, end in enumerate(row_ends) if x - end >= _LABEL_MIN_GAP), None)
        if row is None:
            row = len(row_ends)
            row_ends.append(x)
        row_ends[row] = x
        placed.append((p, row))
    return placed


def _raise_for_labels(ax, rows: int) -> None:
    """Raise a log y axis so that the curves stay below ``rows`` rows of labels."""
    if rows == 0:
        return
    lo, hi = ax.get_ylim()
    share = max(0.45, 1.0 - _LABEL_ROW_HEIGHT * rows - 0.08)
    ax.set_ylim(lo, lo * (hi / lo) ** (1.0 / share))


def _label_peaks(ax, placed, max_frequency_per_m: float) -> None:
    """Name each peak's structure in its row along the top of ``ax``, a thin line to it."""
    for p, row in placed:
        # kept clear of the left edge, where a centred label would be cut
        text_x = max(p.frequency_per_m, 0.06 * max_frequency_per_m)
        ax.annotate(
            f"{p.structure.replace('_', ' ')}\n{p.wavelength_m:.1f} m",
            (p.frequency_per_m, p.psd_mm2_m),
            xytext=(text_x, 0.97 - _LABEL_ROW_HEIGHT * row),
            textcoords=("data", "axes fraction"),
            fontsize=6,
            ha="center",
            va="top",
            arrowprops={"arrowstyle": "-", "lw": 0.4, "color": "0.5", "shrinkB": 1},
        )


def spectra(f: SeriesFindings) -> plt.Figure:
    """AR PSDs per campaign with labelled peaks, Welch of the latest campaign dashed."""
    fig, axes = subplots(1, len(f.kinds), figsize=(A4_WIDTH_IN, 3.2), sharey=True, squeeze=False)
    labels = []
    for ax, kind in zip(axes[0], f.kinds, strict=True):
        items = [x for x in f.spectra if x.kind == kind]
        for k, s in enumerate(items):
            ax.semilogy(
                s.ar.frequency_per_m[1:],
                s.ar.psd_mm2_m[1:],
                lw=0.9,
                color=f"C{k}",
                label=f"{s.year} AR({s.ar.order})",
            )
        if items:
            last = items[-1]
            ax.semilogy(
                last.welch.frequency_per_m[1:],
                last.welch.psd_mm2_m[1:],
                lw=0.6,
                ls="--",
                color="0.4",
                label=f"{last.year} Welch",
            )
            peaks = [p for p in last.peaks if p.structure]
            labels.append((ax, _label_rows(peaks, PSD_MAX_FREQUENCY_PER_M)))
        ax.set_xlim(0.0, PSD_MAX_FREQUENCY_PER_M)
        ax.minorticks_off()
        ax.set_title(KIND_LABEL[kind], fontsize=9)
        ax.set_xlabel("spatial frequency [1/m]", fontsize=8)
        ax.legend(fontsize=6)
        ax.tick_params(labelsize=7)
    # once all curves are drawn: the axes share y, raised once for the most rows
    rows = [1 + row for _, placed in labels for _, row in placed]
    _raise_for_labels(axes[0, 0], max(rows, default=0))
    for ax, placed in labels:
        _label_peaks(ax, placed, PSD_MAX_FREQUENCY_PER_M)
    axes[0, 0].set_ylabel("PSD [mm²·m]", fontsize=8)
    fig.suptitle(series_title(f, "power spectral density"), fontsize=9)
    _layout(fig)
    return fig


def _any_missing(items) -> bool:
    # the grid's ends that a campaign's offset leaves bare are a few bins: not worth a word
    return any((~np.isfinite(s.coi_frequency_per_m)).mean() > 0.01 for _, s in items)


def scalograms(f: SeriesFindings, kind: str) -> plt.Figure:
    """Wavelet power per campaign (seed Fig. 5): the cone of influence greyed out and the
    95 % significance contour against the AR(1) background in white."""
    items = [
        (y, f.scalograms[(int(y), kind)]) for y in f.aligned.years if (int(y), kind) in f.scalograms
    ]
    n = max(len(items), 1)
    fig, axes = subplots(n, 1, figsize=(A4_WIDTH_IN, 1.0 + 1.5 * n), sharex=True, squeeze=False)
    vmax = max((float(np.nanmax(s.power_mm2)) for _, s in items), default=1.0)
    norm = LogNorm(vmin=vmax * 1e-4, vmax=vmax)
    for ax, (year, s) in zip(axes[:, 0], items, strict=False):
        # A column per drawing pixel at most: the figure is ~800 px wide.
        step = max(1, s.position_m.size // MAX_IMAGE_COLUMNS)
        x = s.position_m[::step]
        logf = np.log10(s.frequency_per_m)
        power = np.maximum(s.power_mm2[:, ::step], vmax * 1e-4)
        extent = (x[0], x[-1], logf[0], logf[-1])
        image = ax.imshow(
            power,
            origin="lower",
            aspect="auto",
            extent=extent,
            norm=norm,
            cmap="viridis",
            interpolation="nearest",
        )
        ax.contour(x, logf, s.significance[:, ::step], levels=[1.0], colors="white", linewidths=0.6)
        inside = s.frequency_per_m[:, None] < s.coi_frequency_per_m[None, ::step]
        ax.imshow(
            np.where(inside, 1.0, np.nan),
            origin="lower",
            aspect="auto",
            extent=extent,
            cmap="Greys",
            vmin=0.0,
            vmax=1.5,
            alpha=0.55,
            interpolation="nearest",
        )
        # Where the campaign has no bins the power is not low but unknown: a flat light
        # grey, not the colour of no wear (a campaign of part of the line, a long gap).
        missing = ~np.isfinite(s.coi_frequency_per_m[::step])
        if missing.any():
            ax.imshow(
                np.where(missing[None, :], 1.0, np.nan),
                origin="lower",
                aspect="auto",
                extent=extent,
                cmap=ListedColormap([NOT_MEASURED_COLOUR]),
                interpolation="nearest",
            )
        ticks = np.arange(np.ceil(logf[0]), np.floor(logf[-1]) + 1)
        ax.set_yticks(ticks, [f"{10**t:g}" for t in ticks])
        ax.set_ylabel("frequency [1/m]", fontsize=8)
        # in a box: the strongest power, where plain white text vanishes, is often at
        # the left end (a worn spot near the section's start)
        ax.text(
            0.01,
            0.85,
            str(year),
            transform=ax.transAxes,
            fontsize=8,
            bbox={"facecolor": "white", "alpha": 0.8, "pad": 1.5, "lw": 0},
        )
        ax.tick_params(labelsize=7)
    if items:
        bar = fig.colorbar(image, ax=axes[:, 0], pad=0.01, fraction=0.03)
        bar.set_label("wavelet power [mm²]", fontsize=7)
        bar.ax.minorticks_off()
        bar.ax.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel("position [m]", fontsize=8)
    fig.suptitle(
        series_title(
            f,
            f"Morlet scalogram of the {KIND_LABEL[kind]} "
            "(white: 95 % significant; grey: cone of influence"
            + (";\nlight grey: not measured)" if _any_missing(items) else ")"),
        ),
        fontsize=9,
    )
    fig.subplots_adjust(
        left=0.1,
        right=0.86,
        top=1 - 0.45 / (1.0 + 1.5 * n),
        bottom=0.4 / (1.0 + 1.5 * n),
        hspace=0.12,
    )
    return fig


def analysis_figures(f: SeriesFindings) -> dict[str, plt.Figure]:
    """All figures of one series, keyed by a file stem."""
    figs = {
        "thickness_profiles": thickness_profiles(f),
        "box_plots": box_plots(f),
    }
    if f.spectra:
        figs["naic"] = naic_curves(f)
        figs["psd"] = spectra(f)
    for kind in f.kinds:
        if any(k == kind for _, k in f.scalograms):
            figs[f"scalogram_{kind}"] = scalograms(f, kind)
    return figs


def save_figures(figs: dict[str, plt.Figure], folder, prefix: str = "", dpi: int = 110):
    """Save figures as PNG into ``folder``; returns the file names written."""
    names = []
    for stem, fig in figs.items():
        name = f"{prefix}{stem}.png"
        fig.savefig(folder / name, dpi=dpi)
        names.append(name)
    return names
