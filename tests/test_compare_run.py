"""The comparison's orchestration on a tiny line (fast, also without JIT)."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pandas as pd
import pytest

from cwa.analysis.alignment import AlignedSeries, align_series, align_survey
from cwa.compare.alignment_check import (
    CHECKED_FLOOR_RATIO,
    checked_floor_notes,
    forecast_alignment_check,
    misplaced_campaigns,
)
from cwa.compare.dynamic import dynamic_effects, is_dynamic
from cwa.compare.effects import builtin_effects
from cwa.compare.noise_floor import offsets_since_reference, yearly_loss_noise_floor
from cwa.compare.run import MIN_TRAINING_BINS, compare_survey
from cwa.compare.scores import block_means, loss_scores, yearly_loss_mm
from cwa.compare.simulations import (
    CompareCase,
    interval_conditions,
    simulate_wires,
    wear_offset,
)
from cwa.compare.summary import diagnosis_dict, explain_step, force_words, summary_lines
from cwa.errors import InputError
from cwa.sim.model import RunSettings
from cwa.sim.toml_io import read_case_toml
from cwa.wear.traffic import speed_spread
from cwa.wire import wire_type

TINY = """
[catenary]
base = "en50318-2002"
n_spans = 3
span_m = 20.0
dropper_positions_m = [4.0, 10.0, 16.0]
analysed_spans = [2, 2]
max_presag_m = 0.01

