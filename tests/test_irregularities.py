"""Tests of local-irregularity detection, tracking and decisions on synthetic surveys.

The synthetic surveys follow the seed's description (Wang et al. 2018 §2, §4;
REFERENCE.md §1): 0.5 m bins, 12 mm new, a mean loss of ≈ 0.09 mm/year, a dropper
ripple of 5.5 m and a span pattern of 60 m of a few tenths of a mm, bin noise,
minimum = average − a positive bin-minimum effect, 0.1 mm rounding, dropouts, a
sub-bin alignment error per campaign, and planted local spots 1–3 m long near the
registration arms (every 120 m) growing 0.1–0.3 mm/year.
"""

from dataclasses import dataclass

import numpy as np
import pytest

from cwa.analysis.irregularities import (
    RATE_BASIS_CI,
    RATE_BASIS_NONE,
    RATE_BASIS_POINT,
    TABLE_COLUMNS,
    DetectionSettings,
    detect_local_wear,
    find_irregularities,
    irregularities_table,
)
from cwa.errors import InputError

DX_M = 0.5
THRESHOLD_MM = 9.2  # AC-100 DB minimum, REFERENCE.md §3
SUB = 10  # sub-samples per bin for the bin average and minimum of a planted spot


@dataclass
class Planted:
    centre_m: float
    length_m: float
    depth_year1_mm: float
    growth_mm_per_year: float


@dataclass
class Surveys:
    position_m: np.ndarray
    years: np.ndarray
    min_thickness_mm: np.ndarray
    avg_thickness_mm: np.ndarray
    noiseless_min_mm: np.ndarray
    planted: list


def _spot_profile(x: np.ndarray, spot: Planted, t: float) -> np.ndarray:
    """Depth of a raised-cosine spot at positions x in campaign t = 1, 2, ... [mm]."""
    depth = spot.depth_year1_mm + spot.growth_mm_per_year * (t - 1)
    u = (x - spot.centre_m) / spot.length_m
    return np.where(np.abs(u) < 0.5, 0.5 * depth * (1 + np.cos(2 * np.pi * u)), 0.0)


def make_surveys(
    length_m: float,
    planted: list,
    years=(2021, 2022, 2023, 2024),
    seed: int = 0,
    dropout_fraction: float = 0.005,
) -> Surveys:
    """Synthetic aligned campaigns with planted spots (see module docstring)."""
    rng = np.random.default_rng(seed)
    years = np.asarray(years)
    n = int(round(length_m / DX_M))
    pos = (np.arange(n) + 0.5) * DX_M
    phase_drop, phase_span = rng.uniform(0, 2 * np.pi, 2)
    avg = np.empty((years.size, n))
    mn = np.empty((years.size, n))
    clean = np.empty((years.size, n))
    offsets = (np.arange(SUB) + 0.5) / SUB * DX_M - 0.5 * DX_M
    for j, year in enumerate(years):
        t = float(year - years[0] + 1)
        shift = rng.uniform(-0.25, 0.25)  # residual alignment error of this campaign [m]
        x = pos + shift
        smooth = (
            12.0
            - 0.09 * t
            - (0.04 + 0.015 * t) * np.sin(2 * np.pi * x / 5.5 + phase_drop)
            - (0.12 + 0.04 * t) * np.cos(2 * np.pi * x / 60.0 + phase_span)
        )
        dip_avg = np.zeros(n)
        dip_max = np.zeros(n)
        for spot in planted:
            near = np.flatnonzero(np.abs(x - spot.centre_m) < 0.5 * spot.length_m + DX_M)
            sub = _spot_profile(x[near, None] + offsets[None, :], spot, t)
            dip_avg[near] += sub.mean(axis=1)
            dip_max[near] = np.maximum(dip_max[near], sub.max(axis=1))
        noise = rng.normal(0.0, 0.03, n)
        avg[j] = smooth - dip_avg + noise
        clean[j] = smooth - dip_max
        # Positive bin-minimum effect: mean 0.1 mm, SD 0.05 mm.
        mn[j] = clean[j] + noise - rng.gamma(4.0, 0.025, n)
        drop = rng.random(n) < dropout_fraction
        avg[j, drop] = np.nan
        mn[j, drop] = np.nan
    return Surveys(pos, years, np.round(mn, 1), np.round(avg, 1), clean, planted)


def _planted_on_arms(length_m: float, rng: np.random.Generator) -> list:
    """One spot near each registration arm (every 120 m), random size and growth."""
    centres = np.arange(60.0, length_m - 30.0, 120.0) + rng.uniform(-3, 3)
    return [
        Planted(
            float(c + rng.uniform(-2, 2)),
            float(rng.uniform(1.0, 3.0)),
            float(rng.uniform(0.4, 1.5)),
            float(rng.uniform(0.1, 0.3)),
        )
        for c in centres
    ]


