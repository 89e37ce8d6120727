"""Figures of a model-versus-survey comparison (:mod:`cwa.compare.run`).

Each function takes a :class:`cwa.compare.run.Comparison` (and the catenary's
structure) and returns a :class:`matplotlib.figure.Figure`; saving is the caller's job
(:func:`cwa.report.figures.save_figures`).
"""

from __future__ import annotations

import numpy as np

from cwa.analysis.spectrum import STRUCTURE_WORDS, structure_lengths_m
from cwa.compare.locations import StructurePositions
from cwa.compare.residuals import white_noise_psd_mm2_m
from cwa.compare.run import Comparison
from cwa.report.figures import A4_WIDTH_IN, plt, subplots


def residual_along_line(comparison: Comparison, structure: StructurePositions) -> plt.Figure:
    """Held-out residual along the line over supports, droppers and midspans.

    Significant failure segments are shaded; the band is ± the noise floor.
    """
    x = comparison.position_m
    fig, ax = subplots(figsize=(A4_WIDTH_IN, 3.2), constrained_layout=True)
    lo, hi = x.min(), x.max()

    def within(points):
        return points[(points >= lo) & (points <= hi)]

    for i, d in enumerate(within(structure.dropper_m)):
        ax.axvline(d, color="0.85", lw=0.5, label="dropper" if i == 0 else None)
    for i, m in enumerate(within(structure.midspan_m)):
        ax.axvline(m, color="#2471a3", lw=0.6, ls=":", label="midspan" if i == 0 else None)
    for i, s in enumerate(within(structure.support_m)):
        ax.axvline(s, color="#c0392b", lw=0.9, label="support" if i == 0 else None)
    floor = comparison.noise.pair_mm[-1]
    ax.axhspan(-floor, floor, color="0.9", label="± noise floor")
    for i, seg in enumerate(comparison.failures):
        ax.axvspan(
            seg.start_m, seg.end_m, color="#f5b041", alpha=0.5, label="failure" if i == 0 else None
        )
    ax.plot(x, comparison.residual_mm, color="k", lw=0.7, label="measured − predicted")
    a, b = comparison.year_pairs[-1]
    ax.set(
        xlabel="position along the survey [m]",
        ylabel="residual loss [mm]",
    )
    ax.set_title(
        f"Held-out residual {a}→{b}; model {' + '.join(comparison.final.effects)}", fontsize=9
    )
    # below the axes: inside, the legend would hide the largest residuals
    fig.legend(fontsize=7, ncol=6, loc="outside lower center")
    return fig


def error_ladder_plot(comparison: Comparison) -> plt.Figure:
    """Held-out RMSE of every rung of the ladder and of each candidate, against the noise floor.

    Candidates are each added alone to the final model; green ones pass the improvement
    rule (:mod:`cwa.compare.calibration`).
    """
    rungs = comparison.ladder
    labels = [" + ".join(rungs[0].effects)] + [f"+ {r.added}" for r in rungs[1:]]
    rmse = np.array([r.result.scores.rmse_mm for r in rungs])
    se = np.array([r.result.rmse_se_mm for r in rungs])
    fig, ax = subplots(figsize=(A4_WIDTH_IN, 3.4), constrained_layout=True)
    steps = np.arange(len(rungs))
    ax.errorbar(steps, rmse, yerr=2 * se, fmt="o-", color="k", capsize=3, label="model (± 2 SE)")
    first = len(rungs) + 0.5
    cand_x = first + np.arange(len(comparison.candidates))
    for x, c in zip(cand_x, comparison.candidates, strict=True):
        colour = "#27ae60" if c.verdict.significant else "0.6"
        ax.errorbar(x, c.rmse_mm, yerr=2 * c.result.rmse_se_mm, fmt="s", color=colour, capsize=2)
        labels.append(f"({c.effect})")
    if comparison.candidates:
        ax.axvline(first - 0.75, color="0.8", lw=0.8)
    ax.axhline(comparison.floor_pair_mm[-1], color="#c0392b", ls="--", label="noise floor")
    ax.set_xticks([*steps, *cand_x], labels, fontsize=7, rotation=30, ha="right")
    blocks = comparison.score_block_bins > 1
    quantity = f" of {comparison.score_block_m:g} m block means" if blocks else ""
    ax.set(
        ylabel="held-out RMSE [mm]",
        title=f"Error ladder{quantity}; candidates added alone in brackets",
    )
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    return fig


def candidate_evidence(comparison: Comparison, n_candidates: int = 3) -> plt.Figure:
    """The residual against what each of the best candidates would add to the prediction.

    A candidate that explains the failures adds loss where the residual is positive and
    removes it where it is negative: its curve follows the residual.
    """
    x = comparison.position_m
    shown = comparison.candidates[:n_candidates]
    fig, axes = subplots(
        max(len(shown), 1),
        1,
        figsize=(A4_WIDTH_IN, 1.6 + 1.4 * max(len(shown), 1)),
        sharex=True,
        constrained_layout=True,
        squeeze=False,
    )
    base = comparison.final.result.predicted_mm[-1]
    # the model predicts on grid bins the held-out pair did not measure (the campaigns'
    # offsets widen the grid); there the signature has no residual to be read against
    measured = np.isfinite(comparison.residual_mm)
    for ax, c in zip(axes[:, 0], shown, strict=False):
        ax.plot(x, comparison.residual_mm, color="0.6", lw=0.7, label="residual")
        colour = "#27ae60" if c.verdict.significant else "#2471a3"
        added = np.where(measured, c.result.predicted_mm[-1] - base, np.nan)
        ax.plot(x, added, color=colour, lw=0.9, label=f"+ {c.effect}")
        verdict = "significant" if c.verdict.significant else "not significant"
        ax.set_title(
            f"{c.effect}: held-out RMSE {c.rmse_mm:.4f} mm ({verdict})", fontsize=8, loc="left"
        )
        ax.set_ylabel("[mm]")
        # beside the axes, where it hides neither curve's peaks
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    if not shown:
        axes[0, 0].text(
            0.5, 0.5, "no candidate effect tried", ha="center", transform=axes[0, 0].transAxes
        )
    axes[-1, 0].set_xlabel("position along the survey [m]")
    return fig