[pantograph]
base = "c440-3kv"
static_force_n = 150.0
"""

SPEED_KMH = 170.0


def tiny_survey(n_years: int = 3, seed: int = 3) -> pd.DataFrame:
    """A 19 m survey (39 bins) in the analysed span; the first campaign is a new wire (12.0 mm).

    The loss grows more around 8 m and with a dropper-scale ripple, rounded to 0.1 mm.
    """
    rng = np.random.default_rng(seed)
    x = 0.5 * np.arange(39)
    rows = []
    for k in range(n_years):
        loss = 0.3 * k * (1 + 0.5 * np.exp(-(((x - 8) / 1.5) ** 2)))
        loss += 0.1 * k * np.sin(2 * np.pi * x / 6.5) ** 2
        noise = rng.normal(0.0, 0.02, x.size) if k else 0.0
        avg = np.round(12.0 - loss + noise, 1)
        low = np.round(avg - 0.1 - 0.2 * (k > 0) * np.exp(-(((x - 14) / 1.0) ** 2)), 1)
        rows.append(
            pd.DataFrame(
                {
                    "year": 2020 + k,
                    "position_m": x,
                    "avg_thickness_mm": avg,
                    "min_thickness_mm": low,
                    "epoch_year": float(2020 + k),
                    "section": "S",
                    "wire": "W",
                }
            )
        )
    return pd.concat(rows, ignore_index=True)


def tiny_case(
    tmp_path, current_a=600.0, spread_kmh=0.0, survey_offset_m=None, output_spacing_m=0.25
) -> CompareCase:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    catenary, pantograph = read_case_toml(path)
    return CompareCase(
        catenary=catenary,
        pantograph=pantograph,
        run_settings=RunSettings(
            SPEED_KMH, output_spacing_m=output_spacing_m, element_length_m=1.0
        ),
        speeds=speed_spread(SPEED_KMH, spread_kmh),
        passes_per_year=36_000.0,
        current_a=current_a,
        survey_offset_m=survey_offset_m,
    )


@pytest.fixture(scope="module")
def comparison(tmp_path_factory):
    # Survey bins centred at 20.5 … 39.5 m, symmetric about the centre of the 60 m line;
    # their edges (20.25 + 0.5 j) never meet a strip sample (0.2137 k ± 0.25 m from either
    # end; 2137 k = 5000 j first at k = 5000), so no sample sits on an edge in one
    # direction only.
    case = tiny_case(tmp_path_factory.mktemp("case"), survey_offset_m=20.5, output_spacing_m=0.2137)
    series = align_survey(tiny_survey())[0]
    return compare_survey(series, case, ["mechanical"], ["arcing"])


def test_every_ladder_and_candidate_rmse_is_loss_scores_of_its_prediction(comparison):
    measured = comparison.measured_mm[-1]
    for rung in comparison.ladder:
        expected = loss_scores(measured, rung.result.predicted_mm[-1]).rmse_mm
        assert rung.result.scores.rmse_mm == pytest.approx(expected, rel=1e-12)
    for candidate in comparison.candidates:
        expected = loss_scores(measured, candidate.result.predicted_mm[-1]).rmse_mm
        assert candidate.rmse_mm == pytest.approx(expected, rel=1e-12)
    # the residual is that of the final model
    np.testing.assert_allclose(
        comparison.residual_mm, measured - comparison.final.result.predicted_mm[-1]
    )


def test_a_rerun_with_another_effect_simulates_nothing_again(tmp_path, monkeypatch):
    # The API's "add it and watch the error fall": the same survey and line with
    # +arcing needs no run the first comparison did not make, and gives its numbers.
    import cwa.compare.simulations as simulations

    simulations.clear_simulation_cache()
    runs = []
    real_run = simulations._run

    def counted(job):
        runs.append(job.settings)
        return real_run(job)

    monkeypatch.setattr(simulations, "_run", counted)
    case = tiny_case(tmp_path, survey_offset_m=20.5)
    series = align_survey(tiny_survey())[0]
    first = compare_survey(series, case, ["mechanical"])
    simulated = len(runs)
    assert simulated > 0
    again = compare_survey(series, case, ["mechanical"], ["arcing"])
    assert len(runs) == simulated
    assert again.ladder[0].result.scores.rmse_mm == first.ladder[0].result.scores.rmse_mm
    assert {c.effect for c in again.candidates} == {
        c.effect for c in first.candidates if c.effect != "arcing"
    }


def test_a_kept_outcome_is_a_copy_and_another_input_is_another_run(tmp_path, monkeypatch):
    import cwa.compare.simulations as simulations

    runs = []
    real_run = simulations._run
    monkeypatch.setattr(simulations, "_run", lambda job: runs.append(job) or real_run(job))
    case = tiny_case(tmp_path, survey_offset_m=0.0)
    x = 0.5 * np.arange(39)
    wire = [(x, np.full(x.size, 0.5))]
    simulations.clear_simulation_cache()
    first = simulate_wires(case, x, wire, [case.run_settings])[0][case.run_settings]
    kept = first.wear.mean_contact_force_n.copy()
    first.wear.mean_contact_force_n[:] = 0.0
    again = simulate_wires(case, x, wire, [case.run_settings])[0][case.run_settings]
    np.testing.assert_array_equal(again.wear.mean_contact_force_n, kept)
    assert len(runs) == 1
    # another current, another worn wire: each is simulated
    simulate_wires(dataclasses.replace(case, current_a=300.0), x, wire, [case.run_settings])
    simulate_wires(case, x, [(x, np.full(x.size, 0.6))], [case.run_settings])
    assert len(runs) == 3


def test_ladder_and_candidates_cover_the_catalogue(comparison):
    assert [r.added for r in comparison.ladder] == [None, "arcing"]
    catalogue = set(builtin_effects()) | set(dynamic_effects())
    tried = {c.effect for c in comparison.candidates} | set(comparison.final.effects)
    assert tried | set(comparison.not_tried) == catalogue
    assert not tried & set(comparison.not_tried)
    significant = [c.verdict.significant for c in comparison.candidates]
    assert significant == sorted(significant, reverse=True)


def test_reversed_traffic_on_a_new_symmetric_wire_is_the_mirror_image(comparison):
    # The first campaign is a new wire and the line is mirror-symmetric, so the reversed
    # runs of the first interval wear the mirror image of the forward runs on bins
    # placed symmetrically about the line's centre.
    forward = comparison.signatures["mechanical"][0]
    reverse = forward + comparison.signatures["running_direction"][0]
    np.testing.assert_allclose(reverse, forward[::-1], rtol=1e-9, atol=1e-12)
    assert np.max(np.abs(forward - forward[::-1])) > 1e-3 * np.max(forward)


def test_second_pantograph_counts_each_pantograph_as_a_pass(comparison):
    # Passes are pantograph passes: a two-pantograph run halves the trains, so the
    # variant's loss is the mean of a leading and a trailing pantograph, of the order of
    # the single-pantograph loss rather than twice it.
    single = comparison.signatures["mechanical"][0]
    variant = single + comparison.signatures["second_pantograph"][0]
    ratio = np.nansum(variant) / np.nansum(single)
    assert 0.7 < ratio < 1.5


def test_diagnosis_holds_the_issue_keys_in_survey_coordinates(comparison):
    d = diagnosis_dict(comparison)
    assert set(d["baseline"]) >= {"effects", "rmse_mm", "r2"}
    assert d["noise_floor_mm"] > 0
    for c in d["candidates"]:
        assert set(c) >= {"effect", "rmse_mm", "delta_rmse_mm", "score", "significant"}
    x = comparison.position_m
    for f in d["failures"]:
        assert x[0] - 0.5 <= f["start_m"] < f["end_m"] <= x[-1] + 0.5
        assert f["location_class"] in {"support", "dropper", "midspan", "other"}
    assert len(d["binarisation"]) == len(comparison.year_pairs) == 2
    assert all(0 <= b["occurrence_rate"] <= 1 for b in d["binarisation"])


def test_spread_in_the_base_model_takes_speed_spread_out_of_the_candidates(tmp_path):
    case = tiny_case(tmp_path, spread_kmh=10.0)
    effect = dynamic_effects()["speed_spread"]
    assert is_dynamic(effect)
    with pytest.raises(InputError, match="already runs at several speeds"):
        effect.runs(case.run_settings, case.speeds)


def test_bad_choices_raise_before_any_simulation(tmp_path):
    series = align_survey(tiny_survey())[0]
    case = tiny_case(tmp_path, current_a=None)
    with pytest.raises(InputError, match="needs current"):
        compare_survey(series, case, ["mechanical"], ["arcing"])
    with pytest.raises(InputError, match="unknown effect 'frication'"):
        compare_survey(series, case, ["frication"])
    with pytest.raises(InputError, match="wear-term effect"):
        compare_survey(series, case, ["running_direction"])
    outside = tiny_case(tmp_path, survey_offset_m=45.0)
    with pytest.raises(InputError, match="outside the simulated line"):
        compare_survey(series, outside, ["mechanical"])


def test_wear_offset_holds_the_ends_and_bridges_gaps():
    x = np.array([10.0, 11.0, 12.0, 13.0])
    loss = np.array([0.2, np.nan, 0.4, -0.1])
    offset = wear_offset(x, loss, 20.0)
    assert offset.position_m[0] == 0.0 and offset.position_m[-1] == 20.0
    assert np.interp(11.0, offset.position_m, offset.offset_mm) == pytest.approx(0.3)
    assert offset.offset_mm[0] == pytest.approx(0.2)
    assert offset.offset_mm[-1] == 0.0


def _in_place(x, thickness) -> AlignedSeries:
    """Campaigns already on one grid, a year apart from 2020 (no alignment)."""
    years = np.arange(2020, 2020 + len(thickness))
    avg = np.array(thickness)
    return AlignedSeries(
        section="S",
        wire="W",
        position_m=x,
        years=years,
        epoch_years=years.astype(float),
        avg_thickness_mm=avg,
        min_thickness_mm=avg - 0.05,
        shift_m={int(y): 0.0 for y in years},
        correlation={int(y): 1.0 for y in years},
        reference_year=2020,
        sampling_interval_m=0.5,
        reported={int(y): (x, a, a - 0.05) for y, a in zip(years, avg, strict=True)},
    )


def _worn_by_the_model(case, c_true: float) -> tuple[np.ndarray, list[np.ndarray]]:
    """Three campaigns of a wire that each year loses c_true × the mechanical loss
    simulated on that year's wire, without rounding or noise."""
    catalogue = builtin_effects()
    x = 0.5 * np.arange(39)
    thickness = [11.5 - 0.3 * np.exp(-(((x - 8.0) / 1.5) ** 2))]
    wire = wire_type(case.catenary.wire_type)
    runs = [(case.run_settings, 1.0)]
    for _ in range(2):
        loss = wire.nominal_diameter_mm - thickness[-1]
        outcomes = simulate_wires(case, x, [(x, loss)], [case.run_settings])[0]
        interval = interval_conditions(x, case.passes_per_year, loss, wire, outcomes, runs)
        thickness.append(thickness[-1] - c_true * catalogue["mechanical"].loss_mm(interval))
    return x, thickness