@pytest.fixture(scope="module")
def long_section():
    rng = np.random.default_rng(2024)
    length_m = 10_800.0
    planted = _planted_on_arms(length_m, rng)
    surveys = make_surveys(length_m, planted, seed=11)
    found = find_irregularities(surveys.position_m, surveys.years, surveys.min_thickness_mm)
    return surveys, found


def _match(surveys: Surveys, found, tol_m: float = 2.0):
    """Planted index -> nearest found irregularity within tol_m, and the unmatched found."""
    centres = np.array([p.centre_m for p in surveys.planted])
    found_pos = np.array([f.position_m for f in found])
    matches = {}
    for i, c in enumerate(centres):
        d = np.abs(found_pos - c)
        if d.size and d.min() <= tol_m:
            matches[i] = found[int(np.argmin(d))]
    near_any = [np.min(np.abs(centres - f.position_m)) <= tol_m for f in found]
    return matches, [f for f, ok in zip(found, near_any, strict=True) if not ok]


def test_planted_spots_are_recalled_with_few_false_alarms(long_section):
    surveys, found = long_section
    matches, false_alarms = _match(surveys, found)
    n_planted = len(surveys.planted)
    km = surveys.position_m[-1] / 1000.0
    assert n_planted >= 80
    # Brief for issue 2: recall >= 0.9 within ±2 m, at most one false alarm per km.
    assert len(matches) / n_planted >= 0.9
    assert len(false_alarms) / km <= 1.0


def test_clean_section_has_few_false_alarms():
    # No planted spots: everything found is a false alarm (brief: at most 1 per km).
    surveys = make_surveys(10_800.0, [], seed=12)
    found = find_irregularities(surveys.position_m, surveys.years, surveys.min_thickness_mm)
    assert len(found) / 10.8 <= 1.0


def test_year_one_alone_finds_most_spots(long_section):
    # Year 1 holds the shallowest spots (0.4–1.5 mm); the scale of the residual is
    # ≈ 0.1 mm, so 4.5 sigmas ≈ 0.45 mm: most, not all, of the 0.4–0.6 mm ones.
    surveys, _ = long_section
    found = find_irregularities(surveys.position_m, surveys.years[:1], surveys.min_thickness_mm[:1])
    matches, false_alarms = _match(surveys, found)
    assert len(matches) / len(surveys.planted) >= 0.9
    assert len(false_alarms) / 10.8 <= 1.0


def test_loss_rates_of_matched_spots_recover_the_truth(long_section):
    surveys, found = long_section
    matches, _ = _match(surveys, found)
    years = surveys.years.astype(float)
    errors, allowed, covered = [], [], []
    for i, irr in matches.items():
        spot = surveys.planted[i]
        inside = np.abs(surveys.position_m - spot.centre_m) <= 0.5 * spot.length_m + 1.0
        true_min = surveys.noiseless_min_mm[:, inside].min(axis=1)
        true_rate = -np.polyfit(years, true_min, 1)[0]
        errors.append(irr.loss_rate_mm_per_year - true_rate)
        allowed.append(max(0.2 * true_rate, 0.02))
        low, high = irr.loss_rate_ci95
        if irr.n_years_fitted < 3:
            # Dropouts near the lowest bin in two campaigns: no interval.
            assert low is None and high is None
            continue
        assert low <= irr.loss_rate_mm_per_year <= high
        covered.append(low <= true_rate <= high)
    errors, allowed = np.array(errors), np.array(allowed)
    # The brief asks for 20 % or 0.02 mm/year. Per spot that cannot hold: the
    # window minimum carries ≈ 0.065 mm of noise per campaign (0.03 mm bin noise,
    # 0.05 mm SD of the bin-minimum effect, 0.029 mm rounding), so four campaigns
    # give a slope SD of 0.065/√5 ≈ 0.029 mm/year against a typical tolerance of
    # 0.04 mm/year: ≈ 85 % of spots are expected inside (binomial SD ≈ 4 % on 90).
    # Asserted: no bias (mean error within 0.01 mm/year, > 3 standard errors of
    # the mean), at least 75 % inside the tolerance (> 2.5 SD below the
    # expectation), none beyond 0.1 mm/year (≈ 3.5 slope SD).
    assert abs(errors.mean()) <= 0.01
    assert np.mean(np.abs(errors) <= allowed) >= 0.75
    assert np.all(np.abs(errors) <= 0.1)
    # The t-interval assumes Gaussian errors; a minimum over a window is skewed,
    # so coverage is checked loosely: at least 80 % for a nominal 95 %.
    assert np.mean(covered) >= 0.8


