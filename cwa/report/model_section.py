"""The report's model section: the comparison of the model with the surveys."""

from __future__ import annotations

from cwa.report.document import DASH, FigureBlock, Paragraph, Section, Table, fmt_fixed
from cwa.report.limits import MAX_FAILURE_ROWS

#: Captions of the comparison's figures (:func:`cwa.report.compare_figures.compare_figures`).
FIGURE_CAPTIONS = {
    "residual_along_line": (
        "Held-out residual (measured − predicted loss) along the line, over the supports, "
        "droppers and midspans; grey band: ± the noise floor; shaded: the stretches where "
        "the model fails."
    ),
    "residual_spectrum": (
        "Power spectral density of the held-out residual (AR, order by AIC), with the "
        "catenary's lengths marked and the level of white noise as large as the noise floor: "
        "power well above it at a structural length (dropper spacing, half span, span, two "
        "spans) says that what the model misses repeats with that structure."
    ),
    "error_ladder": (
        "Error ladder: held-out RMSE (± 2 bootstrap SE) of the model as effects are added, "
        "and of each candidate added alone (in brackets; green: significant), against the "
        "noise floor (dashed)."
    ),
    "binarisation": (
        "The seed's comparison (its eqs. 15–16 and Fig. 16): for each pair of campaigns the "
        "normalised loss of the later one from its minimum thickness (grey; orange: its "
        "severe bins), with the positions where the force simulated on the earlier one's "
        "wire reaches its mean + 3σ (red ticks). Severe loss with no high force near it is "
        "what the force alone does not explain."
    ),
    "candidate_evidence": (
        "The held-out residual (grey) against what each of the three best candidates adds "
        "to the prediction (green: significant): a candidate that explains the failures "
        "follows the residual, adding loss where it is positive."
    ),
}


def model_section(comparison, structure) -> Section:
    """Model against the surveys: error ladder, candidate effects, failures, residual map."""
    from cwa.compare.summary import summary_lines
    from cwa.report.compare_figures import compare_figures

    sec = Section("model", "5. Model comparison")
    for line in summary_lines(comparison):
        if line.lstrip().startswith("…"):
            continue  # points to diagnosis.json; the failure table below lists them
        sec.blocks.append(Paragraph(line.strip()[0].upper() + line.strip()[1:]))
    floor = comparison.floor_pair_mm[-1]
    sec.blocks.append(
        Table(
            "ladder",
            "Error ladder: held-out RMSE of the yearly average-thickness loss as effects are "
            f"added (noise floor {floor:.4f} mm)",
            ["model", "held-out RMSE [mm]", "R² [-]", "RMSE / noise floor [-]", "significant"],
            [
                [
                    " + ".join(r.effects),
                    f"{r.result.scores.rmse_mm:.4f}",
                    fmt_fixed(r.result.scores.r2, 3),
                    fmt_fixed(r.result.scores.rmse_mm / floor, 2),
                    DASH if r.verdict is None else ("yes" if r.verdict.significant else "no"),
                ]
                for r in comparison.ladder
            ],
        )
    )
    sec.blocks.append(
        Table(
            "candidates",
            "Effects not in the model, best first (significant: held-out RMSE falls by more "
            "than two bootstrap standard errors and BIC improves)",
            ["effect", "held-out RMSE [mm]", "RMSE decrease [mm]", "2 SE [mm]", "significant"],
            [
                [
                    c.effect,
                    f"{c.result.scores.rmse_mm:.4f}",
                    f"{c.verdict.delta_rmse_mm:+.4f}",
                    f"{c.verdict.two_se_mm:.4f}",
                    "yes" if c.verdict.significant else "no",
                ]
                for c in comparison.candidates
            ],
        )
    )
    # the order of diagnosis.json and the summary above: |mean residual| × length
    failures = comparison.failures
    sec.blocks.append(
        Table(
            "failures",
            "Where the model fails: stretches whose residual (measured − predicted) is "
            f"significant against the noise floor ({len(failures)}"
            f"{'' if len(failures) <= MAX_FAILURE_ROWS else f'; the {MAX_FAILURE_ROWS} largest'}"
            ", largest |mean residual| × length first)",
            [
                "from [m]",
                "to [m]",
                "mean residual [mm]",
                "peak residual [mm]",
                "location class",
            ],
            [
                [
                    f"{g.start_m:.1f}",
                    f"{g.end_m:.1f}",
                    f"{g.residual_mm:+.3f}",
                    f"{g.peak_residual_mm:+.3f}",
                    g.location_class,
                ]
                for g in failures[:MAX_FAILURE_ROWS]
            ],
        )
    )
    for key, figure in compare_figures(comparison, structure).items():
        sec.blocks.append(FigureBlock(f"model-{key}", figure, FIGURE_CAPTIONS[key]))
    return sec
