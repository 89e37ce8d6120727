"""Does the residual repeat span after span? The residual folded on the catenary's period.

Every dynamic effect of the catalogue but ``concentrated_mass`` changes the force the
same way in every span, so the loss it leaves, and the residual of a model without it,
repeats with the span. A spectrum answers this only in part: a pattern repeated every
60 m puts its power into the span's harmonics (span/2, span/3, …, span/9 near the
dropper spacing, …), and an AR estimate smooths the low ones, so its peaks seldom sit
within a tolerance of the span itself. Folding answers it directly: each bin's phase in
the period, (x − first support) mod period, puts it into one of k phase classes; the
mean residual per class over all periods is the periodic component, and its share of
the residual's variance (η² = SS_between / SS_total) is what the period explains.

Noise alone explains (k − 1)/(n − 1) of the variance on average (n bins), so the share
is read against that chance level, with the one-way ANOVA F-test
(``scipy.stats.f_oneway``) for its p-value. The bins of one phase class lie a period
apart, far beyond the residual's correlation length, which is what the test assumes;
neighbouring classes share the residual's smoothness, which makes the p-value somewhat
optimistic, so the rule for "repeats" leans on ω², the share beyond what chance gives
(:attr:`Periodicity.omega2`), as well. A fold on two spans tells an
alternating pattern (registration arms pulling alternately, seed §1: irregularities two
spans apart) from a plain span pattern: its extra share over the span fold is tested as
a nested F-test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import f as f_distribution
from scipy.stats import f_oneway

from cwa.errors import InputError

#: Fewest bins per phase class for a fold [-]: a class needs two periods to have a mean
#: that is not a single bin.
MIN_PER_CLASS = 2
#: Share of the phases that must have :data:`MIN_PER_CLASS` bins for a fold [-].
MIN_PHASE_SHARE = 0.8
#: A fold "repeats" when its p-value is below this [-] and its ω² (the periodic share
#: of the variance beyond what noise gives, below) is at least :data:`MIN_OMEGA2`: the
#: p-value alone would call a share a hair above chance periodic on a long survey, and
#: is optimistic (module docstring). On the hidden-effect trials' surveys
#: (:mod:`cwa.trials`) the base model's residual has ω² 0.78–0.94 where the hidden
#: effect is alike in every span (joule, running_direction, steady_arm_mass, presag,
#: second_pantograph, speed_spread), 0.16 with arcing at the line's irregularity.
REPEAT_P_VALUE = 1e-3
MIN_OMEGA2 = 0.3


@dataclass(frozen=True)
class Periodicity:
    """The residual folded on one period.

    Attributes
    ----------
    period_m : float
        Period folded on [m].
    explained_share : float
        Share of the residual's variance that the mean per phase explains (η²) [-].
    chance_share : float
        Share that noise alone explains on average, (k − 1)/(n − 1) for the k phase
        classes and n bins used [-].
    p_value : float
        One-way ANOVA F-test of the phase means [-].
    periodic_rms_mm : float
        RMS of the periodic component (the phase means about the overall mean, bin by
        bin) [mm]: to be read against the noise floor, since a misplaced campaign
        leaves a periodic error too (it follows the worn profile's slopes, which repeat
        with the span).
    n_periods : float
        Periods the residual covers [-].
    n_bins : int
        Bins in the fold (measured, in a phase class with enough bins).
    phase_m : ndarray, shape (k,)
        Centre of each phase class from the origin support [m].
    profile_mm : ndarray, shape (k,)
        Mean residual of each phase class [mm] (NaN for a class with too few bins).
    """

    period_m: float
    explained_share: float
    chance_share: float
    p_value: float
    periodic_rms_mm: float
    n_periods: float
    n_bins: int
    phase_m: np.ndarray
    profile_mm: np.ndarray

    @property
    def omega2(self) -> float:
        """Share of the variance that is periodic beyond noise, ω² [-].

        ω² = (η² − (k − 1)/(n − k)·(1 − η²)) / (1 + (1 − η²)/(n − k)), the ANOVA effect
        size that corrects η² for the share noise's phase means carry: about 0 for
        noise whatever the number of periods, where η² is (k − 1)/(n − 1) (a half for a
        survey two periods long).
        """
        k = int(np.isfinite(self.profile_mm).sum())
        n, eta2 = self.n_bins, self.explained_share
        if n <= k or not np.isfinite(eta2):
            return float("nan")
        return (eta2 - (k - 1) / (n - k) * (1 - eta2)) / (1 + (1 - eta2) / (n - k))

    @property
    def repeats(self) -> bool:
        """Whether the residual repeats with the period (the thresholds above)."""
        return bool(self.p_value < REPEAT_P_VALUE and self.omega2 >= MIN_OMEGA2)


def _classes(position_m, origin_m: float, period_m: float, sampling_interval_m: float):
    """Phase class of each bin, its count, and the classes' phase offset [class widths].

    The classes are centred on the bins' own phase (their median fractional part), so
    that bins which sit exactly on a class edge, as a grid in step with the origin
    does, do not split between two classes by rounding.
    """
    n_classes = max(1, int(round(period_m / sampling_interval_m)))
    u = np.mod(position_m - origin_m, period_m) / (period_m / n_classes)
    offset = float(np.median(np.mod(u, 1.0))) if u.size else 0.0
    classes = np.floor(u - offset + 0.5).astype(int) % n_classes
    return classes, n_classes, offset


def residual_periodicity(
    residual_mm,
    position_m,
    period_m: float,
    origin_m: float,
    sampling_interval_m: float,
) -> Periodicity:
    """Fold the residual on ``period_m`` from ``origin_m`` and test the phase means.

    Parameters
    ----------
    residual_mm : array_like, shape (n,)
        Residual per bin [mm]; NaN bins are left out.
    position_m : array_like, shape (n,)
        Bin centres in survey coordinates [m].
    period_m : float
        Period [m] (a span, two spans).
    origin_m : float
        A support's position in survey coordinates [m]: phase 0.
    sampling_interval_m : float
        Bin length [m]; the period is cut into period/bin phase classes.

    Returns
    -------
    Periodicity

    Raises
    ------
    InputError
        A non-positive period or bin, shapes that differ, or fewer than two bins in
        more than a fifth of the phase classes (fewer than about two periods of
        measured residual).
    """
    if not (np.isfinite(period_m) and period_m > 0):
        raise InputError(f"period_m must be > 0 m, got {period_m}")
    if not (np.isfinite(sampling_interval_m) and sampling_interval_m > 0):
        raise InputError(f"sampling_interval_m must be > 0 m, got {sampling_interval_m}")
    residual = np.asarray(residual_mm, dtype=float)
    position = np.asarray(position_m, dtype=float)
    if residual.shape != position.shape or residual.ndim != 1:
        raise InputError(
            f"residual {residual.shape} and positions {position.shape} must be one 1-D shape"
        )
    ok = np.isfinite(residual) & np.isfinite(position)
    values, where = residual[ok], position[ok]
    classes, n_classes, offset = _classes(where, origin_m, period_m, sampling_interval_m)
    counts = np.bincount(classes, minlength=n_classes)
    span_covered = float(np.ptp(where) + sampling_interval_m) if where.size else 0.0
    # a survey of about two periods, or one with dropouts, leaves a few phases with a
    # single bin: those are left out, as long as most phases are there twice
    used = counts >= MIN_PER_CLASS
    if used.mean() < MIN_PHASE_SHARE or used.sum() < 2:
        raise InputError(
            f"folding on {period_m:g} m needs at least {MIN_PER_CLASS} periods of measured "
            f"residual in {100 * MIN_PHASE_SHARE:.0f} % of the phases, got "
            f"{span_covered / period_m:.2f} periods ({100 * used.mean():.0f} % of the phases)"
        )
    keep = used[classes]
    values, classes = values[keep], classes[keep]
    groups = [values[classes == c] for c in np.flatnonzero(used)]
    means = np.full(n_classes, np.nan)
    means[used] = np.bincount(classes, weights=values, minlength=n_classes)[used] / counts[used]
    per_bin = means[classes]
    total = float(np.sum((values - values.mean()) ** 2))
    between = float(np.sum((per_bin - values.mean()) ** 2))
    share = between / total if total > 0 else float("nan")
    p_value = float(f_oneway(*groups).pvalue) if total > 0 else float("nan")
    phase = (np.arange(n_classes) + offset) * period_m / n_classes
    return Periodicity(
        period_m=float(period_m),
        explained_share=share,
        chance_share=(int(used.sum()) - 1) / (values.size - 1),
        p_value=p_value,
        periodic_rms_mm=float(np.sqrt(between / values.size)),
        n_periods=span_covered / period_m,
        n_bins=int(values.size),
        phase_m=phase,
        profile_mm=means,
    )


def _extra_p_value(short: Periodicity, long: Periodicity) -> float:
    """Nested F-test: does the fold on ``long`` (a multiple of ``short``) explain more?

    The long fold's classes split each of the short fold's, so the short model is
    nested in the long one: F = ((η²_long − η²_short)/(k_long − k_short)) /
    ((1 − η²_long)/(n − k_long)), k the phase classes used. Where either fold left
    phases out the two rest on slightly different bins, and the test is approximate.
    """
    n = long.n_bins
    k_short = int(np.isfinite(short.profile_mm).sum())
    k_long = int(np.isfinite(long.profile_mm).sum())
    extra = long.explained_share - short.explained_share
    within = 1.0 - long.explained_share
    if k_long <= k_short or not within > 0 or n <= k_long:
        return float("nan")
    statistic = max(extra, 0.0) / (k_long - k_short) / (within / (n - k_long))
    return float(f_distribution.sf(statistic, k_long - k_short, n - k_long))


@dataclass(frozen=True)
class SpanPeriodicity:
    """The residual folded on the span and on two spans.

    Attributes
    ----------
    span : Periodicity
    two_spans : Periodicity or None
        None when the residual covers fewer than four spans.
    alternation_p_value : float
        Nested F-test of the two-span fold's extra share over the span fold's [-] (NaN
        without a two-span fold): small when the pattern alternates from span to span.
    """

    span: Periodicity
    two_spans: Periodicity | None
    alternation_p_value: float


def span_periodicity(
    residual_mm, position_m, span_m: float, support_m: float, sampling_interval_m: float
) -> SpanPeriodicity:
    """The residual folded on ``span_m`` and, where it covers four spans, on two spans.

    ``support_m`` is one support's position in survey coordinates [m] (phase 0); the
    other arguments are those of :func:`residual_periodicity`, whose errors it raises
    for the span fold.
    """
    span = residual_periodicity(residual_mm, position_m, span_m, support_m, sampling_interval_m)
    try:
        two = residual_periodicity(
            residual_mm, position_m, 2.0 * span_m, support_m, sampling_interval_m
        )
    except InputError:
        return SpanPeriodicity(span, None, float("nan"))
    return SpanPeriodicity(span, two, _extra_p_value(span, two))
