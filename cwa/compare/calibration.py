"""Calibration of the wear model against a survey, held-out scoring and the improvement rule.

The predicted loss of a survey interval is Σ_j c_j · loss_j(x), loss_j the loss
signature of effect j with its published coefficients (:mod:`cwa.compare.effects`) and
c_j ≥ 0 one fitted factor per effect. The factors are fitted by non-negative least
squares (``scipy.optimize.nnls``) on every interval but the last and the model is
scored on the last (issue 5 item 1b); with a single interval the fit is scored on the
data it was fitted on, which :class:`HeldOutResult` flags and a warning reports. As a
check on that in-sample score, a single interval also gets a spatial cross-validation:
the line is cut into ``DEFAULT_SPATIAL_FOLDS`` contiguous stretches, each predicted by
the fit on the others (:func:`spatial_cv_rmse`); contiguous stretches keep the
spatially correlated residuals of neighbouring bins on one side of the split.

The uncertainty of the held-out RMSE is a moving-block bootstrap of the held-out bins:
residuals of neighbouring bins are correlated (a missing effect leaves a structured
residual), so bins are resampled in blocks, ``block_length_bins`` long.

**Improvement rule** (issue 5 item 4): a candidate effect added to a model counts as an
improvement only if (1) its held-out RMSE is lower than the model's by more than two
bootstrap standard errors of the model's held-out RMSE, and (2) the penalised criterion
of the training fit improves, BIC by default (AIC on request):
AIC = n·ln(RSS/n) + 2k, BIC = n·ln(RSS/n) + k·ln n, with n the fitted bins, RSS their
residual sum of squares [mm²] and k the number of fitted factors plus the number of
*searched* parameters (an effect whose signature was chosen from a grid, e.g. the
position and mass of ``concentrated_mass``, pays for every parameter it searched).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from cwa.compare.scores import LossScores, loss_scores
from cwa.errors import InputError

DEFAULT_BLOCK_LENGTH_BINS = 20
DEFAULT_N_BOOTSTRAP = 400
DEFAULT_SPATIAL_FOLDS = 5
CRITERIA = ("bic", "aic")


class InSampleWarning(UserWarning):
    """The model could only be scored on the data it was fitted on (one interval)."""


def _design(signatures_mm, measured_mm=None) -> tuple[np.ndarray, np.ndarray | None]:
    x = np.asarray(signatures_mm, dtype=float)
    if x.ndim != 2 or x.shape[1] < 1:
        raise InputError(
            f"signatures_mm must have shape (bins, effects) with at least one effect, got {x.shape}"
        )
    if measured_mm is None:
        return x, None
    y = np.asarray(measured_mm, dtype=float)
    if y.shape != (x.shape[0],):
        raise InputError(f"measured_mm must have shape ({x.shape[0]},), got {y.shape}")
    return x, y


class WearCalibration:
    """Non-negative factors, one per effect, on the effects' loss signatures.

    Parameters
    ----------
    effect_names : sequence of str, optional
        Names of the signature columns, for the record.

    Attributes
    ----------
    coefficients_ : ndarray, shape (effects,)
        Fitted factors c_j ≥ 0 [-].
    n_fit_ : int
        Bins used in the fit (finite measured loss and signatures).
    rss_mm2_ : float
        Residual sum of squares of the fit [mm²].
    aic_, bic_ : float
        Information criteria of the fit (module docstring).
    """

    def __init__(self, effect_names: Sequence[str] | None = None):
        self.effect_names = None if effect_names is None else tuple(effect_names)

    def fit(self, signatures_mm, measured_mm) -> WearCalibration:
        """Fit the factors by NNLS.

        Parameters
        ----------
        signatures_mm : array_like, shape (bins, effects)
            Loss signature of every effect in every bin [mm].
        measured_mm : array_like, shape (bins,)
            Measured loss [mm]; rows with a NaN anywhere are left out.

        Returns
        -------
        self
        """
        x, y = _design(signatures_mm, measured_mm)
        if self.effect_names is not None and len(self.effect_names) != x.shape[1]:
            raise InputError(
                f"{len(self.effect_names)} effect names for {x.shape[1]} signature columns"
            )
        rows = np.all(np.isfinite(x), axis=1) & np.isfinite(y)
        n = int(rows.sum())
        k = x.shape[1]
        if n <= k:
            raise InputError(f"need more than {k} bins with a measured loss to fit, got {n}")
        # Columns differ by orders of magnitude (the arc term is ~1e-7 of friction in
        # Table 2 units), so they are scaled to unit RMS for a well-conditioned NNLS.
        scale = np.sqrt(np.mean(x[rows] ** 2, axis=0))
        scale[scale == 0] = 1.0
        scaled, _ = nnls(x[rows] / scale, y[rows])
        self.coefficients_ = scaled / scale
        residual = y[rows] - x[rows] @ self.coefficients_
        self.n_fit_ = n
        self.rss_mm2_ = float(residual @ residual)
        log_term = n * np.log(max(self.rss_mm2_, np.finfo(float).tiny) / n)
        self.aic_ = float(log_term + 2 * k)
        self.bic_ = float(log_term + k * np.log(n))
        return self

    def predict(self, signatures_mm) -> np.ndarray:
        """Predicted loss Σ c_j · loss_j [mm], shape (bins,)."""
        x, _ = _design(signatures_mm)
        if x.shape[1] != self.coefficients_.size:
            raise InputError(
                f"signatures have {x.shape[1]} columns, the fit {self.coefficients_.size}"
            )
        return x @ self.coefficients_

    def score(self, signatures_mm, measured_mm) -> float:
        """RMSE of the prediction against the measured loss [mm] (lower is better)."""
        x, y = _design(signatures_mm, measured_mm)
        return loss_scores(y, self.predict(x)).rmse_mm


def block_bootstrap_rmse_se(
    residual_mm,
    block_length_bins: int = DEFAULT_BLOCK_LENGTH_BINS,
    n_bootstrap: int = DEFAULT_N_BOOTSTRAP,
    seed: int = 0,
) -> float:
    """Standard error of an RMSE by a moving-block bootstrap of the residuals [mm].

    Parameters
    ----------
    residual_mm : array_like, shape (bins,)
        Residuals along the line in bin order [mm]; NaN bins are dropped first.
    block_length_bins : int
        Length of the resampled blocks [bins].
    n_bootstrap : int
        Number of resamples.
    seed : int
        Seed of the random generator.

    Returns
    -------
    float
        Standard deviation of the resampled RMSEs [mm].
    """
    r = np.asarray(residual_mm, dtype=float)
    r = r[np.isfinite(r)]
    if r.size < 2:
        raise InputError(f"need at least 2 residuals for a bootstrap, got {r.size}")
    if block_length_bins < 1 or n_bootstrap < 2:
        raise InputError("block_length_bins must be >= 1 and n_bootstrap >= 2")
    length = min(int(block_length_bins), r.size)
    n_blocks = int(np.ceil(r.size / length))
    rng = np.random.default_rng(seed)
    starts = rng.integers(0, r.size - length + 1, size=(n_bootstrap, n_blocks))
    index = (starts[:, :, None] + np.arange(length)[None, None, :]).reshape(n_bootstrap, -1)
    squares = (r**2)[index[:, : r.size]]
    return float(np.std(np.sqrt(squares.mean(axis=1)), ddof=1))


def spatial_cv_rmse(signatures_mm, measured_mm, n_folds: int = DEFAULT_SPATIAL_FOLDS) -> float:
    """RMSE [mm] of contiguous-stretch cross-validation along the line.

    Parameters
    ----------
    signatures_mm : array_like, shape (bins, effects)
        Loss signatures in bin order along the line [mm].
    measured_mm : array_like, shape (bins,)
        Measured loss [mm], NaN for gaps.
    n_folds : int
        Number of contiguous stretches, each predicted from a fit on the others.

    Returns
    -------
    float
        RMSE of all out-of-stretch predictions against the measured loss [mm].
    """
    x, y = _design(signatures_mm, measured_mm)
    if int(n_folds) != n_folds or n_folds < 2:
        raise InputError(f"n_folds must be an integer >= 2, got {n_folds}")
    predicted = np.full(y.shape, np.nan)
    for fold in np.array_split(np.arange(y.size), int(n_folds)):
        train = np.ones(y.size, dtype=bool)
        train[fold] = False
        model = WearCalibration().fit(x[train], y[train])
        predicted[fold] = model.predict(x[fold])
    return loss_scores(y, predicted).rmse_mm


@dataclass(frozen=True)
class HeldOutResult:
    """A model fitted on all intervals but the last and scored on the last.

    Attributes
    ----------
    effects : tuple of str
        Effects of the model, in signature-column order.
    coefficients : ndarray
        Fitted factors c_j ≥ 0 [-].
    scores : LossScores
        Scores on the held-out interval (on the fitted one when ``in_sample``).
    rmse_se_mm : float
        Block-bootstrap standard error of ``scores.rmse_mm`` [mm].
    aic, bic : float
        Criteria of the training fit.
    n_fit : int
        Bins in the training fit.
    in_sample : bool
        True when there was a single interval, fitted and scored on the same data.
    predicted_mm : ndarray, shape (intervals, bins)
        Predicted loss of every interval [mm].
    spatial_cv_rmse_mm : float
        With a single interval, the spatial cross-validation RMSE [mm]
        (:func:`spatial_cv_rmse`); NaN otherwise.
    """

    effects: tuple[str, ...]
    coefficients: np.ndarray
    scores: LossScores
    rmse_se_mm: float
    aic: float
    bic: float
    n_fit: int
    in_sample: bool
    predicted_mm: np.ndarray
    spatial_cv_rmse_mm: float

    def criterion(self, name: str) -> float:
        """The training fit's ``"bic"`` or ``"aic"``."""
        if name not in CRITERIA:
            raise InputError(f"unknown criterion {name!r}; use one of {CRITERIA}")
        return self.bic if name == "bic" else self.aic


