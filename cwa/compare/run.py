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
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from cwa.analysis.alignment import AlignedSeries, estimate_shift, resample_to_grid
from cwa.compare.binarisation import OverlapScores, overlap_scores
from cwa.compare.calibration import (
    Candidate,
    InSampleWarning,
    LadderRung,
    error_ladder,
    held_out_evaluation,
    rank_candidates,
)
from cwa.compare.dynamic import (
    RunningDirection,
    dynamic_effects,
    dynamic_signature_mm,
    is_dynamic,
    is_searched,
)
from cwa.compare.effects import (
    KNOWN_NEEDS,
    Effect,
    IntervalConditions,
    SimulatedPass,
    builtin_effects,
    check_dynamic_runs,
    check_needs,
)
from cwa.compare.locations import (
    distance_to_nearest_m,
    model_position_m,
    structure_positions,
    survey_location_classes,
)
from cwa.compare.periodicity import SpanPeriodicity, span_periodicity
from cwa.compare.residuals import (
    ClassStatistics,
    Correlation,
    ResidualSegment,
    ResidualSpectrum,
    residual_by_class,
    residual_correlations,
    residual_segments,
    residual_spectrum,
    standard_quantities,
)
from cwa.compare.scores import NoiseFloor, yearly_loss_mm, yearly_loss_noise_floor
from cwa.compare.wire_profile import WIRE_PROFILES
from cwa.errors import InputError
from cwa.sim.model import Catenary, ContactOffset, Pantograph, RunSettings
from cwa.sim.run import simulate
from cwa.wear.evolution import SpeedDistribution
from cwa.wear.per_pass import PassWear, simulated_pass_wear
from cwa.wire import WireType, wire_type


@dataclass(frozen=True)
class CompareCase:
    """The line, the traffic and the inputs of a comparison.

    Attributes
    ----------
    catenary, pantograph : the simulated line and pantograph.
    run_settings : RunSettings
        Simulation settings; the speed is replaced by each speed of ``speeds``.
    speeds : SpeedDistribution
        Speeds of the base traffic [km/h] and their shares.
    passes_per_year : float or None
        Pantograph passes a year; None when not given.
    current_a : float or None
        Collected current [A]; None when not given (the runs then carry 0 A).
    survey_offset_m : float or None
        Model position of the survey's 0 m [m]; default the start of the analysed section.
    wires_per_contact : int
        Contact wires modelled as one.
    wire_profile : str
        How a campaign becomes the simulated wire (:mod:`cwa.compare.wire_profile`):
        ``pits`` (default) its own bins, pits put back from the bin minima; ``average``
        the bin averages on the common grid joined by straight lines.
    height_irregularity : ContactOffset or None
        Installation height irregularity of the contact wire along the model line [mm]
        (positive: underside higher), e.g. from the measuring coach's height record;
        every run carries it beside the wear offset (:func:`cwa.sim.run.simulate`).
    """

    catenary: Catenary
    pantograph: Pantograph
    run_settings: RunSettings
    speeds: SpeedDistribution
    passes_per_year: float | None = None
    current_a: float | None = None
    survey_offset_m: float | None = None
    wires_per_contact: int = 1
    wire_profile: str = "pits"
    height_irregularity: ContactOffset | None = None

    def __post_init__(self) -> None:
        if self.wire_profile not in WIRE_PROFILES:
            raise InputError(
                f"wire_profile must be one of {', '.join(WIRE_PROFILES)}, got {self.wire_profile!r}"
            )

    @property
    def available(self) -> tuple[str, ...]:
        """Inputs given, from :data:`cwa.compare.effects.KNOWN_NEEDS`."""
        have = {"passes": self.passes_per_year is not None, "current": self.current_a is not None}
        return tuple(n for n in KNOWN_NEEDS if have[n])


@dataclass(frozen=True, eq=False)
class _Job:
    catenary: Catenary
    pantograph: Pantograph
    settings: RunSettings
    offset: ContactOffset
    current_a: float
    edges_m: np.ndarray
    wires_per_contact: int
    height_irregularity: ContactOffset | None = None


