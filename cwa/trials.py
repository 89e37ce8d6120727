"""Hidden-effect trials: does the diagnosis find an effect that was hidden in the truth?

A trial (issue 5 item 6) synthesises a survey (:func:`cwa.synth.synthesize_survey`)
from a truth = base model + one hidden effect, aligns it as a user's survey is aligned
(through a file, :func:`cwa.analysis.alignment.align_survey`) and compares it
(:func:`cwa.compare.run.compare_survey`) with the base model *without* the effect,
every other effect of the catalogue a candidate. It reports:

* the hidden effect's **share** of the loss: the RMS over all intervals and bins of the
  noise-free yearly loss with it minus without it. The *twin* truth without it has the
  same seed and the same random draws (:func:`twin_of`), so the difference is the
  effect alone;
* the **noise floor** of the survey (:func:`cwa.compare.noise_floor.yearly_loss_noise_floor`),
  over all pairs (against the share) and of the held-out pair (against the RMSE);
* the **measurement error** the floor estimates, RMS of (measured − noise-free) loss,
  of the held-out pair and over all pairs, and where the alignment left each campaign
  against where the noise-free loss alone moves it
  (:func:`cwa.analysis.alignment.loss_induced_shift_m`), with the floor those offsets
  give: what the floor misses on heavily worn surveys, and why;
* the hidden effect's **rank** among the candidates and whether it is significant,
  every candidate reported significant, and the held-out RMSE before and after adding
  it, against the measurement and against the noise-free truth (over the same bins,
  those the held-out pair measures).

The criteria of issue 5 (:class:`TrialResult`): ranked first and significant; adding
it cuts the held-out RMSE by at least 40 % to within 2× the noise floor; against the
noise-free truth by at least 60 %. A null trial (no hidden effect) counts the
candidates reported significant; a *removal* trial hides an effect that is left out of
the candidates, and asks whether the failure list finds it and no candidate claims it.

The scenarios of :func:`standard_trials` are the ones the test suite runs and
``benchmarks/bench_hidden_effects.py`` prints; :func:`both_ways_trials` and
:func:`both_ways_null_trials` put the same questions on a single-track line whose
traffic runs both ways, where the noise floor holds on heavily worn surveys too.
"""

from __future__ import annotations

import dataclasses
import functools
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cwa.analysis.alignment import AlignedSeries, align_survey, loss_induced_shift_m
from cwa.compare.dynamic import dynamic_effects
from cwa.compare.effects import builtin_effects
from cwa.compare.noise_floor import yearly_loss_noise_floor
from cwa.compare.run import Comparison, compare_survey
from cwa.compare.scores import block_means, loss_scores
from cwa.compare.simulations import CompareCase
from cwa.sim.presets import get_preset
from cwa.survey import read_survey
from cwa.synth import (
    SyntheticSurvey,
    TruthSettings,
    synthesize_survey,
    truth_height_irregularity,
)
from cwa.wear.evolution import speed_spread

#: Campaigns of every trial: three intervals, two to calibrate on and one to score.
YEARS = 4
#: Speed spread of the base model and of most truths [km/h] (the seed's 200 ± 3).
BASE_SPREAD_KMH = 3.0
#: Reverse share and speed spread of a twin that keep the truth's random draws while
#: adding no traffic of their own [-], [km/h].
TWIN_REVERSE_SHARE = 1e-12
TWIN_SPREAD_KMH = 1e-9


@dataclass(frozen=True)
class Trial:
    """One scenario: the truth, its twin without the hidden effect, the base model.

    Attributes
    ----------
    hidden : str
        The effect hidden in the truth ("" for a null trial).
    preset : str
        Catenary and pantograph preset.
    truth : TruthSettings
    twin : TruthSettings or None
        The truth without the hidden effect, same draws (None for a null trial).
    base_spread_kmh : float
        Speed spread of the base model [km/h] (0: one speed).
    seed : int
    candidates : tuple of str or None
        Effects tried; None for the whole catalogue but the base model's.
    speed_count : int
        Speeds of the base model across its spread (``cwa compare --speed-count``).
    baseline : tuple of str
        Effects of the base model (``cwa compare --effects``).
    score_block_m : float or None
        Block length of the calibration and scores (``cwa compare --score-block-m``);
        the share, the truth RMSE and the measurement error are then taken on the same
        blocks. None: every bin.
    """

    hidden: str
    preset: str
    truth: TruthSettings
    twin: TruthSettings | None
    base_spread_kmh: float
    seed: int
    candidates: tuple[str, ...] | None = None
    speed_count: int = 3
    baseline: tuple[str, ...] = ("mechanical",)
    score_block_m: float | None = None


