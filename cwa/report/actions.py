"""The report's action summary: what to replace now and what to plan, most urgent first.

Every ``replace_now`` and ``plan`` irregularity of all series in one table, the cautions
that bear on it (a misplaced campaign, renewed wire) above it, and the count per section
below. :mod:`cwa.report.content` puts it first in the report.
"""

from __future__ import annotations

from cwa.analysis.irregularities import Irregularity, urgency_key
from cwa.analyze import CAUTION_PREFIXES, SeriesFindings
from cwa.report.document import (
    DASH,
    Paragraph,
    Section,
    Table,
    count_text,
    fmt_fixed,
    rate_text,
    series_name,
)


def _thickness_now_text(f: SeriesFindings, irr: Irregularity) -> str:
    """The minimum thickness, with its campaign where the latest did not measure it."""
    text = fmt_fixed(irr.min_thickness_mm, 1)
    if irr.measured_year < int(f.aligned.years[-1]):
        text += f" (in {irr.measured_year})"
    return text


def when_text(irr: Irregularity) -> str:
    if irr.action == "replace_now":
        return f"now (≤ {irr.threshold_mm:.2f} mm)"
    if irr.year_reaching_threshold is None and irr.year_reaching_threshold_pessimistic is None:
        return DASH
    return (
        f"{fmt_fixed(irr.year_reaching_threshold, 1)} "
        f"({fmt_fixed(irr.year_reaching_threshold_pessimistic, 1)})"
    )


def ranked_actions(findings: list[SeriesFindings]) -> list[tuple[SeriesFindings, Irregularity]]:
    """Every ``replace_now`` and ``plan`` irregularity of all series, most urgent first.

    Urgency as within a series (:mod:`cwa.analysis.irregularities`): replace-now thinnest
    first, then plan by the pessimistic year at the threshold; ties by section and position.
    """
    items = [(f, i) for f in findings for i in f.irregularities if i.action != "monitor"]
    return sorted(items, key=lambda fi: (*urgency_key(fi[1]), fi[0].section, fi[0].wire))


def series_order(findings: list[SeriesFindings]) -> list[SeriesFindings]:
    """Series with the most urgent work first (replace-now count, then plan count)."""

    def key(f: SeriesFindings):
        n_now = sum(i.action == "replace_now" for i in f.irregularities)
        n_plan = sum(i.action == "plan" for i in f.irregularities)
        return (-n_now, -n_plan)

    return sorted(findings, key=key)


def action_section(findings, ranked, horizon_years: float) -> Section:
    sec = Section("actions", "1. Action summary")
    n_now = sum(i.action == "replace_now" for _, i in ranked)
    n_plan = len(ranked) - n_now
    threshold = {f"{f.threshold_mm:.2f}" for f in findings}
    sec.blocks.append(
        Paragraph(
            f"{count_text(n_now, 'irregularity is', 'irregularities are')} at or below the "
            f"replacement limit ({' / '.join(sorted(threshold))} mm) and "
            f"{'needs' if n_now == 1 else 'need'} replacing now; {count_text(n_plan, 'is', 'are')} "
            f"expected to reach it within the planning horizon of {horizon_years:g} years "
            "(by the pessimistic end of the loss rate's 95 % interval) and "
            f"{'needs' if n_plan == 1 else 'need'} planning. Most urgent first."
            if ranked
            else "No irregularity is at the replacement limit or expected to reach it within "
            "the planning horizon."
        )
    )
    # A campaign placed at a wrong offset puts ghost irregularities in the table below;
    # renewed wire takes irregularities out of it.
    for f in series_order(findings):
        for note in f.warnings:
            if note.startswith(CAUTION_PREFIXES):
                where = f" ({series_name(f)})" if len(findings) > 1 else ""
                sec.blocks.append(Paragraph(f"Caution{where}: {note}."))
    rows, data = [], []
    for k, (f, i) in enumerate(ranked, start=1):
        rows.append(
            [
                str(k),
                i.action,
                series_name(f),
                fmt_fixed(i.position_m, 1),
                f"{fmt_fixed(i.start_m, 1)}–{fmt_fixed(i.end_m, 1)}",
                _thickness_now_text(f, i),
                rate_text(i.loss_rate_mm_per_year, i.loss_rate_ci95),
                when_text(i),
            ]
        )
        data.append(
            {
                "action": i.action,
                "section": f.section,
                "wire": f.wire,
                "position-m": f"{i.position_m:.2f}",
            }
        )
    sec.blocks.append(
        Table(
            "action-summary",
            "Irregularities needing action, most urgent first",
            [
                "#",
                "action",
                "section",
                "position [m]",
                "extent [m]",
                "min. thickness now [mm]",
                "loss rate [mm/year] (95 % CI)",
                "year at limit [year]: fitted (pessimistic)",
            ],
            rows,
            data,
        )
    )
    older = sum(i.measured_year < int(f.aligned.years[-1]) for f, i in ranked)
    if older:
        sec.blocks.append(
            Paragraph(
                f"{count_text(older, 'thickness has', 'thicknesses have')} a year in brackets: the "
                "latest campaign did not measure the spot, so the wire there may be thinner "
                "now, and its year at limit is projected from that year's reading. Measure it "
                "before deciding."
            )
        )
    counts = []
    for f in series_order(findings):
        n = {a: sum(i.action == a for i in f.irregularities) for a in ("replace_now", "plan")}
        n["monitor"] = len(f.irregularities) - n["replace_now"] - n["plan"]
        counts.append(
            [
                series_name(f),
                str(n["replace_now"]),
                str(n["plan"]),
                str(n["monitor"]),
                fmt_fixed(f.threshold_mm, 2),
            ]
        )
    sec.blocks.append(
        Table(
            "action-counts",
            "Irregularities per section",
            ["section", "replace now", "plan", "monitor", "limit [mm]"],
            counts,
        )
    )
    return sec
