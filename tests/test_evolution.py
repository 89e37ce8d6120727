"""Wear-evolution loop: bookkeeping, location classes, accumulation (fast, also without JIT)."""

from __future__ import annotations

import numpy as np
import pytest
from _cases import tiny_catenary

from cwa.errors import InputError
from cwa.sim.model import Pantograph, RunSettings
from cwa.sim.results import SimulationResult
from cwa.wear.evolution import EvolutionSettings, bins_centred_on, evolve_wear, interval_ends_months
from cwa.wear.irregularity import installation_irregularity
from cwa.wear.locations import class_means, location_classes
from cwa.wear.per_pass import wear_per_pass
from cwa.wear.terms import ExtrapolationWarning
from cwa.wear.traffic import DAYS_PER_MONTH, passes_per_month, speed_spread
from cwa.wire import segment_area_mm2, wire_type

CONSTANT_FORCE_N = 120.0

TINY_CATENARY = tiny_catenary()
TWO_STRIPS = Pantograph(
    (7.12, 6.0, 5.8), (9430.0, 14100.0, 0.1), (0.0, 0.0, 70.0), 150.0, n_strips=2
)


def constant_force_simulator(catenary, pantograph, settings, wear_offset=None, **_):
    """A stand-in simulation: both strips press with half the constant force everywhere,
    whatever the wear offset."""
    v = settings.speed_m_per_s
    dt = settings.output_spacing_m / v
    t = dt * np.arange(1, int(catenary.length_m / settings.output_spacing_m) + 1)
    strips = np.array([0.25, -0.25])
    return SimulationResult(
        time_s=t,
        strip_position_m=v * t[:, None] + strips[None, :],
        strip_force_n=np.full((t.size, 2), CONSTANT_FORCE_N / 2),
        strip_pantograph=np.zeros(2, dtype=int),
        head_position_m=v * t[:, None],
        speed_m_per_s=v,
        support_position_m=catenary.span_m * np.arange(catenary.n_spans + 1),
        support_max_uplift_m=np.zeros(catenary.n_spans + 1),
        analysed_section_m=catenary.analysed_section_m,
    )


def _settings(**overrides) -> EvolutionSettings:
    base = dict(
        speeds=speed_spread(180.0, 0.0),
        total_current_a=600.0,
        passes_per_month=3000.0,
        interval_months=2.0,
        horizon_months=12.0,
    )
    base.update(overrides)
    return EvolutionSettings(**base)


def _constant_run(**overrides):
    return evolve_wear(
        TINY_CATENARY,
        TWO_STRIPS,
        RunSettings(speed_kmh=180.0, output_spacing_m=0.1),
        _settings(**overrides),
        simulator=constant_force_simulator,
    )


def test_seed_traffic_bookkeeping():
    # seed §5: 2 months = 6000 passes at 100 passes a day, 6 months = 18 000
    assert passes_per_month(passes_per_day=100) * 2 == pytest.approx(6000.0)
    assert passes_per_month(passes_per_day=100) * 6 == pytest.approx(18000.0)
    assert passes_per_month(passes_per_year=36_000) == pytest.approx(3000.0)
    assert DAYS_PER_MONTH == 30.0
    np.testing.assert_allclose(interval_ends_months(2, 36), np.arange(2, 37, 2))
    np.testing.assert_allclose(interval_ends_months(5, 12), [5, 10, 12])
    assert speed_spread(200, 3).speeds_kmh == (197, 200, 203)
    assert speed_spread(200, 3).weights == pytest.approx((1 / 3,) * 3)
    assert speed_spread(200, 0).speeds_kmh == (200,)
    # a finer spread: evenly spaced across v ± Δ, equally weighted, mean v
    five = speed_spread(200, 3, n_speeds=5)
    np.testing.assert_allclose(five.speeds_kmh, [197, 198.5, 200, 201.5, 203])
    assert five.weights == pytest.approx((0.2,) * 5)