def residual_spectrum_plot(comparison: Comparison, structure: StructurePositions) -> plt.Figure:
    """PSD of the held-out residual against the catenary's lengths and a white floor.

    Drawn over wavelength on a log axis, long waves left, so that the two spans, the
    span, the half span and the dropper spacing stand apart. The white level is that of
    white noise as large as the noise floor
    (:func:`cwa.compare.residuals.white_noise_psd_mm2_m`): residual power well above it
    at a structural length is what the model misses there.
    """
    fig, ax = subplots(figsize=(A4_WIDTH_IN, 3.0), constrained_layout=True)
    found = comparison.spectrum
    if found is None:
        ax.text(0.5, 0.5, "no residual spectrum (see the notes)", ha="center")
        ax.set_axis_off()
        return fig
    s = found.spectrum
    wavelength = 1.0 / s.frequency_per_m[1:]
    ax.loglog(
        wavelength, s.psd_mm2_m[1:], color="k", lw=0.9, label=f"held-out residual, AR({s.order})"
    )
    white = white_noise_psd_mm2_m(comparison.noise.pair_mm[-1], s.sampling_interval_m)
    ax.axhline(white, color="#c0392b", ls="--", lw=0.9, label="white noise at the noise floor")
    spacing = structure.dropper_spacing_m
    lengths = structure_lengths_m(structure.span_m, spacing if np.isfinite(spacing) else None)
    for key, length in lengths.items():
        name = STRUCTURE_WORDS[key]
        if wavelength[-1] <= length <= wavelength[0]:
            ax.axvline(length, color="#2471a3", lw=0.7, ls=":")
            ax.text(
                length,
                0.02,
                f" {name}",
                transform=ax.get_xaxis_transform(),
                rotation=90,
                va="bottom",
                fontsize=7,
                color="#2471a3",
            )
    # peaks below the white level are the noise's own: not labelled
    for peak in [q for q in found.peaks[:5] if q.psd_mm2_m > white]:
        ax.annotate(
            f"{peak.wavelength_m:.3g} m",
            (peak.wavelength_m, peak.psd_mm2_m),
            textcoords="offset points",
            xytext=(2, 4),
            fontsize=7,
        )
    ax.set_xlim(wavelength[0], wavelength[-1])
    ticks = [
        t for t in (1, 2, 5, 10, 20, 50, 100, 200, 500) if wavelength[-1] <= t <= wavelength[0]
    ]
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax.set(xlabel="wavelength [m]", ylabel="PSD [mm²·m]")
    ax.set_title("Spectrum of the held-out residual (peaks labelled by wavelength)", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    return fig


def binarisation_plot(comparison: Comparison) -> plt.Figure:
    """The seed's Fig. 16: high force on year k's wire over the normalised loss of year k+1.

    One panel a pair of campaigns: L_N of the later campaign (from its minimum
    thickness, seed eq. 16), its severe bins (the top share) and the positions where
    the force simulated on the earlier campaign's wire reaches mean + 3σ (eq. 15).
    """
    pairs = list(zip(comparison.year_pairs, comparison.overlap, strict=True))
    fig, axes = subplots(
        len(pairs),
        1,
        figsize=(A4_WIDTH_IN, 1.0 + 1.5 * len(pairs)),
        sharex=True,
        constrained_layout=True,
        squeeze=False,
    )
    x = comparison.position_m
    for ax, ((a, b), o) in zip(axes[:, 0], pairs, strict=True):
        ax.plot(
            x,
            o.normalised_loss,
            color="0.45",
            lw=0.6,
            label="normalised loss of the later campaign",
        )
        severe = o.normalised_loss >= o.severe_cut
        ax.plot(
            x[severe],
            o.normalised_loss[severe],
            "o",
            ms=2.5,
            color="#e67e22",
            label=f"severe (top {100 * o.severe_fraction:g} %)",
        )
        ax.plot(
            o.high_position_m,
            np.full(o.high_position_m.size, 1.08),
            "|",
            ms=7,
            color="#c0392b",
            label="high force",
        )
        ax.set_ylim(-0.05, 1.18)
        ax.set_ylabel("L_N [-]", fontsize=8)
        near = "—" if np.isnan(o.high_near_severe) else f"{100 * o.high_near_severe:.0f} %"
        ax.set_title(
            f"force on the {a} wire ≥ {o.threshold_n:.0f} N ({100 * o.occurrence_rate:.2g} "
            f"%), loss of {b}: {near} of it within ±{o.window_m:g} m of severe loss",
            fontsize=8,
            loc="left",
        )
        ax.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel("position along the survey [m]")
    fig.legend(
        *axes[0, 0].get_legend_handles_labels(), fontsize=7, ncol=3, loc="outside lower center"
    )
    return fig


def compare_figures(comparison: Comparison, structure: StructurePositions) -> dict[str, plt.Figure]:
    """All figures of a comparison, by file stem."""
    return {
        "residual_along_line": residual_along_line(comparison, structure),
        "residual_spectrum": residual_spectrum_plot(comparison, structure),
        "error_ladder": error_ladder_plot(comparison),
        "candidate_evidence": candidate_evidence(comparison),
        "binarisation": binarisation_plot(comparison),
    }
