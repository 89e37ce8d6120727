"""Power spectra of thickness series: AR (Yule-Walker, AIC order) and Welch estimates.

The AR estimate follows the seed (Wang et al. 2018, section 3.1): remove the mean,
fit x(n) = sum_k a_k x(n-k) + e_n by the Yule-Walker equations on the biased
autocovariance, choose the order that minimises AIC(p) = N ln sigma_p^2 + 2p and
evaluate the model spectrum. Inputs must be gap-free; bridge short gaps with
:func:`cwa.analysis.gaps.bridge_gaps` first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks, freqz, welch
from statsmodels.tsa.stattools import acovf, levinson_durbin

from cwa.errors import InputError

DEFAULT_MAX_ORDER = 100
DEFAULT_N_FREQUENCIES = 2048
DEFAULT_WELCH_SEGMENT_SAMPLES = 256
# At least this many samples per AR order; longer models on shorter series are capped.
SAMPLES_PER_ORDER = 3
DEFAULT_MIN_PROMINENCE_DB = 3.0
DEFAULT_LABEL_REL_TOL = 0.1
# Deviations from the mean below this fraction of the largest value count as rounding.
CONSTANT_RTOL = 16 * np.finfo(float).eps


@dataclass(frozen=True)
class ARSpectrum:
    """AR model power spectrum of a mean-removed series with its AIC curve.

    Attributes
    ----------
    order : int
        Model order with the minimum AIC (0 for a constant series).
    orders : ndarray of int
        Orders searched, ``1 .. max_order`` (after capping, see :func:`ar_spectrum`).
    aic : ndarray
        AIC(p) = N ln sigma_p^2 + 2p for each of ``orders`` (NaN for a constant series).
    naic : ndarray
        Normalised AIC, (AIC - min) / (max - min), in [0, 1].
    coefficients : ndarray
        a_1 .. a_p of x(n) = sum_k a_k x(n-k) + e_n for the chosen order [-].
    noise_variance_mm2 : float
        Innovation variance sigma^2 of the chosen order [mm^2].
    variance_mm2 : float
        Biased variance (lag-0 autocovariance) of the mean-removed series [mm^2].
    frequency_per_m : ndarray
        Spatial frequencies from 0 to 1/(2 dx) inclusive [1/m].
    psd_mm2_m : ndarray
        One-sided power spectral density [mm^2 m].
    n_samples : int
        Length N of the series.
    sampling_interval_m : float
        Grid spacing dx [m].
    """

    order: int
    orders: np.ndarray
    aic: np.ndarray
    naic: np.ndarray
    coefficients: np.ndarray
    noise_variance_mm2: float
    variance_mm2: float
    frequency_per_m: np.ndarray
    psd_mm2_m: np.ndarray
    n_samples: int
    sampling_interval_m: float


@dataclass(frozen=True)
class WelchSpectrum:
    """Welch (averaged periodogram) power spectrum of a mean-removed series.

    Attributes
    ----------
    frequency_per_m : ndarray
        Spatial frequencies from 0 to 1/(2 dx) [1/m].
    psd_mm2_m : ndarray
        One-sided power spectral density [mm^2 m].
    segment_length_m : float
        Length of each Hann-windowed segment [m]; the frequency resolution is its inverse.
    n_samples : int
        Length N of the series.
    sampling_interval_m : float
        Grid spacing dx [m].
    """

    frequency_per_m: np.ndarray
    psd_mm2_m: np.ndarray
    segment_length_m: float
    n_samples: int
    sampling_interval_m: float


@dataclass(frozen=True)
class SpectralPeak:
    """A local maximum of a power spectrum.

    Attributes
    ----------
    frequency_per_m : float
        Spatial frequency of the maximum [1/m].
    wavelength_m : float
        Its inverse [m].
    psd_mm2_m : float
        Spectral density at the maximum [mm^2 m].
    prominence_db : float
        Height above the higher of the two neighbouring minima, 10 log10 of the ratio [dB].
    structure : str or None
        Catenary feature whose length matches the wavelength (see :func:`structure_label`).
    """

    frequency_per_m: float
    wavelength_m: float
    psd_mm2_m: float
    prominence_db: float
    structure: str | None


def _validated_series(values_mm: np.ndarray, sampling_interval_m: float) -> np.ndarray:
    x = np.asarray(values_mm, dtype=float)
    if x.ndim != 1:
        raise InputError(f"spectrum: expected a 1-D series, got an array of shape {x.shape}")
    if not np.all(np.isfinite(x)):
        n_bad = int(np.count_nonzero(~np.isfinite(x)))
        raise InputError(
            f"spectrum: series has {n_bad} non-finite values; bridge gaps with "
            "cwa.analysis.gaps.bridge_gaps first"
        )
    if not (np.isfinite(sampling_interval_m) and sampling_interval_m > 0):
        raise InputError(
            f"spectrum: sampling_interval_m must be positive and finite, got {sampling_interval_m}"
        )
    return x


def _centered(x: np.ndarray) -> np.ndarray:
    centered = x - x.mean()
    # Removing the mean of a constant series leaves rounding residue, not signal.
    if np.max(np.abs(centered)) <= CONSTANT_RTOL * np.max(np.abs(x)):
        return np.zeros_like(x)
    return centered


def ar_spectrum(
    values_mm: np.ndarray,
    sampling_interval_m: float,
    max_order: int = DEFAULT_MAX_ORDER,
    n_frequencies: int = DEFAULT_N_FREQUENCIES,
) -> ARSpectrum:
    """AR power spectrum with the order chosen by minimum AIC.

    The series mean is removed; the biased autocovariance (FFT) feeds one
    Levinson-Durbin sweep that yields the Yule-Walker coefficients and the
    innovation variance sigma_p^2 of every order p = 1 .. max_order. The order
    minimising AIC(p) = N ln sigma_p^2 + 2p is kept (seed eq. 5; the seed's
    sigma^2 is the least-squares residual mean square, for which the Yule-Walker
    sigma_p^2 is the standard stand-in). The one-sided density is

        S(f) = 2 sigma^2 dx / |1 - sum_k a_k exp(-i 2 pi f k dx)|^2,   0 <= f <= 1/(2 dx),

    so that the integral of S over 0 .. 1/(2 dx) equals the lag-0 autocovariance of
    the fitted model, which Yule-Walker makes equal to the series' biased variance.

    Parameters
    ----------
    values_mm : ndarray
        Gap-free series on a uniform grid [mm] (thickness or thickness loss).
    sampling_interval_m : float
        Grid spacing dx [m].
    max_order : int
        Highest order searched. It is capped at ``N // 3`` so that each
        coefficient rests on at least three samples; ``orders`` shows the range used.
    n_frequencies : int
        Number of evenly spaced frequencies from 0 to 1/(2 dx) inclusive.

    Returns
    -------
    ARSpectrum
        The AIC curve, the chosen model and its spectrum. A constant series
        gives order 0, NaN AIC, and a zero spectrum.

    Raises
    ------
    InputError
        Non-finite values, a non-positive interval, ``max_order < 1``,
        ``n_frequencies < 2``, or fewer than three samples.

    References
    ----------
    Wang et al., Vehicle System Dynamics 56(8), 2018, section 3.1, eqs. 3-7.
    """
    x = _validated_series(values_mm, sampling_interval_m)
    if max_order < 1:
        raise InputError(f"ar_spectrum: max_order must be at least 1, got {max_order}")
    if n_frequencies < 2:
        raise InputError(f"ar_spectrum: n_frequencies must be at least 2, got {n_frequencies}")
    n = x.size
    order_cap = min(int(max_order), n // SAMPLES_PER_ORDER)
    if order_cap < 1:
        raise InputError(
            f"ar_spectrum: need at least {SAMPLES_PER_ORDER} samples for an AR model, got {n}"
        )
    orders = np.arange(1, order_cap + 1)
    frequency_per_m = np.linspace(0.0, 0.5 / sampling_interval_m, n_frequencies)

    centered = _centered(x)
    if not centered.any():
        nan = np.full(order_cap, np.nan)
        return ARSpectrum(
            order=0,
            orders=orders,
            aic=nan,
            naic=nan.copy(),
            coefficients=np.empty(0),
            noise_variance_mm2=0.0,
            variance_mm2=0.0,
            frequency_per_m=frequency_per_m,
            psd_mm2_m=np.zeros(n_frequencies),
            n_samples=n,
            sampling_interval_m=float(sampling_interval_m),
        )

    acov = acovf(centered, adjusted=False, demean=False, fft=True, nlag=order_cap)
    variance = float(acov[0])
    # sigma[p] is the innovation variance of order p (sigma[0] is unused);
    # phi[1:p+1, p] holds the order-p coefficients.
    ld = levinson_durbin(acov, nlags=order_cap, isacov=True)
    # A perfectly predictable series can drive sigma_p^2 to zero or, by rounding,
    # below it; the floor keeps the logarithm finite without affecting real data.
    sigma2 = np.maximum(ld.sigma[1:], variance * np.finfo(float).eps)
    aic = n * np.log(sigma2) + 2.0 * orders
    aic_range = aic.max() - aic.min()
    naic = (aic - aic.min()) / aic_range if aic_range > 0 else np.zeros_like(aic)
    best = int(np.argmin(aic))
    order = int(orders[best])
    coefficients = ld.phi[1 : order + 1, order].copy()
    noise_variance = float(sigma2[best])

    denominator = np.concatenate(([1.0], -coefficients))
    _, response = freqz([1.0], denominator, worN=frequency_per_m, fs=1.0 / sampling_interval_m)
    psd = 2.0 * noise_variance * sampling_interval_m * np.abs(response) ** 2
    return ARSpectrum(
        order=order,
        orders=orders,
        aic=aic,
        naic=naic,
        coefficients=coefficients,
        noise_variance_mm2=noise_variance,
        variance_mm2=variance,
        frequency_per_m=frequency_per_m,
        psd_mm2_m=psd,
        n_samples=n,
        sampling_interval_m=float(sampling_interval_m),
    )


def welch_spectrum(
    values_mm: np.ndarray,
    sampling_interval_m: float,
    segment_length_m: float | None = None,
) -> WelchSpectrum:
    """Welch power spectrum, one-sided density, for comparison with the AR estimate.

    The series mean is removed once (as for the AR estimate) and segments are not
    detrended again, so long-wavelength power is not discarded segment by segment.
    Hann windows with 50 % overlap; ``scipy.signal.welch`` with ``fs = 1/dx`` and
    density scaling, so the integral over 0 .. 1/(2 dx) approximates the variance.

    Parameters
    ----------
    values_mm : ndarray
        Gap-free series on a uniform grid [mm].
    sampling_interval_m : float
        Grid spacing dx [m].
    segment_length_m : float, optional
        Segment length [m], rounded to whole samples. Default: 256 samples, or the
        whole series if it is shorter.

    Returns
    -------
    WelchSpectrum
        Frequencies [1/m] and density [mm^2 m].

    Raises
    ------
    InputError
        Non-finite values, a non-positive interval, fewer than two samples, or a
        segment shorter than two samples or longer than the series.
    """
    x = _validated_series(values_mm, sampling_interval_m)
    n = x.size
    if n < 2:
        raise InputError(f"welch_spectrum: need at least 2 samples, got {n}")
    if segment_length_m is None:
        n_segment = min(n, DEFAULT_WELCH_SEGMENT_SAMPLES)
    else:
        n_segment = int(round(segment_length_m / sampling_interval_m))
        if not 2 <= n_segment <= n:
            raise InputError(
                f"welch_spectrum: segment_length_m={segment_length_m} gives {n_segment} "
                f"samples; it must give between 2 and the series length {n}"
            )
    frequency_per_m, psd = welch(
        _centered(x),
        fs=1.0 / sampling_interval_m,
        window="hann",
        nperseg=n_segment,
        detrend=False,
        return_onesided=True,
        scaling="density",
    )
    return WelchSpectrum(
        frequency_per_m=frequency_per_m,
        psd_mm2_m=psd,
        segment_length_m=n_segment * sampling_interval_m,
        n_samples=n,
        sampling_interval_m=float(sampling_interval_m),
    )


#: The catenary features a spectral peak or band is named by, in plain words.
STRUCTURE_WORDS = {
    "dropper": "dropper spacing",
    "half_span": "half span",
    "span": "span",
    "two_spans": "two spans",
}


def structure_lengths_m(
    span_m: float | None = None, dropper_spacing_m: float | None = None
) -> dict[str, float]:
    """The lengths [m] of the features of :data:`STRUCTURE_WORDS` a catenary has.

    ``dropper`` from the dropper spacing; ``half_span``, ``span`` and ``two_spans``
    (registration arms alternate, so features repeat every two spans) from the span.
    A length not given leaves its features out.

    Raises
    ------
    InputError
        A length that is given but not positive.
    """
    lengths: dict[str, float] = {}
    if dropper_spacing_m is not None:
        if not dropper_spacing_m > 0:
            raise InputError(f"dropper_spacing_m must be positive, got {dropper_spacing_m}")
        lengths["dropper"] = float(dropper_spacing_m)
    if span_m is not None:
        if not span_m > 0:
            raise InputError(f"span_m must be positive, got {span_m}")
        lengths.update(half_span=0.5 * span_m, span=float(span_m), two_spans=2.0 * span_m)
    return lengths


def structure_label(
    frequency_per_m: float,
    span_m: float | None = None,
    dropper_spacing_m: float | None = None,
    rel_tol: float = DEFAULT_LABEL_REL_TOL,
) -> str | None:
    """Name the catenary feature whose length matches a spatial wavelength.

    Candidates are ``dropper`` (dropper spacing), ``half_span``, ``span`` and
    ``two_spans`` (registration arms alternate, so features repeat every two
    spans). The wavelength 1/f matches a candidate length L when
    |1/f - L| / L <= ``rel_tol``; the nearest match (smallest relative error) wins.
    Only fundamentals are matched: a harmonic such as the dropper spacing / 2
    gets no label, because at survey resolution it is as likely to be a feature
    of its own as a harmonic.

    Parameters
    ----------
    frequency_per_m : float
        Spatial frequency [1/m]; zero or below gives no label.
    span_m : float, optional
        Span length [m]; without it the span-based labels are not considered.
    dropper_spacing_m : float, optional
        Dropper spacing [m]; without it ``dropper`` is not considered.
    rel_tol : float
        Relative tolerance on the wavelength (0.1 = 10 %).

    Returns
    -------
    str or None
        The label, or None when nothing matches.

    Raises
    ------
    InputError
        A non-positive length or tolerance.
    """
    if not rel_tol > 0:
        raise InputError(f"structure_label: rel_tol must be positive, got {rel_tol}")
    try:
        candidates = structure_lengths_m(span_m, dropper_spacing_m)
    except InputError as exc:
        raise InputError(f"structure_label: {exc}") from None
    if not frequency_per_m > 0 or not candidates:
        return None
    wavelength_m = 1.0 / frequency_per_m
    errors = {name: abs(wavelength_m - length) / length for name, length in candidates.items()}
    name = min(errors, key=errors.__getitem__)
    return name if errors[name] <= rel_tol else None


def spectral_peaks(
    spectrum: ARSpectrum | WelchSpectrum,
    span_m: float | None = None,
    dropper_spacing_m: float | None = None,
    max_peaks: int = 8,
    min_prominence_db: float = DEFAULT_MIN_PROMINENCE_DB,
    rel_tol: float = DEFAULT_LABEL_REL_TOL,
) -> list[SpectralPeak]:
    """Local maxima of a spectrum, most prominent first, labelled by structure.

    Peaks are found by ``scipy.signal.find_peaks`` on 10 log10(PSD): a peak is kept
    when it stands at least ``min_prominence_db`` above the higher of the minima
    that separate it from higher ground on either side (its topographic
    prominence). Working in decibels makes the rule independent of the overall
    level, so a small peak on a steep low-frequency slope counts as much as a tall
    one. Maxima at 0 and at 1/(2 dx) are not peaks.

    Parameters
    ----------
    spectrum : ARSpectrum or WelchSpectrum
        The spectrum to search.
    span_m, dropper_spacing_m : float, optional
        Catenary geometry [m] for the labels (see :func:`structure_label`).
    max_peaks : int
        Keep at most this many peaks.
    min_prominence_db : float
        Smallest prominence kept [dB]; 3 dB is a factor of two in density.
    rel_tol : float
        Relative wavelength tolerance for the labels.

    Returns
    -------
    list of SpectralPeak
        Sorted by decreasing prominence.

    Raises
    ------
    InputError
        ``max_peaks < 1`` or a negative prominence.
    """
    if max_peaks < 1:
        raise InputError(f"spectral_peaks: max_peaks must be at least 1, got {max_peaks}")
    if not min_prominence_db >= 0:
        raise InputError(
            f"spectral_peaks: min_prominence_db must be zero or more, got {min_prominence_db}"
        )
    psd = spectrum.psd_mm2_m
    positive = psd > 0
    if not positive.any():
        return []
    # Zero-density bins (only in degenerate spectra) sit far below any real level.
    floor = psd[positive].min() * 1e-12
    level_db = 10.0 * np.log10(np.maximum(psd, floor))
    indices, properties = find_peaks(level_db, prominence=min_prominence_db)
    by_prominence = np.argsort(properties["prominences"])[::-1][:max_peaks]
    peaks = []
    for k in by_prominence:
        i = indices[k]
        f = float(spectrum.frequency_per_m[i])
        peaks.append(
            SpectralPeak(
                frequency_per_m=f,
                wavelength_m=1.0 / f,
                psd_mm2_m=float(psd[i]),
                prominence_db=float(properties["prominences"][k]),
                structure=structure_label(f, span_m, dropper_spacing_m, rel_tol),
            )
        )
    return peaks