def test_depths_and_extents_match_planted_spots(long_section):
    surveys, found = long_section
    matches, _ = _match(surveys, found)
    for i, irr in matches.items():
        spot = surveys.planted[i]
        depth_last = spot.depth_year1_mm + spot.growth_mm_per_year * (surveys.years.size - 1)
        # Depth is read off 0.1 mm-rounded minima against a running median that
        # includes the 0.1 mm bin-minimum effect and ±0.15 mm of ripple: ±0.35 mm.
        assert irr.depth_mm == pytest.approx(depth_last, abs=0.35)
        assert irr.start_m <= irr.position_m <= irr.end_m
        assert irr.end_m - irr.start_m <= spot.length_m + 2.0


def test_results_are_sorted_by_urgency(long_section):
    _, found = long_section
    ranks = [("replace_now", "plan", "monitor").index(f.action) for f in found]
    assert ranks == sorted(ranks)
    plan_years = [f.year_reaching_threshold_pessimistic for f in found if f.action == "plan"]
    assert plan_years == sorted(plan_years)


def _decision_case(years=(2021, 2022, 2023, 2024), seed=5):
    spots = [
        # Severe spot near the start (as in the seed): below 9.2 mm by the last year.
        Planted(3.5, 2.5, 2.0, 0.3),
        # Reaches the threshold about two years after the last campaign.
        Planted(300.0, 2.0, 0.6, 0.25),
        # Shallow and slow: far from the threshold.
        Planted(600.0, 1.5, 0.5, 0.1),
    ]
    return make_surveys(1000.0, spots, years=years, seed=seed, dropout_fraction=0.0)


def _at(found, position_m, tol_m=2.0):
    near = [f for f in found if abs(f.position_m - position_m) <= tol_m]
    assert len(near) == 1, f"expected one irregularity near {position_m} m, got {len(near)}"
    return near[0]


def test_decisions_replace_plan_monitor():
    surveys = _decision_case()
    found = find_irregularities(surveys.position_m, surveys.years, surveys.min_thickness_mm)
    severe, soon, shallow = (_at(found, p) for p in (3.5, 300.0, 600.0))
    assert severe.action == "replace_now" and severe.min_thickness_mm <= THRESHOLD_MM
    assert soon.action == "plan" and soon.rate_basis == RATE_BASIS_CI
    # Truth: about 11.4 − 1.35 ≈ 10.0 mm in 2024, losing ≈ 0.35 mm/year -> ≈ 2026.
    assert soon.year_reaching_threshold == pytest.approx(2026.0, abs=1.0)
    assert soon.year_reaching_threshold_pessimistic <= soon.year_reaching_threshold
    assert shallow.action == "monitor"
    assert found[0] is severe


def test_a_spot_the_latest_campaign_left_out_keeps_the_year_it_was_measured():
    # The latest campaign measured only from 200 m on: the severe spot at 3.5 m is
    # judged on its 2023 reading, and says so; the one at 300 m on 2024's.
    surveys = _decision_case()
    mn = surveys.min_thickness_mm.copy()
    mn[-1, surveys.position_m < 200.0] = np.nan
    found = find_irregularities(surveys.position_m, surveys.years, mn)
    severe, soon = _at(found, 3.5), _at(found, 300.0)
    assert severe.measured_year == 2023 and soon.measured_year == 2024
    assert severe.min_thickness_mm == np.nanmin(mn[2, :20])
    assert np.isnan(severe.min_thickness_by_year_mm[2024])
    full = _at(
        find_irregularities(surveys.position_m, surveys.years, surveys.min_thickness_mm), 3.5
    )
    assert full.measured_year == 2024


def test_every_bin_below_threshold_is_in_a_replace_now_irregularity():
    surveys = _decision_case()
    mn = surveys.min_thickness_mm.copy()
    # A long uniformly worn stretch: not local, but below the limit.
    mn[:, 1400:1700] -= 3.0
    # A bin below the limit in 2023 that is missing in 2024 still counts.
    mn[2, 1900] = 9.0
    mn[3, 1900] = np.nan
    found = find_irregularities(surveys.position_m, surveys.years, mn)
    latest = np.where(np.isfinite(mn[-1]), mn[-1], mn[-2])
    below = np.flatnonzero(latest <= THRESHOLD_MM)
    assert below.size > 300
    covered = np.zeros(surveys.position_m.size, dtype=bool)
    for f in found:
        if f.action == "replace_now":
            covered |= (surveys.position_m >= f.start_m) & (surveys.position_m <= f.end_m)
    assert covered[below].all()
    stretch = _at(found, surveys.position_m[1550], tol_m=80.0)
    assert "threshold" in stretch.detected_by