def twin_of(truth: TruthSettings, hidden: str) -> TruthSettings:
    """The truth without ``hidden``, keeping every random draw of ``truth``."""
    if hidden == "running_direction":
        return dataclasses.replace(truth, reverse_share=TWIN_REVERSE_SHARE)
    if hidden == "second_pantograph":
        return dataclasses.replace(truth, second_pantograph=False)
    if hidden == "speed_spread":
        return dataclasses.replace(truth, speed_spread_kmh=TWIN_SPREAD_KMH)
    if hidden == "concentrated_mass":
        return dataclasses.replace(truth, point_masses=())
    if hidden == "steady_arm_mass":
        return dataclasses.replace(truth, steady_arm_mass_kg=0.0)
    if hidden == "presag":
        return dataclasses.replace(truth, presag_m=None)
    if hidden in truth.effects:
        return dataclasses.replace(truth, effects=tuple(e for e in truth.effects if e != hidden))
    raise ValueError(f"no twin for hidden effect {hidden!r}")


@dataclass(frozen=True)
class TrialResult:
    """What a trial measured (see the module docstring).

    Attributes
    ----------
    trial : Trial
    share_mm : float
        RMS of the hidden effect's share of the yearly loss [mm] (NaN for a null trial).
    floor_total_mm, floor_mm : float
        Noise floor over all pairs and of the held-out pair [mm].
    rank : int or None
        1-based rank of the hidden effect among the candidates (None if not tried).
    significant : tuple of str
        Candidates reported significant.
    rmse_before_mm, rmse_after_mm : float
        Held-out RMSE against the measurement of the base model and with the hidden
        effect added [mm] (``after`` NaN if not tried).
    truth_before_mm, truth_after_mm : float
        The same against the noise-free truth [mm], over the same bins (those the
        held-out pair measures).
    measurement_error_mm : float
        RMS of the held-out pair's (measured − noise-free) loss [mm]: what the floor
        estimates.
    measurement_error_total_mm : float
        The same over every pair [mm]: what ``floor_total_mm`` estimates.
    offset_error_m : dict of int to float
        Each campaign's estimated offset less the synthesis's own [m]: where the
        alignment left it off the wire (0 for the reference).
    loss_offset_m : dict of int to float
        The offset the noise-free loss alone gives each campaign
        (:func:`cwa.analysis.alignment.loss_induced_shift_m`) [m]: the part of
        ``offset_error_m`` the worn pattern's movement explains.
    floor_with_loss_offsets_mm : float
        The noise floor over every pair with ``loss_offset_m`` as further misalignments
        (:func:`cwa.compare.noise_floor.yearly_loss_noise_floor`) [mm]: the floor with the
        alignment error it cannot see from the thickness supplied.
    comparison : Comparison
    seconds : float
        Wall time of the trial [s].
    """

    trial: Trial
    share_mm: float
    floor_total_mm: float
    floor_mm: float
    rank: int | None
    significant: tuple[str, ...]
    rmse_before_mm: float
    rmse_after_mm: float
    truth_before_mm: float
    truth_after_mm: float
    measurement_error_mm: float
    measurement_error_total_mm: float
    offset_error_m: dict[int, float]
    loss_offset_m: dict[int, float]
    floor_with_loss_offsets_mm: float
    comparison: Comparison
    seconds: float

    @property
    def share_ratio(self) -> float:
        """Share over the noise floor of all pairs [-]."""
        return self.share_mm / self.floor_total_mm

    @property
    def share_over_error(self) -> float:
        """Share over the actual measurement error of all pairs [-]: the premise as it
        would read with a noise floor that matched that error."""
        return self.share_mm / self.measurement_error_total_mm

    @property
    def rmse_cut(self) -> float:
        """Relative cut of the held-out RMSE against the measurement [-]."""
        return 1.0 - self.rmse_after_mm / self.rmse_before_mm

    @property
    def truth_cut(self) -> float:
        """Relative cut of the held-out RMSE against the noise-free truth [-]."""
        return 1.0 - self.truth_after_mm / self.truth_before_mm

    @property
    def ranked_first(self) -> bool:
        """Ranked first and significant."""
        return self.rank == 1 and self.trial.hidden in self.significant

    @property
    def error_falls(self) -> bool:
        """Held-out RMSE cut by ≥ 40 % to within 2× the held-out noise floor."""
        return self.rmse_cut >= 0.4 and self.rmse_after_mm <= 2.0 * self.floor_mm

    @property
    def truth_falls(self) -> bool:
        """RMSE against the noise-free truth cut by ≥ 60 %."""
        return self.truth_cut >= 0.6


