"""The survey-analysis orchestrator: survey table -> findings, no physics of its own.

It runs, for every (section, wire) series: alignment, yearly statistics and trends,
AR and Welch spectra with labelled peaks, Morlet scalograms and emerging components,
and local irregularities with replacement decisions. The functions doing the work live
in :mod:`cwa.analysis`; this module only chains them and collects the results in
:class:`SeriesFindings` (arrays kept for the report layer) and a JSON-ready dict.
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass, field

import numpy as np
import pandas as pd

from cwa.analysis.alignment import (
    DEFAULT_MAX_SHIFT_M,
    AlignedSeries,
    align_survey,
)
from cwa.analysis.alignment_notes import alignment_notes
from cwa.analysis.campaign_spectra import SpectrumFindings, campaign_spectrum, growth_spectra
from cwa.analysis.emerging import EmergingComponent, emerging_components
from cwa.analysis.gaps import DEFAULT_MAX_GAP_M, fill_short_gaps
from cwa.analysis.irregularities import Irregularity, find_irregularities
from cwa.analysis.renewal import (
    Renewal,
    current_wire,
    realigned_on_new_wire,
    replaced_note,
    series_renewals,
)
from cwa.analysis.spectrum import DEFAULT_MAX_ORDER
from cwa.analysis.statistics import BoxStatistics, Trend, trend, yearly_statistics
from cwa.analysis.wavelet import Scalogram, scalogram
from cwa.wire import DEFAULT_WIRE_TYPE, replacement_threshold_mm, wire_type

KINDS = ("avg", "min")
#: Warnings that change what the losses and irregularities mean (a misplaced campaign,
#: renewed wire, a campaign read thicker): said on the terminal and in the report's
#: caution box, not only in the list of notes.
CAUTION_PREFIXES = ("alignment of", "wire renewed", "thicker reading")


@dataclass(frozen=True)
class AnalysisSettings:
    """Parameters of ``cwa analyze``.

    Attributes
    ----------
    wire_type : str
        EN 50149 wire designation for the threshold (default AC-100).
    threshold_mm : float or None
        Replacement threshold [mm]; None = from the wire type (REFERENCE.md §3).
    planning_horizon_years : float
        An irregularity expected at the threshold within this many years is ``plan``.
    max_ar_order : int
        Largest AR order searched by AIC.
    span_m, dropper_spacing_m : float or None
        Catenary geometry [m] for labelling spectral peaks.
    reference_year : int or None
        Campaign whose grid the others are aligned to (default: the first).
    max_shift_m : float
        Largest alignment offset searched [m].
    max_gap_m : float
        Longest gap [m] spectral methods may bridge.
    campaign_offsets_m : dict of int to float or None
        Known offsets [m] of some campaigns (e.g. from support positions the measuring
        car logged), added to their reported positions instead of estimated offsets
        (:func:`cwa.analysis.alignment.align_series`); None = all estimated.
    """

    wire_type: str = DEFAULT_WIRE_TYPE
    threshold_mm: float | None = None
    planning_horizon_years: float = 3.0
    max_ar_order: int = DEFAULT_MAX_ORDER
    span_m: float | None = None
    dropper_spacing_m: float | None = None
    reference_year: int | None = None
    max_shift_m: float = DEFAULT_MAX_SHIFT_M
    max_gap_m: float = DEFAULT_MAX_GAP_M
    campaign_offsets_m: dict[int, float] | None = None

    def resolved_threshold_mm(self) -> float:
        if self.threshold_mm is not None:
            return float(self.threshold_mm)
        return replacement_threshold_mm(wire_type(self.wire_type))


@dataclass
class SeriesFindings:
    """Everything ``cwa analyze`` found on one (section, wire) series."""

    aligned: AlignedSeries
    kinds: list[str]
    yearly: list[BoxStatistics]
    trends: dict[str, Trend]
    spectra: list[SpectrumFindings]
    scalograms: dict[tuple[int, str], Scalogram]
    emerging: dict[str, list[EmergingComponent]]
    irregularities: list[Irregularity]
    threshold_mm: float
    warnings: list[str] = field(default_factory=list)
    renewals: list[Renewal] = field(default_factory=list)
    #: by kind, each campaign's spectrum on the stretch every campaign's covers, where
    #: their own spectra span different stretches (band power is compared on these;
    #: :func:`cwa.analysis.campaign_spectra.growth_spectra`)
    growth_spectra: dict[str, list[SpectrumFindings]] = field(default_factory=dict)

    @property
    def section(self) -> str:
        return self.aligned.section

    @property
    def wire(self) -> str:
        return self.aligned.wire


def _spectra(series: AlignedSeries, kind: str, settings: AnalysisSettings, notes: list[str]):
    spectra, scalos = [], {}
    dx = series.sampling_interval_m
    for i, year in enumerate(series.years):
        values = series.thickness(kind)[i]
        if not np.isfinite(values).any():
            continue
        found = campaign_spectrum(series, int(year), kind, values, settings, notes)
        if found is None:
            continue
        spectra.append(found)
        # Short gaps bridged as for the spectra; longer ones stay NaN and the wavelet
        # code treats them like the ends of the record (cone of influence).
        filled, _ = fill_short_gaps(values, dx, settings.max_gap_m)
        scalos[(int(year), kind)] = scalogram(filled, dx, position_m=series.position_m)
    return spectra, scalos


def analyze_series(series: AlignedSeries, kinds: list[str], settings: AnalysisSettings):
    """Run every analysis on one aligned series; see :class:`SeriesFindings`."""
    notes: list[str] = replaced_note(series) + alignment_notes(series)
    if series.years.size == 1:
        notes.append("single campaign: trends and loss rates need two or more campaigns")
    threshold = settings.resolved_threshold_mm()
    renewals = series_renewals(series)
    notes += [r.note() for r in renewals]
    # Trends and irregularities concern the wire in place now; statistics, spectra
    # and scalograms describe each campaign as measured.
    wire = current_wire(series, renewals)
    yearly = yearly_statistics(series, kinds)
    trends = {kind: trend(wire, kind) for kind in kinds}
    spectra, scalos = [], {}
    emerging, comparable = {}, {}
    for kind in kinds:
        s, sc = _spectra(series, kind, settings, notes)
        spectra += s
        shared, note = growth_spectra(series, kind, s, settings)
        if shared is not None:
            comparable[kind] = shared
        notes += [note] if note else []
        scalos.update(sc)
        ordered = [sc[(int(y), kind)] for y in series.years if (int(y), kind) in sc]
        years = [int(y) for y in series.years if (int(y), kind) in sc]
        emerging[kind] = emerging_components(years, ordered) if len(ordered) >= 2 else []
    # Irregularities are decided on the minimum thickness (the thin spots), falling
    # back on the average where only that was measured.
    kind = "min" if "min" in kinds else "avg"
    irregularities = find_irregularities(
        wire.position_m,
        wire.years,
        wire.thickness(kind),
        threshold_mm=threshold,
        planning_horizon_years=settings.planning_horizon_years,
    )
    return SeriesFindings(
        aligned=series,
        kinds=kinds,
        yearly=yearly,
        trends=trends,
        spectra=spectra,
        scalograms=scalos,
        emerging=emerging,
        irregularities=irregularities,
        threshold_mm=threshold,
        warnings=notes,
        renewals=renewals,
        growth_spectra=comparable,
    )


def _analyze_part(
    part: pd.DataFrame, settings: AnalysisSettings, kinds: list[str], keep_scalograms: bool
) -> SeriesFindings:
    """Align and analyse one (section, wire) part of a survey (runs in a worker)."""
    with warnings.catch_warnings():
        # Empty slices of all-NaN columns are reported through the findings instead.
        warnings.simplefilter("ignore", RuntimeWarning)
        (series,) = align_survey(
            part,
            settings.reference_year,
            settings.max_shift_m,
            known_shift_m=settings.campaign_offsets_m,
        )
        series = realigned_on_new_wire(part, series)
        findings = analyze_series(series, kinds, settings)
    if not keep_scalograms:
        # Only figures need the full scalogram arrays (tens of MB per series); the
        # emerging components already hold what was found in them.
        findings.scalograms = {}
    return findings


def analyze_survey(
    survey: pd.DataFrame,
    settings: AnalysisSettings | None = None,
    progress=None,
    workers: int = 1,
    keep_scalograms: int | None = None,
) -> list[SeriesFindings]:
    """Analyse every (section, wire) series of a survey table.

    Parameters
    ----------
    survey : pandas.DataFrame
        As returned by :func:`cwa.survey.read_survey`.
    settings : AnalysisSettings, optional
    progress : callable, optional
        Called with each finished :class:`SeriesFindings` (for a progress bar).
    workers : int
        Processes to analyse series in parallel (series are independent).
    keep_scalograms : int, optional
        Keep the scalogram arrays of the first this many series only (None: all); the
        rest are dropped after the emerging components are found, to bound memory.

    Returns
    -------
    list of SeriesFindings
        In order of first appearance of the (section, wire) pairs.
    """
    settings = settings or AnalysisSettings()
    kinds = list(
        survey.attrs.get("kinds") or [k for k in KINDS if survey[f"{k}_thickness_mm"].notna().any()]
    )
    parts = [part for _, part in survey.groupby(["section", "wire"], sort=False)]
    keep = [keep_scalograms is None or i < keep_scalograms for i in range(len(parts))]
    if workers <= 1 or len(parts) < 2:
        out = []
        for part, k in zip(parts, keep, strict=True):
            out.append(_analyze_part(part, settings, kinds, k))
            if progress is not None:
                progress(out[-1])
        return out
    from concurrent.futures import ProcessPoolExecutor, as_completed

    results: list[SeriesFindings | None] = [None] * len(parts)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {
            pool.submit(_analyze_part, part, settings, kinds, k): i
            for i, (part, k) in enumerate(zip(parts, keep, strict=True))
        }
        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            if progress is not None:
                progress(results[futures[fut]])
    return results


def _num(x, digits: int = 6):
    if x is None:
        return None
    x = float(x)
    return None if not np.isfinite(x) else round(x, digits)


def findings_to_dict(findings: list[SeriesFindings], settings: AnalysisSettings) -> dict:
    """The JSON-ready content of ``findings.json`` (years as strings in object keys)."""
    sections = []
    for f in findings:
        a = f.aligned
        gaps = {
            str(int(y)): {kind: int(np.isnan(a.thickness(kind)[i]).sum()) for kind in f.kinds}
            for i, y in enumerate(a.years)
        }
        sections.append(
            {
                "section": f.section,
                "wire": f.wire,
                "sampling_interval_m": _num(a.sampling_interval_m),
                "years": [int(y) for y in a.years],
                "position_range_m": [_num(a.position_m[0]), _num(a.position_m[-1])],
                "alignment": {
                    "reference_year": int(a.reference_year),
                    "shift_m": {str(y): _num(s, 4) for y, s in a.shift_m.items()},
                    "correlation": {str(y): _num(c, 4) for y, c in a.correlation.items()},
                    "given_years": [int(y) for y in a.given_years],
                    "max_shift_m": _num(a.max_shift_m),
                    # campaigns matching far better beyond the search (see warnings)
                    "far_match": {
                        str(y): {"shift_m": _num(m, 4), "correlation": _num(c, 4)}
                        for y, (m, c) in a.far_match.items()
                    },
                    # campaigns matching far better as C − position (reversed runs)
                    "mirror_match": {
                        str(y): {"c_m": _num(m, 4), "correlation": _num(c, 4)}
                        for y, (m, c) in a.mirror_match.items()
                    },
                    # campaigns matching hundreds of metres off (another origin)
                    "origin_match": {
                        str(y): {"shift_m": _num(m, 4), "correlation": _num(c, 4)}
                        for y, (m, c) in a.origin_match.items()
                    },
                    # given offsets the estimate beats clearly (a typo, a sign)
                    "given_mismatch": {
                        str(y): {"estimated_shift_m": _num(m, 4), "correlation": _num(c, 4)}
                        for y, (m, c) in a.given_mismatch.items()
                    },
                    # given offsets farther from the estimate than a moving pattern explains
                    "given_distance": {
                        str(y): {
                            "estimated_shift_m": _num(m, 4),
                            "correlation": _num(c, 4),
                            "allowed_m": _num(d, 4),
                            "mean_loss_since_reference_mm": _num(loss, 4),
                        }
                        for y, (m, c, d, loss) in a.given_distance.items()
                    },
                    # estimated offsets matched almost as well elsewhere in the search
                    "ambiguous_match": {
                        str(y): {"shift_m": _num(m, 4), "correlation": _num(c, 4)}
                        for y, (m, c) in a.ambiguous_match.items()
                    },
                    # estimated offsets at the end of a search the stretch's length caps
                    "edge_match": {
                        str(y): {"search_m": _num(m, 4)} for y, m in a.edge_match.items()
                    },
                    "flat_years": [int(y) for y in a.flat_years],
                    # campaigns left out: they measured a wire since renewed as a whole
                    "replaced_years": [int(y) for y in a.replaced_years],
                },
                "missing_bins": gaps,
                # stretches reading thicker than the campaign before (new wire or offset)
                "renewals": [r.to_dict() for r in f.renewals],
                "yearly": [
                    {
                        k: (_num(v) if isinstance(v, float) else v)
                        for k, v in s.to_dict().items()
                        if k != "outlier_positions_m"
                    }
                    for s in f.yearly
                ],
                "trend": {kind: t.to_dict() for kind, t in f.trends.items()},
                "spectra": [
                    {
                        "year": s.year,
                        "kind": s.kind,
                        "ar_order": int(s.ar.order),
                        "variance_mm2": _num(s.ar.variance_mm2, 8),
                        "n_bridged_bins": s.n_bridged,
                        "range_m": [_num(s.start_m), _num(s.end_m)],
                        "peaks": [
                            {
                                "frequency_per_m": _num(p.frequency_per_m),
                                "wavelength_m": _num(p.wavelength_m, 4),
                                "psd_mm2_m": _num(p.psd_mm2_m, 8),
                                "prominence_db": _num(p.prominence_db, 3),
                                "structure": p.structure,
                            }
                            for p in s.peaks
                        ],
                    }
                    for s in f.spectra
                ],
                "emerging_components": {
                    kind: [_emerging_dict(c) for c in comps] for kind, comps in f.emerging.items()
                },
                "threshold_mm": _num(f.threshold_mm, 4),
                "irregularities": [_irregularity_dict(i) for i in f.irregularities],
                "warnings": f.warnings,
            }
        )
    return {
        "settings": {
            "wire_type": settings.wire_type,
            "threshold_mm": _num(settings.resolved_threshold_mm(), 4),
            "planning_horizon_years": settings.planning_horizon_years,
            "max_ar_order": settings.max_ar_order,
            "span_m": settings.span_m,
            "dropper_spacing_m": settings.dropper_spacing_m,
            "max_gap_m": settings.max_gap_m,
            "campaign_offsets_m": (
                None
                if settings.campaign_offsets_m is None
                else {str(y): v for y, v in sorted(settings.campaign_offsets_m.items())}
            ),
        },
        "sections": sections,
    }


def _emerging_dict(c: EmergingComponent) -> dict:
    d = {k: (_num(v) if isinstance(v, float) else v) for k, v in asdict(c).items()}
    d["years"] = [int(y) for y in c.years]
    d["power_by_year_mm2"] = {
        str(int(y)): _num(p, 8) for y, p in zip(c.years, c.power_by_year_mm2, strict=True)
    }
    return d


def _irregularity_dict(irr: Irregularity) -> dict:
    lo, hi = irr.loss_rate_ci95
    return {
        "position_m": _num(irr.position_m, 3),
        "start_m": _num(irr.start_m, 3),
        "end_m": _num(irr.end_m, 3),
        "min_thickness_mm": _num(irr.min_thickness_mm, 3),
        "measured_year": irr.measured_year,
        "min_thickness_by_year_mm": {
            str(int(y)): _num(v, 3) for y, v in irr.min_thickness_by_year_mm.items()
        },
        "depth_mm": _num(irr.depth_mm, 3),
        "loss_rate_mm_per_year": _num(irr.loss_rate_mm_per_year, 4),
        "loss_rate_ci95": None if lo is None or hi is None else [_num(lo, 4), _num(hi, 4)],
        "year_reaching_threshold": _num(irr.year_reaching_threshold, 2),
        "year_reaching_threshold_pessimistic": _num(irr.year_reaching_threshold_pessimistic, 2),
        "action": irr.action,
        "rate_basis": irr.rate_basis,
        "detected_by": irr.detected_by,
    }
