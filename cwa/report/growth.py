"""Growth of the structural wear components, in numbers and in words.

Growth of the structural wear components ("wear at dropper spacing grew by X % since last
year") is measured as the Welch power spectral density integrated over the band of each
catenary feature: the wavelengths within the peak-labelling tolerance (±10 %) of the
dropper spacing, half span, span and two spans (:func:`cwa.analysis.spectrum.structure_label`).
That band power is the variance [mm²] the feature contributes to the thickness profile.
The Welch estimate is used rather than the AR one because a high-order AR model puts a
periodic component into a peak that can be narrower than the frequency grid, so its
sampled integral is off by some 10 %; Welch's Hann segments spread it over a few grid
points well inside the band. Bands that the Welch segments cannot resolve (span-scale
bands of short sections: fewer than three Welch frequencies in the band) fall back on the
AR spectrum, and the report says which estimate each band used.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import trapezoid

from cwa.analysis.spectrum import DEFAULT_LABEL_REL_TOL, STRUCTURE_WORDS, structure_lengths_m
from cwa.analyze import AnalysisSettings, SeriesFindings
from cwa.report import figures as fig_mod

#: Welch frequencies a band needs for its power to come from the Welch spectrum.
MIN_BAND_POINTS = 3


def band_power_mm2(
    frequency_per_m: np.ndarray, psd_mm2_m: np.ndarray, band: tuple[float, float]
) -> float:
    """Power of a one-sided PSD in a frequency band (trapezoid rule over the grid points).

    Parameters
    ----------
    frequency_per_m : ndarray
        Frequency grid [1/m].
    psd_mm2_m : ndarray
        One-sided power spectral density on that grid [mm²·m].
    band : (float, float)
        Lowest and highest frequency [1/m], both included.

    Returns
    -------
    float
        The band's share of the variance [mm²]; NaN with fewer than two grid points in
        the band.
    """
    lo, hi = band
    inside = (frequency_per_m >= lo) & (frequency_per_m <= hi)
    if np.count_nonzero(inside) < 2:
        return float("nan")
    return float(trapezoid(psd_mm2_m[inside], frequency_per_m[inside]))


def structural_bands(
    settings: AnalysisSettings, f: SeriesFindings, kind: str
) -> dict[str, tuple[float, float]]:
    """Frequency bands [1/m] of the catenary features, or of the latest year's peaks.

    With the geometry given: wavelengths within ±10 % of the dropper spacing, half span,
    span and two spans. Without it: the three most prominent peaks of the latest AR
    spectrum, each with the same ±10 % wavelength band, named by their wavelength.

    Parameters
    ----------
    settings : AnalysisSettings
        For ``span_m`` and ``dropper_spacing_m`` [m].
    f : SeriesFindings
        For the peaks when the geometry is not given.
    kind : {"avg", "min"}

    Returns
    -------
    dict
        Band name -> (lowest, highest) frequency [1/m].
    """
    tol = DEFAULT_LABEL_REL_TOL
    lengths = {
        STRUCTURE_WORDS[name]: length
        for name, length in structure_lengths_m(
            settings.span_m or None, settings.dropper_spacing_m or None
        ).items()
    }
    if not lengths:
        latest = [s for s in f.spectra if s.kind == kind]
        for p in latest[-1].peaks[:3] if latest else []:
            lengths[f"{p.wavelength_m:.1f} m component"] = p.wavelength_m
    return {name: (1.0 / (L * (1 + tol)), 1.0 / (L * (1 - tol))) for name, L in lengths.items()}


def band_growth(
    f: SeriesFindings, kind: str, bands: dict[str, tuple[float, float]]
) -> tuple[list[int], dict[str, list[float]], dict[str, str]]:
    """Band power per campaign [mm²] for each band, from the spectra of one kind (on the
    stretch every campaign's spectrum covers where theirs differ, :func:`compared_stretch_m`).

    Returns
    -------
    years : list of int
        Campaigns with a spectrum of this kind.
    powers : dict
        Band name -> power per campaign [mm²].
    estimator : dict
        Band name -> ``"Welch"`` or ``"AR"``: Welch where its frequency grid has at least
        :data:`MIN_BAND_POINTS` points in the band in every campaign (the segments are
        too short for span-scale bands on short sections), else the AR spectrum.
    """
    # on one stretch of the wire where the campaigns' own spectra span different ones
    items = f.growth_spectra.get(kind) or [s for s in f.spectra if s.kind == kind]
    years = [s.year for s in items]
    powers, estimator = {}, {}
    for name, (lo, hi) in bands.items():
        welch_ok = all(
            np.count_nonzero((s.welch.frequency_per_m >= lo) & (s.welch.frequency_per_m <= hi))
            >= MIN_BAND_POINTS
            for s in items
        )
        estimator[name] = "Welch" if welch_ok else "AR"
        spectra = [s.welch if welch_ok else s.ar for s in items]
        powers[name] = [
            band_power_mm2(sp.frequency_per_m, sp.psd_mm2_m, (lo, hi)) for sp in spectra
        ]
    return years, powers, estimator


def compared_stretch_m(f: SeriesFindings, kind: str) -> tuple[float, float] | None:
    """The stretch [m] (first and last bin centres) band power of ``kind`` is compared
    on, where the campaigns' own spectra span different stretches; else None."""
    shared = f.growth_spectra.get(kind)
    if not shared:
        return None
    return shared[0].start_m, shared[0].end_m


def change_pct(p: list[float], k: int) -> float:
    """Change of the latest value against ``p[k]`` [%]; NaN if undefined."""
    if len(p) < 2 or not (np.isfinite(p[-1]) and np.isfinite(p[k]) and p[k] > 0):
        return float("nan")
    return 100.0 * (p[-1] / p[k] - 1.0)


def growth_sentences(
    years: list[int], powers: dict[str, list[float]], kind: str, estimator: dict[str, str]
) -> list[str]:
    """Plain-words growth since last year of the first band (the dropper spacing when
    the geometry is given) and of the band that grew most, if that is another one."""
    label = fig_mod.KIND_LABEL[kind].capitalize()
    if len(years) < 2:
        return [f"{label}: one campaign with a spectrum, so no growth can be measured yet."]
    steps = {name: change_pct(p, -2) for name, p in powers.items()}
    steps = {name: v for name, v in steps.items() if np.isfinite(v)}
    if not steps:
        return []
    chosen = [next(iter(steps))]
    fastest = max(steps, key=steps.__getitem__)
    if fastest != chosen[0] and steps[fastest] > 0:
        chosen.append(fastest)
    out = []
    for name in chosen:
        p, step = powers[name], steps[name]
        text = (
            f"{label}: wear at the {name} {'grew' if step >= 0 else 'fell'} by "
            f"{abs(step):.0f} % since last year ({years[-2]} to {years[-1]}; power in the "
            f"{estimator[name]} spectrum's band {p[-2]:.2g} to {p[-1]:.2g} mm²)"
        )
        since_first = change_pct(p, 0)
        if len(years) > 2 and np.isfinite(since_first):
            text += f", {since_first:+.0f} % since {years[0]}"
        out.append(text + ".")
    return out