def _synth(trial: Trial, truth: TruthSettings, workers: int) -> SyntheticSurvey:
    return _synthesized(trial.preset, truth, trial.seed, workers)


# The survey of a (line, truth, seed) is the same whatever the candidates compared with
# it: the removal and mass trials share theirs, truth and twin (≈ 20 s on two cores).
# Callers only read it.
@functools.lru_cache(maxsize=2)
def _synthesized(
    preset_name: str, truth: TruthSettings, seed: int, workers: int
) -> SyntheticSurvey:
    preset = get_preset(preset_name)
    return synthesize_survey(
        preset.catenary,
        preset.pantograph,
        preset.settings(),
        truth,
        seed=seed,
        max_workers=workers,
    )


def aligned_survey(
    made: SyntheticSurvey, directory: Path, truth_offsets: bool = False
) -> AlignedSeries:
    """The synthetic survey aligned as a user's would be: written, read, aligned.

    With ``truth_offsets`` the campaigns are placed with the offsets the synthesis
    applied (perfect alignment) instead of estimated ones: a diagnostic that separates
    what the alignment costs from what the model misses.
    """
    path = directory / "survey.csv"
    made.survey.to_csv(path, index=False)
    known = made.truth.shift_m if truth_offsets else None
    (series,) = align_survey(read_survey(path), known_shift_m=known)
    return series


def truth_on_series(made: SyntheticSurvey, series: AlignedSeries) -> np.ndarray:
    """Noise-free yearly loss [mm], shape (intervals, bins), on the aligned grid.

    The aligned grid is the first campaign's, which carries no offset, so its bins are
    the truth's bins; bins off the truth's grid are NaN.
    """
    truth = made.truth
    yearly = np.diff(truth.avg_loss_mm, axis=0)
    index = np.clip(np.searchsorted(truth.position_m, series.position_m - 1e-6), 0, None)
    index = np.minimum(index, truth.position_m.size - 1)
    on = np.isclose(truth.position_m[index], series.position_m)
    out = np.full((yearly.shape[0], series.position_m.size), np.nan)
    out[:, on] = yearly[:, index[on]]
    return out


def compare_case(trial: Trial, speed_count: int = 3, wire_profile: str = "pits") -> CompareCase:
    """The base model a user would set up for the trial's line and traffic.

    ``speed_count`` speeds span the base spread (:func:`cwa.wear.evolution.speed_spread`);
    ``wire_profile`` is :attr:`cwa.compare.simulations.CompareCase.wire_profile`.
    """
    preset = get_preset(trial.preset)
    return CompareCase(
        catenary=preset.catenary,
        pantograph=preset.pantograph,
        run_settings=preset.settings(),
        speeds=speed_spread(trial.truth.speed_kmh, trial.base_spread_kmh, speed_count),
        passes_per_year=12.0 * trial.truth.passes_per_month,
        current_a=trial.truth.current_a,
        wires_per_contact=preset.catenary.contact_wires,
        wire_profile=wire_profile,
        height_irregularity=truth_height_irregularity(preset.catenary, trial.truth),
    )


