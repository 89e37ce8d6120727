"""The report's section "Why it wears there": spectra, band growth, scalograms.

The growth of the structural bands is measured in :mod:`cwa.report.growth`, on the
stretch every campaign's spectrum covers where their own spectra differ
(:mod:`cwa.analysis.campaign_spectra`); emerging components come from
:mod:`cwa.analysis.emerging`.
"""

from __future__ import annotations

from cwa.analysis.spectrum import DEFAULT_LABEL_REL_TOL, STRUCTURE_WORDS
from cwa.analysis.wavelet import SIGNIFICANCE_LEVEL
from cwa.analyze import SeriesFindings
from cwa.report import figures as fig_mod
from cwa.report import report_figures as rfig
from cwa.report.document import (
    DASH,
    FigureBlock,
    Paragraph,
    Section,
    Table,
    figure_cap_note,
    fmt_fixed,
    fmt_sig,
    series_name,
    series_slug,
)
from cwa.report.growth import (
    band_growth,
    change_pct,
    compared_stretch_m,
    growth_sentences,
    structural_bands,
)
from cwa.report.limits import MAX_EMERGING_SENTENCES


def _band_table(
    f: SeriesFindings, kinds_growth: list[tuple[str, list[int], dict, dict, dict]]
) -> Table:
    """Band power per campaign with its changes, one row per kind and band."""
    years = sorted({y for _, ys, *_ in kinds_growth for y in ys})
    rows = []
    for kind, ys, powers, estimator, bands in kinds_growth:
        for name, p in powers.items():
            by_year = dict(zip(ys, p, strict=True))
            lo, hi = bands[name]
            rows.append(
                [
                    kind,
                    name,
                    f"{1 / hi:.1f}–{1 / lo:.1f}",
                    estimator[name],
                    *[fmt_sig(by_year.get(y)) for y in years],
                    fmt_fixed(change_pct(p, -2), 0),
                    fmt_fixed(change_pct(p, 0), 0),
                ]
            )
    return Table(
        f"bands-{series_slug(f)}",
        f"Section {series_name(f)}: power of the structural bands per campaign",
        [
            "kind",
            "band",
            "wavelengths [m]",
            "spectrum",
            *[f"{y} [mm²]" for y in years],
            "change since last year [%]",
            f"change since {years[0] if years else 'first'} [%]",
        ],
        rows,
    )


def _emerging_sentences(f: SeriesFindings, kind: str) -> list[str]:
    """The emerging components that grow faster than the wire as a whole, fastest first."""
    comps = sorted(f.emerging.get(kind, []), key=lambda c: -c.excess_growth_ratio)
    faster = [c for c in comps if c.excess_growth_ratio > 1]
    out = []
    for c in faster[:MAX_EMERGING_SENTENCES]:
        out.append(
            f"Between {c.start_m:.0f} and {c.end_m:.0f} m ({fig_mod.KIND_LABEL[kind]}), "
            f"significant wavelet power at wavelengths {1 / c.frequency_high_per_m:.1f}–"
            f"{1 / c.frequency_low_per_m:.1f} m (strongest {1 / c.peak_frequency_per_m:.1f} m) "
            f"grew every year, {c.growth_ratio:.1f}-fold from {c.years[0]} to {c.years[-1]}: "
            f"{c.excess_growth_ratio:.1f} times faster than the wire's irregularity as a whole."
        )
    rest = len(comps) - len(out)
    if rest:
        out.append(
            f"{rest} further region{'s' if rest != 1 else ''} of the {fig_mod.KIND_LABEL[kind]} "
            "grew every year"
            + (
                ", no faster than the wire as a whole"
                if len(faster) <= MAX_EMERGING_SENTENCES
                else ""
            )
            + " (all are in findings.json of `cwa analyze`)."
        )
    return out


def _compared_stretch_notes(f: SeriesFindings) -> list[Paragraph]:
    """Where band power is compared on a stretch shorter than the campaigns' spectra."""
    stretches = [
        f"{fmt_fixed(st[0], 1)} to {fmt_fixed(st[1], 1)} m for the {fig_mod.KIND_LABEL[kind]}"
        for kind in f.kinds
        if (st := compared_stretch_m(f, kind)) is not None
    ]
    if not stretches:
        return []
    return [
        Paragraph(
            "The band powers below are compared on the stretch every campaign's spectrum "
            f"covers, {' and '.join(stretches)}: a campaign of part of the line, or one cut "
            "short by a long gap, holds other irregularities than the whole line. The "
            "spectra and their peaks are each campaign's own."
        )
    ]