@pytest.mark.parametrize(
    ("call", "needle"),
    [
        (lambda: interval_ends_months(6, 4), "longer than the horizon"),
        (lambda: passes_per_month(passes_per_day=0), "positive"),
        (lambda: passes_per_month(), "either"),
        (lambda: passes_per_month(passes_per_day=1, passes_per_year=1), "either"),
        (lambda: _settings(total_current_a=-1.0), ">= 0 A"),
        (lambda: speed_spread(200, 250), "spread"),
        (lambda: speed_spread(200, 3, n_speeds=4), "odd"),
    ],
)
def test_impossible_values_raise(call, needle):
    with pytest.raises(InputError, match=needle):
        call()


def test_location_classes_follow_the_windows():
    # supports at 0, 20, 40 m; midspans at 10, 30 m (also a dropper: midspan wins);
    # droppers at 4, 16, 24, 36 m (REFERENCE.md §5 windows ±1, ±0.5, ±1 m)
    x = np.array([0.25, 19.05, 21.0, 22.0, 4.4, 4.6, 9.1, 10.0, 30.9, 31.2, 36.5])
    got = location_classes(x, 20.0, 2, (4.0, 10.0, 16.0))
    want = [
        "support",
        "support",
        "support",
        "other",
        "dropper",
        "other",
        "midspan",
        "midspan",
        "midspan",
        "other",
        "dropper",
    ]
    assert got.tolist() == want


def test_class_means_are_plain_means():
    rng = np.random.default_rng(3)
    values = rng.normal(size=(4, 9))
    classes = np.array(["support"] * 3 + ["midspan"] * 2 + ["other"] * 4)
    means = class_means(values, classes)
    np.testing.assert_allclose(means["support"], values[:, :3].mean(axis=1))
    np.testing.assert_allclose(means["midspan"], values[:, 3:5].mean(axis=1))
    assert np.all(np.isnan(means["dropper"]))


def test_constant_force_wear_grows_linearly_with_passes():
    """With a force history that ignores the wear, every interval removes the same area
    per pass, so the worn area is (passes) x (area of one pass) at every state."""
    result = _constant_run(interval_months=2.0, horizon_months=12.0)
    one_pass = result.worn_area_per_pass_mm2[0]
    assert one_pass[result.in_section].min() > 0
    np.testing.assert_allclose(result.worn_area_per_pass_mm2, one_pass[None, :].repeat(6, 0))
    np.testing.assert_allclose(
        result.worn_area_mm2, result.passes[:, None] * one_pass[None, :], rtol=1e-12
    )
    np.testing.assert_allclose(result.passes, 3000.0 * np.arange(0, 13, 2))
    # and the interval length does not matter then
    coarse = _constant_run(interval_months=6.0, horizon_months=12.0)
    np.testing.assert_allclose(coarse.worn_area_mm2[-1], result.worn_area_mm2[-1], rtol=1e-12)


SEEN_OFFSETS = []


def recording_simulator(catenary, pantograph, settings, wear_offset=None, **kwargs):
    """The constant-force stand-in, recording the wear offset it is given."""
    SEEN_OFFSETS.append(wear_offset)
    return constant_force_simulator(catenary, pantograph, settings, wear_offset, **kwargs)


def test_each_interval_simulates_the_wire_as_worn_so_far():
    """Fig. 10 loop: the wear offset of interval k is the thickness loss of state k."""
    SEEN_OFFSETS.clear()
    result = evolve_wear(
        TINY_CATENARY,
        TWO_STRIPS,
        RunSettings(speed_kmh=180.0, output_spacing_m=0.1),
        _settings(speeds=speed_spread(180.0, 5.0), horizon_months=6.0),
        simulator=recording_simulator,
    )
    assert len(SEEN_OFFSETS) == 3 * 3  # 3 intervals x 3 speeds
    for k in range(3):
        expected = 12.0 - result.thickness_mm[k]
        for offset in SEEN_OFFSETS[3 * k : 3 * k + 3]:
            np.testing.assert_allclose(offset.position_m, result.position_m)
            np.testing.assert_allclose(offset.offset_mm, expected, atol=1e-12)


def test_constant_force_matches_one_pass_of_the_wear_model():
    """The loop's area per pass is wear_per_pass on the same histories (one wire)."""
    result = _constant_run(horizon_months=2.0)
    sim = constant_force_simulator(TINY_CATENARY, TWO_STRIPS, RunSettings(180.0, 0.1))
    # equal forces give equal strip currents (two-strip circuit), half the total each
    wear = wear_per_pass(
        sim.strip_position_m,
        sim.strip_force_n,
        np.full((sim.time_s.size, 2), 300.0),
        sim.speed_m_per_s,
        np.arange(0.0, 60.0 + 0.25, 0.5),
    )
    np.testing.assert_allclose(result.worn_area_per_pass_mm2[0], wear.worn_area_mm2, rtol=1e-9)


