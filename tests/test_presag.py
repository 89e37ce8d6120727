"""The ``presag`` effect: the contact wire's pre-sag as built, carried by the run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_compare_run import tiny_case, worn_survey

from cwa.compare.dynamic import dynamic_effects
from cwa.compare.line_effects import PRESAG_STEPS_M, PRESAGS_M
from cwa.compare.run import compare_survey
from cwa.compare.summary import summary_lines
from cwa.errors import InputError
from cwa.sim.assembly import build_mesh
from cwa.sim.model import RunSettings
from cwa.sim.run import simulate
from cwa.sim.statics import find_shape


def slack_case(tmp_path, current_a=None):
    """The tiny line with its contact wire at 8 kN instead of 20 kN.

    A tensioned wire can hang with a pre-sag up to about w·L²/(8T) on droppers in
    tension: 0.033 m in the tiny line's 20 m spans at 20 kN, 0.083 m at 8 kN, so the
    first pre-sags 0, 0.03 and 0.06 m of the search fit (and 0.09 m does not).
    """
    case = tiny_case(tmp_path, current_a=current_a)
    return dataclasses.replace(
        case, catenary=dataclasses.replace(case.catenary, cw_tension_n=8000.0)
    )


def test_the_run_hangs_the_wire_with_its_presag_in_every_span(tmp_path):
    case = slack_case(tmp_path, current_a=600.0)
    design = case.catenary
    flat = dataclasses.replace(design, max_presag_m=0.0)
    sagged = dataclasses.replace(design, max_presag_m=0.05)
    mesh = build_mesh(design, 1.0)
    midspans = np.isin(mesh.node_x_m, [10.0, 30.0, 50.0])
    assert midspans.sum() == 3
    # the shape-finding hangs the contact wire on the design profile: at every midspan
    # it sits the pre-sag below the supports
    flat_height = find_shape(flat, mesh).cw_height_m[midspans]
    sag_height = find_shape(sagged, mesh).cw_height_m[midspans]
    np.testing.assert_allclose(flat_height - sag_height, 0.05, atol=1e-9)
    # the run's field gives the same simulation as the catenary's own value
    settings = dataclasses.replace(case.run_settings, presag_m=0.05)
    by_run = simulate(design, case.pantograph, settings)
    by_line = simulate(sagged, case.pantograph, case.run_settings)
    np.testing.assert_array_equal(by_run.strip_force_n, by_line.strip_force_n)
    # a run given the design's own pre-sag is the design's run
    same = dataclasses.replace(case.run_settings, presag_m=design.max_presag_m)
    np.testing.assert_array_equal(
        simulate(design, case.pantograph, same).strip_force_n,
        simulate(design, case.pantograph, case.run_settings).strip_force_n,
    )
    # and a pre-sag is felt: the force changes
    base = simulate(design, case.pantograph, case.run_settings)
    assert np.abs(by_run.strip_force_n - base.strip_force_n).max() > 1.0


@pytest.mark.parametrize("presag", [-0.01, float("nan"), float("inf")])
def test_a_bad_presag_is_refused(presag):
    with pytest.raises(InputError, match="presag_m"):
        RunSettings(100.0, presag_m=presag)


def test_every_point_of_the_search_sets_its_presag():
    effect = dynamic_effects()["presag"]
    x = 0.5 * np.arange(10)
    grid = effect.search_grid(np.zeros(x.size), x)
    assert [effect.describe(p) for p in grid] == [{"presag_m": v} for v in PRESAGS_M]
    ((settings, share),) = effect.variant_runs(RunSettings(200.0), 3.0, 0.03)
    assert share == 1.0 and settings.presag_m == 0.03
    # the local search steps both ways by each step and stays in its range
    big, small = PRESAG_STEPS_M
    assert [v for _, v in effect.refine_grid((0.0, 0.06), 0.5)] == pytest.approx(
        [0.06 - big, 0.06 + big, 0.06 - small, 0.06 + small]
    )
    assert [v for _, v in effect.refine_grid((0.0, 0.0), 0.5)] == pytest.approx([big, small])


def _worn_with(case, presag_m: float, c_true: float, years: int = 3):
    """:func:`test_compare_run.worn_survey` on a wire with ``presag_m``."""
    variant = dataclasses.replace(case.run_settings, presag_m=presag_m)
    return worn_survey(case, variant, c_true, years)


def test_a_presag_of_the_grid_is_found_and_the_survey_recovered_exactly(tmp_path):
    # Truth: c × the mechanical loss on a wire hung with 0.06 m of pre-sag where the line
    # says 0.01 m. With no noise the search must keep 0.06 m and the refit
    # c·L_base + s·(L_var − L_base) reproduce the survey with s = c.
    case = slack_case(tmp_path)
    c_true = 0.37
    series = _worn_with(case, 0.06, c_true)
    result = compare_survey(series, case, ["mechanical"], candidates=("presag",))
    assert result.searched["presag"] == {"presag_m": 0.06}
    (candidate,) = result.candidates
    assert candidate.result.coefficients == pytest.approx([c_true, c_true], rel=1e-6)
    assert candidate.rmse_mm < 1e-9 < result.final.result.scores.rmse_mm
    assert candidate.verdict.significant
    assert any("presag (searched: presag_m 0.06)" in line for line in summary_lines(result))


def test_a_presag_between_the_grid_points_is_found_within_the_smallest_step(tmp_path):
    # 0.04 m lies between the first pre-sags 0.03 and 0.06 m; the local search moves by
    # 15 and 7.5 mm, so the pre-sag kept must lie within 7.5 mm of the truth.
    case = slack_case(tmp_path)
    series = _worn_with(case, 0.04, 0.37)
    result = compare_survey(series, case, ["mechanical"], candidates=("presag",))
    found = result.searched["presag"]["presag_m"]
    assert abs(found - 0.04) <= PRESAG_STEPS_M[1] + 1e-12, found
    (candidate,) = result.candidates
    assert candidate.rmse_mm < 0.2 * result.final.result.scores.rmse_mm


def test_a_presag_the_droppers_cannot_hold_is_not_tried(tmp_path):
    # At 8 kN the 20 m spans hold at most ≈ 0.083 m: 0.09 and 0.12 m would put droppers
    # in compression, so the search leaves them out and runs on the rest
    case = slack_case(tmp_path)
    effect = dynamic_effects()["presag"]
    grid = effect.search_grid(np.zeros(5), 0.5 * np.arange(5))
    admitted = [p[1] for p in grid if effect.admits(case.catenary, case.run_settings, p)]
    assert admitted == [0.0, 0.03, 0.06]
    with pytest.raises(InputError, match="compression"):
        simulate(
            case.catenary, case.pantograph, dataclasses.replace(case.run_settings, presag_m=0.09)
        )