def run_trial(
    trial: Trial,
    workers: int = 2,
    directory: Path | None = None,
    truth_offsets: bool = False,
    speed_count: int | None = None,
    wire_profile: str = "pits",
) -> TrialResult:
    """Synthesise, align, compare and score one trial.

    ``truth_offsets`` aligns with the synthesis's own campaign offsets
    (:func:`aligned_survey`); the issue's criteria apply to the default, estimated ones.
    ``speed_count`` (default: the trial's) and ``wire_profile`` set the base model's
    speeds and simulated wire (:func:`compare_case`).
    """
    if speed_count is None:
        speed_count = trial.speed_count
    start = time.perf_counter()
    made = _synth(trial, trial.truth, workers)
    bin_m = float(made.truth.position_m[1] - made.truth.position_m[0])
    block = 1 if trial.score_block_m is None else round(trial.score_block_m / bin_m)
    share = float("nan")
    if trial.twin is not None:
        twin = _synth(trial, trial.twin, workers)
        difference = np.diff(made.truth.avg_loss_mm, axis=0) - np.diff(
            twin.truth.avg_loss_mm, axis=0
        )
        share = float(np.sqrt(np.mean(block_means(difference, block) ** 2)))
    with tempfile.TemporaryDirectory(dir=directory) as tmp:
        series = aligned_survey(made, Path(tmp), truth_offsets)
    comparison = compare_survey(
        series,
        compare_case(trial, speed_count, wire_profile),
        list(trial.baseline),
        candidates=trial.candidates,
        max_workers=workers,
        score_block_m=trial.score_block_m,
    )
    base = comparison.final.result
    # the held-out RMSE against the truth is taken over the bins of the one against the
    # measurement: those the held-out pair measures (the grid's ends and the dropouts
    # carry a prediction but no measurement to have calibrated or judged it on), and on
    # the comparison's blocks
    true = truth_on_series(made, series)
    unmeasured = ~np.isfinite(comparison.measured_mm)
    true_blocks = block_means(np.where(unmeasured, np.nan, true), block)

    def truth_rmse(predicted_mm: np.ndarray) -> float:
        predicted = block_means(np.where(unmeasured[-1], np.nan, predicted_mm[-1]), block)
        return loss_scores(true_blocks[-1], predicted).rmse_mm

    names = [c.effect for c in comparison.candidates]
    rank = names.index(trial.hidden) + 1 if trial.hidden in names else None
    after = truth_after = float("nan")
    if rank is not None:
        hidden = comparison.candidates[rank - 1].result
        after = hidden.scores.rmse_mm
        truth_after = truth_rmse(hidden.predicted_mm)
    error = block_means(comparison.measured_mm, block) - true_blocks
    offset_error = {
        int(y): float(series.shift_m[int(y)] - made.truth.shift_m.get(int(y), 0.0))
        for y in series.years
    }
    loss_offset = loss_induced_shift_m(series, true)
    years = [int(y) for y in series.years]
    # the floor's convention: each campaign's distance to the wire against the one before
    relative = {
        years[k]: -(loss_offset[years[k]] - loss_offset[years[k - 1]]) for k in range(1, len(years))
    }
    return TrialResult(
        trial=trial,
        share_mm=share,
        floor_total_mm=float(comparison.floor_total_mm),
        floor_mm=float(comparison.floor_pair_mm[-1]),
        rank=rank,
        significant=tuple(c.effect for c in comparison.candidates if c.verdict.significant),
        rmse_before_mm=float(base.scores.rmse_mm),
        rmse_after_mm=float(after),
        truth_before_mm=truth_rmse(base.predicted_mm),
        truth_after_mm=float(truth_after),
        measurement_error_mm=float(np.sqrt(np.nanmean(error[-1] ** 2))),
        measurement_error_total_mm=float(np.sqrt(np.nanmean(error**2))),
        offset_error_m=offset_error,
        loss_offset_m=loss_offset,
        floor_with_loss_offsets_mm=yearly_loss_noise_floor(
            series, relative_shift_m=relative
        ).block_total_mm(block),
        comparison=comparison,
        seconds=time.perf_counter() - start,
    )


def catalogue_without(*names: str) -> tuple[str, ...]:
    """Every effect of the built-in catalogue but ``names`` and the base ``mechanical``."""
    every = [*builtin_effects(), *dynamic_effects()]
    return tuple(n for n in every if n not in names and n != "mechanical")