def test_a_survey_worn_by_the_model_itself_is_recovered_exactly(tmp_path):
    # Truth: each year the wire loses c × the mechanical loss simulated on that year's
    # wire. No rounding and no noise, so the held-out fit must find c and leave no error;
    # this checks the whole chain (wear offsets, passes per interval, interval order).
    case = tiny_case(tmp_path, current_a=None)
    c_true = 0.37
    x, thickness = _worn_by_the_model(case, c_true)
    # the campaigns are in place by construction: no alignment, whose correlation would
    # take the wear's change of the profile's shape for small offsets
    series = _in_place(x, thickness)
    result = compare_survey(series, case, ["mechanical"], candidates=())
    assert result.candidates == []
    # the campaigns are where the model's forecast puts them: the check sees no gap
    assert set(result.alignment_check_m) == {2021, 2022}
    assert all(abs(gap) < 0.01 for gap in result.alignment_check_m.values())
    fit = result.final.result
    # NNLS on exact data: only floating-point round-off separates the fit from the truth
    assert fit.coefficients[0] == pytest.approx(c_true, rel=1e-9)
    assert fit.scores.rmse_mm < 1e-9
    # with nothing left to try the diagnosis says so plainly
    assert diagnosis_dict(result)["unexplained"] is True
    assert any("no candidate effect" in line for line in summary_lines(result))
    assert not any(w.startswith("alignment of") for w in result.warnings)
    assert not summary_lines(result)[0].startswith("caution")
    # a campaign the alignment found a far better match for beyond its search is named
    # among the comparison's warnings (its losses are then wrong)
    doubtful = dataclasses.replace(series, far_match={2022: (-13.3, 0.86)})
    result = compare_survey(doubtful, case, ["mechanical"], candidates=())
    (note,) = [w for w in result.warnings if w.startswith("alignment of 2022")]
    assert "--campaign-offset 2022:-13.30" in note
    # and the summary says first that everything after it rests on that campaign
    assert result.doubtful_years == (2022,)
    assert summary_lines(result)[0].startswith("caution: the alignment of campaign 2022")
    assert diagnosis_dict(result)["doubtful_campaigns"] == [2022]


def test_wire_renewed_before_the_last_campaign_is_not_scored_as_a_negative_loss(tmp_path):
    # The model's own wear, with 13–18.5 m replaced by new wire (12.0 mm) before the last
    # campaign. Read as loss, the renewal leaves 0.51 mm RMS in the held-out pair
    # (measured with the renewal check switched off). Left out, the fit is as exact as
    # without it but for the earlier campaigns' readings there, which the simulation
    # then bridges like dropouts, so that the force beside the stretch (the bin at
    # 19 m) differs from the truth's: 4.2e-3 mm RMS measured, so 0.01 mm, 50 times
    # below what the renewal would leave, and c within 0.1 %.
    case = tiny_case(tmp_path, current_a=None)
    x, thickness = _worn_by_the_model(case, 0.37)
    thickness[-1] = np.where((x >= 13.0) & (x <= 18.5), 12.0, thickness[-1])
    result = compare_survey(_in_place(x, thickness), case, ["mechanical"], candidates=())
    (note,) = [w for w in result.warnings if w.startswith("wire renewed: ")]
    assert "13.0–18.5 m" in note and "in 2022 than in 2021" in note
    fit = result.final.result
    assert fit.coefficients[0] == pytest.approx(0.37, rel=1e-3)
    assert fit.scores.rmse_mm < 0.01


