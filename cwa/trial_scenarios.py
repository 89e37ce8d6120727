"""The hidden-effect scenarios of issue 5 item 6, run by :func:`cwa.trials.run_trial`.

:func:`standard_trials` are the ones the test suite runs and
``benchmarks/bench_hidden_effects.py`` prints: each hides one effect of the catalogue
in the truth of a line chosen so that the effect has something to act on (contact loss
for arcing, low-force regions for joule, ...). :func:`null_trials` hide nothing,
:func:`mass_trial` and :func:`removal_trial` hide a concentrated mass (the latter with
``concentrated_mass`` left out of the candidates), and :func:`both_ways_trials` and
:func:`both_ways_null_trials` put the same questions on a single-track line whose
traffic runs both ways, where the noise floor holds on heavily worn surveys too.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from cwa.trials import BASE_SPREAD_KMH, YEARS, Trial, catalogue_without, twin_of
from cwa.truth import TruthSettings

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