def why_section(findings, with_figures, settings) -> Section:
    sec = Section("why", "3. Why it wears there")
    sec.blocks += figure_cap_note(findings, with_figures)
    if not (settings.span_m or settings.dropper_spacing_m):
        sec.blocks.append(
            Paragraph(
                "The catenary geometry was not given (--span-m, --dropper-spacing-m), so the "
                "spectral peaks are not matched with structures; growth is measured on the "
                "latest campaign's strongest peaks instead."
            )
        )
    for f in with_figures:
        key = series_slug(f)
        sentences, band_figures, growth = [], [], []
        for kind in f.kinds:
            bands = structural_bands(settings, f, kind)
            years, powers, estimator = band_growth(f, kind, bands)
            growth.append((kind, years, powers, estimator, bands))
            sentences += growth_sentences(years, powers, kind, estimator)
            if len(years) >= 2 and powers:
                band_figures.append(
                    FigureBlock(
                        f"bands-{kind}-{key}",
                        rfig.band_power_trend(f, kind, years, powers),
                        f"Power of the structural bands of the {fig_mod.KIND_LABEL[kind]} "
                        "per campaign: the power spectral density (AR or Welch, as the band "
                        "table says) integrated over the band of each feature (wavelengths "
                        f"within ±{DEFAULT_LABEL_REL_TOL:.0%} of its length).",
                    )
                )
        for kind in f.kinds:
            sentences += _emerging_sentences(f, kind)
        sec.blocks.append(Paragraph(f"Section {series_name(f)}:"))
        sec.blocks += _compared_stretch_notes(f)
        sec.blocks += [Paragraph(text) for text in sentences]
        if any(g[2] for g in growth):
            sec.blocks.append(_band_table(f, growth))
        sec.blocks += band_figures
        latest = {}
        for s in f.spectra:
            latest[s.kind] = s
        rows = [
            [
                s.kind,
                str(s.year),
                f"{p.frequency_per_m:.4f}",
                f"{p.wavelength_m:.2f}",
                STRUCTURE_WORDS.get(p.structure, DASH) if p.structure else DASH,
                f"{p.psd_mm2_m:.3g}",
                f"{p.prominence_db:.1f}",
            ]
            for s in latest.values()
            for p in s.peaks
        ]
        sec.blocks.append(
            Table(
                f"peaks-{key}",
                f"Section {series_name(f)}: peaks of the latest AR spectrum, most prominent first",
                [
                    "kind",
                    "year",
                    "frequency [1/m]",
                    "wavelength [m]",
                    "structure",
                    "PSD [mm²·m]",
                    "prominence [dB]",
                ],
                rows,
            )
        )
        if f.spectra:
            sec.blocks.append(
                FigureBlock(
                    f"psd-{key}",
                    fig_mod.spectra(f),
                    "AR power spectral densities per campaign (Welch estimate of the latest "
                    "dashed), peaks of the latest campaign labelled with the structure they match.",
                )
            )
            sec.blocks.append(
                FigureBlock(
                    f"naic-{key}",
                    fig_mod.naic_curves(f),
                    "Normalised AIC against the AR order per campaign, the order chosen marked "
                    "(the seed's order selection): a curve still falling at the largest order "
                    "searched means a nearly periodic profile, whose AR spectrum may be "
                    "over-fitted (see the notes from the analysis).",
                )
            )
        for kind in f.kinds:
            if any(k == kind for _, k in f.scalograms):
                sec.blocks.append(
                    FigureBlock(
                        f"scalogram-{kind}-{key}",
                        fig_mod.scalograms(f, kind),
                        f"Morlet scalograms of the {fig_mod.KIND_LABEL[kind]}: white contour "
                        f"{SIGNIFICANCE_LEVEL:.0%} significant against AR(1) red noise; greyed "
                        "out: the cone of influence, where the ends of the line (or of a "
                        "stretch the campaign did not measure, light grey) distort the power.",
                    )
                )
    return sec