@dataclass(frozen=True, eq=False)
class RunOutcome:
    """One simulated pass on one interval's wire.

    Attributes
    ----------
    wear : PassWear
        Per-bin force, current and contact loss of every strip, on the survey's bins.
    min_force_n : ndarray, shape (bins,)
        Lowest force of any strip in each bin [N] (NaN where not passed).
    force_position_m : ndarray
        Model positions of the leading pantograph's head [m].
    contact_force_n : ndarray
        Total contact force of the leading pantograph [N].
    """

    wear: PassWear
    min_force_n: np.ndarray
    force_position_m: np.ndarray
    contact_force_n: np.ndarray


def _run(job: _Job) -> RunOutcome:
    result = simulate(
        job.catenary,
        job.pantograph,
        job.settings,
        wear_offset=job.offset,
        height_irregularity=job.height_irregularity,
        progress=False,
    )
    wear = simulated_pass_wear(
        result, job.current_a, job.edges_m, wires_per_contact=job.wires_per_contact
    )
    n_bins = job.edges_m.size - 1
    index = np.searchsorted(job.edges_m, result.strip_position_m, side="right") - 1
    inside = (index >= 0) & (index < n_bins)
    min_force = np.full(n_bins, np.inf)
    np.minimum.at(min_force, index[inside], result.strip_force_n[inside] / job.wires_per_contact)
    min_force[~np.isfinite(min_force)] = np.nan
    lead = result.strip_pantograph == 0
    return RunOutcome(
        wear=wear,
        min_force_n=min_force,
        force_position_m=result.head_position_m[:, 0],
        contact_force_n=result.strip_force_n[:, lead].sum(axis=1),
    )