def test_time_to_threshold_is_interpolated_and_stops_the_run():
    first = _constant_run(horizon_months=2.0)
    rate = first.worn_area_per_pass_mm2[0][first.in_section].max()
    wire = wire_type("AC-100")
    threshold_mm = 11.0
    needed_area = segment_area_mm2(wire.nominal_diameter_mm - threshold_mm, 12.0)
    expected_months = needed_area / rate / 3000.0
    result = _constant_run(
        horizon_months=10 * expected_months,
        interval_months=expected_months / 2.5,
        threshold_mm=threshold_mm,
    )
    assert result.months_to_threshold == pytest.approx(expected_months, rel=1e-9)
    assert result.months[-1] == pytest.approx(expected_months, rel=1e-9)
    assert result.min_thickness_mm()[-1] == pytest.approx(threshold_mm, abs=1e-9)
    history = result.history()
    assert history["months"].is_monotonic_increasing
    not_reached = _constant_run(horizon_months=expected_months / 2, threshold_mm=threshold_mm)
    assert not_reached.months_to_threshold is None
    assert not_reached.min_thickness_mm()[-1] > threshold_mm


def test_stop_below_ends_after_the_interval_that_passes_it_threshold_or_not():
    first = _constant_run(horizon_months=2.0)
    loss_per_interval = 12.0 - first.min_thickness_mm()[-1]
    # a stop two and a half first intervals' loss below nominal is passed inside the
    # horizon, after more than one interval (asserted below on the run to the horizon)
    stop_mm = 12.0 - 2.5 * loss_per_interval
    full = _constant_run(horizon_months=12.0, stop_at_threshold=False)
    expected = int(np.flatnonzero(full.min_thickness_mm() < stop_mm)[0])
    assert 1 < expected < full.months.size - 1
    stopped = _constant_run(horizon_months=12.0, stop_at_threshold=False, stop_below_mm=stop_mm)
    assert stopped.months.size == expected + 1
    np.testing.assert_allclose(stopped.thickness_mm, full.thickness_mm[: expected + 1])
    assert stopped.min_thickness_mm()[-2] >= stop_mm > stopped.min_thickness_mm()[-1]
    with pytest.raises(InputError, match="stop thickness must be > 0 mm"):
        _settings(stop_below_mm=0.0)


def test_initial_state_from_a_thickness_loss():
    from cwa.sim.model import ContactOffset

    loss = ContactOffset(np.array([0.0, 60.0]), np.array([0.5, 0.5]))
    fresh = _constant_run(horizon_months=2.0)
    worn = evolve_wear(
        TINY_CATENARY,
        TWO_STRIPS,
        RunSettings(speed_kmh=180.0, output_spacing_m=0.1),
        _settings(horizon_months=2.0),
        initial_thickness_loss=loss,
        simulator=constant_force_simulator,
    )
    np.testing.assert_allclose(worn.thickness_mm[0], 11.5)
    added = worn.worn_area_mm2[-1] - worn.worn_area_mm2[0]
    np.testing.assert_allclose(added, fresh.worn_area_mm2[-1], rtol=1e-12)
    # the flat face is wider on the worn wire, so the same area costs less thickness
    assert np.all(
        (worn.thickness_mm[0] - worn.thickness_mm[-1])[worn.in_section]
        < (12.0 - fresh.thickness_mm[-1])[fresh.in_section]
    )


@pytest.mark.parametrize(
    ("centres", "start"),
    [
        (20.0 + 0.5 * np.arange(40), 0.25),  # a survey reported at 0, 0.5, … m
        (20.25 + 0.5 * np.arange(40), 0.0),  # one reported at its bins' centres
        (20.0 + 0.5 * np.arange(40) + 1e-9, 0.25),  # written to a few decimals
        (20.25 + 0.5 * np.arange(40) - 1e-9, 0.0),  # just below a bin edge: still 0
        (np.r_[20.1 + 0.5 * np.arange(10), 30.1 + 0.5 * np.arange(10)], 0.35),  # a gap
    ],
)
def test_bins_centred_on_a_surveys_bins(centres, start):
    assert bins_centred_on(centres, 0.5) == pytest.approx(start, abs=1e-6)


