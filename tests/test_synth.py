"""Synthetic surveys with a hidden effect: truth bookkeeping and artefacts (fast, also
without JIT: a stand-in simulation on a tiny line, or the real one on few elements)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
from _cases import tiny_catenary

from cwa.cli import main
from cwa.errors import InputError
from cwa.sim.model import Pantograph
from cwa.sim.results import SimulationResult
from cwa.survey import read_survey
from cwa.synth import SurveyArtefacts, synthesize_survey
from cwa.truth import ARC_K3_FACTOR, TruthSettings, truth_terms
from cwa.wear.terms import ArcingWear

LINE = tiny_catenary(n_spans=5, analysed_spans=(2, 4))
ONE_STRIP = Pantograph((7.12, 6.0, 5.8), (9430.0, 14100.0, 0.1), (0.0, 0.0, 70.0), 80.0)
# The default coach: 0.5 m bins over a 0.1 m profile (the stand-in samples every 0.05 m).
ARTEFACTS = SurveyArtefacts()


def span_force_simulator(catenary, pantograph, settings, wear_offset=None, **_):
    """A stand-in simulation: one strip whose force follows the span (high at supports)
    and grows with speed, tilted along the running direction; no contact loss."""
    v = settings.speed_m_per_s
    spacing = settings.output_spacing_m
    t = spacing / v * np.arange(1, int(catenary.length_m / spacing))
    x = v * t
    if settings.reverse:
        x = catenary.length_m - x
    travelled = v * t / catenary.length_m
    force = (
        pantograph.static_force_n
        * (1.0 + 0.3 * np.cos(2 * np.pi * x / catenary.span_m))
        * (settings.speed_kmh / 150.0)
        * (1.0 + 0.2 * travelled)
    )
    n_pan = settings.n_pantographs
    return SimulationResult(
        time_s=t,
        strip_position_m=np.repeat(x[:, None], n_pan, axis=1),
        strip_force_n=np.repeat(force[:, None], n_pan, axis=1),
        strip_pantograph=np.arange(n_pan),
        head_position_m=np.repeat(x[:, None], n_pan, axis=1),
        speed_m_per_s=v,
        support_position_m=catenary.span_m * np.arange(catenary.n_spans + 1),
        support_max_uplift_m=np.zeros(catenary.n_spans + 1),
        analysed_section_m=catenary.analysed_section_m,
    )


def _truth(**overrides) -> TruthSettings:
    base = dict(
        effects=("mechanical", "current_lubrication"),
        speed_kmh=150.0,
        years=3,
        passes_per_month=3000.0,
        speed_spread_kmh=5.0,
        current_a=400.0,
    )
    base.update(overrides)
    return TruthSettings(**base)


def _synth(seed: int = 7, truth: TruthSettings | None = None, **kwargs):
    from cwa.sim.model import RunSettings

    return synthesize_survey(
        LINE,
        ONE_STRIP,
        RunSettings(speed_kmh=150.0),
        truth or _truth(),
        seed=seed,
        artefacts=kwargs.pop("artefacts", ARTEFACTS),
        max_workers=1,
        simulator=kwargs.pop("simulator", span_force_simulator),
        **kwargs,
    )


@pytest.fixture(scope="module")
def made():
    return _synth()


def test_truth_is_the_evolutions_noise_free_loss(made):
    evo, truth = made.evolution, made.truth
    start, stop = LINE.analysed_section_m
    # the survey's bins are pairs of the evolution's fine bins inside the section
    inside = (evo.position_m > start) & (evo.position_m < stop)
    fine = evo.thickness_mm[1:, inside].reshape(3, -1, ARTEFACTS.fine_per_bin)
    np.testing.assert_allclose(truth.avg_loss_mm, 12.0 - fine.mean(axis=2), atol=1e-12)
    np.testing.assert_allclose(truth.min_loss_mm, 12.0 - fine.min(axis=2), atol=1e-12)
    assert truth.position_m[0] == pytest.approx(0.25) and truth.position_m.size == 120
    # one campaign after every year of traffic
    assert truth.record["campaign_months"] == [12.0, 24.0, 36.0]
    assert np.all(np.diff(truth.avg_loss_mm.mean(axis=1)) > 0)


def test_truth_is_not_the_nominal_model(made):
    record = made.truth.record
    speeds = np.array(record["speeds_kmh"])
    assert speeds.size == 3 and np.all((speeds > 145.0) & (speeds < 155.0))
    assert not np.any(np.isin(speeds, [145.0, 150.0, 155.0]))
    for key in ("uplift_factor", "current_factor"):
        assert 0.01 - 1e-12 <= abs(record[key] - 1.0) <= 0.04 + 1e-12, key
    assert record["static_force_n"] == pytest.approx(80.0 * record["uplift_factor"])
    assert record["current_a"] == pytest.approx(400.0 * record["current_factor"])


def test_artefacts_resolution_bin_minima_offsets_and_gaps(made):
    survey = made.survey
    values = survey[["avg_thickness_mm", "min_thickness_mm"]].to_numpy()
    finite = values[np.isfinite(values)]
    np.testing.assert_allclose(finite * 10.0, np.round(finite * 10.0), atol=1e-9)
    both = survey.dropna(subset=["avg_thickness_mm", "min_thickness_mm"])
    assert np.all(both["min_thickness_mm"] <= both["avg_thickness_mm"])
    # the roughness puts a good share of bin minima strictly below their averages
    assert np.mean(both["min_thickness_mm"] < both["avg_thickness_mm"]) > 0.2
    shifts = made.truth.shift_m
    assert shifts[2021] == 0.0
    assert all(0.5 <= abs(shifts[y]) <= 2.0 for y in (2022, 2023))
    rows = survey.groupby("year").size()
    assert rows[2023] == 120 - 4  # the last campaign misses 2 m of rows


def test_same_seed_same_survey_other_seed_other_noise(made):
    again = _synth(seed=7)
    pd.testing.assert_frame_equal(made.survey, again.survey)
    assert made.truth.to_dict() == again.truth.to_dict()
    other = _synth(seed=8)
    assert other.truth.shift_m != made.truth.shift_m
    assert not np.array_equal(
        other.survey["avg_thickness_mm"].to_numpy(), made.survey["avg_thickness_mm"].to_numpy()
    )


def test_arc_term_scaled_in_truth_only():
    (term,) = truth_terms(["arcing"])
    assert isinstance(term, ArcingWear)
    assert term.k3 == pytest.approx(0.4 * ARC_K3_FACTOR)
    (unscaled,) = truth_terms(["arcing"], arc_k3_factor=1.0)
    assert unscaled.k3 == pytest.approx(0.4)  # seed Table 2


def _recording(calls):
    def simulator(catenary, pantograph, settings, **kwargs):
        calls.append((settings.speed_kmh, settings.reverse))
        return span_force_simulator(catenary, pantograph, settings, **kwargs)

    return simulator


def test_reverse_share_weights_and_direction():
    calls = []
    made = _synth(truth=_truth(reverse_share=0.3, years=1), simulator=_recording(calls))
    record = made.truth.record
    reverse = set(record["reverse_speeds_kmh"])
    weights = dict(zip(record["speeds_kmh"], record["speed_weights"], strict=True))
    assert len(reverse) == 3 and len(weights) == 6
    assert sum(weights[v] for v in reverse) == pytest.approx(0.3)
    assert {v for v, r in calls if r} == reverse
    assert {v for v, r in calls if not r} == set(weights) - reverse


def test_truth_speed_count_draws_that_many_speeds_inside_the_spread():
    calls = []
    made = _synth(truth=_truth(speed_count=7, years=1), simulator=_recording(calls))
    speeds = np.array(made.truth.record["speeds_kmh"])
    assert speeds.size == 7 and np.unique(speeds).size == 7
    assert np.all((speeds > 145.0) & (speeds < 155.0))
    assert made.truth.record["speed_weights"] == pytest.approx([1 / 7] * 7)
    assert sorted(v for v, _ in calls) == pytest.approx(sorted(speeds))


def test_reverse_without_spread_keeps_directions_apart():
    calls = []
    truth = _truth(reverse_share=0.5, speed_spread_kmh=0.0, years=1)
    made = _synth(truth=truth, simulator=_recording(calls))
    assert made.truth.record["speeds_kmh"] == [150.0, 150.0 + 1e-6]
    assert sorted(calls) == [(150.0, False), (150.0 + 1e-6, True)]
    # the reversed passes see the stand-in's tilt the other way: the loss differs
    forward = _synth(truth=dataclasses.replace(truth, reverse_share=0.0))
    assert not np.allclose(made.truth.avg_loss_mm, forward.truth.avg_loss_mm)


def test_second_pantograph_counts_pantograph_passes():
    # The stand-in gives both pantographs the same force and mechanical wear does not
    # depend on the current, so the same pantograph passes as half as many two-pantograph
    # trains must wear the wire exactly as much.
    one_m = _synth(truth=_truth(years=1, speed_spread_kmh=0.0, effects=("mechanical",)))
    two_m = _synth(
        truth=_truth(years=1, speed_spread_kmh=0.0, effects=("mechanical",), second_pantograph=True)
    )
    assert one_m.truth.record["trains_per_month"] == pytest.approx(3000.0)
    assert two_m.truth.record["trains_per_month"] == pytest.approx(1500.0)
    np.testing.assert_allclose(two_m.truth.avg_loss_mm, one_m.truth.avg_loss_mm, rtol=1e-9)


def test_steady_arm_mass_reaches_the_simulated_line_and_the_record():
    seen = []

    def recording(catenary, pantograph, settings, **kwargs):
        seen.append(catenary.steady_arm_mass_kg)
        return span_force_simulator(catenary, pantograph, settings, **kwargs)

    made = _synth(truth=_truth(years=1, steady_arm_mass_kg=2.5), simulator=recording)
    assert seen and set(seen) == {LINE.steady_arm_mass_kg + 2.5}
    assert made.truth.record["added_steady_arm_mass_kg"] == 2.5


def test_presag_as_built_reaches_the_simulated_line_and_the_record():
    seen = []

    def recording(catenary, pantograph, settings, **kwargs):
        seen.append(catenary.max_presag_m)
        return span_force_simulator(catenary, pantograph, settings, **kwargs)

    assert LINE.max_presag_m == 0.0
    made = _synth(truth=_truth(years=1, presag_m=0.02), simulator=recording)
    assert seen and set(seen) == {0.02}
    assert made.truth.record["presag_m"] == 0.02
    assert made.truth.record["design_presag_m"] == 0.0
    # without one the truth hangs the wire as designed
    seen.clear()
    _synth(truth=_truth(years=1), simulator=recording)
    assert set(seen) == {LINE.max_presag_m}


def test_height_irregularity_reaches_every_simulation_and_the_record():
    """The truth's line carries the documented profile of the RMS it names (the one a
    comparison is given with ``--height-irregularity RMS``), in every run."""
    from cwa.synth import truth_height_irregularity
    from cwa.wear.irregularity import installation_irregularity

    seen = []

    def recording(catenary, pantograph, settings, **kwargs):
        seen.append(kwargs.get("height_irregularity"))
        return span_force_simulator(catenary, pantograph, settings, **kwargs)

    truth = _truth(years=1, height_irregularity_rms_mm=3.0)
    made = _synth(truth=truth, simulator=recording)
    expected = installation_irregularity(LINE.length_m, LINE.span_m, 3.0)
    assert seen and all(s is not None for s in seen)
    for profile in seen:
        np.testing.assert_array_equal(profile.position_m, expected.position_m)
        np.testing.assert_array_equal(profile.offset_mm, expected.offset_mm)
    assert made.truth.record["height_irregularity_rms_mm"] == 3.0
    assert truth_height_irregularity(LINE, _truth()) is None


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (dict(effects=("mechanical", "friction")), "unknown effect 'friction'"),
        (dict(height_irregularity_rms_mm=-1.0), "height irregularity"),
        (dict(passes_per_month=0.0), "traffic"),
        (dict(current_a=-1.0), "current"),
        (dict(years=0), "years"),
        (dict(first_year=-5), "the campaigns -5–-3 must lie in the calendar years"),
        (dict(first_year=2199, years=4), "the campaigns 2199–2202 must lie"),
        (dict(reverse_share=1.5), "reverse share"),
        (dict(steady_arm_mass_kg=-1.0), "steady-arm mass"),
        (dict(presag_m=-0.01), "pre-sag"),
        (dict(presag_m=float("nan")), "pre-sag"),
        (dict(speed_count=0), "speed count"),
    ],
)
def test_bad_truth_settings(overrides, message):
    with pytest.raises(InputError, match=message):
        _synth(truth=_truth(**overrides))


def test_effect_needing_current_without_current():
    with pytest.raises(InputError, match="needs current"):
        _synth(truth=_truth(effects=("mechanical", "joule"), current_a=None))


@pytest.mark.parametrize("seed", [-1, 1.5, True])
def test_seed_must_be_a_whole_number_from_zero(seed):
    with pytest.raises(InputError, match="seed must be a whole number >= 0"):
        _synth(seed=seed)


def test_reverse_needs_symmetric_droppers():
    line = dataclasses.replace(LINE, dropper_positions_m=(4.0, 10.0, 15.0))
    from cwa.sim.model import RunSettings

    with pytest.raises(InputError, match="symmetrically"):
        synthesize_survey(
            line, ONE_STRIP, RunSettings(speed_kmh=150.0), _truth(reverse_share=0.2), seed=1
        )


# ---------------------------------------------------------------- command line

TINY = """
[catenary]
base = "en50318-2002"
n_spans = 5
span_m = 20.0
dropper_positions_m = [4.0, 10.0, 16.0]
analysed_spans = [2, 4]
max_presag_m = 0.01

