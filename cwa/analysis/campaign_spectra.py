"""The spectra of each campaign, and the spectra on which campaigns are compared.

Each campaign's AR and Welch spectra are taken over the longest stretch of it without
gaps longer than the bridging limit (:func:`cwa.analysis.gaps.bridge_gaps`): they
describe that campaign as measured. Band power compared from campaign to campaign
("wear at the dropper spacing grew by 16 %") must come from one stretch of the wire:
where a campaign measured part of the line, or a long dropout cut its spectrum short,
the others' spectra of the whole line hold other irregularities, and a different length
changes the AR order AIC selects. On the example survey with its 2024 campaign cut to
300–600 m, its spectrum came out at order 18 against 98–100, and the two-span band
"grew by 311 %" from 2023, against +2 % on the whole survey (+14 % on 300–600 m);
:func:`growth_spectra` gives every campaign's spectrum on the stretch all of them cover
instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cwa.analysis.alignment import AlignedSeries, one_stretch
from cwa.analysis.gaps import bridge_gaps
from cwa.analysis.spectrum import (
    ARSpectrum,
    SpectralPeak,
    WelchSpectrum,
    ar_spectrum,
    spectral_peaks,
    welch_spectrum,
)

#: Spectra need this many samples at least after bridging gaps.
MIN_SPECTRAL_SAMPLES = 64


@dataclass
class SpectrumFindings:
    """Spectra of one campaign and kind, with how the gaps were handled; ``start_m`` and
    ``end_m`` are the centres [m] of the first and last bins the spectra use."""

    year: int
    kind: str
    ar: ARSpectrum
    welch: WelchSpectrum
    peaks: list[SpectralPeak]
    n_bridged: int
    n_dropped: int
    start_m: float
    end_m: float


def campaign_spectrum(
    series: AlignedSeries,
    year: int,
    kind: str,
    values_mm: np.ndarray,
    settings,
    notes: list[str],
) -> SpectrumFindings | None:
    """AR (order by AIC) and Welch spectra of one campaign's ``values_mm`` on the grid
    [mm], with the peaks labelled; None, with a note, where too few bins are left.

    ``settings`` is a :class:`cwa.analyze.AnalysisSettings` (``max_gap_m``,
    ``max_ar_order``, ``span_m``, ``dropper_spacing_m``).
    """
    dx = series.sampling_interval_m
    bridged = bridge_gaps(values_mm, dx, settings.max_gap_m)
    if bridged.values.size < MIN_SPECTRAL_SAMPLES:
        notes.append(
            f"{year} {kind}: longest stretch without gaps over {settings.max_gap_m:g} m has "
            f"{bridged.values.size} bins; no spectrum"
        )
        return None
    if bridged.n_dropped:
        notes.append(
            f"{year} {kind}: spectra use {series.position_m[bridged.start]:.1f}–"
            f"{series.position_m[bridged.stop - 1]:.1f} m (gaps over "
            f"{settings.max_gap_m:g} m elsewhere; {bridged.n_dropped} bins left out)"
        )
    ar = ar_spectrum(bridged.values, dx, max_order=settings.max_ar_order)
    if ar.order >= 0.9 * ar.orders[-1]:
        notes.append(
            f"{year} {kind}: AIC is lowest at order {ar.order}, near the largest searched "
            f"({ar.orders[-1]}): a lower minimum may lie beyond it (--max-ar-order searches "
            "further, up to a third of the bins), and an order this high may over-fit a "
            "nearly periodic profile; see the NAIC figure"
        )
    return SpectrumFindings(
        int(year),
        kind,
        ar,
        welch_spectrum(bridged.values, dx),
        spectral_peaks(ar, settings.span_m, settings.dropper_spacing_m),
        bridged.n_bridged,
        bridged.n_dropped,
        float(series.position_m[bridged.start]),
        float(series.position_m[bridged.stop - 1]),
    )


def growth_spectra(
    series: AlignedSeries, kind: str, spectra: list[SpectrumFindings], settings
) -> tuple[list[SpectrumFindings] | None, str | None]:
    """The spectra of ``kind`` to compare band power on, from campaign to campaign.

    ``spectra`` are the campaigns' own. Where they all span the same stretch, up to the
    campaigns' offsets and two bins, they are compared as they are: (None, None). Else
    every campaign's spectrum again on the stretch all of them cover, and None; or,
    where that stretch is too short for a spectrum, (None, a note saying that the band
    powers compare different stretches).
    """
    own = [s for s in spectra if s.kind == kind]
    if len(own) < 2:
        return None, None
    if one_stretch([(s.start_m, s.end_m) for s in own], series):
        return None, None
    lo, hi = max(s.start_m for s in own), min(s.end_m for s in own)
    inside = (series.position_m >= lo - 1e-9) & (series.position_m <= hi + 1e-9)
    if inside.sum() < MIN_SPECTRAL_SAMPLES:
        return None, (
            f"{kind}: the campaigns' spectra cover different stretches with less than "
            f"{MIN_SPECTRAL_SAMPLES} bins in common, so the band powers compare different "
            "stretches of the wire"
        )
    rows = {int(y): i for i, y in enumerate(series.years)}
    values = series.thickness(kind)
    shared = []
    for s in own:
        cut = np.where(inside, values[rows[s.year]], np.nan)
        # the campaigns' own spectra said what there is to say about their gaps and orders
        found = campaign_spectrum(series, s.year, kind, cut, settings, notes=[])
        if found is None:
            return None, (
                f"{kind}: the {s.year} campaign leaves too few bins on "
                f"{lo:.1f} to {hi:.1f} m, the stretch every campaign's spectrum covers, so "
                "the band powers compare different stretches of the wire"
            )
        shared.append(found)
    return shared, None
