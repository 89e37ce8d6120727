"""Synthetic thickness surveys with a hidden effect: truth model → evolution → survey.

A *truth model* is the wear-evolution loop (:func:`cwa.wear.evolution.evolve_wear`) run
with a chosen set of wear terms (names from the effect catalogue,
:func:`cwa.compare.effects.builtin_effects`) and optional dynamic truths: a second
pantograph, a share of the traffic running toward decreasing position, concentrated
masses on the contact wire (``point_masses``, at survey positions), a mass at every
steady arm (``steady_arm_mass_kg``) and a contact wire whose pre-sag as built is not the
design's (``presag_m``). Its noise-free thickness after every year of traffic is binned
like a measuring coach does and given the artefacts of a real survey (:mod:`cwa.coach`),
as the bundled example does (:mod:`cwa.example_data`, REFERENCE.md §1): bins of 0.5 m
with the bin average and the bin minimum of a finer wire profile, a rough worn face that
puts the minimum below the average, the coach's own noise, rounding to 0.1 mm, a GPS
position offset per campaign and dropouts.

How the truth departs from a model a user would fit, and what each of its dynamic
truths does, is in :mod:`cwa.truth`.

All draws come from one seed (split by :class:`numpy.random.SeedSequence` into the
truth draws, the wire texture and the measurement) and are recorded in
:attr:`SyntheticSurvey.truth`.

Conventions and choices:

* Campaign k (k = 1…N) is measured after k years of traffic on a new wire; the
  evolution steps a year at a time (one simulation per truth speed and year).
* The new wire is not perfectly flat: a manufacturing texture of
  :data:`TEXTURE_RMS_MM` RMS, about a bin long, on top of :data:`INITIAL_LOSS_MM`,
  is the evolution's initial thickness loss. It persists and is what lets campaigns
  be aligned by correlation (:func:`cwa.analysis.alignment.align_survey`).
* Survey 0 m is the start of the analysed section (REFERENCE.md §5); bin j covers
  [j·Δx, (j+1)·Δx) and is reported at its centre. A campaign's offset ``shift_m`` is
  the distance added to its reported positions to bring them onto the true positions
  (the convention of :func:`cwa.analysis.alignment.align_series`); the first campaign
  has none.

Measured on the three preset scenarios of ``tests/test_synth_presets.py`` with two
seeds each (the test's and the test's + 100; Dutch line; C440 with contact loss and 30 %
reversed traffic; Dutch line with two pantographs): the RMS of (measured − true) yearly
average-thickness loss after alignment is 0.99–1.10 × the noise floor of
:func:`cwa.compare.noise_floor.yearly_loss_noise_floor` (0.97–1.17 × pair by pair), and
:func:`cwa.analysis.alignment.align_survey` recovers the campaign offsets within 0.08 m.
Much heavier wear (the hidden-effect trials) moves the worn pattern along the wire,
which the alignment follows and the floor cannot see (see
:mod:`cwa.compare.noise_floor`).
A four-year survey takes 8–18 s with two worker processes.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from cwa.coach import DEFAULT_ARTEFACTS, SurveyArtefacts, bin_profile, measure_campaigns
from cwa.compare.catalogue import select_effects
from cwa.compare.effects import builtin_effects, check_needs
from cwa.errors import InputError
from cwa.sim.model import Catenary, ContactOffset, Pantograph, RunSettings
from cwa.sim.results import SimulationResult
from cwa.sim.run import simulate
from cwa.survey import PLAUSIBLE_THICKNESS_MM
from cwa.truth import (
    DirectionalSimulator,
    TruthSettings,
    perturbation,
    speed_mix,
    term_parameters,
    truth_catenary,
    truth_height_irregularity,
    truth_terms,
)
from cwa.wear.evolution import EvolutionResult, EvolutionSettings, evolve_wear
from cwa.wear.per_pass import bin_edges_m
from cwa.wear.terms import ArcingWear
from cwa.wear.traffic import MONTHS_PER_YEAR
from cwa.wire import wire_type

#: Mean of the new wire's initial thickness loss [mm] and RMS of its texture [mm].
INITIAL_LOSS_MM = 0.05
TEXTURE_RMS_MM = 0.03


@dataclass(frozen=True)
class SyntheticTruth:
    """Noise-free truth behind a synthetic survey, on the survey's true bins.

    Attributes
    ----------
    position_m : ndarray, shape (n_bins,)
        Bin centres [m] in survey coordinates (true positions).
    years : ndarray of int, shape (n_years,)
    avg_loss_mm, min_loss_mm : ndarray, shape (n_years, n_bins)
        Thickness loss [mm] from the nominal thickness of the bin-average thickness and
        of the bin-minimum thickness (so ``min_loss_mm`` >= ``avg_loss_mm``).
    nominal_thickness_mm : float
        Thickness of the new wire [mm].
    shift_m : dict of int to float
        Distance [m] added to each campaign's reported positions to get the true ones.
    record : dict
        Everything else that made the survey (effects and their parameters, speeds and
        directions, uplift, current, traffic, seeds, artefact settings, warnings),
        JSON-ready.
    """

    position_m: np.ndarray
    years: np.ndarray
    avg_loss_mm: np.ndarray
    min_loss_mm: np.ndarray
    nominal_thickness_mm: float
    shift_m: dict[int, float]
    record: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The truth as a JSON-ready dictionary (arrays as nested lists)."""
        return {
            **self.record,
            "nominal_thickness_mm": self.nominal_thickness_mm,
            "years": [int(y) for y in self.years],
            "shift_m": {str(y): s for y, s in self.shift_m.items()},
            "position_m": self.position_m.tolist(),
            "avg_thickness_loss_mm": self.avg_loss_mm.tolist(),
            "min_thickness_loss_mm": self.min_loss_mm.tolist(),
        }


