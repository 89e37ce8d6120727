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

The scenarios themselves (the lines, traffic and hidden effects the test suite runs and
``benchmarks/bench_hidden_effects.py`` prints) are in :mod:`cwa.trial_scenarios`.
"""

from __future__ import annotations

import dataclasses
import functools
import tempfile
import time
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
from cwa.synth import SyntheticSurvey, synthesize_survey
from cwa.truth import TruthSettings, truth_height_irregularity
from cwa.wear.traffic import speed_spread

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

    ``speed_count`` speeds span the base spread (:func:`cwa.wear.traffic.speed_spread`);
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