def test_scores_on_blocks_are_those_of_block_means_and_the_residual_stays_per_bin(tmp_path):
    # --score-block-m 1.0: two 0.5 m bins a block. Every score is loss_scores of the
    # block means of measurement and prediction, against the floor of block means; the
    # prediction, the residual and the failures stay bin by bin.
    case = tiny_case(tmp_path, survey_offset_m=20.5, output_spacing_m=0.2137)
    series = align_survey(tiny_survey())[0]
    with pytest.raises(InputError, match="whole number"):
        compare_survey(series, case, ["mechanical"], score_block_m=0.7)
    result = compare_survey(series, case, ["mechanical"], ["arcing"], score_block_m=1.0)
    assert result.score_block_bins == 2
    np.testing.assert_allclose(result.floor_pair_mm, result.noise.block_pair_mm(2))
    assert result.floor_total_mm == pytest.approx(result.noise.block_total_mm(2))
    measured = result.measured_mm[-1]
    for fit in [r.result for r in result.ladder] + [c.result for c in result.candidates]:
        assert fit.predicted_mm.shape == result.measured_mm.shape
        predicted = np.where(np.isfinite(measured), fit.predicted_mm[-1], np.nan)
        expected = loss_scores(block_means(measured, 2), block_means(predicted, 2))
        assert fit.scores.rmse_mm == pytest.approx(expected.rmse_mm, rel=1e-12)
        assert fit.scores.n_bins == expected.n_bins < np.isfinite(measured).sum()
        assert fit.scores.noise_floor_mm == result.floor_pair_mm[-1]
    np.testing.assert_allclose(result.residual_mm, measured - result.final.result.predicted_mm[-1])
    assert diagnosis_dict(result)["score_block_m"] == 1.0
    assert diagnosis_dict(result)["noise_floor_mm"] == result.floor_pair_mm[-1]
    checked = result.noise_with_alignment_check.block_pair_mm(2)[-1]
    assert diagnosis_dict(result)["noise_floor_with_alignment_check_mm"] == checked
    # (the tiny survey's first campaign is a flat new wire: a caution may come first)
    lines = [line for line in summary_lines(result) if not line.startswith("caution")]
    assert "1 m blocks" in lines[0]


def worn_survey(case, settings: RunSettings, c_true: float, years: int = 3):
    """Noise-free survey of the tiny line (survey 0–19 m), a new 11.5 mm wire worn by ``settings``.

    Each year the wire loses ``c_true`` × the mechanical loss simulated with ``settings``
    (a variant of the case's run: a mass, a pre-sag) on that year's wire.
    """
    catalogue = builtin_effects()
    x = 0.5 * np.arange(39)
    thickness = [np.full(x.size, 11.5)]
    wire = wire_type(case.catenary.wire_type)
    for _ in range(years):
        loss = wire.nominal_diameter_mm - thickness[-1]
        outcomes = simulate_wires(case, x, [(x, loss)], [settings])[0]
        interval = interval_conditions(
            x, case.passes_per_year, loss, wire, outcomes, [(settings, 1.0)]
        )
        thickness.append(thickness[-1] - c_true * catalogue["mechanical"].loss_mm(interval))
    return _in_place(x, thickness)


def _point_mass_survey(case, mass_kg: float, c_true: float):
    """:func:`worn_survey` with ``mass_kg`` at 29 m of the line (survey 9 m)."""
    heavy = dataclasses.replace(case.run_settings, added_cw_masses=((29.0, mass_kg),))
    return worn_survey(case, heavy, c_true)


def test_a_hidden_point_mass_is_found_by_the_search(tmp_path):
    # Truth: each year the wire loses c × the mechanical loss simulated with a 5 kg mass
    # at 29 m of the line (survey 9 m). With no noise the search must keep that grid point
    # (a residual peak, a mass of the grid), and the refit must reproduce the truth
    # exactly: c·L_base + s·(L_mass − L_base) with s = c.
    case = tiny_case(tmp_path, current_a=None)
    c_true = 0.37
    series = _point_mass_survey(case, 5.0, c_true)
    result = compare_survey(series, case, ["mechanical"], candidates=("concentrated_mass",))
    assert result.searched["concentrated_mass"] == {"position_m": 9.0, "mass_kg": 5.0}
    (candidate,) = result.candidates
    assert candidate.result.coefficients == pytest.approx([c_true, c_true], rel=1e-6)
    assert candidate.rmse_mm < 1e-9 < result.final.result.scores.rmse_mm
    assert candidate.verdict.significant
    entry = diagnosis_dict(result)["candidates"][0]
    assert entry["searched"] == {"position_m": 9.0, "mass_kg": 5.0}


def test_the_search_resolves_a_mass_between_factor_two_steps(tmp_path):
    # Truth as above with 7 kg: from the 5 kg start, steps of 2 alone could keep only
    # 5 or 10 kg (a factor 1.4 off); the √2 steps reach 7.07 kg. On noise-free data the
    # kept mass must lie within half a √2 step (2^¼) of the truth.
    case = tiny_case(tmp_path, current_a=None)
    series = _point_mass_survey(case, 7.0, 0.37)
    result = compare_survey(series, case, ["mechanical"], candidates=("concentrated_mass",))
    found = result.searched["concentrated_mass"]
    assert found["position_m"] == 9.0
    assert abs(np.log(found["mass_kg"] / 7.0)) <= 0.25 * np.log(2.0), found


