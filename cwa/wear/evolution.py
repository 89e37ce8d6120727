"""Wear evolution of the contact wire over months of traffic (seed Fig. 10).

The loop of wear-model-bucca §4–5 (REFERENCE.md §3 "Evolution procedure"): simulate
the pantograph on the wire as it is now worn → contact force of every strip → current
of every strip (two-strip circuit, seed eq. 4) → worn area per pass along the wire
(seed eq. 2) → times the passes of one interval → new worn area and thickness → the
new thickness loss is the simulator's wear offset (seed eq. 14) for the next interval.
Within an interval the wear rate is held constant, which is the approximation whose
effect the seed measured by comparing 2- and 6-month intervals.

Conventions (REFERENCE.md §5): a pass is one pantograph passing once; a month is
30 days (the seed's 2 months = 6000 passes at 100 a day) and a year 12 months; the
speed spread ±Δ means the speeds v−Δ, v, v+Δ equally weighted, and the worn area per
pass is their weighted mean. The wear is computed and fed back along the whole line,
so the wear offset has no artificial step at the ends of the analysed section; the
results (location means, minimum thickness, time to threshold) use the analysed
section only, as the seed kept only its middle spans.

The simulations of the speeds of one interval are independent, so they can run in
parallel processes (``max_workers``); the simulator caches each process's factorised
catenary per time step, so a worker prepares each speed's model once.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import pandas as pd

from cwa.errors import InputError
from cwa.sim.model import Catenary, ContactOffset, Pantograph, RunSettings
from cwa.sim.results import SimulationResult
from cwa.sim.run import simulate
from cwa.wear.electrical import ElectricalModel
from cwa.wear.locations import class_means, location_classes
from cwa.wear.per_pass import (
    DEFAULT_BIN_LENGTH_M,
    add_wear,
    bin_edges_m,
    simulated_pass_wear,
    wire_state_from_thickness_loss,
)
from cwa.wear.terms import WearTerm, check_fitted_range
from cwa.wear.traffic import SpeedDistribution
from cwa.wire import replacement_threshold_mm, segment_area_mm2, wire_type


def interval_ends_months(interval_months: float, horizon_months: float) -> np.ndarray:
    """Ends of the intervals [months]: steps of ``interval_months`` up to the horizon.

    The last interval is shorter when the horizon is not a multiple of the interval.
    """
    if not (math.isfinite(interval_months) and interval_months > 0):
        raise InputError(f"the interval must be a positive number of months, got {interval_months}")
    if not (math.isfinite(horizon_months) and horizon_months > 0):
        raise InputError(f"the horizon must be a positive number of months, got {horizon_months}")
    if interval_months > horizon_months * (1 + 1e-12):
        raise InputError(
            f"the interval ({interval_months:g} months) is longer than the horizon "
            f"({horizon_months:g} months)"
        )
    n_full = int(math.floor(horizon_months / interval_months + 1e-9))
    ends = interval_months * np.arange(1, n_full + 1)
    if horizon_months - ends[-1] > 1e-9 * horizon_months:
        ends = np.append(ends, horizon_months)
    ends[-1] = horizon_months
    return ends


def bins_centred_on(position_m: np.ndarray, bin_length_m: float) -> float:
    """Start [m] of the first of a line's bins when they are centred on ``position_m``.

    ``position_m`` are bin centres [m] of a survey in model positions, one bin length
    apart (gaps allowed); the value is :attr:`EvolutionSettings.bin_start_m`.
    """
    x = np.asarray(position_m, dtype=float)
    # the phase of each centre less half a bin; rounded so that positions of a grid
    # written to a few decimals give one phase, not two either side of a bin edge
    phase = np.round(np.mod(x - 0.5 * bin_length_m, bin_length_m), 6)
    phase = np.where(phase >= bin_length_m, 0.0, phase)
    return float(np.median(phase)) if phase.size else 0.0


@dataclass(frozen=True)
class EvolutionSettings:
    """Traffic and stepping of a wear evolution.

    Attributes
    ----------
    speeds : SpeedDistribution
        Speeds of the passes and their weights.
    total_current_a : float
        Current collected by the pantograph [A], ≥ 0 (seed: 2000 A).
    passes_per_month : float
        Passes a month (see :func:`cwa.wear.traffic.passes_per_month`), > 0.
    interval_months : float
        Length of an interval of constant wear rate [months].
    horizon_months : float
        End of the evolution [months].
    wires_per_contact : int
        Contact wires modelled as one equivalent wire (2 for the c440 pair); force and
        current are shared equally and the results are per wire.
    bin_length_m : float
        Length of the wear bins along the wire [m].
    bin_start_m : float
        Model position [m] where the first bin starts, in [0, ``bin_length_m``); the
        bins follow one another from there to the line's end. A wire taken from a survey
        keeps its bins when they are the survey's own (:func:`bins_centred_on`): bins
        half a bin off would average each measured bin with its neighbour and halve a
        thin spot one bin long before any traffic.
    threshold_mm : float or None
        Replacement threshold of the residual thickness [mm]; by default that of the
        catenary's wire type (:func:`cwa.wire.replacement_threshold_mm`).
    stop_at_threshold : bool
        End the evolution when the threshold is reached within an interval (the last
        state is then the state at that moment). An initial state already at the
        threshold gives ``months_to_threshold`` = 0 and runs to the horizon.
    stop_below_mm : float or None
        End the evolution after the interval in which the thinnest bin of the analysed
        section falls below this residual thickness [mm], whatever ``stop_at_threshold``
        says; None runs on. :func:`cwa.synth.synthesize_survey` stops at the thinnest
        wire a survey may hold, since no campaign of a thinner wire can be written.
    """

    speeds: SpeedDistribution
    total_current_a: float
    passes_per_month: float
    interval_months: float
    horizon_months: float
    wires_per_contact: int = 1
    bin_length_m: float = DEFAULT_BIN_LENGTH_M
    bin_start_m: float = 0.0
    threshold_mm: float | None = None
    stop_at_threshold: bool = True
    stop_below_mm: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.total_current_a) and self.total_current_a >= 0):
            raise InputError(f"the current must be >= 0 A, got {self.total_current_a:g}")
        if not (math.isfinite(self.passes_per_month) and self.passes_per_month > 0):
            raise InputError(f"the traffic must be > 0 passes, got {self.passes_per_month:g}")
        interval_ends_months(self.interval_months, self.horizon_months)
        if int(self.wires_per_contact) != self.wires_per_contact or self.wires_per_contact < 1:
            raise InputError(
                f"wires_per_contact must be an integer >= 1, got {self.wires_per_contact}"
            )
        if not (math.isfinite(self.bin_length_m) and self.bin_length_m > 0):
            raise InputError(f"the bin length must be > 0 m, got {self.bin_length_m:g}")
        if not (math.isfinite(self.bin_start_m) and 0 <= self.bin_start_m < self.bin_length_m):
            raise InputError(
                f"the first bin must start in [0, {self.bin_length_m:g}) m, got "
                f"{self.bin_start_m:g}"
            )
        if self.threshold_mm is not None and not (
            math.isfinite(self.threshold_mm) and self.threshold_mm > 0
        ):
            raise InputError(f"the threshold must be > 0 mm, got {self.threshold_mm:g}")
        if self.stop_below_mm is not None and not (
            math.isfinite(self.stop_below_mm) and self.stop_below_mm > 0
        ):
            raise InputError(f"the stop thickness must be > 0 mm, got {self.stop_below_mm:g}")


@dataclass(frozen=True, eq=False)
class EvolutionResult:
    """Wear states of one contact wire at the end of every interval.

    ``m`` intervals, ``nb`` bins along the whole line; state 0 is the initial state.

    Attributes
    ----------
    position_m : ndarray, shape (nb,)
        Bin centres [m].
    location_class : ndarray of str, shape (nb,)
        Location class of every bin (:mod:`cwa.wear.locations`).
    in_section : ndarray of bool, shape (nb,)
        Bins inside the analysed section.
    months : ndarray, shape (m + 1,)
        Time of every state [months].
    passes : ndarray, shape (m + 1,)
        Passes since the start at every state.
    worn_area_mm2 : ndarray, shape (m + 1, nb)
        Lost cross-section of one wire [mm²].
    thickness_mm : ndarray, shape (m + 1, nb)
        Residual thickness of one wire [mm].
    worn_area_per_pass_mm2 : ndarray, shape (m, nb)
        Speed-weighted worn area per pass during every interval [mm²].
    speeds_kmh, speed_weights : tuple of float
        The speeds [km/h] and their weights.
    mean_contact_force_n, std_contact_force_n, contact_loss_percent : ndarray, shape (m, n_speeds)
        Raw force statistics of the pantograph over the analysed section in every
        interval and at every speed [N, N, %].
    threshold_mm : float
        Replacement threshold [mm].
    months_to_threshold : float or None
        When the thinnest bin of the analysed section reaches the threshold [months],
        interpolated in the interval (constant rate); None if not within the horizon.
    current_per_strip_range_a : (float, float)
        Smallest and largest bin-mean current through one strip into one wire [A].
    """

    position_m: np.ndarray
    location_class: np.ndarray
    in_section: np.ndarray
    months: np.ndarray
    passes: np.ndarray
    worn_area_mm2: np.ndarray
    thickness_mm: np.ndarray
    worn_area_per_pass_mm2: np.ndarray
    speeds_kmh: tuple[float, ...]
    speed_weights: tuple[float, ...]
    mean_contact_force_n: np.ndarray
    std_contact_force_n: np.ndarray
    contact_loss_percent: np.ndarray
    threshold_mm: float
    months_to_threshold: float | None
    current_per_strip_range_a: tuple[float, float]

    def location_means(self, quantity: str = "worn_area_mm2") -> dict[str, np.ndarray]:
        """Mean of ``worn_area_mm2`` or ``thickness_mm`` per location class over time.

        Means over the analysed section's bins of each class (REFERENCE.md §5):
        ``support`` is "under suspension", ``midspan`` "at midspan". Each value has
        shape (m + 1,), in the unit of the quantity.
        """
        if quantity not in ("worn_area_mm2", "thickness_mm"):
            raise InputError(f"quantity must be worn_area_mm2 or thickness_mm, got {quantity!r}")
        values = getattr(self, quantity)[:, self.in_section]
        return class_means(values, self.location_class[self.in_section])

    def min_thickness_mm(self) -> np.ndarray:
        """Smallest residual thickness in the analysed section at every state [mm]."""
        return self.thickness_mm[:, self.in_section].min(axis=1)

    def history(self) -> pd.DataFrame:
        """One row per state: ``months``, ``passes``, worn area and thickness under
        suspension and at midspan [mm², mm], ``min_thickness_mm`` [mm]."""
        area = self.location_means("worn_area_mm2")
        thick = self.location_means("thickness_mm")
        return pd.DataFrame(
            {
                "months": self.months,
                "passes": self.passes,
                "worn_area_mm2_suspension": area["support"],
                "worn_area_mm2_midspan": area["midspan"],
                "thickness_mm_suspension": thick["support"],
                "thickness_mm_midspan": thick["midspan"],
                "min_thickness_mm": self.min_thickness_mm(),
            }
        )

    def profiles(self) -> pd.DataFrame:
        """Long table of the analysed section, one row per state and bin: ``months``,
        ``position_m``, ``location``, ``worn_area_mm2``, ``thickness_mm``,
        ``worn_area_per_pass_mm2`` (of the interval that ends there; NaN at month 0)."""
        sel = self.in_section
        n_states, n_bins = self.months.size, int(sel.sum())
        per_pass = np.vstack([np.full((1, n_bins), np.nan), self.worn_area_per_pass_mm2[:, sel]])
        return pd.DataFrame(
            {
                "months": np.repeat(self.months, n_bins),
                "position_m": np.tile(self.position_m[sel], n_states),
                "location": np.tile(self.location_class[sel], n_states),
                "worn_area_mm2": self.worn_area_mm2[:, sel].ravel(),
                "thickness_mm": self.thickness_mm[:, sel].ravel(),
                "worn_area_per_pass_mm2": per_pass.ravel(),
            }
        )


@dataclass(frozen=True, eq=False)
class _PassJob:
    catenary: Catenary
    pantograph: Pantograph
    settings: RunSettings
    wear_offset: ContactOffset
    height_irregularity: ContactOffset | None
    total_current_a: float
    bin_edges_m: np.ndarray
    terms: tuple[WearTerm, ...] | None
    electrical: ElectricalModel | None
    wires_per_contact: int
    simulator: Callable[..., SimulationResult]


@dataclass(frozen=True, eq=False)
class _PassOutcome:
    worn_area_mm2: np.ndarray
    mean_force_n: float
    std_force_n: float
    contact_loss_percent: float
    current_range_a: tuple[float, float]


def _one_pass(job: _PassJob) -> _PassOutcome:
    """Simulate one pass at one speed and turn it into worn area per bin."""
    result = job.simulator(
        job.catenary,
        job.pantograph,
        job.settings,
        wear_offset=job.wear_offset,
        height_irregularity=job.height_irregularity,
        progress=False,
    )
    # the evolution checks the fitted range once over all passes
    wear = simulated_pass_wear(
        result,
        job.total_current_a,
        job.bin_edges_m,
        terms=job.terms,
        electrical=job.electrical,
        wires_per_contact=job.wires_per_contact,
    )
    sampled = wear.sample_count > 0
    stats = result.statistics(0, filtered=False)
    return _PassOutcome(
        worn_area_mm2=wear.worn_area_mm2,
        mean_force_n=stats.mean_n,
        std_force_n=stats.std_n,
        contact_loss_percent=stats.contact_loss_percent,
        current_range_a=(
            float(np.min(wear.mean_current_a[sampled])),
            float(np.max(wear.mean_current_a[sampled])),
        ),
    )


def _sampled_loss(offset: ContactOffset | None, position_m: np.ndarray) -> np.ndarray:
    if offset is None:
        return np.zeros(position_m.size)
    # A survey's end values are held beyond its ends (no step where it stops), and a
    # slightly negative loss (measured above nominal, i.e. noise on a new wire) is 0.
    return np.maximum(np.interp(position_m, offset.position_m, offset.offset_mm), 0.0)


def _passes_to_threshold(
    worn_area_mm2: np.ndarray, per_pass_mm2: np.ndarray, threshold_area_mm2: float
) -> float:
    """Fewest passes until a bin's worn area reaches ``threshold_area_mm2`` (inf if never)."""
    remaining = threshold_area_mm2 - worn_area_mm2
    with np.errstate(divide="ignore", invalid="ignore"):
        passes = np.where(per_pass_mm2 > 0, remaining / per_pass_mm2, np.inf)
    return float(np.min(np.maximum(passes, 0.0))) if passes.size else math.inf