@dataclass(frozen=True, eq=False)
class SyntheticSurvey:
    """A synthetic survey, its truth and the evolution that made it.

    Attributes
    ----------
    survey : pandas.DataFrame
        Long format ``year``, ``position_m`` [m], ``avg_thickness_mm``,
        ``min_thickness_mm`` [mm], as delivered (reported positions, rounded, gaps).
    truth : SyntheticTruth
    evolution : EvolutionResult
        The truth model's evolution on the fine bins (state k = after k years).
    """

    survey: pd.DataFrame
    truth: SyntheticTruth
    evolution: EvolutionResult


def _texture(rng: np.random.Generator, n: int, points_per_bin: int) -> np.ndarray:
    """Zero-mean smooth noise of RMS :data:`TEXTURE_RMS_MM`, about a bin long [mm]."""
    kernel = np.hanning(2 * points_per_bin + 1)
    noise = np.convolve(rng.normal(0.0, 1.0, n), kernel / np.sqrt(np.sum(kernel**2)), "same")
    return TEXTURE_RMS_MM * noise


def synthesize_survey(
    catenary: Catenary,
    pantograph: Pantograph,
    run_settings: RunSettings,
    truth: TruthSettings,
    seed: int,
    artefacts: SurveyArtefacts = DEFAULT_ARTEFACTS,
    max_workers: int = 2,
    progress: Callable[[int, int], None] | None = None,
    simulator: Callable[..., SimulationResult] = simulate,
) -> SyntheticSurvey:
    """Make a survey of the analysed section from a truth model, with its truth.

    Parameters
    ----------
    catenary, pantograph : the line and the nominal pantograph.
    run_settings : simulation settings; speed, direction and pantograph count are set
        by the truth.
    truth : the truth model.
    seed : seed of every random draw; the same seed gives the same survey.
    artefacts : the measurement artefacts.
    max_workers : processes running the speeds of a year in parallel.
    progress : called with (simulations done, simulations planned).
    simulator : the simulation, as :func:`cwa.sim.simulate` (for tests).

    Returns
    -------
    SyntheticSurvey

    Raises
    ------
    InputError
        Bad truth settings, an effect needing a current that is not given, reverse
        traffic on a line without span-symmetric droppers, a second pantograph on a
        pantograph of several strips, a line too short for the section and offsets, a
        seed that is not a whole number >= 0, or a truth that wears a bin below the
        thinnest wire a survey may hold (``cwa.survey.PLAUSIBLE_THICKNESS_MM``).
    """
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        # numpy's SeedSequence takes only non-negative integers
        raise InputError(f"the seed must be a whole number >= 0, got {seed!r}")
    terms = truth_terms(truth.effects, truth.arc_k3_factor)
    available = {"passes"} | ({"current"} if truth.current_a is not None else set())
    check_needs(select_effects(truth.effects, builtin_effects()), available)
    if truth.reverse_share > 0 and not catenary.is_mirror_symmetric:
        raise InputError(
            "a reverse share needs droppers placed symmetrically in the span, got "
            f"{list(catenary.dropper_positions_m)} in {catenary.span_m:g} m"
        )
    wire = wire_type(catenary.wire_type)
    nominal = float(wire.nominal_diameter_mm)
    start_m, stop_m = catenary.analysed_section_m
    dx = artefacts.bin_length_m
    n_bins = int(math.floor((stop_m - start_m) / dx + 1e-9))
    max_shift = artefacts.shift_range_m[1]
    if start_m - max_shift < 0 or stop_m + max_shift > catenary.length_m:
        raise InputError(
            f"the analysed section {start_m:g}–{stop_m:g} m with offsets up to "
            f"{max_shift:g} m does not fit on the {catenary.length_m:g} m line"
        )

    design_presag_m = catenary.max_presag_m
    catenary = truth_catenary(catenary, truth, run_settings)

    truth_seq, texture_seq, survey_seq = np.random.SeedSequence(seed).spawn(3)
    rng = np.random.default_rng(truth_seq)
    speeds, reverse_speeds = speed_mix(rng, truth)
    uplift_factor = perturbation(rng)
    current_factor = perturbation(rng)
    current_a = 0.0 if truth.current_a is None else truth.current_a * current_factor
    truth_pantograph = dataclasses.replace(
        pantograph, static_force_n=pantograph.static_force_n * uplift_factor
    )
    n_pantographs = 2 if truth.second_pantograph else 1
    settings = dataclasses.replace(run_settings, n_pantographs=n_pantographs, reverse=False)

    fine_step = dx / artefacts.fine_per_bin
    edges = bin_edges_m(0.0, catenary.length_m, fine_step)
    fine_position = 0.5 * (edges[:-1] + edges[1:])
    texture_rng = np.random.default_rng(texture_seq)
    initial = np.maximum(
        INITIAL_LOSS_MM + _texture(texture_rng, fine_position.size, artefacts.fine_per_bin), 0.0
    )
    evolution_settings = EvolutionSettings(
        speeds=speeds,
        total_current_a=current_a,
        passes_per_month=truth.passes_per_month / n_pantographs,
        interval_months=MONTHS_PER_YEAR,
        horizon_months=MONTHS_PER_YEAR * truth.years,
        wires_per_contact=catenary.contact_wires,
        bin_length_m=fine_step,
        stop_at_threshold=False,
        # a wire thinner than any survey may hold ends the synthesis there, instead of
        # evolving every year asked for and then refusing the survey
        stop_below_mm=PLAUSIBLE_THICKNESS_MM[0],
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        evolution = evolve_wear(
            catenary,
            truth_pantograph,
            settings,
            evolution_settings,
            initial_thickness_loss=ContactOffset(fine_position, initial),
            height_irregularity=truth_height_irregularity(catenary, truth),
            terms=terms,
            max_workers=max_workers,
            progress=progress,
            simulator=DirectionalSimulator(reverse_speeds, simulator)
            if reverse_speeds
            else simulator,
        )

    _check_not_worn_through(evolution, truth, start_m)
    messages = sorted({str(w.message) for w in caught})
    if any(isinstance(t, ArcingWear) for t in terms) and not np.any(
        evolution.contact_loss_percent > 0
    ):
        messages.append("arcing is in the truth but no pass lost contact: it adds no wear")
    years = truth.first_year + np.arange(truth.years)
    if evolution.months_to_threshold is not None:
        # the synthesis does not stop there (stop_at_threshold=False): the trials want
        # heavy wear, and a survey past the limit is what the replacement decisions of
        # `cwa analyze` are for
        months = evolution.months_to_threshold
        campaign = truth.first_year - 1 + max(1, math.ceil(months / MONTHS_PER_YEAR - 1e-9))
        messages.append(
            f"the thinnest bin reaches the replacement threshold "
            f"({evolution.threshold_mm:.2f} mm) after {months:.0f} months of traffic, by the "
            f"{campaign} campaign; a line in service would be rewired there, the synthetic "
            "wire wears on"
        )
    bin_start = start_m + dx * np.arange(n_bins)
    thickness = evolution.thickness_mm[1:]
    true_bins = [bin_profile(fine_position, t, bin_start, artefacts) for t in thickness]
    avg_loss = nominal - np.array([b[0] for b in true_bins])
    min_loss = nominal - np.array([b[1] for b in true_bins])

    centres = dx * (np.arange(n_bins) + 0.5)
    survey, shifts = measure_campaigns(
        fine_position,
        thickness,
        years,
        bin_start,
        centres,
        artefacts,
        np.random.default_rng(survey_seq),
    )
    _check_readable(survey)

    effects_record = [
        {"effect": name, "term": type(term).__name__, "parameters": term_parameters(term)}
        for name, term in zip(truth.effects, terms, strict=True)
    ]
    record = {
        "effects": effects_record,
        "arc_k3_factor": truth.arc_k3_factor,
        "speed_kmh": truth.speed_kmh,
        "speed_spread_kmh": truth.speed_spread_kmh,
        "speeds_kmh": list(speeds.speeds_kmh),
        "speed_weights": list(speeds.weights),
        "reverse_speeds_kmh": list(reverse_speeds),
        "reverse_share": truth.reverse_share,
        "point_masses": [
            {"position_m": float(x_m), "mass_kg": float(m)} for x_m, m in truth.point_masses
        ],
        "added_steady_arm_mass_kg": truth.steady_arm_mass_kg,
        "design_presag_m": design_presag_m,
        "presag_m": catenary.max_presag_m,
        "height_irregularity_rms_mm": truth.height_irregularity_rms_mm,
        "nominal_current_a": truth.current_a,
        "current_a": current_a,
        "current_factor": current_factor,
        "nominal_static_force_n": pantograph.static_force_n,
        "static_force_n": truth_pantograph.static_force_n,
        "uplift_factor": uplift_factor,
        "second_pantograph": truth.second_pantograph,
        "trailing_distance_m": settings.trailing_distance_m if truth.second_pantograph else None,
        "passes_per_month": truth.passes_per_month,
        "trains_per_month": truth.passes_per_month / n_pantographs,
        "campaign_months": [float(m) for m in evolution.months[1:]],
        "seed": int(seed),
        "survey_origin_model_m": start_m,
        "initial_loss_mm": INITIAL_LOSS_MM,
        "texture_rms_mm": TEXTURE_RMS_MM,
        "artefacts": dataclasses.asdict(artefacts),
        "warnings": messages,
    }
    truth_out = SyntheticTruth(
        position_m=centres,
        years=years,
        avg_loss_mm=avg_loss,
        min_loss_mm=min_loss,
        nominal_thickness_mm=nominal,
        shift_m={int(y): s for y, s in zip(years, shifts, strict=True)},
        record=record,
    )
    return SyntheticSurvey(survey, truth_out, evolution)


def _check_not_worn_through(evolution, truth: TruthSettings, start_m: float) -> None:
    """Refuse a truth whose evolution stopped early, below the thinnest surveyable wire.

    ``start_m`` is the model position of the survey's 0 m.
    """
    states = evolution.months.size - 1
    if states >= truth.years:
        return
    last = evolution.thickness_mm[-1]
    section = np.flatnonzero(evolution.in_section)
    i = section[np.argmin(last[section])]
    depth = "through" if last[i] <= 0 else f"down to {last[i]:.2f} mm"
    raise InputError(
        f"the truth wears the wire {depth} at {evolution.position_m[i] - start_m:g} m by "
        f"the {truth.first_year + states - 1} campaign, below the "
        f"{PLAUSIBLE_THICKNESS_MM[0]:g} mm a survey may hold; give fewer passes or fewer years"
    )


def _check_readable(survey: pd.DataFrame) -> None:
    """Refuse a survey that :func:`cwa.survey.read_survey` would refuse.

    Enough traffic without current wears a hot spot nearly through in a few years (the
    Dutch line, 100 passes a day, no current: 1.3 mm a year on average, a bin down to
    0.6 mm in the third); no survey of that wire can exist, and analyse or compare would
    reject the file anyway, so it is not written.
    """
    low, _ = PLAUSIBLE_THICKNESS_MM
    for column in ("min_thickness_mm", "avg_thickness_mm"):
        values = survey[column].to_numpy(dtype=float)
        below = np.flatnonzero(np.isfinite(values) & (values < low))
        if below.size:
            i = below[np.argmin(values[below])]
            depth = "through" if values[i] <= 0 else f"down to {values[i]:g} mm"
            raise InputError(
                f"the truth wears the wire {depth} ({column} at "
                f"{survey['position_m'].iloc[i]:g} m in {survey['year'].iloc[i]}), below the "
                f"{low:g} mm a survey may hold; give fewer passes or fewer years"
            )
