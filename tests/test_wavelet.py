"""Tests of the Morlet scalogram, its cone of influence, significance and emerging components."""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from cwa.analysis.emerging import emerging_components
from cwa.analysis.wavelet import scalogram
from cwa.errors import InputError

DX_M = 0.5  # survey bin [m], REFERENCE.md §1


def _ar1(rng, n, alpha, sd):
    """Stationary AR(1) series with lag-1 correlation ``alpha`` and standard deviation ``sd``."""
    e = rng.standard_normal(n) * sd * math.sqrt(1.0 - alpha**2)
    x, _ = lfilter([1.0], [1.0, -alpha], e, zi=[alpha * rng.standard_normal() * sd])
    return x


@pytest.mark.parametrize("wavelength_m", [5.5, 30.0])
def test_sinusoid_peaks_at_its_frequency_with_documented_power(wavelength_m):
    # 5.5 m and 30 m: dropper spacing and half span, the seed's two main wavelengths.
    n = 2400
    position = np.arange(n) * DX_M
    amplitude = 0.1
    f0 = 1.0 / wavelength_m
    grid = np.geomspace(f0 / 1.3, f0 * 1.3, 121)  # 0.44 % steps
    sc = scalogram(
        amplitude * np.sin(2 * np.pi * position / wavelength_m), DX_M, frequencies_per_m=grid
    )
    middle = sc.power_mm2[:, n // 2 - 100 : n // 2 + 100].mean(axis=1)
    peak = np.argmax(middle)
    # One grid step plus pywt's discretisation of the wavelet.
    assert sc.frequency_per_m[peak] == pytest.approx(f0, rel=0.01)
    # Module docstring: A^2 s sqrt(2 pi B) / 4 with s = 1.0166 / (f dx) samples for B = 1.5,
    # C = 1; 3 % allows for the sampled wavelet.
    scale = (1 + math.sqrt(1 + 1 / (math.pi**2 * 1.5))) / 2 / (f0 * DX_M)
    expected = amplitude**2 * scale * math.sqrt(2 * math.pi * 1.5) / 4
    assert middle[peak] == pytest.approx(expected, rel=0.03)


def test_wave_packet_is_localised_in_position_and_frequency():
    position = np.arange(1200) * DX_M
    centre_m, wavelength_m = 200.0, 5.5
    packet = np.exp(-0.5 * ((position - centre_m) / 10.0) ** 2)
    sc = scalogram(packet * np.sin(2 * np.pi * position / wavelength_m), DX_M, n_frequencies=96)
    row, col = np.unravel_index(np.argmax(sc.power_mm2), sc.power_mm2.shape)
    # Position within two bins (pywt shifts by at most half a bin); frequency within half of
    # the 6.6 % grid step plus the packet's own bandwidth skew.
    assert abs(sc.position_m[col] - centre_m) <= 2 * DX_M
    assert sc.frequency_per_m[row] == pytest.approx(1 / wavelength_m, rel=0.05)


@pytest.mark.parametrize("wavelet", ["cmor1.5-1.0", "cmor2.0-1.0"])
def test_cone_of_influence_is_the_efolding_distance_of_a_spike(wavelet):
    # Torrence & Compo define the cone by the e^-2 decay of the power of a spike.
    n = 2001
    spike = np.zeros(n)
    spike[n // 2] = 1.0
    # Scales of 13-50 m, e-folding distances of 25 bins and more: at a few bins per wavelength
    # the sampled wavelet's e-folding departs from the continuous one by up to 5 %.
    grid = np.geomspace(0.03, 0.12, 4)
    sc = scalogram(spike, DX_M, frequencies_per_m=grid, wavelet=wavelet)
    edge_distance_m = (np.arange(n) + 0.5) * DX_M
    for i, f in enumerate(sc.frequency_per_m):
        profile = sc.power_mm2[i, n // 2 :] / sc.power_mm2[i, n // 2]
        drop = np.flatnonzero(profile < math.exp(-2))[0]
        # Linear interpolation of log power between the two bins around e^-2.
        lo, hi = np.log(profile[drop - 1]), np.log(profile[drop])
        measured_m = (drop - 1 + (-2 - lo) / (hi - lo)) * DX_M
        cone_m = edge_distance_m[np.argmax(sc.coi_frequency_per_m[: n // 2] <= f)]
        # The cone is resolved to one bin; the spike measurement to a fraction of one.
        assert cone_m == pytest.approx(measured_m, abs=DX_M)
        if wavelet == "cmor2.0-1.0":
            # pywt's cmor2.0 is T&C's Morlet with omega0 = 2 pi C: their Table 1 gives the
            # scale of Fourier period 1/f and the e-folding time sqrt(2) s. The measured
            # values agree within 0.6 %; 2 % leaves room for the sampling of the wavelet.
            omega0 = 2 * math.pi
            scale_m = (omega0 + math.sqrt(2 + omega0**2)) / (4 * math.pi * f)
            assert measured_m == pytest.approx(math.sqrt(2) * scale_m, rel=0.02)


@pytest.fixture(scope="module")
def noise_scalograms():
    """Six 16 km records of white noise and of AR(1) noise (alpha 0.7), unit variance."""
    rng = np.random.default_rng(20261214)
    grid = np.geomspace(0.05, 0.8, 10)
    return {
        alpha: [
            scalogram(_ar1(rng, 32768, alpha, 1.0), DX_M, frequencies_per_m=grid) for _ in range(6)
        ]
        for alpha in (0.0, 0.7)
    }


@pytest.mark.parametrize("alpha", [0.0, 0.7])
def test_mean_power_of_noise_equals_background_at_every_scale(noise_scalograms, alpha):
    ratios = []
    for sc in noise_scalograms[alpha]:
        inside = sc.outside_coi()
        # White noise: compare with the true variance (1), not only with the fitted one.
        reference = np.ones_like(sc.background_mm2) if alpha == 0 else sc.background_mm2
        ratios.append([sc.power_mm2[i, inside[i]].mean() / reference[i] for i in range(10)])
        # Standard error of the lag-1 estimate sqrt((1 - alpha^2) / N) <= 0.006.
        assert sc.ar1_coefficient == pytest.approx(alpha, abs=0.02)
    ratios = np.array(ratios).mean(axis=0)
    # The standard error of these means, from the spread over the six records, is 0.2-2.6 %
    # per scale (largest at the lowest frequencies, which have the fewest independent wavelet
    # widths); 6 % is at least 2.3 of them, and the mean over the ten scales must be within 2 %.
    assert np.all(np.abs(ratios - 1) < 0.06)
    assert ratios.mean() == pytest.approx(1.0, abs=0.02)


def test_false_positive_rate_on_red_noise_is_five_percent(noise_scalograms):
    hits = [(sc.significance[sc.outside_coi()] > 1).mean() for sc in noise_scalograms[0.7]]
    assert 0.03 <= np.mean(hits) <= 0.08


def test_long_gap_is_masked_like_an_edge_and_leaves_the_rest_unchanged():
    rng = np.random.default_rng(3)
    n = 2400
    position = np.arange(n) * DX_M
    full = 12.0 + 0.1 * np.sin(2 * np.pi * position / 30.0) + 0.005 * rng.standard_normal(n)
    gapped = full.copy()
    gap = (position >= 300) & (position < 340)
    gapped[gap] = np.nan
    grid = np.geomspace(0.01, 1.0, 40)
    ref = scalogram(full, DX_M, frequencies_per_m=grid)
    sc = scalogram(gapped, DX_M, frequencies_per_m=grid)
    assert np.all(np.isfinite(sc.power_mm2))
    assert np.all(np.isinf(sc.coi_frequency_per_m[gap]))
    assert not sc.outside_coi()[:, gap].any()
    # The cone widens from the gap as from an edge: just beside it only high frequencies.
    assert sc.coi_frequency_per_m[np.flatnonzero(gap)[-1] + 1] > 0.5
    row = np.argmin(np.abs(sc.frequency_per_m - 1 / 30.0))
    ok = sc.outside_coi()[row]
    assert ok.sum() > n // 2
    # At the cone's edge the truncated Gaussian envelope drops (1 - erf(1)) / 2 = 8 % of the
    # amplitude, i.e. 15 % of the power; inside the reliable part it can only be less.
    ratio = sc.power_mm2[row, ok] / ref.power_mm2[row, ok]
    assert np.all((ratio > 0.8) & (ratio < 1.2))


def _survey_years(seed, growing=True):
    """Four yearly 600 m surveys (the seed's section): red-noise wear, a stationary dropper
    wave at 120 m and, optionally, a 30 m-wavelength irregularity at 400 m growing yearly."""
    rng = np.random.default_rng(seed)
    position = np.arange(1200) * DX_M
    base = _ar1(rng, position.size, 0.5, 0.03)
    dropper_wave = 0.08 * np.exp(-0.5 * ((position - 120) / 15) ** 2)
    dropper_wave *= np.sin(2 * np.pi * position / 5.5)
    packet = np.exp(-0.5 * ((position - 400) / 30) ** 2) * np.sin(2 * np.pi * position / 30)
    scalograms = []
    for k in range(4):
        growth = 0.04 * (k + 1) * packet if growing else 0.0
        thickness = 11.5 - 0.09 * k + base + dropper_wave + growth
        thickness += _ar1(rng, position.size, 0.5, 0.01)
        scalograms.append(scalogram(thickness, DX_M, position_m=position))
    return [2013, 2014, 2015, 2016], scalograms


def test_growing_packet_is_an_emerging_component_and_stationary_wave_is_not():
    years, scalograms = _survey_years(seed=0)
    found = emerging_components(years, scalograms)
    assert len(found) >= 1
    top = found[0]
    assert abs(top.centre_m - 400.0) <= 5.0
    assert top.frequency_low_per_m < 1 / 30 < top.frequency_high_per_m
    assert top.peak_frequency_per_m == pytest.approx(1 / 30, rel=0.05)  # 1.3 grid steps
    assert np.all(np.diff(top.power_by_year_mm2) > 0)
    assert top.min_step_ratio >= 1.2
    # The packet's amplitude quadruples (power x16) on a background that does not grow,
    # so its growth beats the series' variance growth.
    assert top.excess_growth_ratio > 2
    for component in found:
        near_dropper_wave = component.start_m <= 150 and component.end_m >= 90
        assert not (near_dropper_wave and component.frequency_high_per_m > 0.15)


def test_no_emerging_component_without_growth():
    years, scalograms = _survey_years(seed=1, growing=False)
    assert emerging_components(years, scalograms) == []


def test_uniform_growth_of_the_whole_series_is_not_excess_growth():
    # Scaling a whole series by c scales power and variance by c^2 alike and leaves the
    # significance unchanged, so the excess growth is exactly 1 (to the 1e-7 relative
    # precision of the single-precision FFT convolution the transform uses).
    rng = np.random.default_rng(2)
    position = np.arange(1200) * DX_M
    packet = np.exp(-0.5 * ((position - 300) / 20) ** 2) * np.sin(2 * np.pi * position / 30)
    series = 0.1 * packet + _ar1(rng, position.size, 0.5, 0.01)
    factors = [1.0, 1.5, 2.0, 2.5]
    scalograms = [scalogram(12 + c * series, DX_M) for c in factors]
    found = emerging_components([1, 2, 3, 4], scalograms)
    assert found
    for component in found:
        assert component.excess_growth_ratio == pytest.approx(1.0, rel=1e-6)
        assert component.growth_ratio == pytest.approx(factors[-1] ** 2, rel=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"wavelet": "morl"}, "complex Morlet"),
        ({"wavelet": "cmor"}, "complex Morlet"),
        ({"frequencies_per_m": [0.1, 1.5]}, "Nyquist"),
        ({"frequencies_per_m": [-0.1, 0.2]}, "Nyquist"),
        ({"frequencies_per_m": [1e-6, 0.2]}, "too large"),
        ({"position_m": np.arange(100) * 0.6}, "uniform grid"),
        ({"position_m": np.arange(50) * 0.5}, "shape"),
    ],
)
def test_bad_scalogram_input_raises_input_error(kwargs, message):
    values = np.random.default_rng(0).standard_normal(100)
    with pytest.raises(InputError, match=message):
        scalogram(values, DX_M, **kwargs)


def test_constant_or_short_series_raises_input_error():
    with pytest.raises(InputError, match="constant"):
        scalogram(np.full(100, 12.0), DX_M)
    with pytest.raises(InputError, match="finite samples"):
        scalogram(np.array([12.0, np.nan, 11.9]), DX_M)


def test_emerging_components_rejects_mismatched_years_and_grids():
    rng = np.random.default_rng(0)
    a = scalogram(rng.standard_normal(200), DX_M)
    b = scalogram(rng.standard_normal(300), DX_M)
    with pytest.raises(InputError, match="strictly increasing"):
        emerging_components([2015, 2014], [a, a])
    with pytest.raises(InputError, match="not on the grid"):
        emerging_components([2014, 2015], [a, b])
    with pytest.raises(InputError, match="2 years but 1"):
        emerging_components([2014, 2015], [a])