def test_bins_from_a_given_start_keep_a_thin_bin_whole():
    from cwa.sim.model import ContactOffset

    # a loss of 2 mm in one 0.5 m bin centred at 30 m, none around it
    x = 20.0 + 0.5 * np.arange(41)
    loss = ContactOffset(x, np.where(x == 30.0, 2.0, 0.0))
    run = {
        "catenary": TINY_CATENARY,
        "pantograph": TWO_STRIPS,
        "run_settings": RunSettings(speed_kmh=180.0, output_spacing_m=0.1),
        "initial_thickness_loss": loss,
        "simulator": constant_force_simulator,
    }
    centred = evolve_wear(evolution=_settings(horizon_months=2.0, bin_start_m=0.25), **run)
    offset = evolve_wear(evolution=_settings(horizon_months=2.0), **run)
    assert centred.thickness_mm[0].min() == pytest.approx(10.0)
    assert centred.position_m[centred.thickness_mm[0].argmin()] == pytest.approx(30.0)
    # bins starting at 0 m straddle it: two bins of half the loss
    assert offset.thickness_mm[0].min() == pytest.approx(11.0)
    with pytest.raises(InputError, match=r"first bin must start in \[0, 0.5\) m"):
        _settings(bin_start_m=0.5)


def test_real_simulation_on_a_tiny_line_wears_the_section():
    result = evolve_wear(
        TINY_CATENARY,
        TWO_STRIPS,
        RunSettings(speed_kmh=160.0, output_spacing_m=0.25, element_length_m=1.0),
        _settings(speeds=speed_spread(160.0, 0.0), horizon_months=4.0),
    )
    area = result.worn_area_mm2[:, result.in_section]
    assert np.all(area[1] > 0) and np.all(area[2] > area[1])
    means = result.location_means()
    assert means["support"][-1] > 0 and means["midspan"][-1] > 0
    assert result.mean_contact_force_n.shape == (2, 1)


def test_outside_the_fitted_range_warns_naming_the_range():
    with pytest.warns(ExtrapolationWarning, match="160–200 km/h"):
        _constant_run(speeds=speed_spread(220.0, 0.0), horizon_months=2.0)
    slow_strips = Pantograph(
        (7.12, 6.0, 5.8), (9430.0, 14100.0, 0.1), (0.0, 0.0, 70.0), 90.0, n_strips=2
    )
    # 90 N over two strips: 45 N at each strip contact, the quantity the rig range is of
    with pytest.warns(ExtrapolationWarning, match="static force per strip contact 45 N .*60–90 N"):
        evolve_wear(
            TINY_CATENARY,
            slow_strips,
            RunSettings(speed_kmh=180.0, output_spacing_m=0.1),
            _settings(horizon_months=2.0),
            simulator=constant_force_simulator,
        )
    with pytest.warns(ExtrapolationWarning, match="0–1000 A"):
        _constant_run(total_current_a=2400.0, horizon_months=2.0)


def test_irregularity_profile_has_the_documented_rms_and_band():
    prof = installation_irregularity(600.0, 60.0, 4.0, (5.0, 30.0), seed=1)
    x, z = prof.position_m, prof.offset_mm
    middle = (x >= 60) & (x <= 540)
    assert np.sqrt(np.mean(z[middle] ** 2)) == pytest.approx(4.0, rel=1e-12)
    assert z[0] == 0.0 and abs(z[-1]) < 1e-9
    spectrum = np.abs(np.fft.rfft(z[middle])) ** 2
    freq = np.fft.rfftfreq(int(middle.sum()), d=x[1] - x[0])
    in_band = (freq >= 1 / 30.0 - 0.005) & (freq <= 1 / 5.0 + 0.005)
    # all but leakage of the finite window lies inside the band
    assert spectrum[in_band].sum() > 0.95 * spectrum.sum()
    scaled = installation_irregularity(600.0, 60.0, 1.0, (5.0, 30.0), seed=1)
    np.testing.assert_allclose(scaled.offset_mm, 0.25 * z, atol=1e-12)
