"""The yearly report's content, built once from the findings and shared by HTML and PDF.

A :class:`~cwa.report.document.Report` is a list of sections in reading order: action
summary, condition of the wire, why it wears there (:mod:`cwa.report.why_section`),
irregularities, the model comparison when a model was given
(:mod:`cwa.report.model_section`) and the method appendix
(:mod:`cwa.report.appendix`). The blocks they hold are :mod:`cwa.report.document`'s; the
renderers in :mod:`cwa.report.html` and :mod:`cwa.report.pdf` only lay them out.
The growth of the structural bands is measured in :mod:`cwa.report.growth`.
"""

from __future__ import annotations

import matplotlib

from cwa.analysis.alignment import measured_extent_m, one_stretch
from cwa.analysis.irregularities import urgency_key
from cwa.analyze import AnalysisSettings, SeriesFindings
from cwa.report import figures as fig_mod
from cwa.report import report_figures as rfig
from cwa.report.actions import action_section, ranked_actions, series_order, when_text
from cwa.report.appendix import appendix_section
from cwa.report.document import (
    FigureBlock,
    Paragraph,
    Report,
    ReportInput,
    Section,
    Table,
    figure_cap_note,
    fmt_fixed,
    rate_text,
    series_name,
    series_slug,
)
from cwa.report.limits import (
    DEFAULT_MAX_FIGURE_SERIES,
    MAX_IRREGULARITY_ROWS,
    MAX_MULTIPLES,
)
from cwa.report.model_section import model_section
from cwa.report.why_section import why_section


def _part_of_the_line_notes(findings) -> list[Paragraph]:
    """Where a series' latest campaign measured less than its campaigns cover: its
    "now" is of that stretch; where an earlier one did: the loss rates are of the stretch
    every campaign measured."""
    out = []
    for f in series_order(findings):
        series = f.aligned
        extents = [measured_extent_m(series, int(y)) for y in series.years]
        spans = [e for e in extents if e is not None]
        latest = extents[-1]
        if latest is None or not spans:
            continue
        lo, hi = min(a for a, _ in spans), max(b for _, b in spans)
        where = f"Section {series_name(f)}: the" if len(findings) > 1 else "The"
        if one_stretch([latest, (lo, hi)], series):
            # the latest campaign measured it all; an earlier one may not have
            stretches = {t.lowest_stretch_m for t in f.trends.values()} - {None}
            if stretches:
                a = min(s for s, _ in stretches)
                b = max(e for _, e in stretches)
                out.append(
                    Paragraph(
                        f"{where} loss rates are taken on {fmt_fixed(a, 1)} to "
                        f"{fmt_fixed(b, 1)} m, the stretch every campaign measured, of the "
                        f"{fmt_fixed(lo, 1)} to {fmt_fixed(hi, 1)} m the campaigns cover; "
                        "the thickness now is the latest campaign's, over all of it."
                    )
                )
            continue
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
    sec.blocks += figure_cap_note(findings, with_figures)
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
                f"yearly-{series_slug(f)}",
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
        key = series_slug(f)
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
                    f"multiples-{series_slug(f)}-{start // rfig.PANELS_PER_FIGURE + 1}",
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
            why_section(findings, with_figures, settings),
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
