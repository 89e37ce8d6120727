"""Morlet scalograms of thickness series with cone of influence and red-noise significance.

The seed (Wang et al. 2018, §3.2 eqs. 8-9) maps where along the wire and at which spatial
frequency the wear irregularity sits, and follows regions whose power grows year by year
(:mod:`cwa.analysis.emerging`).
PyWavelets computes the transform; the cone of influence and the 95 % test against an AR(1)
background follow Torrence & Compo (1998), which PyWavelets does not provide.

Power normalisation (used by every function here)
-------------------------------------------------
``power_mm2 = |W(u, s)|^2 / sum_n |h_s(n)|^2`` where ``W`` is the coefficient returned by
``pywt.cwt`` for the mean-removed series and ``h_s`` is the discrete filter that pywt applies at
scale ``s`` (measured once per scale as the transform of a unit impulse). Dividing by the
filter's own energy, not by the continuous wavelet's, keeps the normalisation exact near the
Nyquist frequency, where pywt's sampled wavelet loses energy. Consequences:

* white noise of variance sigma^2 has expected power sigma^2 [mm^2] at every scale;
* a stationary process has expected power equal to its spectrum averaged over the band of each
  wavelet, normalised so that white noise gives sigma^2;
* a sinusoid of amplitude ``A`` gives ``A^2 s sqrt(2 pi B) / 4`` at its peak scale (``s`` in
  samples, ``B`` the bandwidth parameter of ``cmorB-C``): narrow-band power grows with the
  wavelength, as in Torrence & Compo's normalisation.

The power stays in absolute units [mm^2] (not divided by the year's variance) because growth
in mm^2 is what matters for the wire; the significance is the ratio of that power to the 95 %
level of the AR(1) background of the same year, which is Torrence & Compo's variance-normalised
test written in mm^2.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass

import numpy as np
import pywt
from scipy import fft as sp_fft
from scipy import ndimage, stats
from scipy.fft import next_fast_len
from statsmodels.tsa.stattools import acf

from cwa.errors import InputError

DEFAULT_WAVELET = "cmor1.5-1.0"
SIGNIFICANCE_LEVEL = 0.95
# |W|^2 of a complex coefficient of Gaussian noise is chi-square with two degrees of freedom
# divided by two, relative to its expectation (Torrence & Compo 1998, eq. 18).
_CHI2_FACTOR = float(stats.chi2.ppf(SIGNIFICANCE_LEVEL, 2) / 2.0)
_MIN_SAMPLES = 16
# Complex output of one pywt.cwt call [bytes]: a 100 km section (200 000 samples, padded to
# the widest filter, 262 147) takes 64 scales in five calls instead of one 540 MB array;
# shorter series take them in one call, which matters because pywt rebuilds the sampled
# wavelet (0.1-1.5 s) in every call.
_BLOCK_BYTES = 128 * 2**20
# pywt samples the integrated wavelet on 2**precision points; 2**22 (4 M points, about 64 MB
# complex) keeps the transient memory small, and scales are snapped so that each filter sample
# spans at least _MIN_POINTS_PER_SAMPLE of them (see _snapped_scales).
_MAX_PRECISION = 22
_MIN_POINTS_PER_SAMPLE = 16
_TARGET_POINTS_PER_SAMPLE = 64
_CMOR_NAME = re.compile(r"^cmor(\d+(\.\d*)?)-(\d+(\.\d*)?)$")


@dataclass(frozen=True)
class Scalogram:
    """Wavelet power of one thickness series with its cone of influence and significance.

    Attributes
    ----------
    position_m : ndarray, shape (n_pos,)
        Along-track position of each sample [m].
    frequency_per_m : ndarray, shape (n_freq,)
        Spatial (Fourier-equivalent) frequency of each scale, ascending [1/m]. A sinusoid of
        this frequency has its maximum power at this scale.
    power_mm2 : ndarray of float32, shape (n_freq, n_pos)
        Wavelet power in the normalisation of the module docstring [mm^2].
    coi_frequency_per_m : ndarray, shape (n_pos,)
        Frequencies below this value are inside the cone of influence at that position [1/m]:
        the e-folding distance of the wavelet reaches the record's end or a gap (NaN) in the
        input. ``inf`` on missing samples.
    significance : ndarray of float32, shape (n_freq, n_pos)
        ``power_mm2`` divided by the 95 % level of the AR(1) red-noise background; values
        above 1 are significant.
    background_mm2 : ndarray, shape (n_freq,)
        Expected power of AR(1) noise with the series' variance and lag-1 autocorrelation
        [mm^2].
    ar1_coefficient : float
        Lag-1 autocorrelation of the mean-removed series [-].
    variance_mm2 : float
        Variance of the finite samples [mm^2].
    wavelet : str
        PyWavelets name of the complex Morlet mother wavelet (``cmorB-C``).
    """

    position_m: np.ndarray
    frequency_per_m: np.ndarray
    power_mm2: np.ndarray
    coi_frequency_per_m: np.ndarray
    significance: np.ndarray
    background_mm2: np.ndarray
    ar1_coefficient: float
    variance_mm2: float
    wavelet: str

    def outside_coi(self) -> np.ndarray:
        """Boolean mask (n_freq, n_pos), True where the power is free of edge and gap effects."""
        return self.frequency_per_m[:, None] >= self.coi_frequency_per_m[None, :]


def _morlet_parameters(wavelet: str) -> tuple[pywt.ContinuousWavelet, float, float]:
    """The pywt wavelet, its bandwidth B and centre frequency C (cmorB-C only)."""
    match = _CMOR_NAME.match(wavelet) if isinstance(wavelet, str) else None
    if match is None:
        raise InputError(
            f"wavelet {wavelet!r} is not a complex Morlet: expected 'cmorB-C' such as "
            f"'{DEFAULT_WAVELET}' (the cone of influence and significance assume a Morlet)"
        )
    bandwidth, centre = float(match.group(1)), float(match.group(3))
    if bandwidth <= 0 or centre <= 0:
        raise InputError(f"wavelet {wavelet!r} needs positive bandwidth and centre frequency")
    return pywt.ContinuousWavelet(wavelet), bandwidth, centre


def _fourier_factor(bandwidth: float, centre: float) -> float:
    """Frequency x scale [cycles] at which a sinusoid's power peaks for ``cmorB-C``.

    The scaled wavelet's power response to frequency f is s exp(-2 pi^2 B (s f - C)^2); its
    maximum over s gives s f = (C + sqrt(C^2 + 1/(pi^2 B))) / 2 (Torrence & Compo's Fourier
    period, here for pywt's parametrisation). pywt reports C / s, about 1.6 % lower for
    cmor1.5-1.0.
    """
    return 0.5 * (centre + math.sqrt(centre**2 + 1.0 / (math.pi**2 * bandwidth)))


def _efolding_factor(bandwidth: float) -> float:
    """E-folding distance of the wavelet power divided by the scale [-].

    pywt's Morlet envelope is exp(-t^2 / B), so the power of a spike decays as
    exp(-2 t^2 / (B s^2)) and falls by e^-2 at t = sqrt(B) s; for B = 2 (Torrence & Compo's
    omega0 = 6 Morlet) this is their sqrt(2) s.
    """
    return math.sqrt(bandwidth)


def efolding_cycles(wavelet: str) -> float:
    """E-folding distance of the wavelet power times the frequency it resolves [cycles].

    Divided by a frequency f [1/m] it gives the distance [m] over which the wavelet
    spreads a feature at f: the cone of influence's reach from an edge, and the least
    width of a region of growing power (:func:`cwa.analysis.emerging.emerging_components`).
    """
    _, bandwidth, centre = _morlet_parameters(wavelet)
    return _efolding_factor(bandwidth) * _fourier_factor(bandwidth, centre)


def _filter_length(wavelet_name: str, largest_scale: float, n_samples: int) -> int:
    """Length of the impulse row that holds pywt's widest filter (and the series)."""
    w = pywt.ContinuousWavelet(wavelet_name)
    support = w.upper_bound - w.lower_bound
    return max(n_samples, int(math.ceil(support * largest_scale)) + 3)


@functools.lru_cache(maxsize=4)
def _filter_bank(
    wavelet_name: str, scales: tuple[float, ...], precision: int, length: int, n_fft: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """pywt's discrete filters at ``scales``, measured once as the transform of an impulse.

    pywt's FFT method is a full linear convolution followed by a central crop, so its
    output for a row of ``length`` samples is exactly the convolution of the row with
    the impulse response ``r`` (the transform of a unit impulse at ``length // 2``),
    read from index ``length // 2`` on. Measuring ``r`` once and convolving by FFT gives
    pywt's coefficients for every later series of the same length at the cost of one
    FFT per scale, instead of re-integrating the wavelet (the slow part of
    ``pywt.cwt``) on every call; the cache holds a few such banks.

    Returns
    -------
    spectra : ndarray, complex, (n_scales, n_fft)
        FFT of each filter.
    energy : ndarray, (n_scales,)
        sum |h|^2 of each filter.
    gain : ndarray, (n_scales, n_fft)
        |FFT(h)|^2 normalised to unit sum, for the AR(1) expectation.
    """
    impulse = np.zeros(length)
    impulse[length // 2] = 1.0
    coefs, _ = pywt.cwt(
        impulse, np.asarray(scales), wavelet_name, method="fft", precision=precision
    )
    energy = np.sum(np.abs(coefs) ** 2, axis=-1)
    spectra = np.fft.fft(coefs, n_fft, axis=-1)
    del coefs
    gain = np.abs(spectra) ** 2
    gain /= gain.sum(axis=-1, keepdims=True)
    return spectra, energy, gain


def _ar1_factor(gain: np.ndarray, ar1: float) -> np.ndarray:
    """Expected power of unit-variance AR(1) noise over that of unit white noise.

    The AR(1) spectrum averaged over each filter's actual frequency response (``gain``
    rows sum to one), i.e. the exact expectation rather than Torrence & Compo's value
    at the Fourier frequency.
    """
    omega = 2.0 * np.pi * np.fft.fftfreq(gain.shape[-1])
    red = (1.0 - ar1**2) / (1.0 + ar1**2 - 2.0 * ar1 * np.cos(omega))
    return gain @ red


def _transform_power(
    anomaly: np.ndarray,
    wavelet_name: str,
    scales: tuple[float, ...],
    precision: int,
    ar1: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|W|^2 of pywt's transform of ``anomaly`` at ``scales``, filter energies, AR(1) factors.

    Filters come from :func:`_filter_bank`; banks larger than ``_BLOCK_BYTES`` (very long
    sections) are built block by block and not cached, to bound the memory.
    """
    n = anomaly.size
    length = _filter_length(wavelet_name, max(scales), n)
    start = length // 2
    # Circular convolution of this size leaves output indices start .. start + n - 1 of
    # the linear one (support 0 .. n + length - 2) free of wrap-around.
    n_fft = next_fast_len(n + length - start - 1)
    spectrum_x = sp_fft.fft(anomaly.astype(np.float32), n_fft)
    # Single precision, like the FFT convolution that makes it: a 100 km section's
    # scalograms (five years, two kinds) then take 1 GB instead of 2.
    power = np.empty((len(scales), n), dtype=np.float32)
    energy = np.empty(len(scales))
    red_factor = np.empty(len(scales))
    per_block = max(1, _BLOCK_BYTES // (n_fft * 16))
    cached = per_block >= len(scales)
    for first in range(0, len(scales), per_block):
        block = slice(first, min(first + per_block, len(scales)))
        bank = _filter_bank if cached else _filter_bank.__wrapped__
        spectra, energy[block], gain = bank(wavelet_name, scales[block], precision, length, n_fft)
        red_factor[block] = _ar1_factor(gain, ar1)
        coefs = sp_fft.ifft(spectra * spectrum_x, axis=-1)[:, start : start + n]
        np.square(np.abs(coefs), out=power[block])
    return power, energy, red_factor


def _largest_scale(wavelet: pywt.ContinuousWavelet) -> float:
    """Largest scale [samples] that _snapped_scales can serve at _MAX_PRECISION."""
    support = wavelet.upper_bound - wavelet.lower_bound
    return (2.0**_MAX_PRECISION - 1.0) / (support * _MIN_POINTS_PER_SAMPLE)


def _snapped_scales(
    wavelet: pywt.ContinuousWavelet, scales: np.ndarray, smallest: float
) -> tuple[np.ndarray, int]:
    """Scales [samples] on which pywt's sampled wavelet has no zipper, and their precision.

    pywt builds the filter at scale s from the integrated wavelet sampled every ``step`` of its
    support, taking point floor(k / (s step)) for filter sample k. Unless 1 / (s step) is an
    integer m, consecutive filter samples span alternately m and m + 1 points, and the power
    of a spike or a sinusoid ripples from one position to the next by about 2 / m (44 % at
    the default precision and a scale of 68 samples, i.e. 0.03 1/m at 0.5 m). Each scale is
    moved to the nearest one with an integer m (at least 16, 64 where the precision allows),
    which moves it by at most 3 % (0.8 %), but never below ``smallest`` [samples] (the
    Nyquist scale); callers report the frequencies of the moved scales.
    """
    support = wavelet.upper_bound - wavelet.lower_bound
    largest = float(scales.max())
    if largest > _largest_scale(wavelet):
        raise InputError(
            f"a scale of {largest:.0f} samples is too large for the Morlet transform "
            f"(at most {_largest_scale(wavelet):.0f}): raise the lowest frequency"
        )
    precision = max(
        12,
        min(_MAX_PRECISION, math.ceil(math.log2(support * _TARGET_POINTS_PER_SAMPLE * largest))),
    )
    # pywt's grid is linspace(lower, upper, 2**precision); the 1e-12 margin below covers
    # the rounding difference between its step and this one.
    step = support / (2.0**precision - 1.0)
    points = np.clip(np.round(1.0 / (scales * step)), 1.0, np.floor(1.0 / (smallest * step)))
    # A hair below 1 / (m step), so that pywt's floor(k m (1 + 1e-12)) is exactly k m.
    return np.unique((1.0 - 1e-12) / (points * step)), precision


def _default_frequencies(
    n_samples: int,
    sampling_interval_m: float,
    n_frequencies: int,
    coi_factor: float,
    lowest_per_m: float,
) -> np.ndarray:
    """Log-spaced frequencies from the lowest one free of the cone at mid-record to Nyquist."""
    length_m = n_samples * sampling_interval_m
    # Below 2 * coi_factor / length even the middle of the record is inside the cone (about
    # 2.5 / length for cmor1.5-1.0).
    low = max(2.0 * coi_factor / length_m, lowest_per_m)
    high = 0.5 / sampling_interval_m
    return np.geomspace(low, high, n_frequencies)


def _edge_distance_m(valid: np.ndarray, sampling_interval_m: float) -> np.ndarray:
    """Distance from each valid sample to the nearest end of the record or gap [m].

    A sample covers half an interval on either side, so the edge lies half an interval
    beyond the last valid sample; missing samples get 0.
    """
    padded = np.concatenate(([False], valid, [False]))
    samples = ndimage.distance_transform_edt(padded)[1:-1]
    return np.where(valid, (samples - 0.5) * sampling_interval_m, 0.0)


def scalogram(
    values_mm: np.ndarray,
    sampling_interval_m: float,
    position_m: np.ndarray | None = None,
    frequencies_per_m: np.ndarray | None = None,
    wavelet: str = DEFAULT_WAVELET,
    n_frequencies: int = 64,
) -> Scalogram:
    """Morlet scalogram of a thickness series with cone of influence and 95 % significance.

    The mean of the finite samples is removed first (seed §3.2). Missing samples (NaN, i.e.
    gaps longer than what :func:`cwa.analysis.gaps.bridge_gaps` bridges) are set to zero in
    the mean-removed series, so the grid stays that of the input (and of other years), and
    are treated like the record's ends: the cone of influence grows from each gap, and the
    variance and lag-1 autocorrelation use finite samples only.

    Parameters
    ----------
    values_mm : ndarray, shape (n_pos,)
        Series on a uniform grid, e.g. average thickness [mm]; NaN where missing.
    sampling_interval_m : float
        Grid spacing [m].
    position_m : ndarray, optional
        Positions of the samples [m]; must be uniform with spacing ``sampling_interval_m``.
        Default ``arange(n_pos) * sampling_interval_m``.
    frequencies_per_m : ndarray, optional
        Spatial frequencies to analyse [1/m], in (0, 1/(2 dx)]. The returned ones are sorted
        ascending and moved by at most 0.8 % (3 % close to the lowest supported frequency)
        to scales free of pywt's sampling ripple (:func:`_snapped_scales`); requests that
        land on the same scale are merged. Default: ``n_frequencies`` log-spaced from
        ``2 sqrt(B) k / L`` (the lowest frequency whose cone leaves the middle of a record of
        length L free; ``k`` from :func:`_fourier_factor`), but not below the frequency of a
        scale of 16 384 samples (a wavelength of about 8 km at 0.5 m), up to the Nyquist
        frequency ``1/(2 dx)``.
    wavelet : str
        Complex Morlet ``cmorB-C`` in PyWavelets' naming.
    n_frequencies : int
        Number of default frequencies.

    Returns
    -------
    Scalogram
        Power [mm^2] (normalised as in the module docstring), cone of influence and
        significance against AR(1) red noise.

    Notes
    -----
    The background is red noise AR(1) fitted to the series (lag-1 autocorrelation), not a
    high-order AR fit: the latter reproduces the structural peaks (dropper spacing, span) and
    would hide them. The 95 % level is the background's exact expected power at each scale
    times chi2_2(0.95)/2 (Torrence & Compo 1998, §4); an analytic level was preferred to
    Monte-Carlo surrogates because it costs one small transform per scale instead of hundreds
    of full ones, which matters for a 100 km section.

    pywt centres each discrete wavelet up to half a sample after the nominal position
    (0.25 m at a 0.5 m grid). Above about 0.8 of the Nyquist frequency the sampled wavelet is
    no longer narrow-band and a sinusoid's power peaks a few per cent off its frequency.

    References
    ----------
    Wang et al. 2018, §3.2, eqs. 8-9 (seed ``thickness-analysis-wang.txt``).
    Torrence, C. & Compo, G. P. (1998), A practical guide to wavelet analysis, BAMS 79(1).
    """
    pywt_wavelet, bandwidth, centre = _morlet_parameters(wavelet)
    x = np.asarray(values_mm, dtype=float)
    if x.ndim != 1:
        raise InputError(f"values_mm must be one-dimensional, got shape {x.shape}")
    if not (np.isfinite(sampling_interval_m) and sampling_interval_m > 0):
        raise InputError(f"sampling_interval_m must be positive, got {sampling_interval_m}")
    dx = float(sampling_interval_m)
    valid = np.isfinite(x)
    if valid.sum() < _MIN_SAMPLES:
        raise InputError(
            f"scalogram needs at least {_MIN_SAMPLES} finite samples, got {int(valid.sum())}"
        )
    if position_m is None:
        position_m = np.arange(x.size) * dx
    else:
        position_m = np.asarray(position_m, dtype=float)
        if position_m.shape != x.shape:
            raise InputError(
                f"position_m has shape {position_m.shape} but values_mm has shape {x.shape}"
            )
        if not np.allclose(np.diff(position_m), dx, rtol=1e-6, atol=1e-9 * dx):
            raise InputError(f"position_m is not a uniform grid with spacing {dx} m")

    fourier = _fourier_factor(bandwidth, centre)
    coi_factor = _efolding_factor(bandwidth) * fourier
    if frequencies_per_m is None:
        if n_frequencies < 1:
            raise InputError(f"n_frequencies must be at least 1, got {n_frequencies}")
        lowest = fourier / (_largest_scale(pywt_wavelet) * dx)
        frequency = _default_frequencies(x.size, dx, n_frequencies, coi_factor, lowest)
    else:
        frequency = np.unique(np.asarray(frequencies_per_m, dtype=float).ravel())
        nyquist = 0.5 / dx
        if frequency.size == 0 or not np.all(np.isfinite(frequency)):
            raise InputError("frequencies_per_m must be a non-empty array of finite values")
        if frequency[0] <= 0 or frequency[-1] > nyquist * (1 + 1e-9):
            raise InputError(
                f"frequencies_per_m must lie in (0, {nyquist:g}] 1/m (Nyquist of {dx} m), "
                f"got {frequency[0]:g}..{frequency[-1]:g}"
            )

    mean = float(x[valid].mean())
    anomaly = np.where(valid, x - mean, 0.0)
    variance = float(np.mean(anomaly[valid] ** 2))
    if variance <= 0.0:
        raise InputError("values_mm is constant: a scalogram needs a varying series")
    ar1 = float(acf(np.where(valid, anomaly, np.nan), nlags=1, missing="conservative")[1])

    # Descending scales give ascending frequencies.
    scales, precision = _snapped_scales(pywt_wavelet, fourier / (frequency * dx), 2.0 * fourier)
    scales = scales[::-1]
    frequency = fourier / (scales * dx)

    power, energy, red_factor = _transform_power(
        anomaly, pywt_wavelet.name, tuple(scales), precision, ar1
    )
    power /= energy.astype(np.float32)[:, None]
    background = variance * red_factor

    significance = power / (background * _CHI2_FACTOR).astype(np.float32)[:, None]
    with np.errstate(divide="ignore"):
        coi_frequency = coi_factor / _edge_distance_m(valid, dx)
    return Scalogram(
        position_m=position_m,
        frequency_per_m=frequency,
        power_mm2=power,
        coi_frequency_per_m=coi_frequency,
        significance=significance,
        background_mm2=background,
        ar1_coefficient=ar1,
        variance_mm2=variance,
        wavelet=wavelet,
    )
