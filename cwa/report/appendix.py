"""The method appendix of the report: input, method, parameters, software, notes."""

from __future__ import annotations

import dataclasses
from importlib import metadata

import numpy as np

from cwa.analysis.irregularities import DetectionSettings
from cwa.analysis.spectrum import DEFAULT_LABEL_REL_TOL
from cwa.analysis.wavelet import DEFAULT_WAVELET
from cwa.report.document import Paragraph, ReportInput, Section, Table, series_name

SOFTWARE = ("cwa", "numpy", "scipy", "pandas", "statsmodels", "PyWavelets", "matplotlib", "numba")
# What an analysis setting left at None means.
_UNSET = {
    "threshold_mm": "from the wire type",
    "reference_year": "the first campaign",
    "campaign_offsets_m": "all estimated by cross-correlation",
}


def _setting(name: str, value) -> str:
    """A parameter as the appendix prints it."""
    if value is None:
        return _UNSET.get(name, "not given")
    if name == "campaign_offsets_m":
        return "given: " + ", ".join(f"{y} {v:+.3f} m" for y, v in sorted(value.items()))
    if isinstance(value, float):
        # a derived value such as 0.1/√12 is not printed to seventeen digits
        return np.format_float_positional(value, precision=4, fractional=False, trim="-")
    return str(value)


def _versions() -> list[list[str]]:
    rows = []
    for name in SOFTWARE:
        try:
            rows.append([name, metadata.version(name)])
        except metadata.PackageNotFoundError:
            rows.append([name, "not installed"])
    return rows


def appendix_section(
    findings, settings, source: ReportInput, with_figures, comparison=None
) -> Section:
    sec = Section("appendix", "Method appendix")
    used = [y for y in source.years_in_survey if y <= source.year]
    sec.blocks.append(
        Paragraph(
            f"Input {', '.join(f'{name} (SHA-256 {sha})' for name, sha in source.files)}. "
            f"Campaigns in the survey: "
            f"{', '.join(map(str, source.years_in_survey))}; this report for {source.year} uses "
            f"{', '.join(map(str, used))}. Made {source.created_utc}."
        )
    )
    sec.blocks.append(
        Paragraph(
            "Computed per section and wire: the campaigns aligned on the reference year by "
            "cross-correlation and resampled onto one grid; box-plot statistics per campaign on "
            "its own bins; loss rates (OLS over the campaigns with Student-t 95 % intervals) of "
            "the mean over the bins measured every year and of the lowest value; AR spectra "
            "(Yule–Walker, biased autocovariance, order by AIC) and Welch spectra of the "
            "mean-removed series, gaps up to the bridging limit bridged; complex Morlet "
            "scalograms with the cone of influence and a 95 % test against an AR(1) background "
            "(Torrence & Compo 1998); local irregularities as a robust deficit of the minimum "
            "thickness below a running-median baseline, tracked over the campaigns, with the "
            "decision replace now / plan / monitor against the limit."
        )
    )
    if comparison is not None:
        opts = ", ".join(f"{k} {v}" for k, v in source.model_request.items())
        sec.blocks.append(
            Paragraph(
                f"Model comparison ({opts}): for each pair of consecutive campaigns the line "
                "was simulated with the earlier campaign's measured average-thickness loss as "
                "penalty offsets, each effect's predicted loss fitted with one non-negative "
                "factor on all pairs but the last and scored on the last (cwa compare, "
                "baseline: mechanical wear; every other effect of the catalogue tried)."
            )
        )
    elif source.model_request:
        opts = ", ".join(f"{k} {v}" for k, v in source.model_request.items())
        sec.blocks.append(
            Paragraph(
                f"Model comparison was requested ({opts}) but is omitted: it needs --preset, "
                "--speed-kmh, --passes-per-day or --passes-per-year, --current-a and at least "
                "two campaigns. The preset's span and dropper spacing only label the spectral "
                "peaks where --span-m / --dropper-spacing-m were not given (see the parameters)."
            )
        )
    else:
        sec.blocks.append(
            Paragraph(
                "Model comparison: no catenary preset was given, so the report has no model "
                "section (give --preset, --speed-kmh, --passes-per-day and --current-a)."
            )
        )
    det = DetectionSettings()
    params = [[k, _setting(k, v)] for k, v in dataclasses.asdict(settings).items()]
    params.insert(1, ["threshold used [mm]", f"{settings.resolved_threshold_mm():.2f}"])
    params += [[f"irregularity {k}", _setting(k, v)] for k, v in dataclasses.asdict(det).items()]
    params += [
        ["wavelet", DEFAULT_WAVELET],
        ["structural band half width", f"±{DEFAULT_LABEL_REL_TOL:.0%} of the wavelength"],
    ]
    sec.blocks.append(
        Table(
            "parameters",
            "Parameters (lengths in m, thickness in mm)",
            ["parameter", "value"],
            params,
        )
    )
    sec.blocks.append(Table("software", "Software", ["package", "version"], _versions()))
    notes = [[series_name(f), w] for f in findings for w in f.warnings]
    if len(with_figures) < len(findings):
        shown = ", ".join(series_name(f) for f in with_figures)
        notes.append(
            [
                "figures",
                f"drawn for {len(with_figures)} of {len(findings)} series (most urgent first: "
                f"{shown}); the others appear in the tables",
            ]
        )
    if notes:
        sec.blocks.append(Table("notes", "Notes from the analysis", ["series", "note"], notes))
    return sec
