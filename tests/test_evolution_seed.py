"""The c440-3kv wear evolution against the seed's findings (wear-model-bucca §5).

The criterion is the direction of each effect (issue 4). The cases are leaner than the
seed's 36 months at 200 ± 3 km/h, so that the suite stays short: one speed (200 km/h)
and a few months. ``benchmarks/bench_evolve.py`` runs the full 36-month cases and
prints the magnitudes. Two of the seed's directions are not reproduced by the present
simulator and wear model; they are recorded as strict expected failures, so that a
change that reproduces them shows up as a failing test to be turned into a plain one.
"""

from __future__ import annotations

import warnings

import pytest

from cwa.sim.presets import get_preset
from cwa.wear.evolution import EvolutionSettings, evolve_wear
from cwa.wear.irregularity import LEVEL_RMS_MM, installation_irregularity
from cwa.wear.terms import ExtrapolationWarning
from cwa.wear.traffic import passes_per_month, speed_spread

pytestmark = pytest.mark.slow

PRESET = get_preset("c440-3kv")


def _evolve(interval_months: float, horizon_months: float, level: str = "none"):
    cat = PRESET.catenary
    irregularity = None
    if level != "none":
        irregularity = installation_irregularity(cat.length_m, cat.span_m, LEVEL_RMS_MM[level])
    settings = EvolutionSettings(
        speeds=speed_spread(200.0, 0.0),
        total_current_a=2000.0,
        passes_per_month=passes_per_month(passes_per_day=100),
        interval_months=interval_months,
        horizon_months=horizon_months,
        wires_per_contact=2,
    )
    with warnings.catch_warnings():
        # the c440 static force per strip contact (22.5 N) is below the rig's 60–90 N
        warnings.simplefilter("ignore", ExtrapolationWarning)
        result = evolve_wear(
            cat,
            PRESET.pantograph,
            PRESET.settings(200.0),
            settings,
            height_irregularity=irregularity,
        )
    means = result.location_means()
    return means["support"][-1], means["midspan"][-1]


@pytest.fixture(scope="module")
def by_level():
    return {level: _evolve(2.0, 4.0, level) for level in ("none", "low", "high")}


def test_high_irregularity_raises_wear_over_low(by_level):
    """Seed: high irregularity ≈ +35–40 % worn area over low, at both sections."""
    for where in (0, 1):
        assert by_level["high"][where] > 1.05 * by_level["low"][where]


def test_low_irregularity_barely_changes_wear(by_level):
    """Seed: low irregularity changes the worn area by less than 10 % against none."""
    for where in (0, 1):
        assert abs(by_level["low"][where] / by_level["none"][where] - 1.0) < 0.10


@pytest.mark.xfail(
    strict=True,
    reason="seed: 20–30 % more wear under suspension than at midspan, from the force "
    "variation of the stiffer wire there; here, on a new wire at 200 km/h and 2000 A, the "
    "bin-mean force per strip and wire is 36.2 N under suspension and 37.8 N at midspan "
    "(a dropper of the assumed layout sits at midspan), neither window loses contact, and "
    "a pass wears 3.89 against 4.00 ·1e-6 mm² (mostly the Joule term, 3.36 against 3.43), "
    "so midspan wears ≈ 5 % more after 36 months (benchmarks/bench_evolve.py). Evaluating "
    "the terms sample by sample instead of on bin means leaves it at −3 %; the direction "
    "turns only with assumed inputs changed (a 2 kg steady-arm mass, assumed 0: +14 %)",
)
def test_suspension_wears_more_than_midspan(by_level):
    suspension, midspan = by_level["none"]
    assert suspension > midspan


@pytest.mark.xfail(
    strict=True,
    reason="seed: 6-month intervals give ≈ +20 % worn area under suspension after 36 "
    "months; here the wear barely changes the contact force, so 2- and 6-month "
    "intervals agree within 0.1 % (benchmarks/bench_evolve.py), and still do at ten "
    "times the traffic (1000 passes a day, over 2 mm worn off the thinnest bin)",
)
def test_six_month_intervals_overestimate_wear():
    fine = _evolve(2.0, 12.0)
    coarse = _evolve(6.0, 12.0)
    assert coarse[0] > 1.02 * fine[0]
