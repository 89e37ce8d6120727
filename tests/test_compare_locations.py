"""Catenary structure in survey coordinates and location classes (REFERENCE.md §5)."""

import dataclasses
import re

import numpy as np
import pytest

from cwa.compare.locations import (
    distance_to_nearest_m,
    model_position_m,
    structure_positions,
    survey_location_classes,
)
from cwa.errors import InputError
from cwa.sim.presets import get_preset


def test_survey_zero_is_the_start_of_the_analysed_section():
    # dutch-1.5kv: 60 m spans, spans 3-12 analysed, droppers 5.25 m from the supports
    # and 5.5 m apart (REFERENCE.md §2), so survey 0 m is the support at model 120 m.
    catenary = get_preset("dutch-1.5kv").catenary
    x = np.array([0.0, 0.9, 1.2, 5.25, 5.8, 30.0, 31.2, 59.5, 60.0])
    classes = survey_location_classes(x, catenary)
    assert classes.tolist() == [
        "support",
        "support",
        "other",
        "dropper",
        "other",
        "midspan",
        "other",
        "support",
        "support",
    ]
    structure = structure_positions(catenary)
    assert structure.support_m[2] == 0.0
    assert structure.dropper_spacing_m == pytest.approx(5.5)
    assert np.any(np.isclose(structure.midspan_m, 30.0))


def test_an_offset_moves_the_classes():
    catenary = get_preset("dutch-1.5kv").catenary
    # survey 0 m at model 150 m, a midspan
    assert survey_location_classes([0.0, 30.0], catenary, 150.0).tolist() == ["midspan", "support"]


def test_survey_outside_the_simulated_line_is_refused():
    catenary = get_preset("dutch-1.5kv").catenary
    with pytest.raises(InputError, match="outside the simulated line"):
        survey_location_classes([0.0, 800.0], catenary)


def test_a_survey_off_the_line_is_told_an_offset_that_places_it():
    # A survey in line chainage (45 000 m …), and one that would end past the line's
    # end: the offset the message names must place it on the line.
    catenary = get_preset("dutch-1.5kv").catenary
    for first, last, at in ((45_000.0, 45_599.5, 120.0), (-10.0, 750.0, 80.0)):
        x = np.arange(first, last + 0.25, 0.5)
        with pytest.raises(InputError, match="--survey-offset-m") as caught:
            model_position_m(x, catenary)
        offset = float(re.search(r"--survey-offset-m (-?[\d.]+) puts", str(caught.value))[1])
        assert model_position_m(x, catenary, offset)[0] == pytest.approx(at)


def test_a_survey_longer_than_the_line_is_told_a_line_that_holds_it():
    catenary = get_preset("dutch-1.5kv").catenary
    x = np.arange(0.0, 900.25, 0.5)
    with pytest.raises(InputError, match="spans 900.0 m, more than the simulated line") as caught:
        model_position_m(x, catenary)
    found = re.search(r"n_spans = (\d+) and analysed_spans = \[(\d+), (\d+)\]", str(caught.value))
    longer = dataclasses.replace(
        catenary, n_spans=int(found[1]), analysed_spans=(int(found[2]), int(found[3]))
    )
    # the lead-in and lead-out spans stay; the analysed section holds the survey
    assert longer.analysed_spans[0] == catenary.analysed_spans[0]
    assert (
        longer.n_spans - longer.analysed_spans[1] == catenary.n_spans - catenary.analysed_spans[1]
    )
    start, end = longer.analysed_section_m
    assert end - start >= 900.0
    assert model_position_m(x, longer)[-1] <= end


def test_distance_to_nearest():
    assert distance_to_nearest_m([0.0, 4.0, 11.0], [3.0, 10.0]).tolist() == [3.0, 1.0, 1.0]
    assert np.all(np.isinf(distance_to_nearest_m([1.0], [])))
