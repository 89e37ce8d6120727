"""The comparison of a thickness survey with the model, from simulation to diagnosis.

For every pair of consecutive campaigns k → k+1 (issue 5):

1. the line is simulated with year k's measured average-thickness loss as the wear
   offset (seed eq. 14; gaps interpolated, held constant beyond the survey's ends, a
   negative loss taken as 0), on the campaign's own bins with the pits its bin minima
   show put back inside the bins (:mod:`cwa.compare.wire_profile`; the bin averages
   are kept), at every speed of the traffic, plus the runs of every
   dynamic effect (:mod:`cwa.compare.dynamic`); each run is turned into wear per pass
   on the survey's bins (:func:`cwa.wear.per_pass.wear_per_pass`), with the strips'
   current from the two-strip circuit (a one-strip pantograph takes all of it; each
   of two pantographs collects ``current_a``);
2. the runs become :class:`cwa.compare.effects.IntervalConditions`; wear-term effects
   read their signatures off the base runs, dynamic ones are the change of the model's
   wear-term loss on their own runs (:func:`cwa.compare.dynamic.dynamic_signature_mm`);
3. the seed's binarisation: the force of the nominal-speed run on year k's wire
   against the normalised minimum-thickness loss of year k+1
   (:func:`cwa.compare.binarisation.overlap_scores`), within the survey's extent;
4. the factors are calibrated on every interval but the last and scored on the last
   (:func:`cwa.compare.calibration.error_ladder` for the baseline and each added
   effect), the remaining effects ranked (:func:`cwa.compare.calibration.rank_candidates`),
   and the held-out residual of the final model examined (:mod:`cwa.compare.residuals`).
   With ``score_block_m`` the calibration and scores take the mean loss of blocks of
   bins, against the noise floor of block means; the residual stays bin by bin.

The comparison in words and as ``diagnosis.json`` is :mod:`cwa.compare.summary`.

Passes of an interval are ``passes_per_year`` × the time between the campaigns (their
decimal dates). Candidates that lack an input (passes, current) are not tried and are
listed as such; effects the user chose raise instead.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from cwa.analysis.alignment import AlignedSeries
from cwa.analysis.alignment_notes import alignment_notes, doubtful_years
from cwa.analysis.renewal import current_wire, replaced_note, series_renewals
from cwa.compare.alignment_check import (
    check_alignment,
)
from cwa.compare.binarisation import OverlapScores, interval_overlap_scores
from cwa.compare.calibration import (
    Candidate,
    HeldOutResult,
    InSampleWarning,
    LadderRung,
    error_ladder,
    rank_candidates,
)
from cwa.compare.catalogue import checked_effects, effects_to_try
from cwa.compare.dynamic import (
    dynamic_signature_mm,
)
from cwa.compare.effects import (
    Effect,
    IntervalConditions,
)
from cwa.compare.locations import (
    model_position_m,
    survey_location_classes,
)
from cwa.compare.noise_floor import SHIFT_UNCERTAINTY_BINS, NoiseFloor, yearly_loss_noise_floor
from cwa.compare.periodicity import SpanPeriodicity
from cwa.compare.residuals import (
    ClassStatistics,
    Correlation,
    ResidualSegment,
    ResidualSpectrum,
    examine_residual,
)
from cwa.compare.scores import block_means, loss_coverage_notes, yearly_loss_mm
from cwa.compare.search import search_effects
from cwa.compare.simulations import (
    CompareCase,
    interval_conditions,
    simulate_wires,
    simulated_bin_means,
    wear_offset,
)
from cwa.compare.wire_profile import WIRE_PROFILES
from cwa.errors import InputError
from cwa.wire import wire_type


@dataclass(frozen=True)
class Comparison:
    """A model-versus-survey comparison with its diagnosis.

    Attributes
    ----------
    position_m : ndarray, shape (bins,)
        Bin centres in survey coordinates [m].
    year_pairs : tuple of (int, int)
    measured_mm : ndarray, shape (intervals, bins)
        Measured yearly average-thickness loss [mm].
    noise : NoiseFloor
    signatures : dict of str to ndarray, shape (intervals, bins)
        Loss signature of every effect tried [mm].
    ladder : list of LadderRung
        Baseline, then one rung per added effect.
    candidates : list of Candidate
        Effects not in the final model, best first.
    not_tried : dict of str to str
        Effects of the catalogue not tried, with the reason.
    residual_mm : ndarray, shape (bins,)
        Measured − predicted loss of the last interval, final model [mm].
    failures : list of ResidualSegment
    by_class : dict of str to ClassStatistics
    spectrum : ResidualSpectrum or None
        None when the residual is too short for a spectrum.
    correlations : dict of str to Correlation
    overlap : list of OverlapScores
        Seed binarisation, one per interval.
    location_class : ndarray of str, shape (bins,)
    simulated : dict of str to ndarray, shape (bins,)
        Simulated quantities of the last interval's base runs (force, contact loss, current).
    effects : dict of str to object
        The effects tried, by name.
    warnings : list of str
    searched : dict of str to dict
        The grid point each searched effect kept (``concentrated_mass``:
        ``position_m`` in survey coordinates and ``mass_kg``; ``steady_arm_mass``:
        ``mass_kg``; ``presag``: ``presag_m``), by effect name.
    alignment_check_m : dict of int to float
        Offset of each later campaign against the one before, both placed by the chain
        of the base model's forecasts [m]
        (:func:`cwa.compare.alignment_check.forecast_alignment_check`); their sum since
        the reference is the campaign's own offset. Empty when campaign offsets were
        given (``series.given_years``): a campaign placed on the wire needs no check.
    misplaced_m : dict of int to float
        The campaigns that check puts more than 0.1 m off the wire, with their offsets
        [m] (:func:`cwa.compare.alignment_check.misplaced_campaigns`).
    noise_with_alignment_check : NoiseFloor or None
        The noise floor with those offsets as further misalignments: an upper estimate
        where the worn pattern moves (the model's forecast may be biased too); ``noise``
        stays the survey's own estimate and is what the scores use.
    periodicity : SpanPeriodicity or None
        The residual folded on the span and two spans
        (:func:`cwa.compare.periodicity.span_periodicity`); None when it covers fewer
        than two spans.
    score_block_bins : int
        Bins a block of the calibration and scores (1: every bin on its own; see
        ``score_block_m`` of :func:`compare_survey`).
    floor_pair_mm : ndarray, shape (intervals,)
        Noise floor of every pair's compared quantity [mm]: ``noise.pair_mm``, or with
        blocks of bins the floor of their means (:meth:`NoiseFloor.block_pair_mm`).
    floor_total_mm : float
        The same over all pairs [mm].
    doubtful_years : tuple of int
        Campaigns the alignment probably placed at a wrong offset
        (:func:`cwa.analysis.alignment_notes.doubtful_years`): the losses they enter are wrong,
        and so may every score built on them.
    """

    position_m: np.ndarray
    year_pairs: tuple[tuple[int, int], ...]
    measured_mm: np.ndarray
    noise: NoiseFloor
    signatures: dict[str, np.ndarray]
    ladder: list[LadderRung]
    candidates: list[Candidate]
    not_tried: dict[str, str]
    residual_mm: np.ndarray
    failures: list[ResidualSegment]
    by_class: dict[str, ClassStatistics]
    spectrum: ResidualSpectrum | None
    correlations: dict[str, Correlation]
    overlap: list[OverlapScores]
    location_class: np.ndarray
    simulated: dict[str, np.ndarray]
    effects: dict[str, object]
    warnings: list[str]
    searched: dict[str, dict] = dataclasses.field(default_factory=dict)
    alignment_check_m: dict[int, float] = dataclasses.field(default_factory=dict)
    misplaced_m: dict[int, float] = dataclasses.field(default_factory=dict)
    noise_with_alignment_check: NoiseFloor | None = None
    periodicity: SpanPeriodicity | None = None
    score_block_bins: int = 1
    floor_pair_mm: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    floor_total_mm: float = float("nan")
    doubtful_years: tuple[int, ...] = ()

    @property
    def score_block_m(self) -> float:
        """Length of a block of the scores [m]: the bin length when scored bin by bin."""
        x = self.position_m
        return self.score_block_bins * float(x[1] - x[0]) if x.size > 1 else float("nan")

    @property
    def final(self) -> LadderRung:
        """The last rung of the ladder: the model with every added effect."""
        return self.ladder[-1]


def compare_survey(
    series: AlignedSeries,
    case: CompareCase,
    baseline: Sequence[str],
    additions: Sequence[str] = (),
    extra_effects: Sequence[Effect] = (),
    candidates: Sequence[str] | None = None,
    max_workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
    seed: int = 0,
    given_offset_uncertainty_m: float | None = None,
    score_block_m: float | None = None,
) -> Comparison:
    """Compare an aligned survey with the model and diagnose what is missing.

    Parameters
    ----------
    series : AlignedSeries
        At least two campaigns on one grid (:func:`cwa.analysis.alignment.align_survey`).
    case : CompareCase
    baseline : sequence of str
        Effects of the base model (at least one wear-term effect).
    additions : sequence of str
        Effects added one after another: the error ladder.
    extra_effects : sequence of Effect
        User effects (e.g. :func:`cwa.compare.catalogue.load_effect_file`), tried as
        candidates and usable in ``baseline`` and ``additions``.
    candidates : sequence of str, optional
        Effects to try on top of the final model; by default every other effect of the
        catalogue (each dynamic one costs its own simulations).
    max_workers : int
        Processes running the simulations (1: in this process).
    progress : callable, optional
        Called with (simulations done, simulations planned).
    seed : int
        Seed of the block bootstrap.
    given_offset_uncertainty_m : float, optional
        Uncertainty [m] of the campaign offsets the user gave (``series.given_years``),
        for the noise floor; by default that of an estimated offset
        (:data:`cwa.compare.noise_floor.SHIFT_UNCERTAINTY_BINS`).
    score_block_m : float, optional
        Calibrate and score the mean loss of blocks of this length [m], a whole number
        of the survey's bins, against the noise floor of block means; by default every
        bin on its own. Features narrower than a bin (arc pits) carry a measurement
        error of the order of their own loss bin by bin, which averages down over a
        block faster than the loss does (docs/noise-floor.md). Residuals, failures and
        their statistics stay bin by bin.

    Returns
    -------
    Comparison

    Raises
    ------
    InputError
        An unknown or repeated effect, a chosen effect lacking its inputs, a survey
        outside the simulated line, fewer than two campaigns.
    """
    catalogue, chosen, wear_terms = checked_effects(
        baseline, additions, extra_effects, candidates, case
    )
    if not isinstance(max_workers, int) or max_workers < 1:
        raise InputError(f"max_workers must be a positive integer, got {max_workers!r}")
    if series.years.size < 2:
        raise InputError(f"a comparison needs at least two campaigns, got {series.years.size}")

    # A campaign placed at a wrong offset makes every loss it enters wrong.
    notes: list[str] = replaced_note(series) + alignment_notes(series)
    # Renewed wire reads as a negative loss; the replaced wire's campaigns are left
    # out there, as dropouts are (cwa.analysis.renewal).
    renewals = series_renewals(series)
    notes += [r.note() for r in renewals]
    series = current_wire(series, renewals)
    tried, not_tried = effects_to_try(catalogue, chosen, candidates, case)

    position = np.asarray(series.position_m, dtype=float)
    dx = float(series.sampling_interval_m)
    model_x = model_position_m(position, case.catenary, case.survey_offset_m)
    section = case.catenary.analysed_section_m
    # a few metres beyond are campaign offsets of the alignment, not a misplaced survey
    margin = 0.1 * case.catenary.span_m
    if model_x[0] < section[0] - margin or model_x[-1] > section[1] + margin:
        notes.append(
            f"the survey reaches model positions {model_x[0]:.1f}–{model_x[-1]:.1f} m, beyond "
            f"the analysed section {section[0]:g}–{section[1]:g} m: the simulated force "
            "there carries the end effects of the line"
        )
    offset_m = float(model_x[0] - position[0])
    wire = wire_type(case.catenary.wire_type)
    nominal = wire.nominal_diameter_mm
    measured = yearly_loss_mm(series)
    notes += loss_coverage_notes(series, measured)
    given = [int(y) for y in series.given_years]
    given_sigma_m = (
        SHIFT_UNCERTAINTY_BINS * float(series.sampling_interval_m)
        if given_offset_uncertainty_m is None
        else float(given_offset_uncertainty_m)
    )
    noise = yearly_loss_noise_floor(series, shift_uncertainty_m=dict.fromkeys(given, given_sigma_m))
    block = score_block_bins(score_block_m, dx)
    n_intervals = measured.shape[0]
    if n_intervals == 1:
        notes.append(
            "only two campaigns: the model is fitted and scored on the same interval "
            "(in-sample); see the spatial cross-validation RMSE"
        )

    base_runs = [
        (dataclasses.replace(case.run_settings, speed_kmh=float(v)), float(w))
        for v, w in zip(case.speeds.speeds_kmh, case.speeds.weights, strict=True)
    ]
    variants = {"": base_runs} | {n: r for n, (_, r) in tried.items() if r}
    settings_list = list(dict.fromkeys(s for runs in variants.values() for s, _ in runs))
    losses = [nominal - series.avg_thickness_mm[k] for k in range(n_intervals)]
    profile = WIRE_PROFILES[case.wire_profile]
    wires = [profile(series, k, nominal) for k in range(n_intervals)]
    by_settings = simulate_wires(case, position, wires, settings_list, max_workers, progress)
    # the wire each interval starts from, gaps bridged as for the simulation
    initial = [
        np.minimum(np.interp(model_x, o.position_m, o.offset_mm), nominal)
        for o in (wear_offset(model_x, loss, case.catenary.length_m) for loss in losses)
    ]

    epochs = np.asarray(series.epoch_years, dtype=float)
    per_year = 0.0 if case.passes_per_year is None else float(case.passes_per_year)

    def conditions(k: int, runs) -> IntervalConditions:
        passes = per_year * float(epochs[k + 1] - epochs[k])
        return interval_conditions(position, passes, initial[k], wire, by_settings[k], runs)

    base_intervals = [conditions(k, base_runs) for k in range(n_intervals)]
    signatures = _signatures(tried, base_intervals, conditions, wear_terms, position.shape)

    searching = {n: e for n, (e, r) in tried.items() if r == ()}
    searched: dict[str, dict] = {}
    if searching:
        simulated_n = len(settings_list) * n_intervals

        def later(done: int, planned: int) -> None:
            if progress is not None:
                progress(simulated_n + done, simulated_n + planned)

        searched, found = search_effects(
            searching,
            signatures,
            reference=[n for n in chosen if n not in searching],
            measured=measured,
            base_runs=base_runs,
            model_x=model_x,
            position=position,
            wires=wires,
            by_settings=by_settings,
            conditions=conditions,
            wear_terms=wear_terms,
            case=case,
            max_workers=max_workers,
            progress=later,
            not_tried=not_tried,
        )
        signatures.update(found)

    signatures, unfit_notes, unfit = _without_unfittable(signatures, chosen, n_intervals)
    notes.extend(unfit_notes)
    not_tried.update(unfit)

    # with one bin a block these are the bins' floors (PairNoise.block_mean_mm)
    floor_pairs, floor_total = noise.block_pair_mm(block), noise.block_total_mm(block)
    if block == 1:
        fitted, fitted_measured = signatures, measured
    else:
        # a block's prediction is the mean over the bins its measurement averages
        unmeasured = ~np.isfinite(measured)
        fitted = {
            n: block_means(np.where(unmeasured, np.nan, v), block) for n, v in signatures.items()
        }
        fitted_measured = block_means(measured, block)
    floor = float(floor_pairs[-1])
    penalties = {n: int(searching[n].n_searched) for n in searching}
    options = dict(noise_floor_mm=floor, seed=seed, searched=penalties)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InSampleWarning)  # reported once in ``notes``
        ladder = error_ladder(fitted, fitted_measured, baseline, additions, **options)
        final_effects = ladder[-1].effects
        remaining = [n for n in signatures if n not in final_effects]
        _, ranked = rank_candidates(
            fitted, fitted_measured, final_effects, candidates=remaining, **options
        )
    if block > 1:
        # the factors were fitted on blocks; what follows reads the prediction bin by bin
        ladder = [dataclasses.replace(r, result=_on_bins(r.result, signatures)) for r in ladder]
        ranked = [dataclasses.replace(c, result=_on_bins(c.result, signatures)) for c in ranked]

    # the forecast is the fitted baseline's, so that it runs the baseline's traffic
    # (a line run both ways wears its pattern in place)
    alignment_check, misplaced, noise_checked, check_notes = check_alignment(
        series, measured, ladder[0].result.predicted_mm, noise, given_sigma_m
    )
    notes.extend(check_notes)
    residual = measured[-1] - ladder[-1].result.predicted_mm[-1]
    classes = survey_location_classes(position, case.catenary, case.survey_offset_m)
    last = by_settings[-1]
    simulated = simulated_bin_means([last[s] for s, _ in base_runs], [w for _, w in base_runs])
    examined = examine_residual(
        position,
        residual,
        noise.pairs[-1],
        classes,
        simulated,
        case.catenary,
        case.survey_offset_m,
        dx,
    )
    notes.extend(examined.notes)

    nominal_run = base_runs[len(base_runs) // 2][0]
    overlap = interval_overlap_scores(
        series, [by_settings[k][nominal_run] for k in range(n_intervals)], offset_m, nominal
    )

    return Comparison(
        position_m=position,
        year_pairs=noise.year_pairs,
        measured_mm=measured,
        noise=noise,
        signatures=signatures,
        ladder=ladder,
        candidates=ranked,
        not_tried=not_tried,
        residual_mm=residual,
        failures=examined.failures,
        by_class=examined.by_class,
        spectrum=examined.spectrum,
        correlations=examined.correlations,
        overlap=overlap,
        location_class=classes,
        simulated=simulated,
        effects={n: e for n, (e, _) in tried.items()},
        warnings=notes,
        searched=searched,
        alignment_check_m=alignment_check,
        misplaced_m=misplaced,
        doubtful_years=tuple(doubtful_years(series)),
        noise_with_alignment_check=noise_checked,
        periodicity=examined.periodicity,
        score_block_bins=block,
        floor_pair_mm=np.asarray(floor_pairs, dtype=float),
        floor_total_mm=floor_total,
    )


def _signatures(
    tried: Mapping[str, tuple],
    base_intervals: Sequence[IntervalConditions],
    conditions: Callable[[int, list], IntervalConditions],
    wear_terms: Sequence,
    shape: tuple[int, ...],
) -> dict[str, np.ndarray]:
    """Each tried effect's predicted loss [mm], shape (intervals, bins): a wear term's
    off the base runs, a dynamic effect's as the change of the base model's wear terms
    on its own runs (``conditions(k, runs)``); searched effects come later."""
    signatures = {}
    for name, (effect, runs) in tried.items():
        if runs == ():
            continue  # searched: below
        if runs is None:
            columns = [np.asarray(effect.loss_mm(iv), dtype=float) for iv in base_intervals]
        else:
            columns = [
                dynamic_signature_mm(base_intervals[k], conditions(k, runs), wear_terms)
                for k in range(len(base_intervals))
            ]
        for column in columns:
            if column.shape != shape:
                raise InputError(
                    f"effect {name!r} returned a loss of shape {column.shape}, expected {shape}"
                )
        signatures[name] = np.stack(columns)
    return signatures


def _without_unfittable(
    signatures: Mapping[str, np.ndarray], chosen: Sequence[str], n_intervals: int
) -> tuple[dict[str, np.ndarray], list[str], dict[str, str]]:
    """The signatures with a loss in enough bins of the calibration intervals to fit
    a factor on (:data:`MIN_TRAINING_BINS`), notes on the chosen effects that have too
    few (kept: the user asked for them), and why the candidates dropped are not tried."""
    training = slice(0, max(1, n_intervals - 1))
    intervals = "interval" if n_intervals <= 2 else "intervals"
    notes: list[str] = []
    not_tried: dict[str, str] = {}
    kept = dict(signatures)
    for name in list(kept):
        active = int(np.sum(np.abs(np.nan_to_num(kept[name][training])) > 0))
        if active >= MIN_TRAINING_BINS:
            continue
        bins = f"{active} bin" if active == 1 else f"{active} bins"
        if name in chosen:
            notes.append(
                f"effect {name!r} leaves no loss in the calibration {intervals} (its "
                "mechanism, e.g. contact loss, is absent there): its factor cannot be "
                "fitted and it adds nothing"
                if active == 0
                else f"effect {name!r} leaves a loss in only {bins} of the calibration "
                f"{intervals}: its factor rests on them alone"
            )
            continue
        del kept[name]
        not_tried[name] = (
            f"leaves no loss in the calibration {intervals} (its mechanism, e.g. contact "
            "loss, is absent there): nothing to fit its factor on"
            if active == 0
            else f"leaves a loss in only {bins} of the calibration {intervals}, too few to "
            "fit its factor (its mechanism, e.g. contact loss, is nearly absent there)"
        )
    return kept, notes, not_tried


def score_block_bins(score_block_m: float | None, sampling_interval_m: float) -> int:
    """Bins a block of the scores: ``score_block_m`` over the bin length, a whole number."""
    if score_block_m is None:
        return 1
    length = float(score_block_m)
    bins = round(length / sampling_interval_m) if math.isfinite(length) else 0
    if bins < 1 or abs(bins * sampling_interval_m - length) > 1e-6 * sampling_interval_m:
        raise InputError(
            f"the score block must be a whole number of the survey's "
            f"{sampling_interval_m:g} m bins, got {score_block_m:g} m"
        )
    return int(bins)


def _on_bins(result: HeldOutResult, signatures: Mapping[str, np.ndarray]) -> HeldOutResult:
    """``result`` with its prediction bin by bin: its factors on the bins' signatures."""
    stacked = np.stack([np.asarray(signatures[n], dtype=float) for n in result.effects], axis=-1)
    return dataclasses.replace(result, predicted_mm=stacked @ result.coefficients)


#: An effect is calibrated only if its loss is non-zero in at least this many bins of
#: the calibration intervals. A factor fitted on one or two bins where, say, the
#: pantograph barely lost contact goes through those points exactly, with nothing left
#: to check it against, and multiplies whatever the held-out interval brings: on the
#: second-pantograph trial arcing had one such bin and came out 1.7 mm worse than the
#: baseline. Arc wear is a few spots by nature; the arcing trial's training interval
#: has 9.
MIN_TRAINING_BINS = 3