#: The arcing trial's line: a C440 in poor condition, with an installation height
#: irregularity of this RMS [mm] (the documented profile, cwa.wear.irregularity; "high"
#: is 4 mm), which the comparison is given as measured; the truth's factor on k3 [-];
#: the base model's speeds across 200 ± 3 km/h (``--speed-count``). Contact loss is so
#: sensitive to speed that the three speeds the truth draws inside the spread leave a
#: pattern of arcs of their own; the model's best guess is the mean over the whole
#: spread, which nine evenly spaced speeds approximate better than five (truth cuts
#: 1.5–4.6 points higher on seeds 501 and 520–524, every one significant).
ARCING_IRREGULARITY_RMS_MM = 3.0
ARCING_K3_FACTOR = 6.0e6
ARCING_SPEED_COUNT = 9
#: Block length the arcing trial is calibrated and scored on [m] (``cwa compare
#: --score-block-m``): three bins, over which the arc pits' measurement error averages
#: down (see :func:`standard_trials`).
ARCING_SCORE_BLOCK_M = 1.5


#: Removal trial: a mass hidden at this survey position [m] (between two droppers) [kg].
REMOVAL_MASS = (313.6, 13.0)


#: The Dutch line's base truth: mechanical wear at 120 ± 3 km/h, 1000 A, 2000 passes
#: a month (≈ 0.8 mm a year).
DUTCH_BASE = dict(
    effects=("mechanical",),
    speed_kmh=120.0,
    speed_spread_kmh=BASE_SPREAD_KMH,
    years=YEARS,
    passes_per_month=2000.0,
    current_a=1000.0,
)


#: The EN 50318 line's base truth for the mass trials: mechanical wear at its design
#: speed 300 ± 3 km/h, 500 A, 600 passes a month.
EN50318_BASE = dict(
    effects=("mechanical",),
    speed_kmh=300.0,
    speed_spread_kmh=BASE_SPREAD_KMH,
    years=YEARS,
    passes_per_month=600.0,
    current_a=500.0,
)