def held_out_evaluation(
    signatures_mm,
    measured_mm,
    effects: Sequence[str],
    noise_floor_mm: float = float("nan"),
    block_length_bins: int = DEFAULT_BLOCK_LENGTH_BINS,
    n_bootstrap: int = DEFAULT_N_BOOTSTRAP,
    seed: int = 0,
    searched_parameters: int = 0,
) -> HeldOutResult:
    """Fit on every interval but the last, score on the last.

    Parameters
    ----------
    signatures_mm : array_like, shape (intervals, bins, effects)
        Loss signature of every effect over every survey interval [mm].
    measured_mm : array_like, shape (intervals, bins)
        Measured loss of every interval [mm], NaN for gaps.
    effects : sequence of str
        Effect names, one per signature.
    noise_floor_mm : float
        Noise floor of the held-out interval's loss [mm], carried into the scores.
    block_length_bins, n_bootstrap, seed
        Block bootstrap of the held-out RMSE (:func:`block_bootstrap_rmse_se`).
    searched_parameters : int
        Parameters chosen by a search before the fit, added to k in AIC and BIC.

    Returns
    -------
    HeldOutResult

    Warns
    -----
    InSampleWarning
        With a single interval: fitted and scored in-sample.
    """
    s = np.asarray(signatures_mm, dtype=float)
    y = np.asarray(measured_mm, dtype=float)
    if s.ndim != 3 or y.shape != s.shape[:2]:
        raise InputError(
            f"signatures_mm {s.shape} must be (intervals, bins, effects) and measured_mm "
            f"{y.shape} (intervals, bins)"
        )
    if len(effects) != s.shape[2]:
        raise InputError(f"{len(effects)} effect names for {s.shape[2]} signatures")
    n_intervals = s.shape[0]
    in_sample = n_intervals == 1
    if in_sample:
        warnings.warn(
            "only one survey interval: the model is fitted and scored on the same data "
            "(in-sample); add a campaign for a held-out score",
            InSampleWarning,
            stacklevel=2,
        )
    train = slice(0, 1) if in_sample else slice(0, n_intervals - 1)
    model = WearCalibration(effects).fit(s[train].reshape(-1, s.shape[2]), y[train].reshape(-1))
    predicted = (s.reshape(-1, s.shape[2]) @ model.coefficients_).reshape(y.shape)
    scores = loss_scores(y[-1], predicted[-1], noise_floor_mm)
    se = block_bootstrap_rmse_se(y[-1] - predicted[-1], block_length_bins, n_bootstrap, seed)
    return HeldOutResult(
        effects=tuple(effects),
        coefficients=model.coefficients_,
        scores=scores,
        rmse_se_mm=se,
        aic=model.aic_ + 2.0 * searched_parameters,
        bic=model.bic_ + searched_parameters * float(np.log(model.n_fit_)),
        n_fit=model.n_fit_,
        in_sample=in_sample,
        predicted_mm=predicted,
        spatial_cv_rmse_mm=(spatial_cv_rmse(s[0], y[0]) if in_sample else float("nan")),
    )


