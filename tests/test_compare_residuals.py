"""Where the model fails: residual segments, class statistics, spectrum, correlations."""

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.stats import pearsonr
from test_compare_scores import aligned_example

from cwa.compare.locations import (
    distance_to_nearest_m,
    structure_positions,
    survey_location_classes,
)
from cwa.compare.noise_floor import yearly_loss_noise_floor
from cwa.compare.residuals import (
    effective_bins,
    residual_by_class,
    residual_correlations,
    residual_segments,
    residual_spectrum,
    standard_quantities,
    white_noise_psd_mm2_m,
)
from cwa.compare.scores import yearly_loss_mm

X_M = np.arange(1200) * 0.5
NOISE_MM = 0.04


def _bump(centre_m, length_m):
    u = (X_M - centre_m) / (0.5 * length_m)
    return np.where(np.abs(u) < 1, 0.5 * (1 + np.cos(np.pi * u)), 0.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_planted_residual_bumps_are_located_with_their_class(seed):
    # dutch-1.5kv: survey 0 m is a support, supports every 60 m, so 120.5 m lies at a
    # support and 150 m at midspan (REFERENCE.md §2, §5).
    from cwa.sim.presets import get_preset

    catenary = get_preset("dutch-1.5kv").catenary
    classes = survey_location_classes(X_M, catenary)
    rng = np.random.default_rng(seed)
    residual = rng.normal(0, NOISE_MM, X_M.size) + 0.25 * _bump(120.5, 2.0)
    residual -= 0.2 * _bump(450.0, 3.0)
    force = np.full(X_M.size, 150.0)
    force[np.abs(X_M - 450.0) < 1.0] = 60.0
    segments = residual_segments(
        X_M, residual, NOISE_MM, classes, simulated={"mean_force_n": force}
    )
    assert len(segments) == 2
    by_position = sorted(segments, key=lambda s: s.peak_m)
    support, midspan = by_position
    assert abs(support.peak_m - 120.5) <= 2.0 and support.location_class == "support"
    assert support.start_m <= 120.5 <= support.end_m
    assert support.residual_mm > 0
    assert abs(midspan.peak_m - 450.0) <= 2.0 and midspan.location_class == "midspan"
    assert midspan.residual_mm < 0
    assert midspan.simulated["mean_force_n"]["min"] == 60.0
    # the larger failure (3 m deep bump against 2 m) comes first
    assert segments[0] is midspan


def test_pure_noise_gives_no_segments():
    rng = np.random.default_rng(9)
    residual = rng.normal(0, NOISE_MM, X_M.size)
    classes = np.full(X_M.size, "other")
    assert residual_segments(X_M, residual, NOISE_MM, classes) == []


def test_residual_by_class_on_a_constructed_case():
    residual = np.array([0.1, 0.3, -0.2, 0.0, np.nan, 0.4])
    classes = np.array(["support", "support", "midspan", "other", "other", "dropper"])
    stats = residual_by_class(residual, classes)
    assert stats["support"].n_bins == 2
    assert stats["support"].mean_mm == pytest.approx(0.2)
    assert stats["support"].rms_mm == pytest.approx(np.sqrt((0.01 + 0.09) / 2))
    assert stats["other"].n_bins == 1
    assert stats["dropper"].std_mm == 0.0


def test_residual_spectrum_labels_a_dropper_periodic_residual():
    rng = np.random.default_rng(2)
    residual = 0.05 * np.sin(2 * np.pi * X_M / 5.5) + rng.normal(0, 0.02, X_M.size)
    residual[300:302] = np.nan
    result = residual_spectrum(residual, 0.5, span_m=60.0, dropper_spacing_m=5.5)
    assert result.n_bridged == 2
    top = max(result.peaks, key=lambda p: p.psd_mm2_m)
    assert top.structure == "dropper"
    assert top.wavelength_m == pytest.approx(5.5, rel=0.05)


def test_residual_correlations_match_numpy():
    from cwa.sim.presets import get_preset

    catenary = get_preset("dutch-1.5kv").catenary
    rng = np.random.default_rng(6)
    force = 150 + 30 * np.sin(2 * np.pi * X_M / 60.0) + rng.normal(0, 5, X_M.size)
    loss = np.where(force < 125, 0.1, 0.0)
    distance = distance_to_nearest_m(X_M, structure_positions(catenary).support_m)
    quantities = standard_quantities(X_M, force, loss, distance)
    residual = 0.002 * (force - 150) + rng.normal(0, 0.02, X_M.size)
    result = residual_correlations(residual, quantities)
    assert result["force_n"].r == pytest.approx(np.corrcoef(residual, force)[0, 1], rel=1e-10)
    assert result["inverse_force_per_n"].r < -0.8
    assert result["force_n"].n_bins == X_M.size
    assert distance.max() == pytest.approx(30.0)


def _ar1(rng, phi, n=X_M.size):
    """AR(1) noise of unit innovations: smooth along the line for phi near 1."""
    return lfilter([1.0], [1.0, -phi], rng.normal(size=n))


def test_correlation_p_value_keeps_its_size_on_smooth_independent_bins():
    """Independent but smooth residual and quantity: p < 0.05 one time in twenty.

    300 draws of a residual that is AR(1) with φ = 0.9 along the line (a correlation
    length of 10 bins, as a residual that follows the force has) against three
    quantities unrelated to it: another such series, the span's sine (force and
    distance from support repeat with the span) and the position (a ramp). Counting
    every bin as independent rejects about half the time (measured 0.52 against the AR
    series); with the effective bins the rate must be the nominal 5 %: within
    0.01–0.09, ±3 binomial SE of 300 draws (measured 0.033–0.043).
    """
    rng = np.random.default_rng(11)
    quantities = {
        "smooth": None,
        "span": np.sin(2 * np.pi * X_M / 60.0),
        "ramp": X_M.copy(),
    }
    rejected = dict.fromkeys(quantities, 0)
    naive = 0
    draws = 300
    for _ in range(draws):
        residual = _ar1(rng, 0.9)
        quantities["smooth"] = _ar1(rng, 0.9)
        result = residual_correlations(residual, quantities)
        for name in quantities:
            rejected[name] += result[name].p_value < 0.05
        naive += pearsonr(residual, quantities["smooth"]).pvalue < 0.05
    assert naive / draws > 0.3
    for name, count in rejected.items():
        assert 0.01 <= count / draws <= 0.09, (name, count / draws)


def test_effective_bins_are_the_count_for_white_bins_and_bartletts_for_ar1():
    """White bins count fully; two AR(1) series with φ give n(1 − φ²)/(1 + φ²).

    That is Bartlett's variance of r for two independent AR(1) series, summed to all
    lags; the estimate sums the sample autocorrelations to n/5 lags. Tolerance 25 %:
    over 20 draws the median of the estimate (noisy products of sample autocorrelations
    at long lags) lies within it (measured 126 against 126 for φ = 0.9).
    """
    rng = np.random.default_rng(12)
    n = X_M.size
    white = [effective_bins(rng.normal(size=n), rng.normal(size=n)) for _ in range(20)]
    assert np.min(white) > 0.9 * n
    smooth = [effective_bins(_ar1(rng, 0.9), _ar1(rng, 0.9)) for _ in range(20)]
    assert np.median(smooth) == pytest.approx(n * (1 - 0.81) / (1 + 0.81), rel=0.25)


def test_a_real_link_survives_the_effective_bins_and_gaps_do_not_change_them():
    """A residual that follows 1/force through smooth noise is still found (p < 1e-3);
    a few dropouts (NaN bins) leave the effective bins nearly as they are.

    The force varies irregularly along the line (AR(1), 21 N RMS). A force that only
    repeats with the span would leave few effective bins, rightly: any residual that
    repeats with the span correlates with it, by its phase alone.
    """
    rng = np.random.default_rng(13)
    force = 150 + 10 * _ar1(rng, 0.9)
    residual = 0.1 * (150.0 / force - 1.0) + 0.01 * _ar1(rng, 0.9)
    quantities = standard_quantities(X_M, force, np.zeros_like(force), X_M % 60.0)
    whole = residual_correlations(residual, quantities)["inverse_force_per_n"]
    assert whole.r > 0.4 and whole.p_value < 1e-3  # measured r 0.51, p 1e-11
    assert whole.n_effective < 0.5 * whole.n_bins
    gapped = residual.copy()
    gapped[rng.choice(X_M.size, 30, replace=False)] = np.nan
    holes = residual_correlations(gapped, quantities)["inverse_force_per_n"]
    assert holes.n_bins == X_M.size - 30
    assert holes.n_effective == pytest.approx(whole.n_effective, rel=0.1)


def _measurement_error(seed):
    """Aligned example survey, its noise model and the true error of its yearly loss."""
    series, true = aligned_example(seed)
    error = yearly_loss_mm(series) - (true[:-1] - true[1:])
    return series, yearly_loss_noise_floor(series), error


def test_measurement_error_alone_is_not_taken_for_a_failure():
    # The example surveys' own (measured - true) loss, with its sharp irregularities,
    # gap edges and resampling: over 10 seeds x 3 pairs the noise model let no segment
    # through at z = 4 (a white sigma/sqrt(w) threshold let 16 through); three seeds x
    # three pairs allow at most one.
    found = 0
    for seed in (0, 1, 2):
        series, floor, error = _measurement_error(seed)
        classes = np.full(series.position_m.size, "other")
        for k, pair in enumerate(floor.pairs):
            found += len(residual_segments(series.position_m, error[k], pair, classes))
    assert found <= 1


def test_a_bump_on_real_measurement_error_is_found_at_midspan():
    from cwa.sim.presets import get_preset

    series, floor, error = _measurement_error(4)
    catenary = get_preset("dutch-1.5kv").catenary
    x = series.position_m
    inside = (x >= 0) & (x <= 600)
    classes = np.full(x.size, "other", dtype=object)
    classes[inside] = survey_location_classes(x[inside], catenary)
    u = (x - 150.0) / 1.5
    bump = np.where(np.abs(u) < 1, 0.1 * (1 + np.cos(np.pi * u)), 0.0)
    segments = residual_segments(x, error[-1] + bump, floor.pairs[-1], classes)
    assert len(segments) == 1
    assert abs(segments[0].peak_m - 150.0) <= 2.0
    assert segments[0].location_class == "midspan"


def test_white_noise_lies_at_the_white_level_parseval():
    # White noise of RMS σ on bins of Δx: a flat one-sided PSD 2σ²Δx up to 1/(2Δx),
    # whose integral is σ². Its AR spectrum averages to that level; 20 000 samples
    # estimate the variance to ≈ 1 % (SE √(2/n)), so 5 % is a 5-SE margin.
    sigma, dx = 0.04, 0.5
    level = white_noise_psd_mm2_m(sigma, dx)
    assert level / (2.0 * dx) == pytest.approx(sigma**2)
    noise = np.random.default_rng(5).normal(0.0, sigma, 20_000)
    psd = residual_spectrum(noise, dx).spectrum.psd_mm2_m
    assert np.mean(psd) == pytest.approx(level, rel=0.05)
