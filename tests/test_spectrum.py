"""Tests of the AR and Welch spectra, AIC order selection and peak labels."""

import numpy as np
import pytest
from scipy.integrate import trapezoid
from scipy.signal import find_peaks, freqz, lfilter
from statsmodels.regression.linear_model import yule_walker

from cwa.analysis.alignment import align_series
from cwa.analysis.spectrum import (
    ar_spectrum,
    spectral_peaks,
    structure_label,
    welch_spectrum,
)
from cwa.analyze import AnalysisSettings, analyze_series
from cwa.errors import InputError

DX_M = 0.5  # survey grid, REFERENCE.md section 1
SPAN_M = 60.0  # dutch-1.5kv span, REFERENCE.md section 2
DROPPER_M = 5.5  # dropper spacing, REFERENCE.md section 1


def pole_pair(radius, frequency_per_m):
    """Denominator 1 - a1 z^-1 - a2 z^-2 with poles radius * exp(+-i 2 pi f dx)."""
    theta = 2 * np.pi * frequency_per_m * DX_M
    return np.array([1.0, -2 * radius * np.cos(theta), radius**2])


def simulate_ar(denominator, n, seed, burn_in=1000):
    rng = np.random.default_rng(seed)
    return lfilter([1.0], denominator, rng.standard_normal(n + burn_in))[burn_in:]


def test_ar2_peak_at_analytic_maximum():
    # The AR(2) density peaks where cos(w) = (1 + r^2) cos(theta) / (2 r), slightly
    # off the pole angle theta. Over 20 seeds at N = 4000 the largest error was 1.0 %.
    radius, pole_f = 0.95, 0.2
    theta = 2 * np.pi * pole_f * DX_M
    peak_f = np.arccos((1 + radius**2) * np.cos(theta) / (2 * radius)) / (2 * np.pi * DX_M)
    spectrum = ar_spectrum(simulate_ar(pole_pair(radius, pole_f), 4000, seed=2), DX_M)
    peaks = spectral_peaks(spectrum)
    assert peaks[0].frequency_per_m == pytest.approx(peak_f, rel=0.02)
    assert peaks[0].wavelength_m == pytest.approx(1 / peaks[0].frequency_per_m)


def test_ar4_both_peaks_recovered():
    # Truth: maxima of the exact AR(4) density on a fine grid. Over 40 seeds at
    # N = 4000 the errors had a spread of 0.5 % (0.178) and 0.25 % (0.4).
    denominator = np.convolve(pole_pair(0.97, 0.178), pole_pair(0.97, 0.4))
    fine_f = np.linspace(0, 0.5 / DX_M, 200_001)
    _, response = freqz([1.0], denominator, worN=fine_f, fs=1 / DX_M)
    true_peaks = fine_f[find_peaks(np.abs(response))[0]]
    assert true_peaks.size == 2
    spectrum = ar_spectrum(simulate_ar(denominator, 4000, seed=7), DX_M)
    found = sorted(p.frequency_per_m for p in spectral_peaks(spectrum, max_peaks=2))
    np.testing.assert_allclose(found, true_peaks, rtol=0.02)


def test_aic_order_on_plateau():
    # Criterion: for a true AR(4) the chosen order is at least 4; every order below
    # 4 is clearly worse (NAIC >= 0.25; about 0.5 was seen over 20 seeds); and the
    # curve is flat from the true order on (NAIC <= 0.05 for orders 4 .. 24; at most
    # 0.021 was seen), i.e. the minimum lies on the plateau that starts at p.
    true_order = 4
    denominator = np.convolve(pole_pair(0.97, 0.178), pole_pair(0.97, 0.4))
    spectrum = ar_spectrum(simulate_ar(denominator, 4000, seed=3), DX_M)
    assert spectrum.order >= true_order
    assert spectrum.naic[: true_order - 1].min() >= 0.25
    plateau = spectrum.naic[true_order - 1 : true_order + 20]
    assert plateau.max() <= 0.05
    assert spectrum.naic.min() == 0.0 and spectrum.naic.max() == 1.0
    assert spectrum.naic[spectrum.order - 1] == 0.0
    np.testing.assert_array_equal(spectrum.orders, np.arange(1, 101))


def _ar_survey(denominator, n, seed):
    """Two campaigns of one AR texture [mm] about 11 mm, the second 0.1 mm thinner."""
    texture = simulate_ar(denominator, n, seed)
    avg = 11.0 + 0.1 * texture / texture.std()
    position = DX_M * np.arange(n)
    positions = {2021: position, 2022: position}
    avgs = {2021: avg, 2022: avg - 0.1}
    return align_series(positions, avgs, {y: a - 0.05 for y, a in avgs.items()})