@dataclass(frozen=True)
class Improvement:
    """Whether a candidate model improves on a baseline (the rule of the module docstring).

    Attributes
    ----------
    delta_rmse_mm : float
        Baseline minus candidate held-out RMSE [mm] (positive: the candidate is better).
    two_se_mm : float
        Two bootstrap standard errors of the baseline's held-out RMSE [mm].
    delta_criterion : float
        Candidate minus baseline penalised criterion (negative: the candidate is better).
    criterion : str
        ``"bic"`` or ``"aic"``.
    significant : bool
        Both conditions hold.
    """

    delta_rmse_mm: float
    two_se_mm: float
    delta_criterion: float
    criterion: str
    significant: bool


def improvement(
    baseline: HeldOutResult, candidate: HeldOutResult, criterion: str = "bic"
) -> Improvement:
    """Apply the improvement rule to a candidate against its baseline.

    Both must be scored on the same held-out bins and fitted on the same training bins.
    """
    if baseline.n_fit != candidate.n_fit or baseline.scores.n_bins != candidate.scores.n_bins:
        raise InputError(
            "baseline and candidate must be fitted and scored on the same bins "
            f"({baseline.n_fit}/{baseline.scores.n_bins} vs "
            f"{candidate.n_fit}/{candidate.scores.n_bins})"
        )
    delta_rmse = baseline.scores.rmse_mm - candidate.scores.rmse_mm
    two_se = 2.0 * baseline.rmse_se_mm
    delta_criterion = candidate.criterion(criterion) - baseline.criterion(criterion)
    return Improvement(
        delta_rmse_mm=float(delta_rmse),
        two_se_mm=float(two_se),
        delta_criterion=float(delta_criterion),
        criterion=criterion,
        significant=bool(delta_rmse > two_se and delta_criterion < 0),
    )


