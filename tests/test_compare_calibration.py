"""NNLS calibration on loss signatures, held-out scoring and the improvement rule."""

import numpy as np
import pytest
from test_compare_scores import aligned_example

from cwa.compare.calibration import (
    InSampleWarning,
    WearCalibration,
    block_bootstrap_rmse_se,
    error_ladder,
    held_out_evaluation,
    improvement,
    rank_candidates,
    spatial_cv_rmse,
)
from cwa.compare.noise_floor import yearly_loss_noise_floor
from cwa.compare.scores import yearly_loss_mm

N_INTERVALS = 4
X_M = np.arange(1200) * 0.5
NOISE_MM = 0.04
TRUE_COEFFICIENTS = np.array([1.2, 0.6, 1.0])


def _signatures(seed):
    """Friction-, Joule- and arc-like signatures [mm] of four intervals, (4, 1200, 3)."""
    rng = np.random.default_rng(seed)
    spots = rng.choice(X_M.size, 25, replace=False)
    out = np.empty((N_INTERVALS, X_M.size, 3))
    for k in range(N_INTERVALS):
        growth = 1.0 + 0.1 * k
        dropper = np.cos(2 * np.pi * X_M / 5.5) ** 8
        friction = 0.05 * growth * (1.0 + 0.4 * np.cos(2 * np.pi * X_M / 60.0) + dropper)
        joule = 0.04 * growth * np.exp(-((((X_M % 60.0) - 30.0) / 8.0) ** 2))
        arcs = np.zeros(X_M.size)
        for i in spots:
            arcs += rng.uniform(0.3, 0.6) * growth * np.exp(-(((X_M - X_M[i]) / 1.0) ** 2))
        out[k] = np.stack([friction, joule, arcs], axis=1)
    return out


def _measured(signatures, coefficients, seed):
    rng = np.random.default_rng(seed + 100)
    clean = signatures @ coefficients
    return clean + rng.normal(0.0, NOISE_MM, clean.shape), clean


def test_nnls_recovers_known_coefficients_within_their_standard_errors():
    s = _signatures(1)
    y, _ = _measured(s, TRUE_COEFFICIENTS, 1)
    x_train, y_train = s[:3].reshape(-1, 3), y[:3].reshape(-1)
    model = WearCalibration(("mechanical", "joule", "arcing")).fit(x_train, y_train)
    assert model.fit(x_train, y_train) is model
    # least-squares standard errors sigma * sqrt(diag((X'X)^-1)); 4 SE makes a false
    # failure a < 1e-4 event per coefficient
    se = NOISE_MM * np.sqrt(np.diag(np.linalg.inv(x_train.T @ x_train)))
    assert np.all(np.abs(model.coefficients_ - TRUE_COEFFICIENTS) < 4 * se)
    assert model.score(s[3], y[3]) == pytest.approx(NOISE_MM, rel=0.1)


def test_nnls_keeps_coefficients_non_negative():
    s = _signatures(2)
    y, _ = _measured(s, TRUE_COEFFICIENTS, 2)
    # given the Joule signature negated, least squares would want c = -0.6; NNLS can
    # only switch it off
    flipped = s[:3].reshape(-1, 3) * np.array([1.0, -1.0, 1.0])
    model = WearCalibration().fit(flipped, y[:3].reshape(-1))
    assert np.all(model.coefficients_ >= 0.0)
    assert model.coefficients_[1] == 0.0


def test_block_bootstrap_se_of_iid_rmse_matches_theory():
    # For iid N(0, s^2) residuals the RMSE has a standard error s / sqrt(2 n).
    rng = np.random.default_rng(4)
    r = rng.normal(0.0, 0.05, 2000)
    se = block_bootstrap_rmse_se(r, block_length_bins=20, n_bootstrap=800, seed=1)
    assert se == pytest.approx(0.05 / np.sqrt(2 * 2000), rel=0.2)


@pytest.mark.parametrize("seed", [3, 8])
def test_improvement_rule_accepts_a_missing_true_effect(seed):
    s = _signatures(seed)
    y, _ = _measured(s, TRUE_COEFFICIENTS, seed)
    baseline = held_out_evaluation(s[:, :, :2], y, ("mechanical", "joule"), NOISE_MM)
    full = held_out_evaluation(s, y, ("mechanical", "joule", "arcing"), NOISE_MM)
    verdict = improvement(baseline, full)
    assert verdict.significant
    assert verdict.delta_rmse_mm > verdict.two_se_mm and verdict.delta_criterion < 0
    # with the missing effect back the held-out error falls to the noise
    assert full.scores.rmse_mm == pytest.approx(NOISE_MM, rel=0.1)
    assert not full.in_sample


@pytest.mark.parametrize("seed", [3, 8, 13])
def test_improvement_rule_rejects_a_useless_signature(seed):
    s = _signatures(seed)
    y, _ = _measured(s, TRUE_COEFFICIENTS, seed)
    rng = np.random.default_rng(seed + 7)
    noise = rng.uniform(0.0, 0.1, s.shape[:2])[:, :, None]
    baseline = held_out_evaluation(s, y, ("mechanical", "joule", "arcing"))
    padded = held_out_evaluation(
        np.concatenate([s, noise], axis=2), y, ("mechanical", "joule", "arcing", "noise")
    )
    verdict = improvement(baseline, padded)
    assert not verdict.significant
    assert verdict.delta_rmse_mm < verdict.two_se_mm