def standard_trials() -> list[Trial]:
    """The hidden-effect scenarios of issue 5 item 6.

    Each was sized so that the hidden effect's share of the loss is at least 3× the
    noise floor (measured shares in ``benchmarks/bench_hidden_effects.py``;
    concentrated_mass falls short, below); the traffic is heavy where the effect is a
    small part of each pass's wear:

    * ``arcing``: C440 at 200 ± 3 km/h, 1000 A, 3000 passes a month, on a line in poor
      condition: an installation height irregularity of 3 mm RMS
      (:data:`ARCING_IRREGULARITY_RMS_MM`), which the comparison is given as measured
      and which makes the whole pantograph leave the wire in ≈ 4 % of the bins (on a
      straight wire ≤ 1 %, in pits narrower than a bin that neither survey nor model
      resolves). The truth scales k3 by 6e6 (:data:`ARCING_K3_FACTOR`; with Table 2's
      k3 the arc term is ≈ 1e-7 of the others, REFERENCE.md §3); the arcs that wear are
      those where the whole pantograph leaves the wire (a strip flying alone hands its
      current to the other, :class:`cwa.wear.terms.ArcingWear`). Three campaigns; the
      base model runs nine speeds (``--speed-count 9``), since contact loss is
      sensitive to speed. The arc pits, one to three bins wide, carry a measurement
      error bin by bin of the order of their loss (the share is 2.1× the floor of
      bins, whatever k3), which averages down over a few bins faster than the loss:
      the comparison is calibrated and scored on 1.5 m blocks
      (:data:`ARCING_SCORE_BLOCK_M`, ``--score-block-m 1.5``), against the floor of
      block means (share 4.0× it on this seed);
    * ``joule``: C440 at 200 ± 3 km/h, 4000 A (1000 A per strip contact, the top of
      the fitted range), 6000 passes a month: the heating is largest where the force
      is low, unlike friction;
    * ``running_direction``: the Dutch line at 120 ± 3 km/h, 1000 A, 2300 passes a
      month, half of them reversed;
    * the dynamic effects on the EN 50318 line at 300 ± 3 km/h (its design speed, above
      the wear coefficients' fitted 160–200 km/h, which the comparison warns of), 500 A.
      The two chosen for the issue's "two of your choice": ``steady_arm_mass``, 6 kg at
      every steady arm (a heavy steel registration arm and its clamps; the presets
      carry none), 800 passes a month; and ``presag``, a contact wire hung without the
      design's 0.055 m of pre-sag (dropper lengths set for a level wire), 800 passes a
      month (≈ 0.24 mm a year between campaigns; the held-out pair's measurement error
      is 1.8× its floor, the pattern moving on this line too). Kept as a trial
      too, ``concentrated_mass``,
      15 kg at the support at survey 60 m (a heavy fitting at a registration point; a
      mass between droppers spreads its loss over the span, and the search, which
      looks for a local feature, is then not run), 600 passes a month. Its share is
      2.9× the floor (2.7× before 2026-12-15): a heavier mass or more traffic raises
      the floor with the share (with the earlier floor, 18 kg: 2.7×; 800 passes: 3.0×
      but a truth cut of 59.8 %; 16 kg at 800 passes 3.01× on this seed, 2.5–2.9× on
      seeds 511–514, two of which the search does not run; 1000 passes wear the wire
      through). On this short, heavily worn survey the
      residual of the model without a mass already has a local feature at the
      support (contrast 5.8–12.9 against the 10 the search asks for, 9.1–10.2 with the
      mass), so the search's trigger cannot tell the mass from the model's miss there;
    * ``second_pantograph``: C440 at 220 ± 3 km/h (the trailing pantograph's wave
      interaction grows with speed), 28 000 passes a month, every train with two
      pantographs 200 m apart;
    * ``speed_spread``: C440, truth speeds inside 200 ± 15 km/h, 24 000 passes a month;
      the base model runs at 200 km/h only.

    Where the hidden effect is not the speed spread, the base model runs at the truth's
    v ± 3 km/h, so ``speed_spread`` is not a candidate there.
    """
    c440 = dict(speed_kmh=200.0, speed_spread_kmh=BASE_SPREAD_KMH, years=YEARS)
    arcing = TruthSettings(
        effects=("mechanical", "arcing"),
        passes_per_month=3000.0,
        current_a=1000.0,
        arc_k3_factor=ARCING_K3_FACTOR,
        height_irregularity_rms_mm=ARCING_IRREGULARITY_RMS_MM,
        **{**c440, "years": 3},
    )
    joule = TruthSettings(
        effects=("mechanical", "joule"), passes_per_month=6000.0, current_a=4000.0, **c440
    )
    reverse = TruthSettings(**{**DUTCH_BASE, "passes_per_month": 2300.0}, reverse_share=0.5)
    second = TruthSettings(
        effects=("mechanical",),
        passes_per_month=28000.0,
        current_a=1000.0,
        second_pantograph=True,
        **{**c440, "speed_kmh": 220.0},
    )
    spread = TruthSettings(
        effects=("mechanical",),
        passes_per_month=24000.0,
        current_a=1000.0,
        **{**c440, "speed_spread_kmh": 15.0},
    )
    steady_arm = TruthSettings(
        **{**EN50318_BASE, "passes_per_month": 800.0}, steady_arm_mass_kg=6.0
    )
    mass = TruthSettings(**EN50318_BASE, point_masses=((60.0, 15.0),))
    presag = TruthSettings(**{**EN50318_BASE, "passes_per_month": 800.0}, presag_m=0.0)
    cases = [
        ("arcing", "c440-3kv", arcing, BASE_SPREAD_KMH, 501, ARCING_SPEED_COUNT),
        ("joule", "c440-3kv", joule, BASE_SPREAD_KMH, 502, 3),
        ("running_direction", "dutch-1.5kv", reverse, BASE_SPREAD_KMH, 503, 3),
        ("second_pantograph", "c440-3kv", second, BASE_SPREAD_KMH, 504, 3),
        ("speed_spread", "c440-3kv", spread, 0.0, 505, 3),
        ("steady_arm_mass", "en50318-2002", steady_arm, BASE_SPREAD_KMH, 506, 3),
        ("presag", "en50318-2002", presag, BASE_SPREAD_KMH, 530, 3),
        ("concentrated_mass", "en50318-2002", mass, BASE_SPREAD_KMH, 510, 3),
    ]
    blocks = {"arcing": ARCING_SCORE_BLOCK_M}
    return [
        Trial(
            hidden,
            preset,
            truth,
            twin_of(truth, hidden),
            base_spread,
            seed,
            None,
            count,
            score_block_m=blocks.get(hidden),
        )
        for hidden, preset, truth, base_spread, seed, count in cases
    ]