def _stack(signatures: Mapping[str, np.ndarray], names: Sequence[str]) -> np.ndarray:
    missing = [n for n in names if n not in signatures]
    if missing:
        raise InputError(f"no signature for {missing}; have {sorted(signatures)}")
    return np.stack([np.asarray(signatures[n], dtype=float) for n in names], axis=-1)


@dataclass(frozen=True)
class Candidate:
    """One effect tried on top of a baseline model.

    Attributes
    ----------
    effect : str
        The added effect.
    result : HeldOutResult
        The refitted model (baseline effects + this one).
    verdict : Improvement
        The improvement rule against the baseline.
    """

    effect: str
    result: HeldOutResult
    verdict: Improvement

    @property
    def rmse_mm(self) -> float:
        """Held-out RMSE with the effect added [mm]."""
        return self.result.scores.rmse_mm


def rank_candidates(
    signatures: Mapping[str, np.ndarray],
    measured_mm,
    baseline: Sequence[str],
    candidates: Sequence[str] | None = None,
    criterion: str = "bic",
    noise_floor_mm: float = float("nan"),
    block_length_bins: int = DEFAULT_BLOCK_LENGTH_BINS,
    n_bootstrap: int = DEFAULT_N_BOOTSTRAP,
    seed: int = 0,
    searched: Mapping[str, int] | None = None,
) -> tuple[HeldOutResult, list[Candidate]]:
    """Add every candidate effect to the baseline in turn, refit and rank them.

    Parameters
    ----------
    signatures : mapping of str to array, shape (intervals, bins)
        Loss signature of every effect [mm].
    measured_mm : array_like, shape (intervals, bins)
        Measured loss [mm].
    baseline : sequence of str
        Effects of the current model.
    candidates : sequence of str, optional
        Effects to try; by default every signature not in the baseline.
    criterion : str
        ``"bic"`` or ``"aic"`` for the improvement rule.
    noise_floor_mm, block_length_bins, n_bootstrap, seed
        As :func:`held_out_evaluation`.
    searched : mapping of str to int, optional
        Searched parameters of an effect (see the module docstring), by effect name.

    Returns
    -------
    baseline_result : HeldOutResult
    candidates : list of Candidate
        Significant candidates first, then by decreasing held-out RMSE reduction.
    """
    baseline = tuple(baseline)
    if not baseline:
        raise InputError("the baseline model needs at least one effect")
    tried = [n for n in signatures if n not in baseline] if candidates is None else candidates
    options = dict(
        noise_floor_mm=noise_floor_mm,
        block_length_bins=block_length_bins,
        n_bootstrap=n_bootstrap,
        seed=seed,
    )
    searched = dict(searched or {})

    def evaluate(effects):
        extra = sum(searched.get(n, 0) for n in effects)
        return held_out_evaluation(
            _stack(signatures, effects), measured_mm, effects, searched_parameters=extra, **options
        )

    base = evaluate(baseline)
    ranked = []
    for name in tried:
        if name in baseline:
            raise InputError(f"candidate {name!r} is already in the baseline")
        effects = (*baseline, name)
        result = evaluate(effects)
        ranked.append(Candidate(name, result, improvement(base, result, criterion)))
    ranked.sort(key=lambda c: (not c.verdict.significant, -c.verdict.delta_rmse_mm))
    return base, ranked


