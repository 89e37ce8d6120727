"""The yearly report's content, built once from the findings and shared by HTML and PDF.

A :class:`~cwa.report.document.Report` is a list of sections in reading order: action
summary, condition of the wire, why it wears there, irregularities, the model comparison
when a model was given (:mod:`cwa.report.model_section`) and the method appendix
(:mod:`cwa.report.appendix`). The blocks they hold are :mod:`cwa.report.document`'s; the
renderers in :mod:`cwa.report.html` and :mod:`cwa.report.pdf` only lay them out.
The growth of the structural bands is measured in :mod:`cwa.report.growth`.
"""

from __future__ import annotations

import matplotlib

from cwa.analysis.alignment import measured_extent_m
from cwa.analysis.irregularities import urgency_key
from cwa.analysis.spectrum import DEFAULT_LABEL_REL_TOL, STRUCTURE_WORDS
from cwa.analysis.wavelet import SIGNIFICANCE_LEVEL
from cwa.analyze import AnalysisSettings, SeriesFindings
from cwa.report import figures as fig_mod
from cwa.report import report_figures as rfig
from cwa.report.actions import action_section, ranked_actions, series_order, when_text
from cwa.report.appendix import appendix_section
from cwa.report.document import (
    DASH,
    FigureBlock,
    Paragraph,
    Report,
    ReportInput,
    Section,
    Table,
    fmt_fixed,
    fmt_sig,
    rate_text,
    series_name,
)
from cwa.report.growth import (
    band_growth,
    change_pct,
    compared_stretch_m,
    growth_sentences,
    structural_bands,
)
from cwa.report.limits import (
    DEFAULT_MAX_FIGURE_SERIES,
    MAX_EMERGING_SENTENCES,
    MAX_IRREGULARITY_ROWS,
    MAX_MULTIPLES,
)
from cwa.report.model_section import model_section