def wear_offset(position_m: np.ndarray, loss_mm: np.ndarray, line_length_m: float) -> ContactOffset:
    """A measured thickness loss as the simulator's wear offset over the whole line.

    Gaps are interpolated, the end values held beyond the survey (no step where it
    stops) and a negative loss (noise on a new wire) taken as 0.
    """
    finite = np.isfinite(loss_mm)
    if finite.sum() < 2:
        raise InputError("a campaign needs at least two measured bins")
    grid = np.union1d(np.array([0.0, line_length_m]), position_m[finite])
    grid = grid[(grid >= 0.0) & (grid <= line_length_m)]
    values = np.interp(grid, position_m[finite], loss_mm[finite])
    return ContactOffset(grid, np.maximum(values, 0.0))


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
        of the base model's forecasts [m] (:func:`forecast_alignment_check`); their sum
        since the reference is the campaign's own offset.
    noise_with_alignment_check : NoiseFloor or None
        The noise floor with those offsets as further misalignments: an upper estimate
        where the worn pattern moves (the model's forecast may be biased too); ``noise``
        stays the survey's own estimate and is what the scores use.
    periodicity : SpanPeriodicity or None
        The residual folded on the span and two spans
        (:func:`cwa.compare.periodicity.span_periodicity`); None when it covers fewer
        than two spans.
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
    noise_with_alignment_check: NoiseFloor | None = None
    periodicity: SpanPeriodicity | None = None

    @property
    def final(self) -> LadderRung:
        """The last rung of the ladder: the model with every added effect."""
        return self.ladder[-1]


def simulate_wires(
    case: CompareCase,
    position_m,
    wires: Sequence[tuple[np.ndarray, np.ndarray]],
    settings: Sequence[RunSettings],
    max_workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[RunSettings, RunOutcome]]:
    """Simulate every run on every measured wire, as wear per pass on the survey's bins.

    Parameters
    ----------
    case : CompareCase
    position_m : array_like, shape (bins,)
        Uniform bin centres in survey coordinates [m]: the bins the wear is counted on.
    wires : sequence of (ndarray, ndarray)
        Each wire as (position [m] in survey coordinates, thickness loss [mm]), NaN for
        gaps (:mod:`cwa.compare.wire_profile`); the wear offset of its runs
        (:func:`wear_offset`).
    settings : sequence of RunSettings
        The runs, each simulated on every wire.
    max_workers : int
        Processes (1: in this process).
    progress : callable, optional
        Called with (simulations done, simulations planned).

    Returns
    -------
    list of dict
        One per wire: the outcome of every run.
    """
    position = np.asarray(position_m, dtype=float)
    model_x = model_position_m(position, case.catenary, case.survey_offset_m)
    shift = float(model_x[0] - position[0]) if position.size else 0.0
    dx = float(np.median(np.diff(position))) if position.size > 1 else 1.0
    edges = np.concatenate([model_x - dx / 2, [model_x[-1] + dx / 2]])
    current = 0.0 if case.current_a is None else float(case.current_a)
    settings = list(settings)
    offsets = [_wire_offset(x, loss, shift, case.catenary.length_m) for x, loss in wires]
    jobs = [
        _Job(
            case.catenary,
            case.pantograph,
            s,
            offset,
            current,
            edges,
            case.wires_per_contact,
            case.height_irregularity,
        )
        for offset in offsets
        for s in settings
    ]
    outcomes = []
    executor = ProcessPoolExecutor(max_workers=max_workers) if max_workers > 1 else None
    try:
        mapped = executor.map(_run, jobs) if executor else map(_run, jobs)
        for outcome in mapped:
            outcomes.append(outcome)
            if progress is not None:
                progress(len(outcomes), len(jobs))
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    n = len(settings)
    return [
        dict(zip(settings, outcomes[k * n : (k + 1) * n], strict=True)) for k in range(len(wires))
    ]


def _wire_offset(position_m, loss_mm, shift_m: float, line_length_m: float) -> ContactOffset:
    """:func:`wear_offset` of a wire given in survey coordinates, moved by ``shift_m``."""
    x = np.asarray(position_m, dtype=float) + shift_m
    loss = np.asarray(loss_mm, dtype=float)
    inside = (x >= 0.0) & (x <= line_length_m)
    return wear_offset(x[inside], loss[inside], line_length_m)


def interval_conditions(
    position_m,
    passes: float,
    initial_loss_mm,
    wire: WireType,
    outcomes: Mapping[RunSettings, RunOutcome],
    runs: Sequence[tuple[RunSettings, float]],
) -> IntervalConditions:
    """What one interval's runs give the effects.

    ``passes`` are pantograph passes (REFERENCE.md §5): a run of two pantographs stands
    for two of them, so its interval counts half as many runs.
    """
    simulated = tuple(SimulatedPass(outcomes[s].wear, s.speed_m_per_s, float(w)) for s, w in runs)
    return IntervalConditions(
        np.asarray(position_m, dtype=float),
        passes / runs[0][0].n_pantographs,
        initial_loss_mm,
        wire,
        simulated,
    )


def _bin_means(outcomes: Sequence[RunOutcome], shares: Sequence[float]) -> dict[str, np.ndarray]:
    def weighted(values):
        return sum(w * v for w, v in zip(shares, values, strict=True))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # bins no strip passed stay NaN
        return {
            "mean_force_n": weighted(
                [np.nanmean(o.wear.mean_contact_force_n, 1) for o in outcomes]
            ),
            "min_force_n": np.nanmin(np.stack([o.min_force_n for o in outcomes]), axis=0),
            "contact_loss_fraction": weighted(
                [np.nanmean(o.wear.contact_loss_fraction, 1) for o in outcomes]
            ),
            "current_a": weighted([np.nanmean(o.wear.mean_current_a, 1) for o in outcomes]),
        }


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
        User effects (e.g. :func:`cwa.compare.effects.load_effect_file`), tried as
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

    Returns
    -------
    Comparison

    Raises
    ------
    InputError
        An unknown or repeated effect, a chosen effect lacking its inputs, a survey
        outside the simulated line, fewer than two campaigns.
    """
    catalogue: dict[str, object] = {**builtin_effects(), **dynamic_effects()}
    for effect in extra_effects:
        if effect.name in catalogue:
            raise InputError(f"effect name {effect.name!r} is already in the catalogue")
        catalogue[effect.name] = effect
    chosen = list(baseline) + list(additions)
    for name in chosen + list(candidates or ()):
        if name not in catalogue:
            raise InputError(
                f"unknown effect {name!r}; known effects: {', '.join(sorted(catalogue))}"
            )
    if len(set(chosen)) != len(chosen):
        raise InputError(f"an effect is listed twice in {chosen}")
    check_needs([catalogue[n] for n in chosen], case.available)
    wear_terms = [
        catalogue[n]
        for n in baseline
        if not is_dynamic(catalogue[n]) and not is_searched(catalogue[n])
    ]
    if not wear_terms:
        raise InputError("the baseline needs at least one wear-term effect (e.g. mechanical)")
    if not isinstance(max_workers, int) or max_workers < 1:
        raise InputError(f"max_workers must be a positive integer, got {max_workers!r}")
    if series.years.size < 2:
        raise InputError(f"a comparison needs at least two campaigns, got {series.years.size}")

    notes: list[str] = []
    not_tried: dict[str, str] = {}
    tried = {}
    for name, effect in catalogue.items():
        if candidates is not None and name not in chosen and name not in candidates:
            continue
        missing = [n for n in effect.needs if n not in case.available]
        if missing and name not in chosen:
            not_tried[name] = f"needs {' and '.join(missing)}"
            continue
        if is_searched(effect):
            tried[name] = (effect, ())  # its runs come after the search
        elif is_dynamic(effect):
            try:
                returned = effect.runs(case.run_settings, case.speeds)
            except InputError as exc:
                if name in chosen:
                    raise
                not_tried[name] = str(exc)
                continue
            except Exception as exc:  # a bug in a user's runs() is an input error
                raise InputError(
                    f"effect {name!r}: runs(settings, speeds) failed: {type(exc).__name__}: {exc}"
                ) from exc
            # outside the try: a broken result of a user's candidate is an error, not
            # an effect quietly left untried
            runs = check_dynamic_runs(name, returned)
            if any(s.reverse for s, _ in runs) and not case.catenary.is_mirror_symmetric:
                reason = "reverse running needs droppers placed symmetrically in the span"
                if name in chosen:
                    raise InputError(f"effect {name!r}: {reason}")
                not_tried[name] = reason
                continue
            tried[name] = (effect, runs)
        else:
            tried[name] = (effect, None)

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
    noise = yearly_loss_noise_floor(series)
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
    signatures = {}
    for name, (effect, runs) in tried.items():
        if runs == ():
            continue  # searched: below
        if runs is None:
            columns = [np.asarray(effect.loss_mm(iv), dtype=float) for iv in base_intervals]
        else:
            columns = [
                dynamic_signature_mm(base_intervals[k], conditions(k, runs), wear_terms)
                for k in range(n_intervals)
            ]
        for column in columns:
            if column.shape != position.shape:
                raise InputError(
                    f"effect {name!r} returned a loss of shape {column.shape}, "
                    f"expected {position.shape}"
                )
        signatures[name] = np.stack(columns)

    searching = {n: e for n, (e, r) in tried.items() if r == ()}
    searched: dict[str, dict] = {}
    if searching:
        simulated_n = len(settings_list) * n_intervals

        def later(done: int, planned: int) -> None:
            if progress is not None:
                progress(simulated_n + done, simulated_n + planned)

        searched, found = _search(
            searching,
            signatures,
            [n for n in chosen if n not in searching],
            measured,
            base_runs,
            model_x,
            position,
            wires,
            by_settings,
            conditions,
            wear_terms,
            case,
            max_workers,
            later,
            not_tried,
        )
        signatures.update(found)

    training = slice(0, max(1, n_intervals - 1))
    for name in list(signatures):
        active = int(np.sum(np.abs(np.nan_to_num(signatures[name][training])) > 0))
        if active >= MIN_TRAINING_BINS:
            continue
        if name in chosen:
            notes.append(
                f"effect {name!r} leaves no loss in the calibration interval(s) (its "
                "mechanism, e.g. contact loss, is absent there): its factor cannot be "
                "fitted and it adds nothing"
                if active == 0
                else f"effect {name!r} leaves a loss in only {active} bin(s) of the "
                "calibration interval(s): its factor rests on them alone"
            )
            continue
        del signatures[name]
        not_tried[name] = (
            "leaves no loss in the calibration interval(s) (its mechanism, e.g. contact "
            "loss, is absent there): nothing to fit its factor on"
            if active == 0
            else f"leaves a loss in only {active} bin(s) of the calibration interval(s), "
            "too few to fit its factor (its mechanism, e.g. contact loss, is nearly absent "
            "there)"
        )

    floor = float(noise.pair_mm[-1])
    penalties = {n: int(searching[n].n_searched) for n in searching}
    options = dict(noise_floor_mm=floor, seed=seed, searched=penalties)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InSampleWarning)  # reported once in ``notes``
        ladder = error_ladder(signatures, measured, baseline, additions, **options)
        final_effects = ladder[-1].effects
        remaining = [n for n in signatures if n not in final_effects]
        _, ranked = rank_candidates(
            signatures, measured, final_effects, candidates=remaining, **options
        )

    # the forecast is the fitted baseline's, so that it runs the baseline's traffic
    # (a line run both ways wears its pattern in place)
    alignment_check = forecast_alignment_check(series, measured, ladder[0].result.predicted_mm)
    noise_checked = yearly_loss_noise_floor(series, relative_shift_m=alignment_check)
    for year, gap in misplaced_campaigns(alignment_check).items():
        notes.append(
            f"campaign {year}: the base model's forecast of it lines up {gap:+.2f} m from "
            "where the alignment put it; the wear pattern may have moved along the wire "
            "(heavy wear grows downstream) and the alignment followed it, an error the "
            "noise floor does not include"
        )
    notes.extend(checked_floor_notes(noise, noise_checked))
    residual = measured[-1] - ladder[-1].result.predicted_mm[-1]
    classes = survey_location_classes(position, case.catenary, case.survey_offset_m)
    last = by_settings[-1]
    simulated = _bin_means([last[s] for s, _ in base_runs], [w for _, w in base_runs])
    failures = residual_segments(position, residual, noise.pairs[-1], classes, simulated)
    by_class = residual_by_class(residual, classes)
    structure = structure_positions(case.catenary, case.survey_offset_m)
    try:
        spectrum = residual_spectrum(
            residual,
            dx,
            span_m=structure.span_m,
            dropper_spacing_m=(
                None if math.isnan(structure.dropper_spacing_m) else structure.dropper_spacing_m
            ),
        )
    except InputError as exc:
        spectrum = None
        notes.append(f"no residual spectrum: {exc}")
    try:
        periodicity = span_periodicity(
            residual, position, structure.span_m, float(structure.support_m[0]), dx
        )
    except InputError as exc:
        periodicity = None
        notes.append(f"the residual is not folded on the span: {exc}")
    quantities = standard_quantities(
        position,
        simulated["mean_force_n"],
        simulated["contact_loss_fraction"],
        distance_to_nearest_m(position, structure.support_m),
    )
    correlations = residual_correlations(residual, quantities)

    nominal_run = base_runs[len(base_runs) // 2][0]
    overlap = []
    for k in range(n_intervals):
        run = by_settings[k][nominal_run]
        x_force = run.force_position_m - offset_m
        keep = (x_force >= position[0] - dx / 2) & (x_force <= position[-1] + dx / 2)
        overlap.append(
            overlap_scores(
                x_force[keep],
                run.contact_force_n[keep],
                position,
                nominal - series.min_thickness_mm[k + 1],
            )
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
        failures=failures,
        by_class=by_class,
        spectrum=spectrum,
        correlations=correlations,
        overlap=overlap,
        location_class=classes,
        simulated=simulated,
        effects={n: e for n, (e, _) in tried.items()},
        warnings=notes,
        searched=searched,
        alignment_check_m=alignment_check,
        noise_with_alignment_check=noise_checked,
        periodicity=periodicity,
    )


#: An effect is calibrated only if its loss is non-zero in at least this many bins of
#: the calibration intervals. A factor fitted on one or two bins where, say, the
#: pantograph barely lost contact goes through those points exactly, with nothing left
#: to check it against, and multiplies whatever the held-out interval brings: on the
#: second-pantograph trial arcing had one such bin and came out 1.7 mm worse than the
#: baseline. Arc wear is a few spots by nature; the arcing trial's training interval
#: has 9.
MIN_TRAINING_BINS = 3

#: Gap between the alignment and the model's forecast worth a warning [m]: a fifth of
#: the 0.5 m bin, twice what the correlation alignment achieves on a lightly worn wire.
ALIGNMENT_CHECK_M = 0.1
#: Ratio of the floor with the alignment check to the survey's own floor worth a note
#: [-]: the 20 % issue 5 allows the floor against the actual measurement error.
CHECKED_FLOOR_RATIO = 1.2


def misplaced_campaigns(alignment_check_m: Mapping[int, float]) -> dict[int, float]:
    """Campaigns the alignment check puts more than :data:`ALIGNMENT_CHECK_M` off [m].

    The check holds each campaign against the one before; a campaign's offset from where
    the alignment put it is their sum since the reference, by year.
    """
    years = sorted(alignment_check_m)
    total = np.cumsum([alignment_check_m[y] for y in years]).tolist()
    return {y: g for y, g in zip(years, total, strict=True) if abs(g) > ALIGNMENT_CHECK_M}


def checked_floor_notes(noise: NoiseFloor, checked: NoiseFloor) -> list[str]:
    """Notes for the pairs whose floor with the alignment check is well above their own.

    Small gaps of :func:`forecast_alignment_check` (below :data:`ALIGNMENT_CHECK_M`)
    add up over the campaigns: a pair whose campaigns sit 0.1–0.2 m off the wire has a
    larger error than its floor says although no single gap is worth a warning. On the
    null trial of seed 601 (:mod:`cwa.trials`) the last pair's floor is 0.101 mm against
    an actual error of 0.175 mm, its checked floor 0.139 mm (a note); on seed 603 two
    pairs get a note, one of them (checked 0.135 mm, actual 0.125 mm) an over-estimate.
    When the base model misses an effect its forecast is biased too, so the note says
    both.
    """
    notes = []
    for own, with_check in zip(noise.pairs, checked.pairs, strict=True):
        ratio = with_check.total_mm / own.total_mm
        if ratio > CHECKED_FLOOR_RATIO:
            y0, y1 = own.years
            notes.append(
                f"pair {y0}–{y1}: with the base model's alignment check the noise floor is "
                f"{with_check.total_mm:.3f} mm, {ratio:.1f}× the survey's own "
                f"{own.total_mm:.3f} mm: the worn pattern probably moved along the wire and "
                "the alignment followed it (heavy one-way wear), or the base model misses an "
                "effect; residuals near the survey's floor may be measurement error"
            )
    return notes


def forecast_alignment_check(
    series: AlignedSeries, measured_mm: np.ndarray, modelled_mm: np.ndarray
) -> dict[int, float]:
    """Where each later campaign lines up against the base model's forecast of it [m].

    Campaigns are aligned by correlating thickness profiles (:mod:`cwa.analysis.
    alignment`). Under heavy wear the worn pattern moves downstream from year to year
    (a worn spot raises the force just after it), and the correlation follows the
    pattern rather than the wire. The forecast of campaign k+1 is campaign k minus the
    modelled loss of the interval (``modelled_mm``, the fitted base model's prediction in
    the comparison, scaled to the measured mean loss); it carries the pattern's movement
    as the model sees it. The forecasts
    are chained from the first campaign (the reference, on the wire by definition):
    campaign k enters the forecast of k+1 at the place its own forecast put it, since a
    misplaced campaign k would pass its error on as half-relative, half-absolute (on
    the null trial of seed 601, :mod:`cwa.trials`, the noise-free loss as forecast finds
    the campaigns' true offset errors of 0.081, 0.135 and 0.188 m as 0.065, 0.133 and
    0.203 m chained, and as 0.060, 0.149 and 0.244 m summed from unchained forecasts).
    The returned offsets are a check on the alignment, not a correction: a model
    missing an effect forecasts a biased pattern too.

    Parameters
    ----------
    series : AlignedSeries
    measured_mm : ndarray, shape (intervals, bins)
        Measured yearly loss [mm] (:func:`cwa.compare.scores.yearly_loss_mm`).
    modelled_mm : ndarray, shape (intervals, bins)
        The model's loss of each interval [mm]; only its shape matters.

    Returns
    -------
    dict of int to float
        Offset [m] of each campaign (the second on) against the one before, both placed
        by the chain: the distance to add to its aligned positions, less the previous
        campaign's; their sum since the reference is the campaign's own offset.
    """
    dx = float(series.sampling_interval_m)
    out: dict[int, float] = {}
    placed = series.avg_thickness_mm[0]  # the reference campaign, on the wire
    previous = 0.0
    for k, modelled in enumerate(np.asarray(modelled_mm, dtype=float)):
        ok = np.isfinite(measured_mm[k]) & np.isfinite(modelled)
        if ok.sum() < 10 or not np.nanmean(modelled[ok]) > 0:
            break  # the chain needs every link
        scale = float(np.mean(measured_mm[k][ok]) / np.mean(modelled[ok]))
        forecast = placed - scale * modelled
        year = int(series.years[k + 1])
        position, avg, low = series.reported[year]
        profile, _ = resample_to_grid(position, avg, low, series.position_m, dx)
        gap, _ = estimate_shift(forecast, profile, dx, 4.0 * dx)
        # once more on the moved profile, as the alignment itself refines its offset
        moved, _ = resample_to_grid(position + gap, avg, low, series.position_m, dx)
        extra, _ = estimate_shift(forecast, moved, dx, 2.0 * dx)
        gap += extra
        placed, _ = resample_to_grid(position + gap, avg, low, series.position_m, dx)
        out[year] = float(gap - previous)
        previous = gap
    return out


def fitted_reverse_share(
    fit, signatures: Mapping[str, np.ndarray], wear_names: Sequence[str], rows: slice
) -> float:
    """Share of the traffic a fitted model runs reversed [-] (0 without ``running_direction``).

    The model's prediction is Σ c_e·L_e + c_r·(L_rev − L_fwd), L at the published
    coefficients (:mod:`cwa.compare.dynamic`), so the share is c_r over the wear terms'
    mean factor, weighted by their loss over the fitted intervals ``rows``; clipped to
    0…1.
    """
    name = RunningDirection.name
    if name not in fit.effects:
        return 0.0
    coefficient = dict(zip(fit.effects, np.asarray(fit.coefficients, dtype=float), strict=True))
    terms = [n for n in wear_names if n in coefficient]
    published = sum(np.nansum(signatures[n][rows]) for n in terms)
    fitted = sum(coefficient[n] * np.nansum(signatures[n][rows]) for n in terms)
    if not (published > 0 and fitted > 0):
        return 0.0
    return float(np.clip(coefficient[name] / (fitted / published), 0.0, 1.0))


def _search(
    searching,
    signatures,
    reference,
    measured,
    base_runs,
    model_x,
    position,
    wires,
    by_settings,
    conditions,
    wear_terms,
    case,
    max_workers,
    progress,
    not_tried,
):
    """Search the grid of every searched effect; keep the point with the lowest training BIC.

    The grid comes from the training residual of the ``reference`` model (the chosen
    effects without the searched ones): what the model misses is where to look. During
    the search a point's signature is the change of the wear-term loss when its variant
    runs at the nominal speed instead of the nominal run
    (:func:`cwa.compare.dynamic.dynamic_signature_mm`); the point kept is simulated at
    every speed of the traffic for the final signature, against the base runs.

    Where the ``reference`` model has traffic both ways (``running_direction`` with a
    fitted share S, :func:`fitted_reverse_share`), every run of the search, the point's
    variant and what it is compared with alike, runs as that mix: a share 1 − S as it
    is and S reversed. A mass at the steady arms wears the wire after each arm in the
    running direction, so its signature on a line run both ways is not that of one
    direction. The dynamic candidates that are not searched (``speed_spread``,
    ``second_pantograph``) are signed before any fit, on the base runs as they are.
    """
    n_intervals = measured.shape[0]
    nominal = base_runs[len(base_runs) // 2][0]
    train = slice(0, max(n_intervals - 1, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InSampleWarning)
        fit = held_out_evaluation(
            np.stack([signatures[n] for n in reference], axis=-1), measured, reference
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN bins stay NaN
        residual = np.nanmean(measured[train] - fit.predicted_mm[train], axis=0)
    dx = float(np.median(np.diff(position))) if position.size > 1 else 1.0
    done = [0]
    reverse_share = fitted_reverse_share(fit, signatures, [e.name for e in wear_terms], train)

    def both_ways(runs):
        """The runs as the reference model's traffic: a share of them reversed."""
        if reverse_share <= 0.0:
            return tuple(runs)
        return tuple((r, w * (1.0 - reverse_share)) for r, w in runs) + tuple(
            (dataclasses.replace(r, reverse=True), w * reverse_share) for r, w in runs
        )

    def simulate_points(points, runs_of, reference_runs):
        """Signatures of grid points against ``reference_runs``; runs simulated first."""
        plan = [(point, runs_of(point)) for point in points]
        new = [s for _, runs in plan for s, _ in runs if s not in by_settings[0]]
        new = list(dict.fromkeys(new))
        if new:
            offset = done[0]

            def report(d: int, t: int) -> None:
                progress(offset + d, offset + t)

            more = simulate_wires(case, position, wires, new, max_workers, report)
            done[0] += len(new) * n_intervals
            for k in range(n_intervals):
                by_settings[k].update(more[k])
        out = []
        for point, runs in plan:
            signature = np.stack(
                [
                    dynamic_signature_mm(
                        conditions(k, reference_runs), conditions(k, runs), wear_terms
                    )
                    for k in range(n_intervals)
                ]
            )
            out.append((point, signature))
        return out

    def training_bic(name, signature):
        names = (*reference, name)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InSampleWarning)
            return held_out_evaluation(
                np.stack([*(signatures[n] for n in reference), signature], axis=-1),
                measured,
                names,
            ).bic

    def at_nominal(effect):
        def runs_of(point):
            return both_ways(
                effect.variant_runs(
                    nominal, float(np.interp(point[0], position, model_x)), point[1]
                )
            )

        return runs_of

    def admitted(effect, points):
        admits = getattr(effect, "admits", None)
        if admits is None:
            return tuple(points)
        return tuple(p for p in points if admits(case.catenary, nominal, p))

    kept, found = {}, {}
    for name, effect in searching.items():
        coarse = effect.search_grid(residual, position)
        if not coarse:
            not_tried[name] = "the training residual has no local feature for it to explain"
            continue
        coarse = admitted(effect, coarse)
        if not coarse:
            not_tried[name] = "the line can take none of its first points"
            continue
        at_one_speed = both_ways(((nominal, 1.0),))
        tried = simulate_points(coarse, at_nominal(effect), at_one_speed)
        best = min(tried, key=lambda item: training_bic(name, item[1]))
        for _ in range(int(getattr(effect, "rounds", 1))):
            near = simulate_points(
                admitted(effect, effect.refine_grid(best[0], dx)), at_nominal(effect), at_one_speed
            )
            better = min([best, *near], key=lambda item: training_bic(name, item[1]))
            if better[0] == best[0]:
                break
            best = better
        point = best[0]

        def every_speed(point, effect=effect):
            at = float(np.interp(point[0], position, model_x))
            return both_ways(
                tuple(
                    (r, w * share)
                    for s, w in base_runs
                    for r, share in effect.variant_runs(s, at, point[1])
                )
            )

        ((_, signature),) = simulate_points([point], every_speed, both_ways(base_runs))
        kept[name] = effect.describe(point)
        found[name] = signature
    return kept, found
