"""The residual folded on the span (cwa.compare.periodicity): recovered truth on
synthetic residuals, the chance level and the F-test's size on pure noise."""

from __future__ import annotations

import numpy as np
import pytest

from cwa.compare.periodicity import residual_periodicity, span_periodicity
from cwa.errors import InputError

DX = 0.5
SPAN = 60.0


def _pattern(phase_m):
    # a dynamic-effect-like pattern: a peak after each support and a dip at midspan
    return 0.1 * np.exp(-(((phase_m - 3.0) / 1.5) ** 2)) - 0.04 * np.cos(2 * np.pi * phase_m / SPAN)


def _line(n_spans: float, origin_m: float = 7.25):
    position = np.arange(0.0, n_spans * SPAN, DX) + DX / 2
    return position, _pattern(np.mod(position - origin_m, SPAN)), origin_m


def test_a_periodic_pattern_under_noise_is_recovered():
    position, pattern, origin = _line(10)
    rng = np.random.default_rng(1)
    sigma = 0.03
    residual = pattern + rng.normal(0.0, sigma, position.size)
    fold = residual_periodicity(residual, position, SPAN, origin, DX)
    # the share the pattern explains is its variance over the total, plus the chance
    # share the noise's phase means carry (each a mean of ten bins: σ²/10 of variance)
    var_p = pattern.var()
    expected = (var_p + sigma**2 / 10) / (var_p + sigma**2)
    assert fold.explained_share == pytest.approx(expected, abs=0.03)
    assert fold.repeats and fold.p_value < 1e-30
    assert fold.n_periods == pytest.approx(10.0)
    # the phase means carry noise of σ/√10, which caps their correlation with the pattern
    cap = np.sqrt(var_p / (var_p + sigma**2 / 10))
    assert np.corrcoef(fold.profile_mm, _pattern(fold.phase_m))[0, 1] > cap - 0.03
    assert fold.periodic_rms_mm == pytest.approx(np.sqrt(var_p), rel=0.1)


def test_white_noise_explains_the_chance_share_and_the_f_test_keeps_its_size():
    position, _, origin = _line(10)
    rng = np.random.default_rng(2)
    shares, p_values, omegas = [], [], []
    for _ in range(300):
        fold = residual_periodicity(rng.normal(0, 0.05, position.size), position, SPAN, origin, DX)
        shares.append(fold.explained_share)
        p_values.append(fold.p_value)
        omegas.append(fold.omega2)
    chance = fold.chance_share
    assert chance == pytest.approx(119 / 1199)
    assert np.mean(shares) == pytest.approx(chance, rel=0.05)
    # ω² corrects for it: about 0 on noise (its SD over one run is ≈ 0.03)
    assert abs(np.mean(omegas)) < 0.01
    # independent bins: p uniform, 5 % below 0.05 (binomial SD over 300 runs ≈ 1.3 %)
    assert np.mean(np.array(p_values) < 0.05) == pytest.approx(0.05, abs=0.04)
    assert not any(
        residual_periodicity(rng.normal(0, 0.05, position.size), position, SPAN, origin, DX).repeats
        for _ in range(50)
    )


def test_an_alternating_pattern_shows_in_the_two_span_fold_only():
    position, pattern, origin = _line(12)
    sign = np.where(np.mod(np.floor((position - origin) / SPAN), 2) == 0, 1.0, -1.0)
    rng = np.random.default_rng(3)
    sigma = 0.02
    residual = sign * pattern + rng.normal(0.0, sigma, position.size)
    folded = span_periodicity(residual, position, SPAN, origin, DX)
    assert not folded.span.repeats
    # as above: the pattern's share plus the chance share of six-bin phase means
    var_p = pattern.var()
    expected = (var_p + sigma**2 / 6) / (var_p + sigma**2)
    assert folded.two_spans.repeats
    assert folded.two_spans.explained_share == pytest.approx(expected, abs=0.03)
    assert folded.alternation_p_value < 1e-30
    # a plain span pattern gains nothing from the two-span fold
    plain = span_periodicity(
        pattern + rng.normal(0.0, 0.02, position.size), position, SPAN, origin, DX
    )
    assert plain.span.repeats and plain.alternation_p_value > 1e-3


def test_gaps_are_left_out_and_short_residuals_are_refused():
    position, pattern, origin = _line(6)
    residual = pattern.copy()
    residual[100:140] = np.nan
    fold = residual_periodicity(residual, position, SPAN, origin, DX)
    assert np.isfinite(fold.explained_share) and fold.explained_share > 0.99
    three = span_periodicity(
        pattern[: int(3 * SPAN / DX)], position[: int(3 * SPAN / DX)], SPAN, origin, DX
    )
    assert three.two_spans is None and np.isnan(three.alternation_p_value)
    # two spans less three bins, as a two-span survey with dropouts at its ends: the
    # three phases seen once are left out, the other 117 folded
    short = slice(0, int(2 * SPAN / DX) - 3)
    rng = np.random.default_rng(4)
    noisy = pattern[short] + rng.normal(0.0, 0.02, pattern[short].size)
    two = residual_periodicity(noisy, position[short], SPAN, origin, DX)
    assert np.isnan(two.profile_mm).sum() == 3 and two.n_bins == 2 * 117
    assert two.chance_share == pytest.approx(116 / (2 * 117 - 1))
    assert two.repeats
    with pytest.raises(InputError, match="at least 2 periods"):
        residual_periodicity(pattern[:150], position[:150], SPAN, origin, DX)
    with pytest.raises(InputError, match="period_m"):
        residual_periodicity(pattern, position, 0.0, origin, DX)
    with pytest.raises(InputError, match="one 1-D shape"):
        residual_periodicity(pattern[:-1], position, SPAN, origin, DX)
