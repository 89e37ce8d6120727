"""Hidden-effect trials on a single-track line whose traffic runs both ways (issue 5 item 6).

Traffic both ways wears the pattern in place, so the alignment keeps to the wire and the
survey's own noise floor is what its measurement error is, where the one-way trials of
tests/test_hidden_effects.py under-state it by up to 3.6× (the worn pattern moving
downstream). The base model has ``running_direction`` with its share fitted
(:func:`cwa.trial_scenarios.both_ways_trials`); a searched candidate runs both ways at that share.

Measured (benchmarks/bench_hidden_effects.py ``--both-ways``, 2026-12-15, with the floor
of that day: part 2 from a band-limited estimate of the resampling error, part 3
assuming 0.025 m; the base model at five speeds, :data:`cwa.trial_scenarios.BOTH_WAYS_SPEED_COUNT`;
both hidden effects meet every criterion of the issue, their premise also against the
actual measurement error):

* ``steady_arm_mass`` (6 kg at every arm, EN 50318 line, 1300 passes a month): share
  3.9× the floor (4.0× the measurement error), ranked first, significant, held-out
  RMSE 0.238 → 0.086 mm (−64 %) against a floor of 0.056 mm, truth 0.241 → 0.061 mm
  (−75 %); measurement error over the floor 0.97 on the whole survey (figures
  re-measured on 2026-12-20; 3.7×, 0.059 mm and 0.92 taken mid-change; 0.83 with
  the floor before 2026-12-15, which assumed each offset uncertain by 0.05 m where the
  alignment misses by 0.001–0.033 m);
* ``presag`` (the contact wire hung level where the line says 0.055 m of pre-sag,
  1800 passes a month): share 4.0× the floor and 4.8× the measurement error, ranked
  first, significant (0 m of pre-sag kept), held-out RMSE 0.254 → 0.065 mm (−74 %)
  against a floor of 0.069 mm, truth 0.232 → 0.038 mm (−84 %); measurement error over
  the floor 0.84 on the whole survey (0.69 before 2026-12-15; campaigns within 0.016 m
  of the wire, the white estimate 0.038 mm against the coach's 0.033 mm);
* nulls (the Dutch line at 2000 passes a month, half reversed, seeds 601–605 in the
  bench, 605 in the suite, :data:`NULL_SEEDS`):
  measurement error over the floor 0.86–0.98 on the whole survey, campaigns within
  0.022 m of the wire, no candidate significant in 25 fits. With three model speeds
  ``steady_arm_mass`` was significant on three of them (seeds 603–605): the model's
  miss at the supports of a spread that six truth speeds fill looked like a small mass
  at the arms.
"""

from __future__ import annotations

import functools

import pytest

from cwa.trial_scenarios import both_ways_null_trials, both_ways_trials
from cwa.trials import run_trial

pytestmark = pytest.mark.slow

TRIALS = {t.hidden: t for t in both_ways_trials()}
#: One of the five null seeds the bench runs (0 of 25 fits significant there): each
#: null trial both ways costs ≈ 165 s on two cores (five speeds each way), and the
#: suite must stay under 30 minutes. 605 has a campaign half a bin off the grid.
NULL_SEEDS = (605,)


@functools.cache
def _result(hidden: str):
    return run_trial(TRIALS[hidden])


@functools.cache
def _null(seed: int):
    (trial,) = both_ways_null_trials([seed])
    return run_trial(trial)


@pytest.mark.parametrize("hidden", list(TRIALS))
def test_the_hidden_effect_meets_every_criterion_on_a_line_run_both_ways(hidden):
    result = _result(hidden)
    figures = (
        result.share_ratio,
        result.rank,
        result.significant,
        result.rmse_before_mm,
        result.rmse_after_mm,
        result.floor_mm,
        result.truth_cut,
    )
    assert result.share_ratio >= 3.0, figures
    assert result.ranked_first, figures
    assert result.error_falls, figures
    assert result.truth_falls, figures


@pytest.mark.parametrize(
    "name",
    [f"null{seed}" for seed in NULL_SEEDS] + list(TRIALS),
)
def test_where_the_pattern_wears_in_place_the_floor_is_the_measurement_error(name):
    # the 20 %, over the whole survey (measured 0.83–0.98)
    result = _null(int(name[4:])) if name.startswith("null") else _result(name)
    ratio = result.measurement_error_total_mm / result.floor_total_mm
    assert 0.8 <= ratio <= 1.2, ratio


def test_no_hidden_effect_gives_at_most_one_significant_candidate_on_a_line_run_both_ways():
    # the allowance, one false alarm over five seeds, held on this one
    found = []
    for seed in NULL_SEEDS:
        found += [(seed, name) for name in _null(seed).significant]
    assert len(found) <= 1, found