def test_summary_names_the_closest_candidate_when_none_is_significant(comparison):
    best = comparison.candidates[0]
    weak = dataclasses.replace(
        best,
        verdict=dataclasses.replace(
            best.verdict, delta_rmse_mm=0.01, two_se_mm=0.03, significant=False
        ),
    )
    quiet = dataclasses.replace(comparison, candidates=[weak])
    lines = summary_lines(quiet)
    # after a ladder the line speaks of candidates beyond the effects already added
    expected = "no further candidate effect" if len(quiet.ladder) > 1 else "no candidate effect"
    assert any(line.startswith(expected) for line in lines)
    (closest,) = [line for line in lines if "closest:" in line]
    assert best.effect in closest and "0.0300 mm" in closest
    # failures are called unexplained only when there are some
    assert comparison.failures
    assert any("the failures below stay unexplained" in line for line in lines)
    explained = summary_lines(dataclasses.replace(quiet, failures=[]))
    assert not any("unexplained" in line for line in explained)
    assert any("no stretch of the residual stands out" in line for line in explained)


def test_summary_of_a_significant_candidate_says_why_what_and_how_to_add_it(comparison):
    from cwa.commands.compare import parse_effects

    best = comparison.candidates[0]
    strong = dataclasses.replace(
        best,
        verdict=dataclasses.replace(
            best.verdict,
            delta_rmse_mm=0.05,
            two_se_mm=0.02,
            delta_criterion=-40.0,
            significant=True,
        ),
    )
    lines = summary_lines(dataclasses.replace(comparison, candidates=[strong]))
    (head,) = [line for line in lines if line.startswith("best candidate:")]
    assert f"adding {best.effect}" in head
    assert "down 0.0500 mm, more than two bootstrap SE of 0.0200 mm" in head
    assert "BIC -40" in head
    effect = comparison.effects[best.effect]
    assert f"  what it stands for: {effect.physics}" in lines
    assert f"  without it the model assumes: {effect.without}" in lines
    prefix = "  add it: rerun cwa compare with --effects "
    (hint,) = [line for line in lines if line.startswith(prefix)]
    # the hint reruns the comparison's own ladder with the candidate as one more rung
    baseline, additions = parse_effects(hint.removeprefix(prefix))
    assert baseline == list(comparison.ladder[0].effects)
    assert additions == [r.added for r in comparison.ladder[1:]] + [best.effect]
    assert not any("also significant" in line for line in lines)


def test_a_significant_candidate_on_a_model_within_the_noise_floor_is_flagged(comparison):
    # a heavily worn two-campaign survey (cwa synth, Dutch line, mechanical truth, 100
    # passes a day, seed 1) had speed_spread "significant" at 0.179 → 0.159 mm against a
    # floor of 0.222 mm, while against the noise-free truth it went 0.107 → 0.143 mm: it
    # fitted the measurement error. The summary says so beside such a candidate
    best = comparison.candidates[0]
    strong = dataclasses.replace(best, verdict=dataclasses.replace(best.verdict, significant=True))
    rmse = comparison.final.result.scores.rmse_mm

    def caution(floor_mm: float) -> bool:
        floors = np.append(np.asarray(comparison.floor_pair_mm)[:-1], floor_mm)
        lines = summary_lines(
            dataclasses.replace(comparison, candidates=[strong], floor_pair_mm=floors)
        )
        return any("already within the noise floor" in line for line in lines)

    assert caution(1.2 * rmse)
    assert not caution(0.8 * rmse)


def test_an_effect_absent_from_the_calibration_intervals_is_not_fitted(comparison, tmp_path):
    # 150 N of uplift at 170 km/h on the tiny line: the pantograph never loses contact,
    # so arcing leaves no loss to calibrate its factor on. Chosen by the user it stays,
    # with a note; as a candidate it is not tried (a factor fitted on a bin or two
    # would multiply whatever contact loss the held-out interval brings).
    assert np.count_nonzero(comparison.signatures["arcing"][:-1]) < MIN_TRAINING_BINS
    assert any("'arcing' leaves no loss" in note for note in comparison.warnings)
    case = tiny_case(tmp_path, survey_offset_m=20.5, output_spacing_m=0.2137)
    series = align_survey(tiny_survey())[0]
    alone = compare_survey(series, case, ["mechanical"], candidates=("arcing",))
    assert [c.effect for c in alone.candidates] == []
    assert "nothing to fit its factor on" in alone.not_tried["arcing"]


@dataclasses.dataclass(frozen=True)
class _TwoBinEffect:
    """A user's effect that wears only two bins: too few to calibrate a factor on."""

    name: str = "two_bins"
    physics: str = "a test effect"
    signature: str = "two bins"
    without: str = "nothing"
    parameters: tuple = ()
    needs: tuple = ("passes",)

    def loss_mm(self, interval):
        loss = np.zeros(interval.position_m.shape)
        loss[[10, 20]] = 0.05
        return loss


def test_an_effect_with_loss_in_two_calibration_bins_is_not_fitted(tmp_path):
    case = tiny_case(tmp_path, survey_offset_m=20.5, output_spacing_m=0.2137)
    series = align_survey(tiny_survey())[0]
    effect = _TwoBinEffect()
    alone = compare_survey(
        series, case, ["mechanical"], candidates=("two_bins",), extra_effects=[effect]
    )
    assert [c.effect for c in alone.candidates] == []
    assert "only 2 bins" in alone.not_tried["two_bins"]
    chosen = compare_survey(
        series, case, ["mechanical"], ["two_bins"], candidates=(), extra_effects=[effect]
    )
    assert any("'two_bins' leaves a loss in only 2 bins" in n for n in chosen.warnings)


def test_a_force_near_zero_is_not_printed_as_zero():
    # "min 0 N" beside "no contact loss" read as a contradiction on a C440 survey whose
    # stretch came within 0.008 N of losing contact; only an exact 0 prints as 0
    assert force_words(0.00786) == "0.0079 N"
    assert force_words(0.0) == "0 N"
    assert force_words(1.75) == "1.8 N"
    assert force_words(20.3) == "20 N"


