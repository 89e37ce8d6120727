"""A concentrated mass on the contact wire: its weight, its inertia, its direction."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from cwa.errors import InputError
from cwa.sim.assembly import assemble, build_mesh, point_mass_nodes
from cwa.sim.model import GRAVITY_M_PER_S2, RunSettings
from cwa.sim.presets import get_preset
from cwa.sim.run import simulate
from cwa.sim.statics import find_shape
from tests._cases import tiny_catenary

#: Inside span 2 of the tiny line, between the droppers at 24 m and 30 m.
MASS_X_M = 26.0
MASS_KG = 8.0


def test_point_mass_weight_sags_the_wire_as_a_tensioned_string():
    """Between two held droppers a point load P sags the wire by P·a·b / (T·(a + b)).

    The shape finding holds the contact wire at the droppers, so the added weight is a
    point load on a tensioned beam between two held points. Bending stiffens it by about
    √(EI/T)·(1/a + 1/b) (7 % with the tiny line's EI = 195 N·m²), so EI is made 1e-2
    N·m² here (0.05 %); cubic elements much longer than √(EI/T) act stiffer, so they
    are 5 cm (measured: 0.35 % off, against 1.7 % with 25 cm). 1 % must hold.
    """
    plain = tiny_catenary(cw_bending_stiffness_nm2=1e-2)
    heavy = dataclasses.replace(plain, cw_point_masses=((MASS_X_M, MASS_KG),))
    mesh = build_mesh(plain, 0.05)
    (node,), _ = point_mass_nodes(heavy, mesh)
    assert mesh.node_x_m[node] == pytest.approx(MASS_X_M)
    sag = find_shape(plain, mesh).cw_height_m[node] - find_shape(heavy, mesh).cw_height_m[node]
    a, b = MASS_X_M - 24.0, 30.0 - MASS_X_M
    string = MASS_KG * GRAVITY_M_PER_S2 * a * b / (plain.cw_tension_n * (a + b))
    assert sag == pytest.approx(string, rel=0.01)
    # the droppers and supports carry the weight, the droppers nearly all of it
    before, after = find_shape(plain, mesh), find_shape(heavy, mesh)
    droppers = after.dropper_tension_n.sum() - before.dropper_tension_n.sum()
    supports = after.cw_support_force_n.sum() - before.cw_support_force_n.sum()
    weight = MASS_KG * GRAVITY_M_PER_S2
    assert droppers + supports == pytest.approx(weight, rel=1e-9)
    assert droppers == pytest.approx(weight, rel=1e-2)


def test_point_mass_adds_its_inertia_once():
    plain = tiny_catenary()
    heavy = tiny_catenary(cw_point_masses=((MASS_X_M, MASS_KG), (45.1, 2.0)))
    mesh = build_mesh(plain, 0.25)
    lengths = find_shape(plain, mesh).dropper_length_m
    added = assemble(heavy, mesh, lengths).mass - assemble(plain, mesh, lengths).mass
    assert added.sum() == pytest.approx(MASS_KG + 2.0, rel=1e-12)
    assert np.count_nonzero(added) == 2


def test_point_mass_changes_the_force_only_where_the_pantograph_meets_it():
    """Before the wave the pantograph sends ahead reaches the mass, the force is unchanged."""
    preset = get_preset("en50318-2002")
    catenary = tiny_catenary(n_spans=5)
    settings = RunSettings(100.0, element_length_m=0.5)
    plain = simulate(catenary, preset.pantograph, settings)
    heavy = simulate(
        catenary, preset.pantograph, dataclasses.replace(settings, added_cw_masses=((50.0, 10.0),))
    )
    head = plain.head_position_m[:, 0]
    difference = np.abs(heavy.strip_force_n - plain.strip_force_n).max(axis=1)
    # the wave the pantograph sends ahead travels at c = √(T/ρA) ≈ 122 m/s against
    # v = 27.8 m/s: its front, sent from 0 m, is back from the mass at 50 m when the
    # head is at 2·50·v/(c + v) ≈ 18.6 m; the implicit scheme lets a trace through
    # earlier that decays with distance (measured 5e-4 N 1 m before, 1e-6 N 3 m before)
    c, v = math.sqrt(catenary.cw_tension_n / catenary.cw_mass_kg_per_m), 100.0 / 3.6
    arrival_m = 2 * 50.0 * v / (c + v)
    assert difference[head < arrival_m - 3.0].max() < 1e-4
    assert difference[np.abs(head - arrival_m - 1.0) < 1.0].max() > 0.1
    near = np.abs(head - 50.0) < 3.0
    assert difference[near].max() > 10.0  # a 10 kg mass is a hard spot


def test_reverse_run_sees_the_mass_mirrored():
    """Running backwards over a mass at x equals running forwards over one at L − x."""
    preset = get_preset("en50318-2002")
    catenary = tiny_catenary()
    settings = RunSettings(100.0, element_length_m=0.5)
    backward = simulate(
        catenary,
        preset.pantograph,
        dataclasses.replace(settings, reverse=True, added_cw_masses=((MASS_X_M, MASS_KG),)),
    )
    forward = simulate(
        catenary,
        preset.pantograph,
        dataclasses.replace(settings, added_cw_masses=((catenary.length_m - MASS_X_M, MASS_KG),)),
    )
    np.testing.assert_allclose(backward.strip_force_n, forward.strip_force_n, atol=1e-9)
    np.testing.assert_allclose(
        backward.strip_position_m, catenary.length_m - forward.strip_position_m, atol=1e-9
    )


@pytest.mark.parametrize(
    "masses, message",
    [
        (((0.0, 5.0),), "inside the line"),
        (((60.0, 5.0),), "inside the line"),
        (((30.0, 0.0),), "mass_kg"),
        (((30.0,),), "position_m, mass_kg"),
    ],
)
def test_bad_point_masses_are_refused(masses, message):
    with pytest.raises(InputError, match=message):
        tiny_catenary(cw_point_masses=masses)


def test_an_added_mass_beyond_the_line_is_refused_at_the_run():
    with pytest.raises(InputError, match="inside the line"):
        simulate(
            tiny_catenary(),
            get_preset("en50318-2002").pantograph,
            RunSettings(100.0, element_length_m=0.5, added_cw_masses=((75.0, 5.0),)),
        )
