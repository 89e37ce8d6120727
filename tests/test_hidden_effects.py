"""Issue 5 item 6: the diagnosis finds effects hidden in synthetic surveys.

Each trial (:mod:`cwa.trials`) synthesises a survey from a truth = base model + one
hidden effect (its own seed, truth speeds drawn inside the spread, uplift and current
perturbed, its own measurement noise, campaign offsets), aligns it through a file and
compares it with the base model without the effect, every other effect a candidate.
The criteria are the issue's, untouched:

* the hidden effect's share of the loss is at least 3× the noise floor (a property of
  the scenario, checked so that a weakened scenario cannot pass unnoticed);
* it is ranked first and significant (held-out RMSE down by more than two bootstrap
  SE and BIC better);
* adding it cuts the held-out RMSE against the measurement by ≥ 40 % to within 2× the
  noise floor, and against the noise-free truth by ≥ 60 %.

The premise is checked against the noise floor, as the issue words it. Since
2026-12-15 the floor (:mod:`cwa.compare.noise_floor`) estimates the resampling error bin by
bin and assumes 0.025 m of offset uncertainty; it is the measurement error (0.90–1.03
of it) on the surveys whose worn pattern stays on the wire (arcing, joule,
running_direction), but on the others, heavily worn one way, the worn pattern moves
along the wire and the alignment follows it: 1.18–3.61× (see
``test_what_the_floor_misses_on_heavy_wear_is_the_worn_pattern_moving``). On a
single-track line whose traffic runs both ways the pattern does not move, the floor is
the measurement error (0.83–0.98), and a steady-arm mass and a level-hung contact wire
(pre-sag) meet every criterion against it (tests/test_hidden_effects_both_ways.py).
The arcing trial is compared on 1.5 m blocks of bins, where the compared quantity is
the mean loss of a block and the floor that of block means (below).

The issue asks for arcing, joule, running_direction and two dynamic effects of our
choice: ``steady_arm_mass`` and ``presag``. Measured with ``python
benchmarks/bench_hidden_effects.py --both-ways`` on 2026-12-15 and again on
2026-12-20 (1468 s), which gave the same figures but for the EN 50318 trials, given here
as measured that day:

* ``joule``: share 3.5× the floor, ranked first and significant, held-out RMSE 0.154 →
  0.054 mm (−65 %) against a floor of 0.054 mm, truth 0.148 → 0.023 mm (−85 %);
* ``running_direction``: 4.1×, 0.265 → 0.085 mm (−68 %), floor 0.062, truth 0.256 →
  0.072 mm (−72 %);
* ``steady_arm_mass`` (6 kg at every arm, 800 passes a month): 3.9×, 0.209 → 0.089 mm
  (−58 %), floor 0.056, truth 0.205 → 0.058 mm (−72 %);
* ``presag`` (the contact wire hung level where the EN 50318 line says 0.055 m of
  pre-sag, 800 passes a month, ≈ 0.24 mm a year): 4.8×, ranked first and significant
  (0 m kept), 0.183 → 0.095 mm (−48 %), truth 0.167 → 0.035 mm (−79 %), but the floor
  of the held-out pair is 0.044 mm against a measurement error of 0.080 mm there (the
  pattern moving, 0.11–0.25 m off the wire), so the RMSE after is 2.1× the floor, not
  within 2× (a strict xfail). On the line run both ways pre-sag meets every criterion.
  Before 2026-12-15, with its floor at 0.053 mm, seeds 531–534 met every criterion too
  (shares 3.6–4.1×, cuts 54–56 %, truth cuts 81–83 %); twice the design (0.11 m) was
  found as well (0.11 m kept, first, significant, cut 42 %) but with a truth cut of
  37 % (campaigns 0.15–0.24 m off the wire, which the fit learns);
* ``arcing``, calibrated and scored on 1.5 m blocks of bins (``cwa compare
  --score-block-m 1.5``, :data:`cwa.trial_scenarios.ARCING_SCORE_BLOCK_M`): share 4.0× the floor
  of block means (0.230 against 0.057 mm, which is 0.93 of the actual error), ranked
  first and significant, 0.245 → 0.078 mm (−68 %) against a held-out floor of 0.055 mm
  (1.43×), truth 0.228 → 0.055 mm (−76 %). Why blocks: on the survey's bins the share is
  2.1× the floor (0.267 against 0.126 mm), whatever the arc term's scale. The arc loss
  sits in some fifteen pits of 1.5–2 mm a year, one to three bins wide, with 13 % of
  its variance above half the bins' Nyquist wavenumber; resampled onto the grid their
  bins err by a good part of their loss (the floor's resampling part is 0.13 and
  0.09 mm of its 0.14 and 0.11 mm per pair on seed 501, and the floor is 1.03 of the
  actual error). Over a few bins that error cancels faster than the loss: share over
  the actual error 2.04, 2.79, 3.69 and 4.16 for 0.5, 1, 1.5 and 2 m blocks. The floor
  of block means (:meth:`cwa.compare.noise_floor.PairNoise.block_mean_mm`) keeps the
  coherent parts' signs so that they cancel as the error does; it is 1.04, 1.17, 0.93
  and 1.00 of the actual error at those lengths on seed 501. On seeds 520–524 at
  1.5 m the share is 3.5–4.9× the floor and the effect is first and significant on all
  five; every criterion is met on 521, 522 and 524, while 520 (RMSE after 2.03× the
  floor, truth cut 51 %) and 523 (truth cut 56 %) miss; the floor is 0.74–1.03 of the
  actual error (0.74 on 522 and 523, where the bins' floor is 0.96 and 0.92: fifteen
  pits are few draws, and over three bins their signed resampling estimate cancels
  less than their error). Tried first on seed 501 to widen the pits on bins, all below
  3×: k3 × 6e6 with the high irregularity (4 mm RMS) 2.6×, not found (the model's
  speeds miss the truth's arcs there); k3 × 9e6 2.4× (truth cut 59 %); k3 × 1.2e7 wears
  the wire through; with the truth drawing nine speeds instead of three
  (``TruthSettings.speed_count``) 2.24× (cut 49 %, truth 58 %), and with 3.5 or 4 mm of
  irregularity 2.41× and 2.38× (both found); traffic at 200 ± 10 km/h, truth and model,
  2.28×; 230 and 250 km/h 1.53× and 2.01×, not found; the EN 50318 line at 300 km/h
  (one strip, every contact loss an arc) 1.68×. Resampling the campaigns by the
  band-limited interpolation instead of bin overlap does not help either (actual error
  0.131 → 0.134 mm): the pits alias either way.

``concentrated_mass``, the second dynamic effect tried before ``presag``, is kept:
ranked first and significant, it meets both cuts (0.187 → 0.077 mm, −59 %, truth −66 %)
but misses the premise, with a share of 2.9× the floor (a strict xfail; a heavier mass
or more traffic raises the floor with the share, :func:`cwa.trial_scenarios.standard_trials`).
``second_pantograph`` and ``speed_spread``, the dynamic effects tried first, are kept
as trials too. They miss the cuts, and the bench runs them (:data:`BENCH_ONLY`): the
suite must stay under 30 minutes.

The arcing scenario (every truth RMSE here is taken over the bins, or blocks, of the
RMSE against the measurement, those the held-out pair measures: 707 of the 720 bins
where the truth is on the grid) is a C440 in poor condition, with an
installation height irregularity of 3 mm RMS (the documented profile,
:mod:`cwa.wear.irregularity`; "high" is 4 mm) that the comparison is given as
measured, k3 × 6e6 in the truth and nine model speeds across 200 ± 3 km/h. The
irregularity is what spreads the arcs: on a straight wire the whole pantograph leaves
the wire in at most 0.8 % of the C440 bins in one pass (180–250 km/h, static force
40–90 N, a worn texture of up to 0.4 mm RMS; 1.4 % for a trailing pantograph at
190–220 km/h) and in at most 1.8 % on the one-strip lines (EN 50318 and 2015 benchmark
at 250–320 km/h, the Dutch line at 120–160 km/h, uplift down to 40 %). With 3 mm of
irregularity it does in 4 % of the C440 bins. On a straight wire the arc loss sat in
five pits 6–7 m after the supports, which lost 1.4–3.2 mm a year and were narrower
than a bin: the measured loss was up to 1.6 mm off the truth there. The cut was 27 %
(truth 31 %), never significant, and 45 % (54 %) even with the truth's own wire and
traffic given to the model. Evaluating the wear terms on 0.1 m sub-bins did not help
(27 %) and was not kept.

What limits the arcing truth cut is the truth's own speeds: contact loss is so sensitive
to speed that the three speeds the truth draws inside 200 ± 3 km/h leave a pattern of
arcs of their own, which no model without those speeds can know. On seed 524 the
correlation of the model's arc loss with the truth's is 0.90 with five model speeds,
0.91 with seven and 0.95 with the truth's three speeds, uplift and current given
(truth cut 54 %, 57 % and 68 %); the uplift and current alone change nothing. Nine
evenly spaced speeds approximate the spread's mean best and raise the truth cut by
1.5–4.6 points on every seed tried, so the trial's model runs nine. Over seeds 501 and
520–524 (``--only arcing --seeds 501,520,...,524``, 266 s), scored on bins, the effect is
ranked first and significant on all six; with the floor before 2026-12-15 every criterion was met on
501, 521 and 522, exactly the seeds where the premise then held (a share of at least
3× that floor); the other three had shares of 2.6–2.97× and truth cuts of 43–57 %.
With five speeds it was significant on four, and every criterion was met on two.

* ``second_pantograph`` and ``speed_spread`` are ranked first and significant, but the
  heavy traffic that gives them a share of 3× the floor (they change each pass's wear by
  only 10–30 %) makes the wear pattern migrate downstream by 0.2–0.4 m a year; the
  correlation alignment follows the pattern rather than the wire, so the measured loss
  carries an error of 2.6× (spread) and 4.9× (second pantograph) the noise floor of the
  held-out pair and the cuts are 19 % and 14 %. The alignment is not the whole story:
  aligned with the synthesis's own offsets (``run_trial(..., truth_offsets=True)``,
  measurement error then 0.6× and 0.6× the floor before 2026-12-15) the cuts are still
  only 29 % and 32 % (truth 28 % and 33 %). The model itself misses at this wear: in
  experiments outside the suite, drawing seven truth speeds instead of three raised the
  perfectly aligned second-pantograph cut to 42 %, giving the model the truth's exact
  speeds too to 45 %, and running it on the noise-free truth state as well to 58 %; what
  is left is the truth's 0.1 m wire against the model's 0.5 m bins, at 220 km/h where
  the trailing pantograph's force is sensitive to both.

The trials were sized on their own seed. On other seeds (``python
benchmarks/bench_hidden_effects.py --only NAME --seeds ...``, measured 2026-12-14,
with the floor's central gradient, the floor before 2026-12-15 and the scenarios
before their resizing):
``joule`` and ``running_direction`` meet every criterion on all of 520–524;
``steady_arm_mass`` on 4 of 520–524 and on 508, and the two seeds that miss (509, 522)
have a share of only 2.6× the floor, below the issue's premise for the test;
``concentrated_mass`` is the marginal one: its share reaches 3× the floor only on its
own seed (2.2–2.8× on the others), it meets every criterion on 3 of the seven seeds
510–512, 520–522 and 524 (510, 511, 521), and on 523 the search is not run (no local
feature stands out). What varies is the survey's noise floor (0.046–0.12 mm)
and the measurement error the alignment leaves (up to 1.5× the floor), more than the
model's fit.

Arcing was also tried where contact loss has a structural cause the model knows (a 6 kg
steady arm in the line description of truth and model alike, contact loss then after
every support): cuts of 8–20 % on C440 and 13 % on the EN 50318 line, truth 24–45 %.

Folded on the span (:mod:`cwa.compare.periodicity`), the base model's residual repeats
span after span where the hidden effect is alike in every span (joule,
running_direction, steady_arm_mass, presag: ω² 0.87–0.94, periodic part at least the
floor, 2.4–3.2× it before 2026-12-15) and does not with arcing at the line's
irregularity (ω² 0.16).

With no hidden effect, at most one candidate in total is significant over five seeds.
With a concentrated mass hidden and left out of the candidates, the failure list
locates it within ±5 m and no candidate is significant.

Each trial takes a quarter of a minute to a minute on two cores, so all are ``slow``.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from cwa.trial_scenarios import mass_trial, null_trials, removal_trial, standard_trials
from cwa.trials import run_trial

pytestmark = pytest.mark.slow

#: The suite runs every standard trial but ``second_pantograph`` and ``speed_spread``,
#: which miss the cuts (above): the suite must stay under 30 minutes.
#: ``benchmarks/bench_hidden_effects.py`` runs them and prints their figures.
BENCH_ONLY = ("second_pantograph", "speed_spread")
STANDARD = {t.hidden: t for t in standard_trials() if t.hidden not in BENCH_ONLY}

CUT_MISSES = {
    "presag": (
        "heavy traffic: the pattern moves and the alignment follows it; the held-out "
        "floor (0.044 mm) under-states its measurement error (0.080 mm), so the RMSE "
        "after (0.095 mm, cut 48 %, truth cut 79 %) is 2.1× the floor; met both ways "
        "(tests/test_hidden_effects_both_ways.py)"
    ),
}
SIGNIFICANCE_MISSES: dict[str, str] = {}
SHARE_MISSES = {
    "concentrated_mass": (
        "share 2.9× the floor; a heavier mass or more traffic raises the floor with the "
        "share (see cwa.trial_scenarios)"
    ),
}


@functools.cache
def _result(hidden: str):
    return run_trial(STANDARD[hidden])


NULL_SEEDS = (601, 602, 603, 604, 605)


@functools.cache
def _null(seed: int):
    (trial,) = null_trials([seed])
    return run_trial(trial)


def _figures(result) -> str:
    return (
        f"share {result.share_mm:.4f} mm = {result.share_ratio:.2f}× floor, rank {result.rank}"
        f", significant {result.significant}, RMSE {result.rmse_before_mm:.4f} → "
        f"{result.rmse_after_mm:.4f} mm (floor {result.floor_mm:.4f}, measurement error "
        f"{result.measurement_error_mm:.4f}), truth RMSE {result.truth_before_mm:.4f} → "
        f"{result.truth_after_mm:.4f} mm"
    )


def _marked(names, misses):
    return [
        pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=misses[n]))
        if n in misses
        else n
        for n in names
    ]


@pytest.mark.parametrize("hidden", _marked(STANDARD, SHARE_MISSES))
def test_hidden_effect_share_is_at_least_three_noise_floors(hidden):
    result = _result(hidden)
    assert result.share_ratio >= 3.0, _figures(result)


@pytest.mark.parametrize("hidden", list(STANDARD))
def test_hidden_effect_is_ranked_first(hidden):
    result = _result(hidden)
    assert result.rank == 1, _figures(result)


@pytest.mark.parametrize("hidden", _marked(STANDARD, SIGNIFICANCE_MISSES))
def test_hidden_effect_is_significant(hidden):
    result = _result(hidden)
    assert result.ranked_first, _figures(result)


@pytest.mark.parametrize("hidden", _marked(STANDARD, CUT_MISSES))
def test_adding_the_hidden_effect_cuts_the_error(hidden):
    result = _result(hidden)
    assert result.error_falls, _figures(result)
    assert result.truth_falls, _figures(result)


@pytest.mark.parametrize("hidden", ["joule", "running_direction", "steady_arm_mass", "presag"])
def test_an_effect_alike_in_every_span_leaves_a_residual_that_repeats_with_the_span(hidden):
    # the base model's residual folded on the span (cwa.compare.periodicity): measured
    # ω² 0.87–0.94 against the 0.3 the rule asks, its periodic part 2.4–3.2× the floor
    comparison = _result(hidden).comparison
    span = comparison.periodicity.span
    assert span.repeats, (span.omega2, span.p_value)
    assert span.periodic_rms_mm >= comparison.noise.pair_mm[-1]


def test_arcing_at_the_irregularity_leaves_a_residual_that_does_not_repeat_with_the_span():
    # the arcs follow the line's height irregularity, not the span: measured ω² 0.16
    span = _result("arcing").comparison.periodicity.span
    assert not span.repeats, (span.omega2, span.p_value)


def test_no_hidden_effect_gives_at_most_one_significant_candidate_over_five_seeds():
    found = []
    for seed in NULL_SEEDS:
        found += [(seed, name) for name in _null(seed).significant]
    assert len(found) <= 1, found


@pytest.mark.parametrize(
    "name",
    [f"null{seed}" for seed in NULL_SEEDS] + list(STANDARD),
)
def test_what_the_floor_misses_on_heavy_wear_is_the_worn_pattern_moving(name):
    """The noise floor under-states these surveys' measurement error by up to 3.6×.

    The cause: the worn pattern moves along the wire and the alignment follows it.
    The offsets the noise-free loss alone gives the campaigns
    (cwa.analysis.alignment.loss_induced_shift_m) must be where the alignment left
    them (0.1–0.5 m off the wire), to 0.03 m (measured: within 0.026 m), and with
    them as further misalignments the floor must match the whole survey's measurement
    error within the issue's 20 % (measured 0.90–1.18×). The floor itself cannot
    use them: they need the noise-free loss, which a survey does not have (see
    cwa.compare.noise_floor). Where the pattern stays (arcing, joule, running_direction) the
    offsets are near 0 and the floor is the error either way.
    """
    result = _null(int(name[4:])) if name.startswith("null") else _result(name)
    for year, error in result.offset_error_m.items():
        assert result.loss_offset_m[year] == pytest.approx(error, abs=0.03), year
    ratio = result.measurement_error_total_mm / result.floor_with_loss_offsets_mm
    assert 0.8 <= ratio <= 1.2, ratio


def test_a_mass_left_out_of_the_catalogue_is_located_by_the_failures():
    trial = removal_trial()
    result = run_trial(trial)
    ((mass_m, _),) = trial.truth.point_masses
    failures = result.comparison.failures
    assert "concentrated_mass" not in [c.effect for c in result.comparison.candidates]

    def distance(f):
        return max(f.start_m - mass_m, mass_m - f.end_m, 0.0)

    assert failures and min(map(distance, failures)) <= 5.0, (mass_m, failures)
    # the largest failure is the mass's too: the head rings after it, so it lies a few
    # metres downstream (measured 1.9 m); anywhere else on the 600 m would be a miss
    largest = max(failures, key=lambda f: abs(f.residual_mm) * (f.end_m - f.start_m + 0.5))
    assert distance(largest) <= 10.0, largest
    # and no other candidate claims it
    assert result.significant == (), _figures(result)


def test_a_hidden_mass_is_found_by_the_search_when_it_is_a_candidate():
    """The removal trial's survey, ``concentrated_mass`` now a candidate.

    The search must find the mass (within a metre, the mass within a factor of two) and
    rank it first. Its significance is not asserted: a mass changes ≈ 25 of the 1200
    bins, so it lowers the held-out RMSE of the whole line by 0.032 mm against two
    bootstrap SE of 0.043 mm (measured), although BIC improves by 1100.
    """
    trial = mass_trial()
    result = run_trial(trial)
    ((mass_m, mass_kg),) = trial.truth.point_masses
    found = result.comparison.searched["concentrated_mass"]
    assert abs(found["position_m"] - mass_m) <= 1.0, found
    assert 0.5 * mass_kg <= found["mass_kg"] <= 2.0 * mass_kg, found
    assert result.rank == 1, _figures(result)
    candidate = result.comparison.candidates[0]
    assert candidate.verdict.delta_rmse_mm > 0 and candidate.verdict.delta_criterion < 0


def test_the_alignment_check_flags_the_migrating_pattern_of_heavy_traffic():
    """On the one-way pre-sag survey the alignment followed the worn pattern.

    Measured: the alignment put campaigns 2–4 0.11, 0.18 and 0.25 m short of where they
    were; the chain of the base model's forecasts puts them 0.21, 0.34 and 0.46 m
    further on, and the floor of the held-out pair with those offsets is 0.132 mm
    against a measurement error of 0.080 mm, where the survey's own floor says 0.044 mm.
    The check over-shoots here because the base model misses the hidden effect, whose
    forecast moves the pattern faster (docs/noise-floor.md, section 1); on the
    second-pantograph survey (the bench) it came to 0.35 mm against an error of 0.42 mm
    and an own floor of 0.105 mm.
    """
    result = _result("presag")
    comparison = result.comparison
    offsets = np.cumsum(list(comparison.alignment_check_m.values()))
    assert offsets.size == 3 and np.all(offsets > 0.1), offsets
    assert sum("lines up" in note for note in comparison.warnings) == 3
    # each pair's floor with the check is well above its own: a note for each
    assert sum(note.startswith("pair ") for note in comparison.warnings) == 3
    # the survey's own floor under-states the error, the check does not
    checked = float(comparison.noise_with_alignment_check.pair_mm[-1])
    assert result.floor_mm < result.measurement_error_mm < checked
    # on the joule survey the pattern moves 0.05 m in three years: neither warning
    notes = _result("joule").comparison.warnings
    assert not any("lines up" in note or note.startswith("pair ") for note in notes)
