"""Where the model fails: significant residual segments, statistics, spectrum, correlations.

The residual is measured − predicted thickness loss [mm] per survey bin. A stretch is a
**significant failure** when its residual, averaged over a window of ``window_m``, lies
more than ``z`` standard errors of that window mean from zero. The standard error comes
from the pair's measurement-error model (:class:`cwa.compare.noise_floor.PairNoise`): white
bin errors average down, resampling and alignment errors are shared by neighbouring
bins and are largest at steep features, so a sharp irregularity that the survey itself
blurs is not taken for a model failure. Given only a number σ the error is taken as
independent from bin to bin, σ/√w. Neighbouring flagged bins form one segment; its
location class is that of the bin with the largest |residual|
(:mod:`cwa.compare.locations`).

The residual's spectrum is the project's AR estimate (:func:`cwa.analysis.spectrum.ar_spectrum`)
with its peaks labelled by the catenary's lengths (dropper spacing, half span, span,
two spans). Correlations with simulated quantities are Pearson's r
(``scipy.stats.pearsonr``). Neighbouring bins are not independent: force, distance from
support and a residual that follows them are smooth along the line and repeat with the
span, so the p-value is taken with an effective number of bins (Bartlett's variance of
r between two autocorrelated series, :func:`effective_bins`), not with their count,
which would make a weak correlation of two smooth quantities look certain.

:func:`examine_residual` runs every examination of a comparison's held-out residual
(the span fold of :mod:`cwa.compare.periodicity` among them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import label, uniform_filter1d
from scipy.stats import pearsonr
from scipy.stats import t as student_t
from statsmodels.tsa.stattools import acf

from cwa.analysis.gaps import bridge_gaps
from cwa.analysis.spectrum import ARSpectrum, SpectralPeak, ar_spectrum, spectral_peaks
from cwa.compare.locations import LOCATION_CLASSES, distance_to_nearest_m, structure_positions
from cwa.compare.noise_floor import PairNoise
from cwa.compare.periodicity import SpanPeriodicity, span_periodicity
from cwa.errors import InputError
from cwa.sim.model import Catenary

DEFAULT_WINDOW_M = 2.0
DEFAULT_Z = 4.0
# the summary names a correlation a link below this p: 0.05 shared by the five
# quantities correlated (Bonferroni)
CORRELATION_P_VALUE = 0.01


@dataclass(frozen=True)
class ResidualSegment:
    """A stretch where the residual is significant against the noise floor.

    Attributes
    ----------
    start_m, end_m : float
        Edges of the segment in survey coordinates [m] (bin edges).
    peak_m : float
        Centre of the bin with the largest |residual| [m].
    residual_mm : float
        Mean residual over the segment's bins [mm] (positive: more loss measured than
        predicted).
    peak_residual_mm : float
        Residual at ``peak_m`` [mm].
    location_class : str
        Location class at ``peak_m``.
    simulated : dict of str to dict
        For every simulated quantity given: ``{"mean", "min", "max"}`` over the segment
        (units those of the quantity).
    """

    start_m: float
    end_m: float
    peak_m: float
    residual_mm: float
    peak_residual_mm: float
    location_class: str
    simulated: dict[str, dict[str, float]] = field(default_factory=dict)


def _checked(position_m, residual_mm) -> tuple[np.ndarray, np.ndarray, float]:
    x = np.asarray(position_m, dtype=float)
    r = np.asarray(residual_mm, dtype=float)
    if x.ndim != 1 or r.shape != x.shape or x.size < 3:
        raise InputError(
            f"position_m {x.shape} and residual_mm {r.shape} must be 1-D of one length >= 3"
        )
    steps = np.diff(x)
    if not np.all(np.isfinite(x)) or np.any(steps <= 0):
        raise InputError("position_m must be finite and increasing [m]")
    dx = float(np.median(steps))
    if not np.allclose(steps, dx, rtol=1e-6, atol=1e-9):
        raise InputError("position_m must be a uniform grid [m] (the aligned survey's bins)")
    return x, r, dx


def residual_segments(
    position_m,
    residual_mm,
    noise: PairNoise | float,
    location_classes,
    simulated: Mapping[str, np.ndarray] | None = None,
    window_m: float = DEFAULT_WINDOW_M,
    z: float = DEFAULT_Z,
) -> list[ResidualSegment]:
    """Segments where the window-averaged residual exceeds z noise standard errors.

    Parameters
    ----------
    position_m : array_like, shape (n,)
        Uniform bin centres in survey coordinates [m].
    residual_mm : array_like, shape (n,)
        Measured − predicted loss [mm]; NaN bins are never flagged.
    noise : PairNoise or float
        Measurement error of the compared loss: the pair's model
        (``yearly_loss_noise_floor(series).pairs[k]``, on the same bins) or the RMS
        error of one bin [mm], > 0, taken as independent between bins.
    location_classes : array_like of str, shape (n,)
        Location class of every bin.
    simulated : mapping of str to array, optional
        Simulated quantities per bin (e.g. ``mean_force_n``, ``min_force_n``,
        ``contact_loss_fraction``, ``current_a``) to summarise over each segment.
    window_m : float
        Averaging window [m] (at least one bin).
    z : float
        Threshold in standard errors of the window mean.

    Returns
    -------
    list of ResidualSegment
        In order of decreasing |residual_mm| × length (the largest failure first).
    """
    x, r, dx = _checked(position_m, residual_mm)
    classes = np.asarray(location_classes)
    if classes.shape != x.shape:
        raise InputError(f"location_classes {classes.shape} must match position_m {x.shape}")
    if isinstance(noise, PairNoise):
        if noise.coherent_mm.shape != x.shape:
            raise InputError(
                f"the noise model has {noise.coherent_mm.size} bins, the residual {x.size}"
            )
    elif not (np.isfinite(noise) and noise > 0):
        raise InputError(f"the noise floor must be > 0 mm, got {noise}")
    if not (np.isfinite(z) and z > 0 and np.isfinite(window_m) and window_m > 0):
        raise InputError(f"z and window_m must be > 0, got {z} and {window_m}")
    quantities = {k: np.asarray(v, dtype=float) for k, v in (simulated or {}).items()}
    for name, values in quantities.items():
        if values.shape != x.shape:
            raise InputError(f"simulated {name} {values.shape} must match position_m {x.shape}")
    w = max(1, int(round(window_m / dx)))
    finite = np.isfinite(r)
    filled = np.where(finite, r, 0.0)
    # mean over the finite bins of each window
    count = uniform_filter1d(finite.astype(float), w, mode="constant")
    mean = uniform_filter1d(filled, w, mode="constant") / np.where(count > 0, count, np.nan)
    if isinstance(noise, PairNoise):
        standard_error = noise.window_mean_mm(w)
    else:
        standard_error = noise / np.sqrt(np.maximum(count * w, 1.0))
    with np.errstate(invalid="ignore"):
        flagged = finite & (np.abs(mean) > z * standard_error)
    labels, n_segments = label(flagged)
    segments = []
    for k in range(1, n_segments + 1):
        idx = np.flatnonzero(labels == k)
        peak = idx[np.argmax(np.abs(r[idx]))]
        segments.append(
            ResidualSegment(
                start_m=float(x[idx[0]] - 0.5 * dx),
                end_m=float(x[idx[-1]] + 0.5 * dx),
                peak_m=float(x[peak]),
                residual_mm=float(np.mean(r[idx])),
                peak_residual_mm=float(r[peak]),
                location_class=str(classes[peak]),
                simulated={
                    name: {
                        "mean": float(np.nanmean(v[idx])),
                        "min": float(np.nanmin(v[idx])),
                        "max": float(np.nanmax(v[idx])),
                    }
                    for name, v in quantities.items()
                    if np.isfinite(v[idx]).any()
                },
            )
        )
    segments.sort(key=lambda s: -abs(s.residual_mm) * (s.end_m - s.start_m))
    return segments


@dataclass(frozen=True)
class ClassStatistics:
    """Residual statistics over the bins of one location class.

    Attributes
    ----------
    n_bins : int
    mean_mm, rms_mm, std_mm : float
        Mean, root mean square and standard deviation of the residual [mm] (NaN when
        the class has no bins).
    """

    n_bins: int
    mean_mm: float
    rms_mm: float
    std_mm: float


def residual_by_class(residual_mm, location_classes) -> dict[str, ClassStatistics]:
    """Residual statistics per location class (:data:`LOCATION_CLASSES`), NaN bins left out."""
    r = np.asarray(residual_mm, dtype=float)
    classes = np.asarray(location_classes)
    if classes.shape != r.shape:
        raise InputError(f"location_classes {classes.shape} must match residual_mm {r.shape}")
    out = {}
    for name in LOCATION_CLASSES:
        values = r[(classes == name) & np.isfinite(r)]
        if values.size:
            out[name] = ClassStatistics(
                int(values.size),
                float(values.mean()),
                float(np.sqrt(np.mean(values**2))),
                float(values.std()),
            )
        else:
            out[name] = ClassStatistics(0, float("nan"), float("nan"), float("nan"))
    return out


@dataclass(frozen=True)
class ResidualSpectrum:
    """AR spectrum of the residual with its structure-labelled peaks.

    Attributes
    ----------
    spectrum : ARSpectrum
        One-sided PSD [mm²·m] over spatial frequency [1/m].
    peaks : list of SpectralPeak
        Most prominent first; ``structure`` names the matching catenary length.
    n_bridged : int
        Gap bins bridged by interpolation before the estimate.
    """

    spectrum: ARSpectrum
    peaks: list[SpectralPeak]
    n_bridged: int


def white_noise_psd_mm2_m(rms_mm: float, sampling_interval_m: float) -> float:
    """One-sided PSD of white noise of RMS ``rms_mm`` on bins of ``sampling_interval_m`` [mm²·m].

    Flat at 2σ²Δx up to the bins' Nyquist frequency 1/(2Δx), so that its integral is
    σ² (Parseval): the level a residual that is only measurement noise would lie at.
    """
    return 2.0 * float(rms_mm) ** 2 * float(sampling_interval_m)


def residual_spectrum(
    residual_mm,
    sampling_interval_m: float,
    span_m: float | None = None,
    dropper_spacing_m: float | None = None,
    max_order: int = 60,
    max_gap_m: float = 2.0,
) -> ResidualSpectrum:
    """Power spectrum of the residual and its peaks labelled by structure.

    Parameters
    ----------
    residual_mm : array_like, shape (n,)
        Residual on a uniform grid [mm]; gaps up to ``max_gap_m`` are bridged
        (:func:`cwa.analysis.gaps.bridge_gaps`), the longest gap-free stretch is used.
    sampling_interval_m : float
        Bin length [m].
    span_m, dropper_spacing_m : float, optional
        Catenary lengths for the peak labels [m].
    max_order : int
        Highest AR order searched.
    max_gap_m : float
        Longest gap bridged [m].

    Returns
    -------
    ResidualSpectrum
    """
    bridged = bridge_gaps(np.asarray(residual_mm, dtype=float), sampling_interval_m, max_gap_m)
    spectrum = ar_spectrum(bridged.values, sampling_interval_m, max_order=max_order)
    peaks = spectral_peaks(spectrum, span_m=span_m, dropper_spacing_m=dropper_spacing_m)
    return ResidualSpectrum(spectrum, peaks, int(bridged.n_bridged))


@dataclass(frozen=True)
class Correlation:
    """Pearson correlation of the residual with one simulated quantity.

    Attributes
    ----------
    r : float
        Correlation coefficient [-].
    p_value : float
        Two-sided p-value of r ≠ 0 with ``n_effective`` bins (t-test, n_effective − 2
        degrees of freedom).
    n_bins : int
        Bins where both are finite.
    n_effective : float
        Effective number of independent bins (:func:`effective_bins`), at most
        ``n_bins``.
    """

    r: float
    p_value: float
    n_bins: int
    n_effective: float = float("nan")


def standard_quantities(
    position_m, mean_force_n, contact_loss_fraction, distance_from_support_m
) -> dict[str, np.ndarray]:
    """The simulated quantities issue 5 correlates with the residual, per bin.

    ``force_n``, ``inverse_force_per_n`` (1/F, NaN where F ≤ 0), ``contact_loss_fraction``,
    ``distance_from_support_m`` and ``position_m`` (along the running direction).
    """
    force = np.asarray(mean_force_n, dtype=float)
    with np.errstate(divide="ignore"):
        inverse = np.where(force > 0, 1.0 / np.where(force > 0, force, 1.0), np.nan)
    return {
        "force_n": force,
        "inverse_force_per_n": inverse,
        "contact_loss_fraction": np.asarray(contact_loss_fraction, dtype=float),
        "distance_from_support_m": np.asarray(distance_from_support_m, dtype=float),
        "position_m": np.asarray(position_m, dtype=float),
    }


def effective_bins(x, y) -> float:
    """Effective number of independent bins for the correlation of ``x`` with ``y``.

    Bartlett's large-sample variance of r between two series with autocorrelations
    ρx, ρy and no correlation between them, as Pyper & Peterman (1998) weight it:
    1/n_eff = 1/n + (2/n) Σ_{j=1}^{n/5} (n − j)/n · ρx(j) ρy(j). Bins where either is
    NaN are left out of the lag products (statsmodels' ``acf``, missing="conservative")
    without closing the gap, so that lags stay distances along the line. Clipped to
    3…n: a sum of noisy products can dip below zero where neither series is correlated.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    gap = ~(np.isfinite(x) & np.isfinite(y))
    x = np.where(gap, np.nan, x)
    y = np.where(gap, np.nan, y)
    n = int((~gap).sum())
    lags = min(n // 5, x.size - 1)
    if lags < 1:
        return float(n)
    rho_x = acf(x, nlags=lags, fft=False, missing="conservative")[1:]
    rho_y = acf(y, nlags=lags, fft=False, missing="conservative")[1:]
    j = np.arange(1, lags + 1)
    inverse = 1.0 / n + 2.0 / n * np.sum((n - j) / n * rho_x * rho_y)
    return float(np.clip(1.0 / inverse if inverse > 0 else n, 3.0, n))


def residual_correlations(
    residual_mm, quantities: Mapping[str, np.ndarray]
) -> dict[str, Correlation]:
    """Pearson correlation of the residual with every quantity (NaN when one is constant).

    The p-value counts the bins as :func:`effective_bins` does, not one per bin.
    """
    r = np.asarray(residual_mm, dtype=float)
    out = {}
    for name, values in quantities.items():
        v = np.asarray(values, dtype=float)
        if v.shape != r.shape:
            raise InputError(f"quantity {name} {v.shape} must match residual_mm {r.shape}")
        both = np.isfinite(r) & np.isfinite(v)
        n = int(both.sum())
        if n < 3 or np.ptp(v[both]) == 0 or np.ptp(r[both]) == 0:
            out[name] = Correlation(float("nan"), float("nan"), n)
            continue
        coefficient = float(pearsonr(r[both], v[both]).statistic)
        n_eff = effective_bins(r, v)
        out[name] = Correlation(coefficient, correlation_p_value(coefficient, n_eff), n, n_eff)
    return out


def correlation_p_value(r: float, n_effective: float) -> float:
    """Two-sided p-value of a correlation r from ``n_effective`` independent pairs."""
    dof = n_effective - 2.0
    if dof <= 0:
        return float("nan")
    if abs(r) >= 1.0:
        return 0.0
    t_value = abs(r) * np.sqrt(dof / (1.0 - r * r))
    return float(2.0 * student_t.sf(t_value, dof))


@dataclass(frozen=True)
class ResidualExamination:
    """What :func:`examine_residual` finds in a residual (issue 5 item 2)."""

    failures: list[ResidualSegment]
    by_class: dict[str, ClassStatistics]
    spectrum: ResidualSpectrum | None
    periodicity: SpanPeriodicity | None
    correlations: list[Correlation]
    notes: list[str]


def examine_residual(
    position: np.ndarray,
    residual: np.ndarray,
    pair_noise,
    classes: np.ndarray,
    simulated: Mapping[str, np.ndarray],
    catenary: Catenary,
    survey_offset_m: float | None,
    dx: float,
) -> ResidualExamination:
    """The held-out residual [mm] on bins of ``dx`` [m] examined (issue 5 item 2): its
    significant stretches,
    its statistics by location class, its spectrum, its repetition span after span, its
    correlation with the simulated quantities, and notes on what could not be done.
    ``survey_offset_m`` is the model position of survey 0 m (None: the start of the
    catenary's analysed section)."""
    notes: list[str] = []
    failures = residual_segments(position, residual, pair_noise, classes, simulated)
    by_class = residual_by_class(residual, classes)
    structure = structure_positions(catenary, survey_offset_m)
    try:
        spectrum = residual_spectrum(
            residual,
            dx,
            span_m=structure.span_m,
            dropper_spacing_m=(
                None if math.isnan(structure.dropper_spacing_m) else structure.dropper_spacing_m
            ),
        )
    except InputError as exc:
        spectrum = None
        notes.append(f"no residual spectrum: {exc}")
    try:
        periodicity = span_periodicity(
            residual, position, structure.span_m, float(structure.support_m[0]), dx
        )
    except InputError as exc:
        periodicity = None
        notes.append(f"the residual is not folded on the span: {exc}")
    quantities = standard_quantities(
        position,
        simulated["mean_force_n"],
        simulated["contact_loss_fraction"],
        distance_to_nearest_m(position, structure.support_m),
    )
    correlations = residual_correlations(residual, quantities)
    return ResidualExamination(failures, by_class, spectrum, periodicity, correlations, notes)