def evolve_wear(
    catenary: Catenary,
    pantograph: Pantograph,
    run_settings: RunSettings,
    evolution: EvolutionSettings,
    initial_thickness_loss: ContactOffset | None = None,
    height_irregularity: ContactOffset | None = None,
    terms: Sequence[WearTerm] | None = None,
    electrical: ElectricalModel | None = None,
    max_workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
    simulator: Callable[..., SimulationResult] = simulate,
) -> EvolutionResult:
    """Evolve the wear of the contact wire interval by interval (seed Fig. 10).

    Parameters
    ----------
    catenary, pantograph : the line and the pantograph (one or two strips).
    run_settings : simulation settings; its speed is replaced by each speed of
        ``evolution.speeds``.
    evolution : traffic, current, intervals and horizon.
    initial_thickness_loss : thickness loss at the start [mm] (e.g. nominal minus a
        survey's average thickness) at model positions [m]; a new wire by default.
    height_irregularity : installation height irregularity [mm] (positive: underside
        higher), constant over the evolution.
    terms : wear terms; the four of seed eq. 2 by default.
    electrical : two-strip circuit parameters; the defaults of
        :class:`cwa.wear.electrical.ElectricalModel` by default.
    max_workers : processes running the speeds of an interval in parallel (1: in
        this process).
    progress : called with (simulations done, simulations planned) after each one.
    simulator : the simulation, called as :func:`cwa.sim.simulate`; another function of
        that signature (picklable when ``max_workers`` > 1) replaces the physics, e.g.
        to test the loop on a known force history.

    Returns
    -------
    EvolutionResult

    Warns
    -----
    ExtrapolationWarning
        Speeds, static force per strip contact or bin currents per strip contact outside
        the range the wear coefficients were fitted on.
    """
    wire = wire_type(catenary.wire_type)
    threshold = (
        replacement_threshold_mm(wire) if evolution.threshold_mm is None else evolution.threshold_mm
    )
    if threshold >= wire.nominal_diameter_mm:
        raise InputError(
            f"the threshold ({threshold:g} mm) must be below the nominal thickness "
            f"({wire.nominal_diameter_mm:g} mm of {wire.name})"
        )
    if not isinstance(max_workers, int) or max_workers < 1:
        raise InputError(f"max_workers must be a positive integer, got {max_workers!r}")
    n_strips_total = pantograph.n_strips * evolution.wires_per_contact
    check_fitted_range(
        speed_kmh=np.asarray(evolution.speeds.speeds_kmh),
        static_force_n=pantograph.static_force_n / n_strips_total,
    )

    edges = bin_edges_m(evolution.bin_start_m, catenary.length_m, evolution.bin_length_m)
    position = 0.5 * (edges[:-1] + edges[1:])
    start, stop = catenary.analysed_section_m
    in_section = (position >= start) & (position <= stop)
    classes = location_classes(
        position, catenary.span_m, catenary.n_spans, catenary.dropper_positions_m
    )
    state = wire_state_from_thickness_loss(
        np.minimum(_sampled_loss(initial_thickness_loss, position), wire.nominal_diameter_mm),
        wire,
    )
    threshold_area = float(
        segment_area_mm2(wire.nominal_diameter_mm - threshold, wire.nominal_diameter_mm)
    )
    ends = interval_ends_months(evolution.interval_months, evolution.horizon_months)
    speeds = evolution.speeds
    weights = np.asarray(speeds.weights)
    jobs_total = ends.size * len(speeds.speeds_kmh)
    terms = None if terms is None else tuple(terms)

    months, passes, areas, thick, per_pass = (
        [0.0],
        [0.0],
        [state.worn_area_mm2],
        [state.thickness_mm],
        [],
    )
    stats = {"mean": [], "std": [], "loss": []}
    current_low, current_high = math.inf, -math.inf
    months_to_threshold = None
    if np.any(state.thickness_mm[in_section] <= threshold):
        months_to_threshold = 0.0

    executor = ProcessPoolExecutor(max_workers=max_workers) if max_workers > 1 else None
    done = 0
    try:
        for end in ends:
            t0 = months[-1]
            offset = ContactOffset(position, state.thickness_loss_mm)
            jobs = [
                _PassJob(
                    catenary,
                    pantograph,
                    dataclasses.replace(run_settings, speed_kmh=float(v)),
                    offset,
                    height_irregularity,
                    float(evolution.total_current_a),
                    edges,
                    terms,
                    electrical,
                    int(evolution.wires_per_contact),
                    simulator,
                )
                for v in speeds.speeds_kmh
            ]
            outcomes = []
            mapped = executor.map(_one_pass, jobs) if executor else map(_one_pass, jobs)
            for outcome in mapped:
                outcomes.append(outcome)
                done += 1
                if progress is not None:
                    progress(done, jobs_total)
            rate = np.tensordot(weights, np.stack([o.worn_area_mm2 for o in outcomes]), axes=1)
            for o in outcomes:
                current_low = min(current_low, o.current_range_a[0])
                current_high = max(current_high, o.current_range_a[1])
            stats["mean"].append([o.mean_force_n for o in outcomes])
            stats["std"].append([o.std_force_n for o in outcomes])
            stats["loss"].append([o.contact_loss_percent for o in outcomes])

            n_passes = evolution.passes_per_month * (end - t0)
            reached = False
            if months_to_threshold is None:
                needed = _passes_to_threshold(
                    state.worn_area_mm2[in_section], rate[in_section], threshold_area
                )
                if needed <= n_passes:
                    months_to_threshold = t0 + needed / evolution.passes_per_month
                    reached = True
            if reached and evolution.stop_at_threshold:
                n_passes = needed
                end = months_to_threshold
            state = add_wear(state, rate, n_passes, wire)
            months.append(float(end))
            passes.append(passes[-1] + n_passes)
            areas.append(state.worn_area_mm2)
            thick.append(state.thickness_mm)
            per_pass.append(rate)
            if reached and evolution.stop_at_threshold:
                break
            if evolution.stop_below_mm is not None and (
                np.min(state.thickness_mm[in_section]) < evolution.stop_below_mm
            ):
                break
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)

    check_fitted_range(current_per_strip_a=np.array([current_low, current_high]))
    return EvolutionResult(
        position_m=position,
        location_class=classes,
        in_section=in_section,
        months=np.asarray(months),
        passes=np.asarray(passes),
        worn_area_mm2=np.vstack(areas),
        thickness_mm=np.vstack(thick),
        worn_area_per_pass_mm2=np.vstack(per_pass),
        speeds_kmh=tuple(float(v) for v in speeds.speeds_kmh),
        speed_weights=tuple(float(w) for w in speeds.weights),
        mean_contact_force_n=np.asarray(stats["mean"]),
        std_contact_force_n=np.asarray(stats["std"]),
        contact_loss_percent=np.asarray(stats["loss"]),
        threshold_mm=float(threshold),
        months_to_threshold=months_to_threshold,
        current_per_strip_range_a=(current_low, current_high),
    )