def band_table(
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
        f"bands-{_slug(f)}",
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


def _figure_cap_note(findings, with_figures) -> list[Paragraph]:
    if len(with_figures) == len(findings):
        return []
    shown = ", ".join(series_name(f) for f in with_figures)
    return [
        Paragraph(
            f"Figures and detailed tables are given for the {len(with_figures)} of "
            f"{len(findings)} sections with the most urgent work ({shown or 'none'}); the "
            "others appear in the overview tables (--figures N changes the number)."
        )
    ]


def _part_of_the_line_notes(findings) -> list[Paragraph]:
    """Where a series' latest campaign measured less than its campaigns cover: its
    "now" is of that stretch."""
    out = []
    for f in series_order(findings):
        series = f.aligned
        extents = [measured_extent_m(series, int(y)) for y in series.years]
        spans = [e for e in extents if e is not None]
        latest = extents[-1]
        if latest is None or not spans:
            continue
        lo, hi = min(a for a, _ in spans), max(b for _, b in spans)
        # campaigns of one stretch at different offsets cover it shifted by them
        spread_m = max(series.shift_m.values()) - min(series.shift_m.values())
        if latest[1] - latest[0] >= (hi - lo) - spread_m - 2.0 * series.sampling_interval_m:
            continue
        where = f"Section {series_name(f)}: the" if len(findings) > 1 else "The"
        out.append(
            Paragraph(
                f"{where} {int(series.years[-1])} campaign measured "
                f"{fmt_fixed(latest[0], 1)} to {fmt_fixed(latest[1], 1)} m of the "
                f"{fmt_fixed(lo, 1)} to {fmt_fixed(hi, 1)} m the campaigns cover: its mean "
                "and lowest now are of that stretch, and the lowest value's trend is taken "
                "on the stretch every campaign measured."
            )
        )
    return out


def _condition_section(findings, with_figures, settings) -> Section:
    sec = Section("condition", "2. Condition of the wire")
    sec.blocks += _figure_cap_note(findings, with_figures)
    rows = []
    for f in series_order(findings):
        for kind in f.kinds:
            t = f.trends[kind]
            lows = [s.min_mm for s in f.yearly if s.kind == kind]
            means = [s.mean_mm for s in f.yearly if s.kind == kind]
            rows.append(
                [
                    series_name(f),
                    kind,
                    fmt_fixed(means[-1] if means else None, 2),
                    fmt_fixed(lows[-1] if lows else None, 1),
                    rate_text(t.mean_loss.rate_mm_per_year, _ci(t.mean_loss)),
                    rate_text(t.lowest_value_loss.rate_mm_per_year, _ci(t.lowest_value_loss)),
                ]
            )
    sec.blocks.append(
        Table(
            "wear-rates",
            "Thickness now and wear rates (positive = thickness lost; 95 % intervals need three "
            "or more campaigns)",
            [
                "section",
                "kind",
                "mean now [mm]",
                "lowest now [mm]",
                "mean loss rate [mm/year] (95 % CI)",
                "lowest value falls [mm/year] (95 % CI)",
            ],
            rows,
        )
    )
    sec.blocks += _part_of_the_line_notes(findings)
    for f in with_figures:
        rows = [
            [
                str(s.year),
                s.kind,
                fmt_fixed(s.mean_mm),
                fmt_fixed(s.std_mm, 3),
                fmt_fixed(s.min_mm, 1),
                fmt_fixed(s.q1_mm, 2),
                fmt_fixed(s.median_mm, 2),
                fmt_fixed(s.q3_mm, 2),
                str(s.n_outliers),
                # a campaign of part of the line shows here, not as missing bins
                str(s.n_bins),
                str(s.n_missing),
            ]
            for s in sorted(f.yearly, key=lambda s: (s.kind, s.year))
        ]
        sec.blocks.append(
            Table(
                f"yearly-{_slug(f)}",
                f"Section {series_name(f)}: statistics per campaign",
                [
                    "year",
                    "kind",
                    "mean [mm]",
                    "SD [mm]",
                    "min [mm]",
                    "Q1 [mm]",
                    "median [mm]",
                    "Q3 [mm]",
                    "outliers [bins]",
                    "measured [bins]",
                    "missing [bins]",
                ],
                rows,
            )
        )
        key = _slug(f)
        sec.blocks += [
            FigureBlock(
                f"profiles-{key}",
                rfig.profile_comparison(f),
                f"Section {series_name(f)}: thickness of the latest campaign over the earlier "
                "ones; shaded: irregularities to replace now (red) or plan (orange).",
            ),
            FigureBlock(
                f"boxplots-{key}",
                fig_mod.box_plots(f),
                "Box plots per campaign (whiskers at 1.5 IQR; dashed: replacement limit).",
            ),
            FigureBlock(
                f"trends-{key}",
                rfig.wear_trends(f, settings.planning_horizon_years),
                "Mean and lowest thickness per campaign; lines: fitted loss rates extended "
                f"{settings.planning_horizon_years:g} years ahead; dashed: replacement limit.",
            ),
        ]
    return sec


def _ci(fit):
    return (fit.ci95_low, fit.ci95_high) if fit.ci_defined else None


def _slug(f: SeriesFindings) -> str:
    text = f.section if f.wire == "1" else f"{f.section}-wire{f.wire}"
    return "".join(c if c.isalnum() or c in "-." else "_" for c in text)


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


def _why_section(findings, with_figures, settings) -> Section:
    sec = Section("why", "3. Why it wears there")
    sec.blocks += _figure_cap_note(findings, with_figures)
    if not (settings.span_m or settings.dropper_spacing_m):
        sec.blocks.append(
            Paragraph(
                "The catenary geometry was not given (--span-m, --dropper-spacing-m), so the "
                "spectral peaks are not matched with structures; growth is measured on the "
                "latest campaign's strongest peaks instead."
            )
        )
    for f in with_figures:
        key = _slug(f)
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
            sec.blocks.append(band_table(f, growth))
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


def _irregularity_section(findings) -> Section:
    sec = Section("irregularities", "4. Irregularities")
    everything = sorted(
        ((f, i) for f in findings for i in f.irregularities),
        key=lambda fi: (*urgency_key(fi[1]), fi[0].section, fi[0].wire),
    )
    years = sorted({int(y) for f in findings for y in f.aligned.years})
    numbers = {id(i): k for k, (_, i) in enumerate(everything, start=1)}
    rows = []
    for k, (f, i) in enumerate(everything[:MAX_IRREGULARITY_ROWS], start=1):
        rows.append(
            [
                str(k),
                i.action,
                series_name(f),
                fmt_fixed(i.position_m, 1),
                fmt_fixed(i.end_m - i.start_m + f.aligned.sampling_interval_m, 1),
                fmt_fixed(i.depth_mm, 2),
                *[fmt_fixed(i.min_thickness_by_year_mm.get(y), 1) for y in years],
                rate_text(i.loss_rate_mm_per_year, i.loss_rate_ci95),
                when_text(i),
            ]
        )
    sec.blocks.append(
        Paragraph(
            f"{len(everything)} irregularities in all (localised severe wear below the "
            "span-scale baseline of the minimum thickness, or bins at or below the limit), most "
            "urgent first. Minimum thickness per campaign within the tracking window; "
            "'–' where a campaign missed bins near the lowest point."
            + (
                f" The table lists the first {MAX_IRREGULARITY_ROWS}; `cwa analyze` writes all of "
                "them to irregularities.csv."
                if len(everything) > MAX_IRREGULARITY_ROWS
                else ""
            )
        )
    )
    sec.blocks.append(
        Table(
            "irregularities",
            "All irregularities, most urgent first",
            [
                "#",
                "action",
                "section",
                "position [m]",
                "length [m]",
                "depth [mm]",
                *[f"min. {y} [mm]" for y in years],
                "loss rate [mm/year] (95 % CI)",
                "year at limit [year]: fitted (pessimistic)",
            ],
            rows,
        )
    )
    drawn = everything[:MAX_MULTIPLES]
    by_series: dict[int, list] = {}
    for f, i in drawn:
        by_series.setdefault(id(f), [f, []])[1].append(i)
    for f, irrs in by_series.values():
        for start in range(0, len(irrs), rfig.PANELS_PER_FIGURE):
            chunk = irrs[start : start + rfig.PANELS_PER_FIGURE]
            sec.blocks.append(
                FigureBlock(
                    f"multiples-{_slug(f)}-{start // rfig.PANELS_PER_FIGURE + 1}",
                    rfig.irregularity_multiples(f, chunk, [f"#{numbers[id(i)]}" for i in chunk]),
                    f"Section {series_name(f)}: thickness within ±"
                    f"{rfig.IRREGULARITY_HALF_WINDOW_M:g} m of each irregularity per campaign "
                    "(latest black; dashed: limit; shaded: extent).",
                )
            )
    if len(everything) > MAX_MULTIPLES:
        sec.blocks.append(
            Paragraph(
                f"Small multiples are drawn for the {MAX_MULTIPLES} most urgent irregularities "
                f"of {len(everything)}."
            )
        )
    return sec


def build_report(
    findings: list[SeriesFindings],
    settings: AnalysisSettings,
    source: ReportInput,
    max_figure_series: int = DEFAULT_MAX_FIGURE_SERIES,
    comparison=None,
    structure=None,
) -> Report:
    """Build the yearly report from the findings of the campaigns up to the report year.

    Parameters
    ----------
    findings : list of SeriesFindings
        From :func:`cwa.analyze.analyze_survey` on the survey restricted to years up to
        ``source.year``.
    settings : AnalysisSettings
        The settings of that analysis.
    source : ReportInput
        Input file, report year and date.
    max_figure_series : int
        Figures are drawn for at most this many series, most urgent first.
    comparison : cwa.compare.run.Comparison, optional
        The model against the surveys (``cwa compare``); adds the model section.
    structure : cwa.compare.locations.StructurePositions, optional
        Supports, droppers and midspans for the residual map (with ``comparison``).

    Returns
    -------
    Report
        Call :meth:`Report.close` when rendered.
    """
    ranked = ranked_actions(findings)
    with_figures = series_order(findings)[:max_figure_series]
    names = sorted({f.section for f in findings})
    subtitle = (
        f"Survey {_files_named(source.files)}, campaign {source.year}; "
        f"{len(names)} section{'s' if len(names) != 1 else ''}"
    )
    # The figures stay open until both renderers have drawn them (Report.close).
    with matplotlib.rc_context({"figure.max_open_warning": 0}):
        sections = [
            action_section(findings, ranked, settings.planning_horizon_years),
            _condition_section(findings, with_figures, settings),
            _why_section(findings, with_figures, settings),
            _irregularity_section(findings),
        ]
        if comparison is not None:
            sections.append(model_section(comparison, structure))
        sections.append(appendix_section(findings, settings, source, with_figures, comparison))
    return Report(f"Contact-wire report {source.year}", subtitle, sections)


def _files_named(files) -> str:
    """The survey's files for a title: the file, or the first and last of several."""
    names = [name for name, _ in files]
    if len(names) == 1:
        return names[0]
    return f"{names[0]} … {names[-1]} ({len(names)} files)"