def test_failure_lines_say_what_the_simulation_shows_there(comparison):
    """Issue 5 item 2: each failure with mean and minimum force, contact loss and
    current; a stretch that never lost contact says so instead of 'up to 0.0 %'."""
    lines = summary_lines(comparison)
    shown = comparison.failures[:5]
    assert shown, "the tiny comparison has no failure to describe"
    for seg in shown:
        (line,) = [ln for ln in lines if ln.startswith(f"  {seg.start_m:.1f}–{seg.end_m:.1f} m")]
        assert f"mean force {force_words(seg.simulated['mean_force_n']['mean'])}" in line
        assert f"min {force_words(seg.simulated['min_force_n']['min'])}" in line
        worst = seg.simulated["contact_loss_fraction"]["max"]
        assert ("no contact loss" in line) == (worst == 0)
        current = seg.simulated["current_a"]["mean"]
        assert (f"mean current {current:.0f} A" in line) == (current > 0)


@pytest.mark.parametrize(
    "after_mm, words",
    [
        (0.1, "lowers the held-out RMSE from 0.2000 to 0.1000 mm"),
        (0.3, "raises the held-out RMSE from 0.2000 to 0.3000 mm"),
        (0.20000004, "leaves the held-out RMSE at 0.2000 mm"),
    ],
)
def test_a_ladder_step_reads_as_what_the_numbers_say(comparison, after_mm, words):
    base, step = comparison.ladder[0], comparison.ladder[1]

    def at(rung, rmse_mm):
        scores = dataclasses.replace(rung.result.scores, rmse_mm=rmse_mm)
        return dataclasses.replace(rung, result=dataclasses.replace(rung.result, scores=scores))

    sentence = explain_step(comparison, at(step, after_mm), at(base, 0.2))
    assert words in sentence
    assert sentence.startswith(f"adding {step.added} ")


def test_a_height_irregularity_given_to_the_case_reaches_every_run(tmp_path):
    """The measured height of the wire enters each simulation beside the wear offset: a
    5 mm dip of the underside changes the force by tens of newtons where it sits (the
    head is pushed down, then bounces), much more than anywhere else."""
    from cwa.sim.model import ContactOffset

    case = tiny_case(tmp_path, survey_offset_m=0.0)
    x = 0.5 * np.arange(39)
    loss = np.full(x.size, 0.5)
    model = np.linspace(0.0, case.catenary.length_m, 1201)
    # a 5 mm bump of the underside's height (lower) around 10 m along the line
    bump = ContactOffset(model, -5.0 * np.exp(-(((model - 10.0) / 1.0) ** 2)))
    bumpy = dataclasses.replace(case, height_irregularity=bump)
    flat = simulate_wires(case, x, [(x, loss)], [case.run_settings])[0][case.run_settings]
    rough = simulate_wires(bumpy, x, [(x, loss)], [case.run_settings])[0][case.run_settings]
    f_flat = np.nanmean(flat.wear.mean_contact_force_n, axis=1)
    f_rough = np.nanmean(rough.wear.mean_contact_force_n, axis=1)
    change = np.abs(f_rough - f_flat)
    near = np.abs(x - 10.0) < 2.0
    assert change[near].max() > 20.0
    assert change[np.abs(x - 10.0) > 8.0].max() < 0.5 * change[near].max()


def test_a_floor_raised_by_the_alignment_check_gets_a_note_naming_the_pair():
    # A wire thinning linearly along the line (0.05 mm/m) that loses 0.1 mm a year
    # everywhere: a campaign 1 m off the wire that the alignment cannot see errs by
    # 1 × 0.05 = 0.05 mm in every bin, above the white floor of ≈ 0.04 mm, so the
    # checked floor of its pair rises past CHECKED_FLOOR_RATIO and that pair alone
    # gets a note, by name.
    x = np.arange(400) * 0.5
    g = -0.05  # [mm/m]
    profiles = [11.5 + g * x - 0.1 * k for k in range(3)]
    years = [2020, 2021, 2022]
    series = align_series(
        {y: x for y in years},
        dict(zip(years, profiles, strict=True)),
        dict(zip(years, profiles, strict=True)),
        max_shift_m=0.0,
        sampling_interval_m=0.5,
    )
    own = yearly_loss_noise_floor(series)
    # 2022 alone is 1 m off its predecessor: only the second pair carries its error
    checked = yearly_loss_noise_floor(series, relative_shift_m={2021: 0.0, 2022: 1.0})
    ratios = [c.total_mm / o.total_mm for o, c in zip(own.pairs, checked.pairs, strict=True)]
    assert ratios[0] == pytest.approx(1.0) and ratios[1] > CHECKED_FLOOR_RATIO
    notes = checked_floor_notes(own, checked)
    assert len(notes) == 1 and notes[0].startswith("pair 2021–2022:")
    assert "--campaign-offset YEAR:M" in notes[0]  # the way out, for a user who has them
    assert checked_floor_notes(own, own) == []