@dataclass(frozen=True)
class LadderRung:
    """One step of the error ladder.

    Attributes
    ----------
    effects : tuple of str
        Effects of the model at this step.
    added : str or None
        Effect added at this step (None for the baseline).
    result : HeldOutResult
    verdict : Improvement or None
        The improvement rule against the previous step (None for the baseline).
    """

    effects: tuple[str, ...]
    added: str | None
    result: HeldOutResult
    verdict: Improvement | None


def error_ladder(
    signatures: Mapping[str, np.ndarray],
    measured_mm,
    baseline: Sequence[str],
    additions: Sequence[str],
    criterion: str = "bic",
    noise_floor_mm: float = float("nan"),
    block_length_bins: int = DEFAULT_BLOCK_LENGTH_BINS,
    n_bootstrap: int = DEFAULT_N_BOOTSTRAP,
    seed: int = 0,
    searched: Mapping[str, int] | None = None,
) -> list[LadderRung]:
    """Held-out error of the baseline and after adding each effect in turn.

    Parameters as :func:`rank_candidates`; ``additions`` are added one after another.

    Returns
    -------
    list of LadderRung
        Baseline first, then one rung per added effect.
    """
    options = dict(
        noise_floor_mm=noise_floor_mm,
        block_length_bins=block_length_bins,
        n_bootstrap=n_bootstrap,
        seed=seed,
    )
    effects = tuple(baseline)
    if not effects:
        raise InputError("the baseline model needs at least one effect")
    searched = dict(searched or {})

    def evaluate(effects):
        extra = sum(searched.get(n, 0) for n in effects)
        return held_out_evaluation(
            _stack(signatures, effects), measured_mm, effects, searched_parameters=extra, **options
        )

    result = evaluate(effects)
    rungs = [LadderRung(effects, None, result, None)]
    for name in additions:
        if name in effects:
            raise InputError(f"effect {name!r} is already in the model")
        effects = (*effects, name)
        previous = result
        result = evaluate(effects)
        rungs.append(LadderRung(effects, name, result, improvement(previous, result, criterion)))
    return rungs
