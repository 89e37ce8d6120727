"""Simulations kept on disk (``cwa compare --simulation-cache``): what is read is what was run."""

from __future__ import annotations

import dataclasses

import numpy as np
from test_compare_run import tiny_case

from cwa.compare.simulation_store import SimulationStore
from cwa.compare.simulations import simulate_wires


def _outcome(tmp_path):
    case = tiny_case(tmp_path, survey_offset_m=0.0)
    x = 0.5 * np.arange(39)
    return simulate_wires(case, x, [(x, np.full(x.size, 0.5))], [case.run_settings])[0][
        case.run_settings
    ]


def _same(a, b):
    for name in ("min_force_n", "force_position_m", "contact_force_n"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    for field in dataclasses.fields(a.wear):
        x, y = getattr(a.wear, field.name), getattr(b.wear, field.name)
        if isinstance(x, dict):
            assert x.keys() == y.keys()
            for k in x:
                np.testing.assert_array_equal(x[k], y[k])
        elif x is None:
            assert y is None
        else:
            np.testing.assert_array_equal(x, y)


def test_an_outcome_reads_back_as_it_was_stored_and_a_damaged_file_is_a_miss(tmp_path):
    outcome = _outcome(tmp_path)
    store = SimulationStore(tmp_path / "sims")
    assert not (tmp_path / "sims").exists()  # made with the first outcome only
    store.put(b"run", outcome)
    _same(store.get(b"run"), outcome)
    # without an arc current too (a run that carries none)
    bare = dataclasses.replace(outcome, wear=dataclasses.replace(outcome.wear, arc_current_a=None))
    store.put(b"bare", bare)
    _same(SimulationStore(tmp_path / "sims").get(b"bare"), bare)
    assert store.get(b"another run") is None
    path = store._path(b"run")
    path.write_bytes(path.read_bytes()[:100])
    assert store.get(b"run") is None