def test_the_chained_forecast_finds_where_a_migrating_pattern_put_each_campaign():
    # A worn pattern that moves 0.2 m downstream a year over a wire losing 0.3 mm a year:
    # the correlation alignment follows the pattern and so puts campaign k 0.2·k m short
    # of where it was measured. Given the true loss as the model's, the chained
    # forecasts must find those offsets: 0.2, 0.4 and 0.6 m since the reference
    # (measured 0.19, 0.41, 0.59; unchained forecasts, each from the campaign as the
    # alignment placed it, summed to 0.18, 0.48, 0.66).
    rng = np.random.default_rng(7)
    fine = np.arange(0.0, 300.0, 0.01)
    texture = np.convolve(rng.normal(size=fine.size), np.ones(150) / 150.0, mode="same")
    texture *= 0.3 / texture.std()
    dx, move, years = 0.5, 0.2, [2020, 2021, 2022, 2023]
    x = np.arange(20.0, 280.0, dx)

    def campaign(k):
        thickness = 11.0 - 0.3 * k + np.interp(fine - move * k, fine, texture)
        return np.array([thickness[np.abs(fine - c) < dx / 2].mean() for c in x])

    true = [campaign(k) for k in range(len(years))]
    series = align_series(
        {y: x for y in years},
        dict(zip(years, true, strict=True)),
        dict(zip(years, true, strict=True)),
        sampling_interval_m=dx,
    )
    assert series.shift_m[2023] == pytest.approx(-0.6, abs=0.05)  # followed the pattern
    losses = [true[k] - true[k + 1] for k in range(len(years) - 1)]
    on_grid = [np.interp(series.position_m, x, loss) for loss in losses]

    check = forecast_alignment_check(series, yearly_loss_mm(series), np.stack(on_grid))
    found = np.cumsum([check[y] for y in years[1:]])
    np.testing.assert_allclose(found, [0.2, 0.4, 0.6], atol=0.02)

    # Aligned on 2021 instead, that campaign is the one on the wire: the others are off
    # by 0.2 m a year from it, 2020 the other way (measured -0.19, 0.19, 0.41).
    later = align_series(
        {y: x for y in years},
        dict(zip(years, true, strict=True)),
        dict(zip(years, true, strict=True)),
        reference_year=2021,
        sampling_interval_m=dx,
    )
    on_grid = [np.interp(later.position_m, x, loss) for loss in losses]  # its own grid
    check = forecast_alignment_check(later, yearly_loss_mm(later), np.stack(on_grid))
    since = offsets_since_reference(check, years, 2021)
    np.testing.assert_allclose([since[y] for y in years], [-0.2, 0.0, 0.2, 0.4], atol=0.02)
    assert misplaced_campaigns(check, later).keys() == {2020, 2022, 2023}
    # a flat campaign is not named: where it sits hardly changes its losses
    flat = dataclasses.replace(later, flat_years=(2020,))
    assert misplaced_campaigns(check, flat).keys() == {2022, 2023}


def test_the_evidence_figure_draws_a_signature_only_where_the_residual_is_measured(comparison):
    from cwa.report.compare_figures import candidate_evidence

    gaps = comparison.residual_mm.copy()
    gaps[:5] = np.nan  # bins the held-out pair did not measure
    fig = candidate_evidence(dataclasses.replace(comparison, residual_mm=gaps))
    try:
        for ax in fig.axes[: len(comparison.candidates[:3])]:
            residual, signature = ax.get_lines()
            assert np.array_equal(
                np.isfinite(signature.get_ydata()), np.isfinite(residual.get_ydata())
            )
    finally:
        import matplotlib.pyplot as plt

        plt.close(fig)


def _fold(share: float, chance: float, p_value: float, periodic_rms_mm: float):
    from cwa.compare.periodicity import Periodicity

    return Periodicity(
        period_m=20.0,
        explained_share=share,
        chance_share=chance,
        p_value=p_value,
        periodic_rms_mm=periodic_rms_mm,
        n_periods=5.0,
        n_bins=200,
        phase_m=np.arange(40) * 0.5,
        profile_mm=np.zeros(40),
    )


def test_the_summary_says_whether_the_residual_repeats_span_after_span(comparison):
    from cwa.compare.periodicity import SpanPeriodicity

    floor = comparison.noise.pair_mm[-1]
    steady = dataclasses.replace(comparison, alignment_check_m={2021: 0.02}, misplaced_m={})

    def lines_with(span, two=None, alternation=float("nan"), base=steady):
        folded = SpanPeriodicity(span, two, alternation)
        return summary_lines(dataclasses.replace(base, periodicity=folded))

    big = lines_with(_fold(0.6, 0.1, 1e-40, 2.0 * floor))
    (line,) = [ln for ln in big if "repeats span after span" in ln]
    assert "alike in every span" in line and "misplaced" not in line
    # with a campaign the alignment check puts 0.12 m off (0.06 m a year against the
    # one before, as the check holds them), the line says so
    moved = dataclasses.replace(
        comparison, alignment_check_m={2021: 0.06, 2022: 0.06}, misplaced_m={2022: 0.12}
    )
    assert any(
        "misplaced" in ln for ln in lines_with(_fold(0.6, 0.1, 1e-40, 2.0 * floor), base=moved)
    )
    small = lines_with(_fold(0.6, 0.1, 1e-40, 0.5 * floor))
    assert any("but within the noise floor" in ln for ln in small)
    # a share barely above chance is no repetition, however small its p-value
    faint = lines_with(_fold(0.15, 0.1, 1e-6, 2.0 * floor))
    assert any(ln.startswith("the residual does not repeat with the span") for ln in faint)
    alternating = lines_with(
        _fold(0.6, 0.1, 1e-40, 2.0 * floor), _fold(0.9, 0.2, 1e-60, 3.0 * floor), 1e-20
    )
    assert any("alternates from span to span" in ln for ln in alternating)
    assert not any("alternates" in ln for ln in big)
    every_other = lines_with(
        _fold(0.15, 0.1, 0.5, 2.0 * floor), _fold(0.9, 0.2, 1e-60, 3.0 * floor), 1e-20
    )
    assert any(ln.startswith("the residual repeats every two spans") for ln in every_other)
    recorded = diagnosis_dict(
        dataclasses.replace(
            comparison,
            periodicity=SpanPeriodicity(_fold(0.6, 0.1, 1e-40, 1.0), None, float("nan")),
        )
    )["residual_periodicity"]
    assert recorded["span"]["repeats"] and recorded["span"]["explained_share"] == 0.6
    assert recorded["two_spans"] is None and recorded["alternation_p_value"] is None


