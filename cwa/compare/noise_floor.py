"""The noise floor of a comparison: the measurement error of the measured yearly loss.

The noise floor (REFERENCE.md §5) is the RMS of the measurement error of the compared
quantity, the measured yearly loss of average thickness ΔL_k(x) = t_k(x) − t_{k+1}(x)
on the aligned grid (:class:`cwa.analysis.alignment.AlignedSeries`). Its variance is
the sum of three parts, for the campaigns k and k+1 of a pair:

1. **White bin error** s² per campaign (rounding to the resolution q, q²/12, plus the
   coach's own noise). Resampling a campaign onto the grid by overlap mixes two bins
   with weights (1 − f, f), f the fractional offset of the campaign's bins from the
   grid, which scales the variance by a(f) = (1 − f)² + f². The pair contributes
   s²·(a_k + a_{k+1}). s² is estimated from the data: the second difference along the
   grid of the difference of two campaigns cancels every spatially coherent part of
   the loss (anything that varies slowly over three bins), so its variance is s² times
   the known gain g(f) of the filter [1, −2, 1] ∗ [1 − f, f], summed over both
   campaigns. It is taken twice: on the campaigns as resampled, and on their
   band-limited values at the grid's bins (part 2; g = 6), which carry the white error
   unchanged (a shift of all-pass gain) but not the error of resampling a campaign off
   the grid's phase, although they ring beside pits narrower than a bin. The variance is
   sigma-clipped at 4σ (scipy.stats.sigmaclip) so that the few growing local
   irregularities, which are real wear, do not count as noise; a median absolute
   deviation would not do, since the differences of rounded values sit on a 0.1 mm
   lattice. Whatever else reaches the second difference (resampling error, ringing,
   true bin-scale wear) only adds to the estimate, so s² is the smallest estimate over
   all pairs of campaigns, either way (one coach, one rounding), and never below
   q²/12. Heavy wear has bin-scale structure of its own (narrow worn spots), which the
   spatial second difference cannot tell from noise. With three or more campaigns the
   estimate also uses the second difference in time of three consecutive campaigns,
   α·t_{k−1} − t_k + β·t_{k+1} (α, β the linear-interpolation weights of their dates,
   α + β = 1), taken along the grid as before: it cancels, bin by bin, any wear that
   grows steadily with time however sharp it is along the line, and carries
   s²·(α²g_{k−1} + g_k + β²g_{k+1}) of white error. The synthetic coach
   (:mod:`cwa.synth`) has s ≈ 0.033 mm; the estimate is 0.035–0.048 mm on the trial
   surveys of lines run both ways and on moderately worn one-way lines, 0.030–0.063 mm
   on the heavily worn one-way trial surveys (:mod:`cwa.trials`): what remains is wear
   that does not grow steadily.
2. **Resampling error**: the overlap average of a campaign is a linear interpolation
   of its bins. Its error E, bin by bin, is estimated as the overlap average less the
   band-limited (Fourier) interpolation of the campaign's own bins at the grid's bins
   (:mod:`cwa.compare.resampling_error`); the pair's is E_k − E_{k+1}. For a smooth
   profile E is the curvature term f(1 − f)/2·δ²t; near the bins' Nyquist wavenumber,
   where the narrow worn spots and arc pits of heavy wear put their variance, it is up
   to twice that. For a profile whose shape persists the pair's error cancels when
   both campaigns sit at the same phase; a worn spot that deepens between them adds
   its own. Its mean square is kept bin by bin, less (on the mean) the white error
   the estimate carries through the same operator, counted at the rounding's q²/12:
   s² is an upper bound that heavy wear inflates, and taking it off would cancel the
   estimate where it matters most (the rest of the synthetic coach's noise adds
   ≲ 1 % to a pair's floor).
3. **Alignment error**: a residual error δ of an estimated offset reads a campaign δ
   along the wire. Resampling by overlap interpolates linearly between bins, so the
   error is (δ/dx)·(t[i ± 1] − t[i]), the one-sided step of the campaign's own profile
   on the side δ points to. With an uncertainty σ_δ per campaign of unknown sign
   (:data:`SHIFT_UNCERTAINTY_BINS`, the alignment's error where the pattern stays on
   the wire; 0 for the reference campaign, whose offset is 0 by definition) each
   campaign of the pair contributes (σ_δ/dx)² times the mean of its two squared
   one-sided steps, less their white part. A central gradient would halve the error at
   a sharp step, and heavy wear is full of them: on the survey of a null trial (:mod:`cwa.trials`,
   seed 601), told its true offset errors (0.08–0.19 m), the one-sided steps give
   0.6–0.8 of the error those offsets cause (correlation 0.7–0.9), the central
   gradient 0.5–0.6 (0.8). The remainder is second order: a misplaced campaign's own
   steps are already smeared by δ/dx.

Parts 2 and 3 are kept per bin (:class:`PairNoise`), since they are largest at steep
features such as local irregularities, and they are shared by neighbouring bins; the
pair's noise floor is the RMS over its bins.

**Block means.** A comparison may be scored on the mean loss of blocks of bins
(``cwa compare --score-block-m``). The floor of a block mean
(:meth:`PairNoise.block_mean_mm`) takes the same parts with their signs: the white
part averages down, part 2 is the block mean of the signed estimate, part 3 that of the
signed one-sided steps (their block sum is the block's end-to-end step). Within 20 %
of the actual error of block means on the example surveys (0.90–1.00 at 1–4 m) and on
the arcing trial (0.93 at 1.5 m on its seed, 0.74–1.03 on six seeds: its few arc pits
are few draws), docs/noise-floor.md.

On the bundled synthetic surveys (:func:`cwa.example_data.make_example_survey`) the
RMS of (measured − true) yearly loss is 0.90–1.08 times this floor on every pair of 36
surveys tried (six seeds × six sets of campaign offsets; a subset is in
tests/test_compare_scores.py); rounding alone would give 0.1/√6 ≈ 0.041 mm for two
unresampled campaigns.

**Where it holds and where not** (measured on synthetic surveys, whose actual error is
known; the figures, and every lead measured and left out, are in docs/noise-floor.md):

* With the campaigns at their true offsets (parts 1 and 2 alone), within 20 % of the
  whole survey's error on 20 of the 21 hidden-effect and null trial surveys of
  :mod:`cwa.trials` (0.83–1.06; 0.74 with a second pantograph).
* With estimated offsets, within 20 % on the example surveys, on every trial survey
  whose worn pattern stays in place: the lines run both ways (0.83–0.98 on seven
  surveys at up to 0.7 mm a year, benchmarks/bench_hidden_effects.py) and the
  one-way arcing, joule and running-direction surveys (1.03, 0.98, 0.90), and on
  one-way lines up to ≈ 0.4 mm a year (0.99 at 0.27 and 1.08 at 0.37 mm a year).
* Under heavy one-way wear the worn pattern moves downstream from year to year (a worn
  spot raises the force just after it) and the correlation alignment follows the
  pattern, not the wire; nothing in the thickness alone tells that movement from a
  campaign offset, so the floor under-states: 1.34–1.71× on five null trials at
  0.73 mm a year, 1.3 at 0.5 mm a year. With the offsets the noise-free loss alone
  causes (:func:`cwa.analysis.alignment.loss_induced_shift_m`, passed as
  ``relative_shift_m``) it matches again (0.90–1.18× on all fourteen one-way trial
  surveys), so the formula is right and what a real survey lacks is the noise-free
  loss. The comparison reports a second floor with the base model's forecast of the
  movement (:func:`cwa.compare.alignment_check.forecast_alignment_check`) and notes the
  pairs it raises by more than 20 % (:func:`cwa.compare.alignment_check.checked_floor_notes`).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import uniform_filter1d
from scipy.stats import sigmaclip

from cwa.analysis.alignment import AlignedSeries
from cwa.compare.resampling_error import resampling_error_mm, white_gain
from cwa.compare.scores import block_means, yearly_loss_mm
from cwa.errors import InputError

SURVEY_RESOLUTION_MM = 0.1
#: Default residual uncertainty of an estimated campaign offset, as a share of the bin
#: length [assumed]: 0.025 m for 0.5 m bins, 1.5 times the RMS error (≈ 0.016 m, at
#: most 0.039 m) of the correlation alignment on the synthetic example surveys, and
#: above its errors (≤ 0.033 m) on the trial surveys whose worn pattern stays in place.
#: Where the pattern moves along the wire the alignment errs by more; part 3 does not
#: pretend to know by how much (module docstring).
SHIFT_UNCERTAINTY_BINS = 0.05
#: Sigma-clipping bound of the second-difference variance [σ].
CLIP_SIGMA = 4.0
_SECOND_DIFFERENCE = np.array([1.0, -2.0, 1.0])
#: White-variance gain of the second difference [1, −2, 1] [-].
_WHITE_GAIN = float(np.sum(_SECOND_DIFFERENCE**2))


@dataclass(frozen=True)
class PairNoise:
    """Measurement error of the yearly loss of one campaign pair, per bin.

    Attributes
    ----------
    years : (int, int)
        The campaigns (k, k+1).
    white_mm : float
        Estimated white bin error s of one campaign [mm].
    variance_gains : (float, float)
        a(f) of both campaigns: how resampling scales the white variance [-].
    coherent_mm : ndarray, shape (n_bins,)
        Resampling and alignment error of every bin [mm]; they follow the profile's
        shape, so neighbouring bins share them (NaN where the loss is not measured).
    resampling_mm, alignment_mm : float
        RMS over the bins of the two coherent parts [mm].
    n_bins : int
        Bins with a measured loss.
    resampling_signed_mm : ndarray, shape (n_bins,) or None
        The resampling error of every bin with its sign [mm] (NaN where unknown), for
        means over blocks of bins, where it averages down as the error does.
    alignment_steps : tuple of (float, ndarray, ndarray, float)
        For every campaign of the pair off the reference: its offset uncertainty over
        the bin length [-], its one-sided steps t[i + 1] − t[i] and t[i − 1] − t[i]
        [mm], and the white variance of one step [mm²].
    unseen_mm : ndarray, shape (n_bins,) or None
        The signed error of the further misalignment (``relative_shift_m``) [mm].
    """

    years: tuple[int, int]
    white_mm: float
    variance_gains: tuple[float, float]
    coherent_mm: np.ndarray
    resampling_mm: float
    alignment_mm: float
    n_bins: int
    resampling_signed_mm: np.ndarray | None = None
    alignment_steps: tuple = ()
    unseen_mm: np.ndarray | None = None

    @property
    def total_mm(self) -> float:
        """RMS measurement error of one bin's loss over the pair's bins [mm]."""
        white_var = self.white_mm**2 * sum(self.variance_gains)
        return float(np.sqrt(white_var + np.nanmean(self.coherent_mm**2)))

    def window_mean_mm(self, n_bins: int) -> np.ndarray:
        """Error [mm] of the mean loss over ``n_bins`` neighbouring bins, per centre bin.

        The white errors of the campaigns average down; resampling mixes each white
        value into two neighbouring bins with weights summing to one, so a sum over m
        measured bins carries s²·(2(m − 1) + a_k + a_{k+1}). The coherent part is
        shared by the window's bins and is taken as its window mean, without averaging
        down. Near gaps m counts only the measured bins of the window.
        """
        n = int(n_bins)
        if n < 1:
            raise InputError(f"n_bins must be >= 1, got {n_bins}")
        measured = np.isfinite(self.coherent_mm)
        m = np.maximum(uniform_filter1d(measured.astype(float), n, mode="constant") * n, 1.0)
        white_var = self.white_mm**2 * (2 * (m - 1) + sum(self.variance_gains)) / m**2
        coherent = np.where(measured, self.coherent_mm, 0.0)
        window_coherent = uniform_filter1d(coherent, n, mode="constant") * n / m
        return np.sqrt(white_var + window_coherent**2)

    def block_mean_mm(self, n_bins: int) -> np.ndarray:
        """Error [mm] of the mean loss of each block of ``n_bins`` bins.

        The blocks are those of :func:`cwa.compare.scores.block_means`. Unlike
        :meth:`window_mean_mm` the coherent parts keep their sign, so they average down
        over a block as the error itself does: resampling takes from one bin what it
        gives its neighbours, and an offset's error over a block is the
        offset times the block's end-to-end step, not the sum of its steps' sizes.
        The white part is that of :meth:`window_mean_mm`; each step's white variance
        is taken off its block mean once (a block's steps telescope). With one bin a
        block this is the pair's own error, bin by bin, exactly.
        """
        n = int(n_bins)
        if n < 1:
            raise InputError(f"n_bins must be >= 1, got {n_bins}")
        if self.resampling_signed_mm is None:
            raise InputError("this noise model keeps no signed parts for block means")
        measured = np.isfinite(self.coherent_mm)
        m = block_means(measured.astype(float), n) * n
        m = np.where(m > 0, m, np.nan)

        def mean(values):
            return block_means(np.where(measured, np.nan_to_num(values), np.nan), n)

        white_var = self.white_mm**2 * (2 * (m - 1) + sum(self.variance_gains)) / m**2
        variance = white_var + mean(self.resampling_signed_mm) ** 2
        for ratio, plus, minus, step_white in self.alignment_steps:
            # a side without a step (past an end, beside a gap) is left out, as the
            # bins' floor leaves it out of its mean of the two sides
            sides = np.stack([block_means(np.where(measured, s, np.nan), n) for s in (plus, minus)])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # no step in either side
                steps = np.nan_to_num(np.nanmean(sides**2, axis=0))
            variance = variance + np.maximum(0.0, steps - step_white / m**2) * ratio**2
        if self.unseen_mm is not None:
            variance = variance + mean(self.unseen_mm) ** 2
        return np.sqrt(variance)


@dataclass(frozen=True)
class NoiseFloor:
    """Noise floor of the measured yearly average-thickness loss, per pair and in total.

    Attributes
    ----------
    total_mm : float
        RMS over all pairs, weighted by their measured bins [mm].
    pairs : tuple of PairNoise
        One per consecutive campaign pair, in order.
    """

    total_mm: float
    pairs: tuple[PairNoise, ...]

    @property
    def year_pairs(self) -> tuple[tuple[int, int], ...]:
        """The campaign pairs (k, k+1)."""
        return tuple(p.years for p in self.pairs)

    @property
    def pair_mm(self) -> np.ndarray:
        """Noise floor of every pair [mm]."""
        return np.array([p.total_mm for p in self.pairs])

    def block_pair_mm(self, n_bins: int) -> np.ndarray:
        """Noise floor of every pair's mean loss over blocks of ``n_bins`` bins [mm]."""
        return np.array([np.sqrt(np.nanmean(p.block_mean_mm(n_bins) ** 2)) for p in self.pairs])

    def block_total_mm(self, n_bins: int) -> float:
        """RMS of :meth:`block_pair_mm` over all pairs, weighted by their blocks [mm]."""
        blocks = [p.block_mean_mm(n_bins) for p in self.pairs]
        counts = np.array([np.isfinite(b).sum() for b in blocks])
        variances = np.array([np.nanmean(b**2) for b in blocks])
        return float(np.sqrt(np.sum(variances * counts) / counts.sum()))

    @property
    def white_mm(self) -> np.ndarray:
        """Estimated white bin error of one campaign, per pair [mm]."""
        return np.array([p.white_mm for p in self.pairs])


def _grid_phase(series: AlignedSeries, year: int) -> float:
    """Fractional offset f in [0, 1) of a campaign's aligned bins from the grid."""
    if year not in series.reported:
        raise InputError(
            f"the aligned series keeps no reported positions of campaign {year}; "
            "align it with cwa.analysis.alignment.align_series"
        )
    positions = series.reported[year][0]
    r = (positions - series.position_m[0]) / series.sampling_interval_m
    return float(np.median(r - np.round(r)) % 1.0)


def _variance_gain(f: float) -> float:
    """Variance gain (1 − f)² + f² of white bin error resampled at phase f [-]."""
    return (1.0 - f) ** 2 + f**2


def _second_difference_gain(f: float) -> float:
    """White-variance gain of the second difference of a campaign resampled at phase f."""
    return float(np.sum(np.convolve(_SECOND_DIFFERENCE, [1.0 - f, f]) ** 2))


def _step_gain(f: float) -> float:
    """White-variance gain of a step t[i + 1] − t[i] of a profile resampled at phase f."""
    return float(np.sum(np.convolve([1.0, -1.0], [1.0 - f, f]) ** 2))


def _one_sided_step(values: np.ndarray, side: int) -> np.ndarray:
    """t[i + side] − t[i] along the grid [mm] (NaN past the ends and at gaps)."""
    out = np.full(values.shape, np.nan)
    if side > 0:
        out[:-1] = values[1:] - values[:-1]
    else:
        out[1:] = values[:-1] - values[1:]
    return out


def _shift_error(values: np.ndarray, shift_m: float, dx: float) -> np.ndarray:
    """Error [mm] of a bin-resampled profile read ``shift_m`` [m] along the grid.

    The step on the side of the shift; at the ends and beside gaps, the other side's.
    """
    if shift_m == 0.0:
        return np.zeros(values.shape)
    side = 1 if shift_m > 0 else -1
    step = _one_sided_step(values, side)
    step = np.where(np.isfinite(step), step, -_one_sided_step(values, -side))
    return step * abs(shift_m) / dx


def _second_difference(values: np.ndarray) -> np.ndarray:
    """Second difference centred on every bin (NaN at the ends and next to gaps)."""
    out = np.full(values.shape, np.nan)
    out[1:-1] = np.convolve(values, _SECOND_DIFFERENCE, mode="valid")
    return out


def _clipped_variance(values: np.ndarray) -> float:
    values = values[np.isfinite(values)]
    if values.size < 3:
        return float("nan")
    return float(np.var(sigmaclip(values, CLIP_SIGMA, CLIP_SIGMA).clipped))


def _temporal_estimates(series: AlignedSeries, profiles: np.ndarray, gains) -> list[float]:
    """White-variance estimates [mm²] from the second difference in time and along the grid.

    One per three consecutive campaigns (module docstring, part 1), on ``profiles``
    (n_years, n_bins), whose second differences carry ``gains`` (by year) times the
    white variance; none with fewer than three campaigns or with campaigns on the same
    date.
    """
    epochs = np.asarray(series.epoch_years, dtype=float)
    years = [int(y) for y in series.years]
    out = []
    for k in range(1, len(years) - 1):
        span = epochs[k + 1] - epochs[k - 1]
        if not (np.isfinite(span) and span > 0):
            continue
        alpha = float((epochs[k + 1] - epochs[k]) / span)
        beta = 1.0 - alpha
        steady = _second_difference(alpha * profiles[k - 1] - profiles[k] + beta * profiles[k + 1])
        g = alpha**2 * gains[years[k - 1]] + gains[years[k]] + beta**2 * gains[years[k + 1]]
        out.append(_clipped_variance(steady) / g)
    return out


def offsets_since_reference(
    step_m: Mapping[int, float], years, reference_year: int
) -> dict[int, float]:
    """Each campaign's offset off the wire from its steps against the one before [m].

    Parameters
    ----------
    step_m : mapping of int to float
        Offset of each campaign against the one before [m], by the later campaign's
        year (a year missing counts 0).
    years : sequence of int
        The campaigns, in time order.
    reference_year : int
        The campaign on the wire by definition: its offset is 0 and the others' are
        their steps summed from it (earlier campaigns with the sign turned).
    """
    years = [int(y) for y in years]
    chained = np.cumsum([0.0] + [float(step_m.get(y, 0.0)) for y in years[1:]])
    origin = chained[years.index(int(reference_year))]
    return {y: float(g - origin) for y, g in zip(years, chained, strict=True)}


def yearly_loss_noise_floor(
    series: AlignedSeries,
    resolution_mm: float = SURVEY_RESOLUTION_MM,
    shift_uncertainty_m: float | Mapping[int, float] | None = None,
    relative_shift_m: Mapping[int, float] | None = None,
) -> NoiseFloor:
    """Noise floor of the yearly average-thickness loss of an aligned survey.

    See the module docstring for the formula and its parts; the coherent parts are
    kept per bin (from the local second difference and gradient of the profile), so
    that steep features such as local irregularities get the larger error they have.

    Parameters
    ----------
    series : AlignedSeries
        Campaigns on one grid (:func:`cwa.analysis.alignment.align_series`), with the
        campaigns' own aligned positions in ``reported``.
    resolution_mm : float
        Resolution the survey values are rounded to [mm] (0.1 mm, REFERENCE.md §1).
    shift_uncertainty_m : float or mapping of int to float, optional
        Residual uncertainty of each campaign offset [m]: one value for every campaign,
        or values by year (e.g. for offsets the user gave, ``given_years`` of the
        series); a campaign without one gets the default, a twentieth of the bin length.
    relative_shift_m : mapping of int to float, optional
        A further misalignment of each campaign against the one before [m], by the
        later campaign's year (e.g. :func:`cwa.compare.alignment_check.forecast_alignment_check`);
        each campaign is then off the wire by their sum since the reference
        (:func:`offsets_since_reference`), and the one-sided step error of that offset
        adds to the alignment part of its pairs.

    Returns
    -------
    NoiseFloor

    Raises
    ------
    InputError
        Fewer than two campaigns, a non-positive resolution, a negative uncertainty, or
        a pair with fewer than five bins measured in both campaigns.
    """
    if series.years.size < 2:
        raise InputError(f"a yearly loss needs at least two campaigns, got {series.years.size}")
    if not (np.isfinite(resolution_mm) and resolution_mm > 0):
        raise InputError(f"resolution_mm must be > 0 mm, got {resolution_mm}")
    dx = series.sampling_interval_m
    years = [int(y) for y in series.years]
    default_shift = SHIFT_UNCERTAINTY_BINS * dx
    if isinstance(shift_uncertainty_m, Mapping):
        sigma_shift = {y: float(shift_uncertainty_m.get(y, default_shift)) for y in years}
    else:
        value = default_shift if shift_uncertainty_m is None else float(shift_uncertainty_m)
        sigma_shift = dict.fromkeys(years, value)
    for y, sigma in sigma_shift.items():
        if not (np.isfinite(sigma) and sigma >= 0):
            raise InputError(f"shift_uncertainty_m of {y} must be >= 0 m, got {sigma}")
    rounding_var = resolution_mm**2 / 12.0
    thickness = series.avg_thickness_mm
    phases = {y: _grid_phase(series, y) for y in years}
    gains = {y: _variance_gain(f) for y, f in phases.items()}
    step_gains = {y: _step_gain(f) for y, f in phases.items()}
    resampling = {y: resampling_error_mm(series, y) for y in years}
    # misalignments the shift estimate cannot see (the worn pattern moving along the
    # wire): campaign y off the wire by G_y = Σ δ since the reference, δ each campaign's
    # offset against the one before
    cumulative = offsets_since_reference(relative_shift_m or {}, years, series.reference_year)
    # One white error for the whole survey (one coach, one rounding). Whatever else
    # reaches a second difference only adds to its estimate, so the smallest estimate
    # is the least contaminated. They are taken on the campaigns as resampled and on
    # their band-limited values at the grid's bins, which carry the white error
    # unchanged (an all-pass shift) but not the error of resampling a campaign off the
    # grid's phase, although they ring beside pits narrower than a bin.
    bands = np.stack([thickness[k] - resampling[y][0] for k, y in enumerate(years)])
    unit = dict.fromkeys(years, _WHITE_GAIN)
    second = {y: _second_difference_gain(f) for y, f in phases.items()}
    estimates = []
    for profiles, g in ((thickness, second), (bands, unit)):
        estimates += [
            _clipped_variance(_second_difference(profiles[i] - profiles[j]))
            / (g[years[i]] + g[years[j]])
            for i in range(len(years))
            for j in range(i + 1, len(years))
        ]
        estimates += _temporal_estimates(series, profiles, g)
    s2 = max(rounding_var, float(np.nanmin(estimates)) if np.isfinite(estimates).any() else 0.0)
    losses = yearly_loss_mm(series)
    pairs = []
    for k in range(len(years) - 1):
        y0, y1 = years[k], years[k + 1]
        measured = np.isfinite(losses[k])
        n = int(measured.sum())
        if n < 5:
            raise InputError(
                f"campaigns {y0} and {y1} share only {n} measured bins; need at least 5"
            )
        a0 = gains[y0]
        a1 = gains[y1]
        profile = thickness[k]
        (e0, f0), (e1, f1) = resampling[y0], resampling[y1]
        estimate = e0 - e1
        known = np.isfinite(estimate) & measured
        squared = np.where(known, estimate**2, 0.0)
        # the estimate carries the campaigns' white error through the same operator, and
        # that error is part 1's. Only the rounding's share of it is taken off, the part
        # surely there: s² is an upper bound that heavy wear inflates (part 1), which would
        # cancel the estimate where it matters most. The mean is taken off, not each bin's
        # (clipped at zero where the estimate is small, that would bias it up).
        white_part = (white_gain(f0) + white_gain(f1)) * rounding_var
        mean_square = float(squared[known].mean()) if known.any() else 0.0
        keep = max(0.0, 1.0 - white_part / mean_square) if mean_square > 0 else 0.0
        resampling_var = squared * keep
        resampling_signed = np.where(known, estimate * np.sqrt(keep), np.nan)
        # A residual offset δ moves a bin-resampled campaign by linear interpolation
        # between neighbouring bins: its error is (δ/dx)·(t[i±1] − t[i]), the side set
        # by the sign of δ. For an unknown sign the mean square is the mean of the two
        # one-sided squared steps (a central gradient halves a sharp step, which heavy
        # wear is full of), less their white part, which is noise already counted.
        alignment_var = np.zeros_like(profile)
        steps_kept = []
        for year, own in ((y0, thickness[k]), (y1, thickness[k + 1])):
            if year == series.reference_year:
                continue
            plus, minus = _one_sided_step(own, +1), _one_sided_step(own, -1)
            steps_kept.append((sigma_shift[year] / dx, plus, minus, s2 * step_gains[year]))
            squared = np.stack([plus, minus]) ** 2
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # no step beside a lone bin
                steps = np.nan_to_num(np.nanmean(squared, axis=0))
            white = s2 * step_gains[year]
            alignment_var = (
                alignment_var + np.maximum(0.0, steps - white) * (sigma_shift[year] / dx) ** 2
            )
        if relative_shift_m:
            # each campaign's error is the one-sided step of its own profile at its
            # offset G, so the pair's is (G_k·step_k − G_k+1·step_k+1)/dx, bin by bin
            unseen = _shift_error(thickness[k], cumulative[y0], dx) - _shift_error(
                thickness[k + 1], cumulative[y1], dx
            )
            alignment_var = alignment_var + np.nan_to_num(unseen) ** 2
        else:
            unseen = None
        coherent = np.where(measured, np.sqrt(resampling_var + alignment_var), np.nan)
        pairs.append(
            PairNoise(
                years=(y0, y1),
                white_mm=float(np.sqrt(s2)),
                variance_gains=(a0, a1),
                coherent_mm=coherent,
                resampling_mm=float(np.sqrt(np.mean(resampling_var[measured]))),
                alignment_mm=float(np.sqrt(np.mean(alignment_var[measured]))),
                n_bins=n,
                resampling_signed_mm=resampling_signed,
                alignment_steps=tuple(steps_kept),
                unseen_mm=unseen,
            )
        )
    counts = np.array([p.n_bins for p in pairs])
    variances = np.array([p.total_mm**2 for p in pairs])
    return NoiseFloor(
        total_mm=float(np.sqrt(np.sum(variances * counts) / counts.sum())),
        pairs=tuple(pairs),
    )
