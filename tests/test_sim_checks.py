"""Runs refused before they start: unit slips in the mesh or sampling, a contact spring
the time step cannot resolve (cwa/sim/checks.py)."""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest
from _cases import tiny_en50318_line

from cwa.errors import InputError
from cwa.sim import RunSettings, get_preset, simulate
from cwa.sim.checks import MAX_CONTACT_OMEGA_DT


@pytest.fixture
def line():
    return tiny_en50318_line(), get_preset("en50318-2002").pantograph


def _settings(**kw):
    base = dict(speed_kmh=150.0, output_spacing_m=0.05, element_length_m=0.25)
    return RunSettings(**{**base, **kw})


def _middle_span_force(result):
    x = result.strip_position_m[:, 0]
    return result.strip_force_n[:, 0][(x >= 20.0) & (x < 40.0)]


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"element_length_m": 1e-5}, "element length 1e-05 m gives about 6,000,"),
        ({"output_spacing_m": 1e-6}, "gives 60,000,000 time steps over 60 m"),
    ],
)
def test_a_mesh_or_sampling_in_the_wrong_unit_is_refused_before_it_runs(line, change, message):
    catenary, pantograph = line
    with pytest.raises(InputError, match=re.escape(message)):
        simulate(catenary, pantograph, _settings(**change))


def test_a_contact_too_stiff_for_the_step_is_refused_and_the_step_it_names_resolves_it(line):
    # 3·10⁷ N/m on the 7.2 kg head at 150 km/h, one step per 0.05 m sample: ω_c·Δt = 2.45.
    # Run anyway, the raw force chatters (SD 74 N, 7.5 % contact loss measured); at the
    # step the message names it is that of a resolved contact, within 15 % of the SD at
    # the seed's 50 000 N/m (17 N; a stiffer contact follows the wire's roughness a
    # little more, 19 N measured) and with the strip always on the wire
    catenary, pantograph = line
    stiff = _settings(contact_stiffness_n_per_m=3e7)
    with pytest.raises(InputError, match="too stiff for the time step") as caught:
        simulate(catenary, pantograph, stiff)
    most_ms = float(re.search(r"steps of at most ([\d.]+) ms", str(caught.value)).group(1))
    steps = math.ceil(stiff.time_step_s * 1000.0 / most_ms)
    resolved = dataclasses.replace(stiff, steps_per_output=steps)
    head_kg = pantograph.masses_kg[0]
    assert math.sqrt(3e7 / head_kg) * resolved.time_step_s <= MAX_CONTACT_OMEGA_DT
    force = _middle_span_force(simulate(catenary, pantograph, resolved))
    seed = _middle_span_force(simulate(catenary, pantograph, _settings()))
    assert np.all(force > 0.0)
    assert force.std() == pytest.approx(seed.std(), rel=0.15)
