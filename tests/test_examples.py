"""The example effect file of the README loads as an effect and has the physics it claims."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cwa.compare.catalogue import check_effect, load_effect_file
from cwa.wear.terms import ContactConditions

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "sqrt_resistance_effect.py"


def test_example_effect_file_follows_the_interface():
    (effect,) = load_effect_file(EXAMPLE)
    check_effect(effect)
    assert effect.name == "joule_sqrt_resistance" and "current" in effect.needs


def test_example_effect_is_joule_heating_with_the_sqrt_law():
    (effect,) = load_effect_file(EXAMPLE)
    term = effect.term
    base = term(ContactConditions(64.0, 300.0, 55.0))
    # R = k_R / sqrt(F): four times the force halves the loss; I² scaling; (1 − u).
    assert term(ContactConditions(256.0, 300.0, 55.0)) == pytest.approx(base / 2.0)
    assert term(ContactConditions(64.0, 600.0, 55.0)) == pytest.approx(4.0 * base)
    assert term(ContactConditions(64.0, 300.0, 55.0, 0.25)) == pytest.approx(0.75 * base)
    # Against the slides' law written out: k2 k_R / sqrt(F) I² / (H V).
    expected = 10.3 * 4.97e-2 / np.sqrt(64.0) * 300.0**2 / (700.0 * 55.0)
    assert base == pytest.approx(expected)