def test_a_residual_shorter_than_two_spans_is_not_folded_and_says_why(comparison):
    # the tiny survey covers 19.5 m of the line's 20 m spans: no phase has two bins
    assert comparison.periodicity is None
    (note,) = [n for n in comparison.warnings if "not folded on the span" in n]
    assert "at least 2 periods" in note
    assert diagnosis_dict(comparison)["residual_periodicity"] is None
    assert not any("repeat" in line for line in summary_lines(comparison))


def test_given_campaign_offsets_skip_the_alignment_check_and_set_their_floor(tmp_path):
    # campaigns placed where the user says are on the wire: the forecast check, which
    # looks for an alignment that followed a moving pattern, is not run, and the noise
    # floor takes the offsets' stated uncertainty (0 m here: no alignment part at all)
    case = tiny_case(tmp_path, survey_offset_m=20.5)
    survey = tiny_survey()
    series = align_survey(survey, known_shift_m={2021: 0.0, 2022: 0.0})[0]
    assert series.given_years == (2021, 2022)
    result = compare_survey(
        series, case, ["mechanical"], candidates=[], given_offset_uncertainty_m=0.0
    )
    assert result.alignment_check_m == {}
    assert result.noise_with_alignment_check is None
    assert all(p.alignment_mm == 0.0 for p in result.noise.pairs)
    assert any("offsets given for 2021, 2022" in n and "0 m" in n for n in result.warnings)
    estimated = compare_survey(align_survey(survey)[0], case, ["mechanical"], candidates=[])
    assert estimated.alignment_check_m
    assert estimated.noise.total_mm > result.noise.total_mm


def test_the_report_lists_the_failures_in_the_order_of_the_diagnosis(comparison, tmp_path):
    """Largest |mean residual| × length first, as diagnosis.json and the summary: a narrow
    spike (high peak, small mean) does not jump ahead of a long stretch."""
    from cwa.compare.locations import structure_positions
    from cwa.compare.residuals import ResidualSegment
    from cwa.report.model_section import model_section

    def stretch(start_m, length_m, mean_mm, peak_mm):
        return ResidualSegment(start_m, start_m + length_m, start_m, mean_mm, peak_mm, "other")

    failures = [  # sizes 0.4, 0.15 and 0.1 mm·m; peaks 0.21, 0.16 and 0.30 mm
        stretch(30.0, 2.0, 0.20, 0.21),
        stretch(36.0, 1.0, -0.15, -0.16),
        stretch(24.0, 1.0, 0.10, 0.30),
    ]
    shown = dataclasses.replace(comparison, failures=failures)
    structure = structure_positions(tiny_case(tmp_path).catenary, 20.5)
    section = model_section(shown, structure)
    table = next(b for b in section.blocks if getattr(b, "key", None) == "failures")
    assert [row[0] for row in table.rows] == ["30.0", "36.0", "24.0"]
    assert [row[3] for row in table.rows] == ["+0.210", "-0.160", "+0.300"]


def test_the_summary_reads_the_residual_spectrum_against_white_noise_at_the_floor(comparison):
    # A residual periodic at the dropper spacing, 3x the floor in amplitude, over white
    # noise as large as the floor: the summary names the dropper spacing and puts it
    # some 30 dB above white noise (its power A²/2 = 4.5 σ² sits in one narrow line);
    # the noise's own peaks stay within a few dB of 0. White noise alone leaves the AR
    # spectrum flat: no peak to report.
    from cwa.compare.residuals import residual_spectrum

    sigma = comparison.noise.pair_mm[-1]
    x = np.arange(1200) * 0.5
    rng = np.random.default_rng(3)
    white = rng.normal(0.0, sigma, x.size)
    for residual, expect_line in (
        (white + 3.0 * sigma * np.sin(2 * np.pi * x / 5.5), True),
        (white, False),
    ):
        spectrum = residual_spectrum(residual, 0.5, span_m=60.0, dropper_spacing_m=5.5)
        lines = summary_lines(dataclasses.replace(comparison, spectrum=spectrum))
        found = [line for line in lines if line.startswith("residual spectrum")]
        assert bool(found) == expect_line
        if expect_line:
            peaks = re.findall(r"([\d.]+) m \((?:([a-z ]+), )?([+-]\d+) dB\)", found[0])
            first_m, first_name, first_db = peaks[0]
            assert first_name == "dropper spacing" and float(first_m) == pytest.approx(
                5.5, rel=0.02
            )
            assert 25 <= int(first_db) <= 40
            assert all(abs(int(db)) <= 4 for _, _, db in peaks[1:])


def test_the_summary_gives_the_residual_by_location_class(comparison):
    line = next(s for s in summary_lines(comparison) if s.startswith("residual by location"))
    for name, stats in comparison.by_class.items():
        if stats.n_bins:
            assert f"{name} {stats.mean_mm:+.3f} ± {stats.std_mm:.3f} ({stats.n_bins})" in line