[pantograph]
base = "dutch-1.5kv"
"""

ARGS = [
    "--truth-effects",
    "mechanical,current_lubrication",
    "--speed-kmh",
    "120",
    "--speed-spread-kmh",
    "3",
    "--years",
    "2",
    "--passes-per-day",
    "100",
    "--current-a",
    "500",
    "--seed",
    "3",
    "--element-length-m",
    "1.0",
    "--output-spacing-m",
    "0.1",
    "--workers",
    "1",
    "--quiet",
]


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_cli_writes_survey_and_truth_that_read_back(tiny, tmp_path, capsys, suffix):
    out = tmp_path / f"survey{suffix}"
    code = main(["synth", "--config", str(tiny), *ARGS, "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    survey = read_survey(out)
    assert sorted(set(survey["year"])) == [2021, 2022]
    truth = json.loads((tmp_path / "survey.truth.json").read_text())
    assert truth["years"] == [2021, 2022] and truth["seed"] == 3
    loss = np.array(truth["avg_thickness_loss_mm"])
    assert loss.shape == (2, len(truth["position_m"])) == (2, 120)
    assert [e["effect"] for e in truth["effects"]] == ["mechanical", "current_lubrication"]
    # the first campaign has no offset: its reported thickness is the truth to within
    # the rounding, roughness and noise (a few tenths of a millimetre at most)
    first = survey[survey["year"] == 2021].dropna(subset=["avg_thickness_mm"])
    idx = np.searchsorted(np.array(truth["position_m"]), first["position_m"].to_numpy())
    measured_loss = 12.0 - first["avg_thickness_mm"].to_numpy()
    assert np.sqrt(np.mean((measured_loss - loss[0, idx]) ** 2)) < 0.1


def test_cli_same_seed_same_files_other_seed_other_survey(tiny, tmp_path, capsys):
    def make(name, seed):
        argv = list(ARGS)
        argv[argv.index("--seed") + 1] = str(seed)
        out = tmp_path / name
        assert main(["synth", "--config", str(tiny), *argv, "--out", str(out)]) == 0
        truth = json.loads(out.with_name(out.stem + ".truth.json").read_text())
        return out.read_bytes(), {k: v for k, v in truth.items() if k != "survey_file"}

    first, second, other = make("a.csv", 3), make("b.csv", 3), make("c.csv", 4)
    assert first == second
    assert other[0] != first[0] and other[1]["shift_m"] != first[1]["shift_m"]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"--truth-effects": "mechanical,friction"}, "unknown effect 'friction'"),
        ({"--passes-per-day": "0"}, "passes per day must be a positive number"),
        ({"--passes-per-day": "-5"}, "passes per day must be a positive number"),
        ({"--passes-per-day": None}, "give the traffic"),
        ({"--current-a": "-10"}, "--current-a"),
        ({"--years": "0"}, "--years"),
        ({"--seed": "-1"}, "seed must be a whole number >= 0, got -1"),
        ({"--truth-reverse-share": "2"}, "reverse share"),
        ({"--truth-point-mass": "5"}, "expected POSITION_M:MASS_KG"),
        ({"--truth-point-mass": "5:-2"}, "mass_kg must be a positive number"),
        ({"--truth-point-mass": "500:5"}, "lies outside the survey"),
        ({"--truth-steady-arm-mass-kg": "-2"}, "steady-arm mass must be >= 0 kg"),
        ({"--truth-presag-m": "-0.01"}, "pre-sag must be >= 0 m"),
        ({"--truth-presag-m": "1"}, "pre-sag of 1 m cannot hang on this line"),
        ({"--truth-height-irregularity-mm": "-1"}, "height irregularity's RMS must be >= 0"),
        # traffic that wears a bin below what a survey may hold: read_survey would refuse
        # the file, so none is written
        ({"--passes-per-day": "20000"}, "below the 2 mm a survey may hold"),
    ],
)
def test_cli_bad_input_exit_2_one_line_no_output(tiny, tmp_path, capsys, change, message):
    argv = list(ARGS)
    for option, value in change.items():
        if option in argv:
            i = argv.index(option)
            if value is None:
                del argv[i : i + 2]
            else:
                argv[i + 1] = value
        else:
            argv += [option, value]
    out = tmp_path / "bad.csv"
    code = main(["synth", "--config", str(tiny), *argv, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == [tiny]


def test_cli_makes_the_folder_of_the_survey_and_refuses_a_file_as_one(tiny, tmp_path, capsys):
    out = tmp_path / "hidden" / "joule" / "survey.csv"
    assert main(["synth", "--config", str(tiny), *ARGS, "--quiet", "--out", str(out)]) == 0
    assert out.is_file() and (out.parent / "survey.truth.json").is_file()
    # a refused truth makes no folder
    argv = [*ARGS, "--passes-per-day", "20000", "--quiet"]
    elsewhere = tmp_path / "refused" / "survey.csv"
    assert main(["synth", "--config", str(tiny), *argv, "--out", str(elsewhere)]) == 2
    assert not (tmp_path / "refused").exists()
    capsys.readouterr()
    # a path through a file is refused before anything runs
    blocker = tmp_path / "notes.txt"
    blocker.write_text("not a folder\n")
    code = main(["synth", "--config", str(tiny), *ARGS, "--out", str(blocker / "s.csv")])
    err = capsys.readouterr().err
    assert code == 2 and f"{blocker} is a file, not a folder" in err and err.count("\n") == 1
    assert blocker.read_text() == "not a folder\n"


def test_arcing_without_contact_loss_is_flagged():
    # the stand-in never loses contact, so a hidden arc effect would be invisible
    made = _synth(truth=_truth(effects=("mechanical", "arcing"), years=1))
    assert any("no pass lost contact" in m for m in made.truth.record["warnings"])
    plain = _synth(truth=_truth(effects=("mechanical",), years=1))
    np.testing.assert_allclose(made.truth.avg_loss_mm, plain.truth.avg_loss_mm, atol=1e-12)


def test_the_replacement_threshold_is_flagged_by_the_campaign_that_first_passes_it():
    # heavy traffic on the stand-in: the noise-free thinnest bin of the analysed section
    # passes the wire's threshold in the third year (30 months); the warning names the first
    # campaign at or below it
    made = _synth(truth=_truth(passes_per_month=60000.0))
    evo = made.evolution
    assert evo.months_to_threshold is not None
    thinnest = evo.thickness_mm[1:, evo.in_section].min(axis=1)
    first = int(np.flatnonzero(thinnest <= evo.threshold_mm)[0])
    (message,) = [m for m in made.truth.record["warnings"] if "replacement threshold" in m]
    assert f"by the {made.truth.years[first]} campaign" in message
    assert f"({evo.threshold_mm:.2f} mm)" in message
    quiet = _synth(truth=_truth(passes_per_month=300.0))
    assert quiet.evolution.months_to_threshold is None
    assert not any("replacement threshold" in m for m in quiet.truth.record["warnings"])


def test_a_truth_worn_below_a_surveyable_wire_stops_the_year_it_gets_there():
    # on the stand-in, 400 000 passes a month wear the thinnest bin below the 2 mm a
    # survey may hold in the second year: a forty-year truth is refused after two years
    # of simulations, not forty, and names that campaign
    calls = []
    with pytest.raises(InputError, match=r"by the 2022 campaign, below the 2 mm") as caught:
        _synth(truth=_truth(passes_per_month=400000.0, years=40), simulator=_recording(calls))
    assert "give fewer passes or fewer years" in str(caught.value)
    two_years = []
    with pytest.raises(InputError, match="below the 2 mm a survey may hold"):
        _synth(truth=_truth(passes_per_month=400000.0, years=2), simulator=_recording(two_years))
    assert len(calls) == len(two_years) > 0
    # one year fewer is a survey, however thin
    made = _synth(truth=_truth(passes_per_month=400000.0, years=1))
    assert made.evolution.months.size == 2