def test_an_order_at_the_end_of_the_search_is_noted_and_one_inside_is_not():
    # A true AR(8): searched to order 4, AIC can only fall to the end of the search, so
    # each campaign is noted as possibly under-searched; searched to 60 the minimum lies
    # well inside (13 on this seed, 11–13 on seeds 4–8) and nothing is noted.
    denominator = np.convolve(
        np.convolve(pole_pair(0.95, 0.05), pole_pair(0.9, 0.18)),
        np.convolve(pole_pair(0.9, 0.3), pole_pair(0.85, 0.42)),
    )
    series = _ar_survey(denominator, 1200, seed=4)
    short = analyze_series(series, ["avg"], AnalysisSettings(max_ar_order=4))
    noted = [w for w in short.warnings if "near the largest searched (4)" in w]
    assert sorted(w.split()[0] for w in noted) == ["2021", "2022"]
    assert all("--max-ar-order" in w for w in noted)
    wide = analyze_series(series, ["avg"], AnalysisSettings(max_ar_order=60))
    assert all(8 <= s.ar.order < 54 for s in wide.spectra)
    assert not [w for w in wide.warnings if "near the largest searched" in w]


def test_dropper_sinusoid_in_red_noise():
    # A 5.5 m wavelength (dropper spacing) of amplitude 0.05 mm in AR(1) noise of
    # about 0.11 mm RMS over 600 m, the seed's section length. Over 5 seeds the
    # largest frequency error was 1.1 %.
    rng = np.random.default_rng(0)
    n = 1200
    position_m = np.arange(n) * DX_M
    noise = lfilter([1.0], [1.0, -0.9], 0.05 * rng.standard_normal(n + 500))[500:]
    thickness_mm = 12.0 + 0.05 * np.sin(2 * np.pi * position_m / DROPPER_M + 1.0) + noise
    spectrum = ar_spectrum(thickness_mm, DX_M)
    peaks = spectral_peaks(spectrum, span_m=SPAN_M, dropper_spacing_m=DROPPER_M)
    assert peaks[0].frequency_per_m == pytest.approx(1 / DROPPER_M, rel=0.02)
    assert peaks[0].structure == "dropper"
    assert peaks[0].prominence_db >= 3.0


def test_ar_parseval():
    # Yule-Walker reproduces the lag-0 autocovariance exactly, so the integral of the
    # model density equals the biased variance; only the trapezoid rule on 2048
    # points errs, far below the 3 % the task allows: 0.1 % is asserted.
    denominator = np.convolve(pole_pair(0.97, 0.178), pole_pair(0.97, 0.4))
    x = 3.0 + 0.2 * simulate_ar(denominator, 4000, seed=11)
    spectrum = ar_spectrum(x, DX_M)
    area = trapezoid(spectrum.psd_mm2_m, spectrum.frequency_per_m)
    assert spectrum.variance_mm2 == pytest.approx(np.var(x), rel=1e-12)
    assert area == pytest.approx(spectrum.variance_mm2, rel=1e-3)
    assert spectrum.frequency_per_m[-1] == pytest.approx(1 / (2 * DX_M))


def test_welch_parseval():
    # The Welch density integrates to the mean windowed segment power, which only
    # approaches the variance statistically; 32768 samples keep that within 1 %
    # over 5 seeds, so 3 % holds with margin.
    x = 5.0 + simulate_ar(pole_pair(0.9, 0.2), 32768, seed=4)
    spectrum = welch_spectrum(x, DX_M)
    area = trapezoid(spectrum.psd_mm2_m, spectrum.frequency_per_m)
    assert area == pytest.approx(np.var(x), rel=0.03)
    assert spectrum.frequency_per_m[-1] == pytest.approx(1 / (2 * DX_M))
    assert spectrum.segment_length_m == pytest.approx(256 * DX_M)


def test_white_noise_level():
    # White noise of variance s^2 has the flat one-sided density 2 s^2 dx. AIC picks
    # a low order and the AR density stays within 10 % of that level everywhere
    # (its coefficients are O(1/sqrt(N)) = 1 % each); Welch averages 64 segments,
    # so its mean over frequency is within 3 %.
    rng = np.random.default_rng(5)
    x = 0.3 * rng.standard_normal(16384)
    level = 2 * np.var(x) * DX_M
    ar = ar_spectrum(x, DX_M, max_order=30)
    assert ar.order <= 5
    np.testing.assert_allclose(ar.psd_mm2_m, level, rtol=0.1)
    welch = welch_spectrum(x, DX_M, segment_length_m=128.0)
    assert welch.psd_mm2_m[1:-1].mean() == pytest.approx(level, rel=0.03)


