"""The ``steady_arm_mass`` effect: a mass at every steady arm, carried by the run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_compare_run import tiny_case, worn_survey

from cwa.compare.dynamic import dynamic_effects
from cwa.compare.line_effects import STEADY_ARM_MASSES_KG
from cwa.compare.run import compare_survey
from cwa.compare.summary import summary_lines
from cwa.errors import InputError
from cwa.sim.assembly import assemble, build_mesh
from cwa.sim.model import RunSettings
from cwa.sim.run import simulate
from cwa.sim.statics import find_shape


def test_the_run_adds_the_mass_at_every_inner_support_and_nowhere_else(tmp_path):
    case = tiny_case(tmp_path)
    plain = case.catenary
    heavy = dataclasses.replace(plain, steady_arm_mass_kg=plain.steady_arm_mass_kg + 2.0)
    mesh = build_mesh(plain, 1.0)
    lengths = find_shape(plain, mesh).dropper_length_m
    added = assemble(heavy, mesh, lengths).mass - assemble(plain, mesh, lengths).mass
    inner = mesh.support_nodes[1:-1]
    # the end supports are held fixed; the 3-span line has two inner supports
    assert np.count_nonzero(added) == inner.size == 2
    assert np.sort(mesh.node_x_m[inner]) == pytest.approx([20.0, 40.0])
    assert added.sum() == pytest.approx(4.0, rel=1e-12)
    # the run's field gives the same simulation as the catenary's own value
    settings = dataclasses.replace(case.run_settings, added_steady_arm_mass_kg=2.0)
    by_run = simulate(plain, case.pantograph, settings)
    by_line = simulate(heavy, case.pantograph, case.run_settings)
    np.testing.assert_array_equal(by_run.strip_force_n, by_line.strip_force_n)
    # and a mass is felt: the force changes near the supports
    base = simulate(plain, case.pantograph, case.run_settings)
    assert np.abs(by_run.strip_force_n - base.strip_force_n).max() > 1.0


@pytest.mark.parametrize("mass", [-1.0, float("nan"), float("inf")])
def test_a_bad_steady_arm_mass_is_refused(mass):
    with pytest.raises(InputError, match="added_steady_arm_mass_kg"):
        RunSettings(100.0, added_steady_arm_mass_kg=mass)


def test_every_point_of_the_search_adds_its_mass_at_the_arms():
    effect = dynamic_effects()["steady_arm_mass"]
    x = 0.5 * np.arange(10)
    grid = effect.search_grid(np.zeros(x.size), x)
    assert [effect.describe(p) for p in grid] == [{"mass_kg": m} for m in STEADY_ARM_MASSES_KG]
    ((settings, share),) = effect.variant_runs(
        RunSettings(200.0, added_steady_arm_mass_kg=0.5), 3.0, 2.0
    )
    assert share == 1.0 and settings.added_steady_arm_mass_kg == 2.5
    # the local search steps by √2 and stays in its range
    assert [m for _, m in effect.refine_grid((0.0, 2.0), 0.5)] == pytest.approx(
        [2.0 / np.sqrt(2.0), 2.0 * np.sqrt(2.0)]
    )
    assert [m for _, m in effect.refine_grid((0.0, 16.0), 0.5)] == pytest.approx(
        [16.0 / np.sqrt(2.0)]
    )


def _worn_with(case, mass_kg: float, c_true: float, years: int = 3):
    """:func:`test_compare_run.worn_survey` on a wire with ``mass_kg`` at the arms."""
    variant = dataclasses.replace(case.run_settings, added_steady_arm_mass_kg=mass_kg)
    return worn_survey(case, variant, c_true, years)


def test_a_mass_of_the_grid_is_found_and_the_survey_recovered_exactly(tmp_path):
    # Truth: c × the mechanical loss with 2 kg at every arm. With no noise the search must
    # keep 2 kg and the refit c·L_base + s·(L_var − L_base) reproduce it with s = c.
    case = tiny_case(tmp_path, current_a=None)
    c_true = 0.37
    series = _worn_with(case, 2.0, c_true)
    result = compare_survey(series, case, ["mechanical"], candidates=("steady_arm_mass",))
    assert result.searched["steady_arm_mass"] == {"mass_kg": 2.0}
    (candidate,) = result.candidates
    assert candidate.result.coefficients == pytest.approx([c_true, c_true], rel=1e-6)
    assert candidate.rmse_mm < 1e-9 < result.final.result.scores.rmse_mm
    assert candidate.verdict.significant
    # the summary says what the search kept
    assert any("steady_arm_mass (searched: mass_kg 2)" in line for line in summary_lines(result))


def test_a_mass_between_the_grid_points_is_found_within_a_search_step(tmp_path):
    # 3 kg lies between the first masses 2 and 4 kg; the local search steps by √2, so the
    # mass kept must lie within a factor √2 of the truth and explain most of the residual.
    case = tiny_case(tmp_path, current_a=None)
    series = _worn_with(case, 3.0, 0.37)
    result = compare_survey(series, case, ["mechanical"], candidates=("steady_arm_mass",))
    found = result.searched["steady_arm_mass"]["mass_kg"]
    assert 3.0 / np.sqrt(2.0) <= found <= 3.0 * np.sqrt(2.0), found
    (candidate,) = result.candidates
    assert candidate.rmse_mm < 0.2 * result.final.result.scores.rmse_mm