#: The base model of a line whose traffic runs both ways: the direction share fitted.
BOTH_WAYS_BASELINE = ("mechanical", "running_direction")
#: Share of a single-track line's passes running toward decreasing position [-].
BOTH_WAYS_SHARE = 0.5
#: Speeds of the base model across its spread on a line run both ways. The truth's
#: reversed passes run at speeds drawn on their own, six speeds in all; three model
#: speeds leave a force pattern at the supports that a small mass at the arms absorbs
#: (steady_arm_mass significant on null seeds 603–605, held-out RMSE lower by
#: 0.0067–0.0078 mm against two bootstrap SE of 0.0040–0.0054 mm), five leave none
#: significant (0.0007–0.0017 mm against 0.0030–0.0051 mm on the same seeds).
BOTH_WAYS_SPEED_COUNT = 5


def both_ways_trials() -> list[Trial]:
    """Hidden-effect trials on a single-track line, half of its traffic running each way.

    The truth runs half of its passes reversed (at speeds drawn on their own, as
    :mod:`cwa.synth` does) and the base model has ``running_direction``
    (:data:`BOTH_WAYS_BASELINE`), its share fitted, at five speeds across its spread
    (:data:`BOTH_WAYS_SPEED_COUNT`); a searched candidate then runs its variants both
    ways at that share (:func:`cwa.compare.search.fitted_reverse_share`).
    Traffic both ways wears the pattern in place instead of moving it downstream, so
    the alignment keeps to the wire and the survey's own noise floor is what its
    measurement error is, even where the wear is heavy.

    * ``steady_arm_mass``: the EN 50318 line at 300 ± 3 km/h, 500 A, 6 kg at every
      steady arm as in :func:`standard_trials`, 1300 passes a month (with the floor
      before 2026-12-15 the share of the hidden mass was 2.5× it at 800 passes, 3.0× at
      1100).
    * ``presag``: the same line's contact wire hung level where the line says 0.055 m
      of pre-sag, as in :func:`standard_trials`, 1800 passes a month (a share of 2.8×
      the floor before 2026-12-15 at 1400 passes).
    """
    sam = TruthSettings(
        **{**EN50318_BASE, "passes_per_month": 1300.0},
        steady_arm_mass_kg=6.0,
        reverse_share=BOTH_WAYS_SHARE,
    )
    presag = TruthSettings(
        **{**EN50318_BASE, "passes_per_month": 1800.0},
        presag_m=0.0,
        reverse_share=BOTH_WAYS_SHARE,
    )
    return [
        Trial(
            hidden,
            "en50318-2002",
            truth,
            twin_of(truth, hidden),
            BASE_SPREAD_KMH,
            seed,
            speed_count=BOTH_WAYS_SPEED_COUNT,
            baseline=BOTH_WAYS_BASELINE,
        )
        for hidden, truth, seed in (("steady_arm_mass", sam, 506), ("presag", presag, 530))
    ]


def both_ways_null_trials(seeds: Sequence[int]) -> list[Trial]:
    """Truth = the base model on the Dutch line (:data:`DUTCH_BASE`), half run reversed."""
    truth = TruthSettings(**DUTCH_BASE, reverse_share=BOTH_WAYS_SHARE)
    return [
        Trial(
            "",
            "dutch-1.5kv",
            truth,
            None,
            BASE_SPREAD_KMH,
            seed,
            speed_count=BOTH_WAYS_SPEED_COUNT,
            baseline=BOTH_WAYS_BASELINE,
        )
        for seed in seeds
    ]


def mass_trial() -> Trial:
    """The removal trial's survey with ``concentrated_mass`` among the candidates."""
    return dataclasses.replace(removal_trial(), candidates=None)


def removal_trial() -> Trial:
    """A 13 kg mass on the Dutch line, left out of the candidates (issue 5 item 6)."""
    truth = TruthSettings(**DUTCH_BASE, point_masses=(REMOVAL_MASS,))
    return Trial(
        "concentrated_mass",
        "dutch-1.5kv",
        truth,
        twin_of(truth, "concentrated_mass"),
        BASE_SPREAD_KMH,
        507,
        candidates=catalogue_without("concentrated_mass"),
    )


def null_trials(seeds: Sequence[int]) -> list[Trial]:
    """Truth = base model (:data:`DUTCH_BASE`)."""
    truth = TruthSettings(**DUTCH_BASE)
    return [Trial("", "dutch-1.5kv", truth, None, BASE_SPREAD_KMH, seed) for seed in seeds]
