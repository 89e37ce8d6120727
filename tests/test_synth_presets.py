"""Synthetic surveys of the 600 m / 360 m analysed sections of the presets: they read back,
analyse, align, and their measurement noise is what the comparison's noise floor says.

Each scenario runs the full simulator for four yearly campaigns (≈ 30 s), so the module
is marked slow.
"""

from __future__ import annotations

import numpy as np
import pytest

from cwa.analysis.alignment import align_survey
from cwa.analyze import analyze_survey
from cwa.compare.noise_floor import yearly_loss_noise_floor
from cwa.compare.scores import yearly_loss_mm
from cwa.sim.presets import get_preset
from cwa.survey import read_survey
from cwa.synth import synthesize_survey
from cwa.truth import TruthSettings

pytestmark = pytest.mark.slow

SCENARIOS = {
    # the seed's Dutch line: friction under current, one direction
    "dutch": (
        "dutch-1.5kv",
        TruthSettings(
            effects=("mechanical", "current_lubrication"),
            speed_kmh=120.0,
            speed_spread_kmh=3.0,
            years=4,
            passes_per_month=3000.0,
            current_a=1000.0,
        ),
        11,
    ),
    # C440 at 200 km/h has contact loss: all four terms, arcing scaled, 30 % reversed
    "c440": (
        "c440-3kv",
        TruthSettings(
            effects=("mechanical", "current_lubrication", "joule", "arcing"),
            speed_kmh=200.0,
            speed_spread_kmh=3.0,
            years=4,
            passes_per_month=3000.0,
            current_a=2000.0,
            reverse_share=0.3,
        ),
        12,
    ),
    # trains with two pantographs 200 m apart
    "dutch-two-pantographs": (
        "dutch-1.5kv",
        TruthSettings(
            effects=("mechanical", "current_lubrication"),
            speed_kmh=120.0,
            years=4,
            passes_per_month=6000.0,
            current_a=1000.0,
            second_pantograph=True,
        ),
        13,
    ),
}


@pytest.fixture(scope="module", params=sorted(SCENARIOS))
def synthetic(request, tmp_path_factory):
    preset_name, truth, seed = SCENARIOS[request.param]
    preset = get_preset(preset_name)
    made = synthesize_survey(
        preset.catenary, preset.pantograph, preset.settings(), truth, seed=seed, max_workers=2
    )
    path = tmp_path_factory.mktemp(request.param) / "survey.csv"
    made.survey.to_csv(path, index=False)
    return made, read_survey(path)


def test_reads_back_and_analyses(synthetic):
    made, survey = synthetic
    assert sorted(set(survey["year"])) == [2021, 2022, 2023, 2024]
    (findings,) = analyze_survey(survey)
    # the analysis sees the truth's wear: its mean loss rate is the truth's over the
    # campaigns to within the survey's resolution over three years (0.1 mm / 3 years)
    true_rate = np.polyfit(np.arange(4), made.truth.avg_loss_mm.mean(axis=1), 1)[0]
    rate = findings.trends["avg"].mean_loss.rate_mm_per_year
    assert rate == pytest.approx(true_rate, abs=0.1 / 3)


def test_alignment_recovers_the_campaign_offsets(synthetic):
    made, survey = synthetic
    (series,) = align_survey(survey)
    for year, shift in made.truth.shift_m.items():
        assert series.shift_m[year] == pytest.approx(shift, abs=0.25), year


def test_noise_floor_matches_the_actual_measurement_error(synthetic):
    made, survey = synthetic
    (series,) = align_survey(survey)
    truth = made.truth
    index = np.searchsorted(truth.position_m, series.position_m - 1e-6)
    on_truth = (index < truth.position_m.size) & np.isclose(
        truth.position_m[np.minimum(index, truth.position_m.size - 1)], series.position_m
    )
    # the aligned grid is the first campaign's, which is the truth's (no offset)
    assert on_truth.mean() > 0.95
    true_loss = np.diff(truth.avg_loss_mm, axis=0)[:, index[on_truth]]
    error = yearly_loss_mm(series)[:, on_truth] - true_loss
    actual = float(np.sqrt(np.nanmean(error**2)))
    floor = yearly_loss_noise_floor(series).total_mm
    # issue 5: the noise floor must match the actual RMS within 20 %
    assert actual == pytest.approx(floor, rel=0.2)
