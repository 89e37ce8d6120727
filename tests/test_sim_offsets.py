"""Survey thickness loss as penalty offsets: coverage and gaps of a real-looking survey."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from cwa.errors import InputError
from cwa.sim.offsets import check_coverage, wear_offset_from_survey
from cwa.sim.presets import get_preset
from cwa.survey import read_survey

EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "example" / "thickness.csv"


@pytest.mark.parametrize("year", [2021, 2022, 2023, 2024])
def test_bundled_example_is_a_valid_wear_input(year):
    # dutch-1.5kv analyses 120–720 m; the example's 0 m sits at 120 m (REFERENCE.md §5).
    survey = read_survey(EXAMPLE)
    offset = wear_offset_from_survey(survey, year, 12.0, 120.0)
    check_coverage(offset, (120.0, 720.0))
    # z_w = nominal - average thickness: the example wire has lost about 0.9-1.2 mm.
    assert 0.8 < np.median(offset.offset_mm) < 1.4


def test_gap_is_counted_as_missing_bins():
    x = np.concatenate([np.arange(0.0, 50.0, 0.5), np.arange(52.0, 100.0, 0.5)])
    from cwa.sim.model import ContactOffset

    two_m = ContactOffset(x, np.ones_like(x))  # bins 50.0 ... 51.5 missing: 2 m
    check_coverage(two_m, (0.0, 99.5))
    y = np.concatenate([np.arange(0.0, 50.0, 0.5), np.arange(52.5, 100.0, 0.5)])
    with pytest.raises(InputError, match="misses 2.5 m after 49.5 m"):
        check_coverage(ContactOffset(y, np.ones_like(y)), (0.0, 99.5))


def _suggested_offset(message: str) -> float:
    return float(re.search(r"--survey-offset-m (-?[\d.]+) puts", message).group(1))


def test_a_survey_in_line_chainage_is_told_the_offset_that_places_it():
    # Real surveys count positions along the line (45 000 m …): with the default offset
    # they miss the model. The offset the message names must put the first bin at the
    # section's start and the survey over the section.
    survey = read_survey(EXAMPLE)
    survey["position_m"] += 45_000.0
    far = wear_offset_from_survey(survey, 2024, 12.0, 120.0)
    with pytest.raises(InputError, match="--survey-offset-m") as caught:
        check_coverage(far, (120.0, 720.0), survey_offset_m=120.0)
    placed_at = _suggested_offset(str(caught.value))
    placed = wear_offset_from_survey(survey, 2024, 12.0, placed_at)
    check_coverage(placed, (120.0, 720.0), survey_offset_m=placed_at)
    assert placed.position_m[0] == pytest.approx(120.0)


def test_a_survey_shorter_than_the_section_is_told_a_section_it_covers():
    catenary = get_preset("dutch-1.5kv").catenary
    survey = read_survey(EXAMPLE)
    short = survey[survey["position_m"] < 300.0]
    offset = wear_offset_from_survey(short, 2024, 12.0, 120.0)
    with pytest.raises(InputError, match="spans 299.5 m, less than the section") as caught:
        check_coverage(
            offset, catenary.analysed_section_m, survey_offset_m=120.0, catenary=catenary
        )
    found = re.search(r"n_spans = (\d+) and analysed_spans = \[(\d+), (\d+)\]", str(caught.value))
    shorter = dataclasses.replace(
        catenary, n_spans=int(found[1]), analysed_spans=(int(found[2]), int(found[3]))
    )
    check_coverage(offset, shorter.analysed_section_m, catenary=shorter)
    # five of the survey's 60 m spans (299.5 m, a bin short of 300 m, within the 2 m
    # a gap may have at either end)
    assert shorter.analysed_section_m == (120.0, 420.0)