@pytest.mark.filterwarnings("ignore::FutureWarning")
def test_one_sweep_matches_yule_walker():
    # statsmodels' yule_walker with method="mle" uses the same biased autocovariance
    # and returns sigma, not sigma^2 (REFERENCE.md section 1, library notes).
    x = simulate_ar(np.convolve(pole_pair(0.97, 0.178), pole_pair(0.97, 0.4)), 2000, seed=1)
    spectrum = ar_spectrum(x, DX_M)
    rho, sigma = yule_walker(x, order=spectrum.order, method="mle")[:2]
    np.testing.assert_allclose(spectrum.coefficients, rho, rtol=1e-8)
    assert spectrum.noise_variance_mm2 == pytest.approx(sigma**2, rel=1e-8)


def test_order_capped_for_short_series():
    x = np.random.default_rng(0).standard_normal(31)
    spectrum = ar_spectrum(x, DX_M, max_order=100)
    np.testing.assert_array_equal(spectrum.orders, np.arange(1, 11))
    assert 1 <= spectrum.order <= 10


@pytest.mark.parametrize("level_mm", [0.0, 11.4])
def test_constant_series(level_mm):
    # 11.4 is not exact in binary, so removing the mean leaves rounding residue.
    x = np.full(200, level_mm)
    spectrum = ar_spectrum(x, DX_M)
    assert spectrum.order == 0
    assert spectrum.variance_mm2 == 0.0
    assert np.all(spectrum.psd_mm2_m == 0.0)
    assert np.all(np.isnan(spectrum.aic))
    assert spectral_peaks(spectrum) == []
    welch = welch_spectrum(x, DX_M)
    assert np.all(welch.psd_mm2_m == 0.0)
    assert spectral_peaks(welch) == []


@pytest.mark.parametrize(
    ("wavelength_m", "expected"),
    [
        (5.5, "dropper"),
        (6.0, "dropper"),  # 9.1 % long: inside 10 %
        (6.2, None),  # 12.7 % long: outside
        (2.75, None),  # half the dropper spacing: harmonics are not matched
        (29.4, "half_span"),
        (62.0, "span"),
        (118.0, "two_spans"),
        (45.0, None),  # 50 % over half a span, 25 % under a span
    ],
)
def test_structure_label_classes(wavelength_m, expected):
    assert structure_label(1 / wavelength_m, SPAN_M, DROPPER_M) == expected


def test_structure_label_seed_peaks():
    # Seed (REFERENCE.md section 1): 0.178 and 0.172 1/m are the dropper spacing of
    # about 5.5 m; 0.034 1/m is about half a 60 m span.
    assert structure_label(0.178, SPAN_M, DROPPER_M) == "dropper"
    assert structure_label(0.172, SPAN_M, DROPPER_M) == "dropper"
    assert structure_label(0.034, SPAN_M, DROPPER_M) == "half_span"


def test_structure_label_nearest_and_missing_geometry():
    # 38 m is 27 % over half a span and 37 % under a span: the nearer one wins.
    assert structure_label(1 / 38.0, SPAN_M, DROPPER_M, rel_tol=0.5) == "half_span"
    assert structure_label(1 / 5.5, span_m=SPAN_M) is None
    assert structure_label(1 / 60.0, dropper_spacing_m=DROPPER_M) is None
    assert structure_label(1 / 5.5) is None
    assert structure_label(0.0, SPAN_M, DROPPER_M) is None


@pytest.mark.parametrize(
    "call",
    [
        lambda: ar_spectrum(np.array([1.0, np.nan, 2.0, 3.0]), DX_M),
        lambda: ar_spectrum(np.ones((4, 4)), DX_M),
        lambda: ar_spectrum(np.arange(10.0), 0.0),
        lambda: ar_spectrum(np.arange(10.0), -0.5),
        lambda: ar_spectrum(np.arange(10.0), DX_M, max_order=0),
        lambda: ar_spectrum(np.arange(10.0), DX_M, n_frequencies=1),
        lambda: ar_spectrum(np.array([1.0, 2.0]), DX_M),
        lambda: welch_spectrum(np.array([1.0, np.inf, 2.0]), DX_M),
        lambda: welch_spectrum(np.arange(10.0), DX_M, segment_length_m=10.0),
        lambda: welch_spectrum(np.arange(10.0), DX_M, segment_length_m=0.5),
        lambda: structure_label(0.1, span_m=-60.0),
        lambda: structure_label(0.1, dropper_spacing_m=0.0),
        lambda: structure_label(0.1, SPAN_M, rel_tol=0.0),
        lambda: spectral_peaks(ar_spectrum(np.sin(np.arange(100.0)), DX_M), max_peaks=0),
        lambda: spectral_peaks(ar_spectrum(np.sin(np.arange(100.0)), DX_M), min_prominence_db=-1),
    ],
)
def test_bad_input_raises_one_line_input_error(call):
    with pytest.raises(InputError) as info:
        call()
    assert "\n" not in str(info.value)