def test_single_campaign_detects_without_rates():
    # The last campaign of the four-year case on its own.
    surveys = _decision_case()
    found = find_irregularities(
        surveys.position_m, surveys.years[-1:], surveys.min_thickness_mm[-1:]
    )
    severe, _, _ = (_at(found, p) for p in (3.5, 300.0, 600.0))
    assert severe.action == "replace_now"
    for f in found:
        assert f.loss_rate_mm_per_year is None and f.loss_rate_ci95 == (None, None)
        assert f.year_reaching_threshold is None and f.rate_basis == RATE_BASIS_NONE
        assert f.action in ("replace_now", "monitor")


def test_two_campaigns_plan_with_the_point_rate():
    surveys = _decision_case()
    found = find_irregularities(
        surveys.position_m, surveys.years[-2:], surveys.min_thickness_mm[-2:]
    )
    soon = _at(found, 300.0)
    assert soon.rate_basis == RATE_BASIS_POINT and soon.loss_rate_ci95 == (None, None)
    assert soon.year_reaching_threshold == soon.year_reaching_threshold_pessimistic


def test_campaign_missing_the_lowest_bin_is_left_out_of_the_rate():
    surveys = _decision_case()
    full = _at(
        find_irregularities(surveys.position_m, surveys.years, surveys.min_thickness_mm), 300.0
    )
    mn = surveys.min_thickness_mm.copy()
    i_low = int(np.argmin(np.abs(surveys.position_m - full.position_m)))
    mn[1, i_low] = np.nan  # 2022 lost the deepest bin: its window minimum is unknown
    gap = _at(find_irregularities(surveys.position_m, surveys.years, mn), 300.0)
    assert np.isnan(gap.min_thickness_by_year_mm[2022])
    assert gap.n_years_fitted == 3
    kept = [y for y in surveys.years if y != 2022]
    expected = -np.polyfit(kept, [full.min_thickness_by_year_mm[y] for y in kept], 1)[0]
    assert gap.loss_rate_mm_per_year == pytest.approx(expected, abs=1e-9)


def test_replace_now_is_sorted_thinnest_first_even_without_rates():
    surveys = _decision_case()
    mn = surveys.min_thickness_mm[-1:].copy()
    mn[0, 1000:1004] = 9.0
    mn[0, 1500:1504] = 8.5
    found = find_irregularities(surveys.position_m, surveys.years[-1:], mn)
    urgent = [f for f in found if f.action == "replace_now"]
    assert len(urgent) == 3
    thickness = [f.min_thickness_mm for f in urgent]
    assert thickness == sorted(thickness)


def test_table_has_unit_columns_and_one_row_each():
    surveys = _decision_case()
    found = find_irregularities(surveys.position_m, surveys.years, surveys.min_thickness_mm)
    table = irregularities_table(found)
    assert len(table) == len(found)
    for column in (
        "position_m",
        "start_m",
        "end_m",
        "min_thickness_mm",
        "depth_mm",
        "loss_rate_mm_per_year",
        "loss_rate_ci95_low_mm_per_year",
        "year_reaching_threshold",
        "min_thickness_mm_2021",
        "min_thickness_mm_2024",
    ):
        assert column in table.columns
    assert list(table["action"]) == [f.action for f in found]
    assert list(irregularities_table([]).columns) == list(table.columns[: len(TABLE_COLUMNS)])


def test_detector_ignores_thickening_and_skips_missing_bins():
    pos = (np.arange(400) + 0.5) * DX_M
    thick = np.full((1, 400), 11.5)
    thick[0, 100:103] += 1.0  # a bump, not wear
    thick[0, 200:203] -= 1.0  # a dip
    thick[0, 300:320] = np.nan
    # On flat data the scale sits at its 0.05 mm floor, so min_depth_mm = 0.3 decides.
    thick[0, 250] = 11.2
    thick[0, 150] = 11.3
    local = detect_local_wear(pos, thick)
    assert np.flatnonzero(local.flagged[0]).tolist() == [200, 201, 202, 250]
    assert not local.flagged[0, 300:320].any()


def test_bad_input_raises_input_error():
    pos = (np.arange(100) + 0.5) * DX_M
    good = np.full((2, 100), 11.5)
    with pytest.raises(InputError, match="shape"):
        find_irregularities(pos, [2023, 2024], good[:, :50])
    with pytest.raises(InputError, match="increasing"):
        find_irregularities(pos, [2024, 2023], good)
    with pytest.raises(InputError, match="uniform"):
        find_irregularities(np.r_[pos[:50], pos[50:] + 0.2], [2023, 2024], good)
    with pytest.raises(InputError, match="k_sigma"):
        DetectionSettings(k_sigma=0.0)