def test_one_interval_is_scored_in_sample_with_a_warning():
    s = _signatures(5)[:1]
    y, _ = _measured(s, TRUE_COEFFICIENTS, 5)
    with pytest.warns(InSampleWarning, match="in-sample"):
        result = held_out_evaluation(s, y, ("mechanical", "joule", "arcing"))
    assert result.in_sample
    assert result.n_fit == X_M.size


def _named(seed):
    s = _signatures(seed)
    y, clean = _measured(s, TRUE_COEFFICIENTS, seed)
    rng = np.random.default_rng(seed + 50)
    # two useless candidates: random positive noise and a span-periodic pattern the
    # truth does not contain
    signatures = {
        "mechanical": s[:, :, 0],
        "joule": s[:, :, 1],
        "arcing": s[:, :, 2],
        "noise": rng.uniform(0.0, 0.1, s.shape[:2]),
        "span_wave": np.broadcast_to(0.05 * (1 + np.sin(2 * np.pi * X_M / 120.0)), s.shape[:2]),
    }
    return signatures, y, clean


def test_ranking_puts_the_missing_effect_first_and_alone_significant():
    signatures, y, _ = _named(21)
    base, ranked = rank_candidates(signatures, y, ("mechanical", "joule"), noise_floor_mm=NOISE_MM)
    assert [c.effect for c in ranked][0] == "arcing"
    assert [c.verdict.significant for c in ranked] == [True, False, False]
    assert ranked[0].rmse_mm < base.scores.rmse_mm


def test_error_ladder_falls_to_the_noise_when_the_missing_effect_is_added():
    signatures, y, clean = _named(22)
    rungs = error_ladder(signatures, y, ("mechanical",), ("joule", "arcing"))
    assert [r.added for r in rungs] == [None, "joule", "arcing"]
    rmse = [r.result.scores.rmse_mm for r in rungs]
    assert rmse[0] > rmse[1] > rmse[2]
    assert rmse[2] == pytest.approx(NOISE_MM, rel=0.1)
    assert rungs[2].verdict.significant
    # against the noise-free truth the final model is far below the noise
    truth_rmse = np.sqrt(np.mean((rungs[2].result.predicted_mm[-1] - clean[-1]) ** 2))
    assert truth_rmse < 0.25 * NOISE_MM


@pytest.mark.parametrize("seed", [0, 5])
def test_a_perfect_model_scores_at_the_noise_floor_of_a_survey(seed):
    # The true yearly loss of a synthetic survey as the only signature: the fitted factor
    # is 1, the held-out RMSE equals the true measurement error, and the noise floor
    # predicts it within 20 % (issue 5 item 1b).
    series, true = aligned_example(seed)
    floor = yearly_loss_noise_floor(series)
    measured = yearly_loss_mm(series)
    true_loss = true[:-1] - true[1:]
    result = held_out_evaluation(
        true_loss[:, :, None], measured, ("truth",), noise_floor_mm=floor.pairs[-1].total_mm
    )
    # 3 x ~1200 bins of a ~0.09 mm loss at a 0.04 mm error pin the factor to ~0.5 %;
    # resampling blurs the sharpest growth, which pulls it ~2 % low, so 5 % is allowed
    assert result.coefficients[0] == pytest.approx(1.0, abs=0.05)
    actual = np.sqrt(np.nanmean((measured[-1] - true_loss[-1]) ** 2))
    assert result.scores.rmse_mm == pytest.approx(actual, rel=0.05)
    assert result.scores.rmse_over_noise == pytest.approx(1.0, abs=0.2)


def test_spatial_cross_validation_of_a_single_interval():
    # One interval: the in-sample score is flattered by the fit, the contiguous-stretch
    # cross-validation is not, and a missing effect shows in both.
    s = _signatures(6)[:1]
    y, _ = _measured(s, TRUE_COEFFICIENTS, 6)
    with pytest.warns(InSampleWarning):
        full = held_out_evaluation(s, y, ("mechanical", "joule", "arcing"))
        partial = held_out_evaluation(s[:, :, :2], y, ("mechanical", "joule"))
    assert full.spatial_cv_rmse_mm >= full.scores.rmse_mm
    # 1200 bins at 0.04 mm: the RMSE is known to ~2 %
    assert full.spatial_cv_rmse_mm == pytest.approx(NOISE_MM, rel=0.1)
    assert partial.spatial_cv_rmse_mm > 2 * NOISE_MM
    assert spatial_cv_rmse(s[0], y[0], n_folds=5) == full.spatial_cv_rmse_mm


def test_several_intervals_have_no_spatial_cross_validation():
    s = _signatures(7)
    y, _ = _measured(s, TRUE_COEFFICIENTS, 7)
    assert np.isnan(held_out_evaluation(s, y, ("m", "j", "a")).spatial_cv_rmse_mm)
