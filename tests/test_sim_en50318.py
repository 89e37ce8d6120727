"""EN 50318:2002 reference model against the acceptance ranges (issue 3, test 4a).

Ranges from REFERENCE.md §2 (2 src; actual max/min 1 src), statistics of the 0–20 Hz
force over spans 5 and 6, contact loss from the raw force. The preset uses only the
documented inputs (REFERENCE.md §2); quantities still outside their range are marked
``xfail(strict=True)`` with the value measured here, so a model change that brings
them inside shows up. No parameter was tuned to approach the ranges.
"""

from __future__ import annotations

import dataclasses
import functools

import pytest

from cwa.sim.presets import get_preset
from cwa.sim.run import simulate

RANGES = {
    250: {
        "mean_n": (110, 120),
        "std_n": (26, 31),
        "stat_max_n": (190, 210),
        "stat_min_n": (20, 40),
        "max_n": (175, 210),
        "min_n": (50, 75),
        "max_uplift_at_support_mm": (48, 55),
        "contact_loss_percent": (0, 0),
    },
    300: {
        "mean_n": (110, 120),
        "std_n": (32, 40),
        "stat_max_n": (210, 230),
        "stat_min_n": (-5, 20),
        "max_n": (190, 225),
        "min_n": (30, 55),
        "max_uplift_at_support_mm": (55, 65),
        "contact_loss_percent": (0, 0),
    },
}

# measured with the documented inputs (see the module docstring)
MISSED = {
    (250, "std_n"): 33.7,
    (250, "stat_max_n"): 220.7,
    (250, "stat_min_n"): 18.5,
    (250, "min_n"): 48.7,
    (250, "max_uplift_at_support_mm"): 42.7,
    (300, "std_n"): 44.9,
    (300, "stat_max_n"): 252.4,
    (300, "stat_min_n"): -16.9,
    (300, "max_n"): 259.1,
    (300, "max_uplift_at_support_mm"): 49.6,
}


@functools.cache
def _statistics(speed_kmh: int) -> dict[str, float]:
    preset = get_preset("en50318-2002")
    result = simulate(preset.catenary, preset.pantograph, preset.settings(speed_kmh))
    return result.statistics().to_dict()


def _cases():
    for speed, ranges in RANGES.items():
        for key, (lo, hi) in ranges.items():
            marks = []
            if (speed, key) in MISSED:
                reason = (
                    f"{key} at {speed} km/h measured {MISSED[speed, key]} outside {lo}…{hi} "
                    "with the documented EN 50318 inputs"
                )
                marks.append(pytest.mark.xfail(strict=True, reason=reason))
            yield pytest.param(speed, key, lo, hi, marks=marks, id=f"{speed}-{key}")


@pytest.mark.slow
@pytest.mark.parametrize(("speed", "key", "lo", "hi"), list(_cases()))
def test_en50318_acceptance_range(speed, key, lo, hi):
    value = _statistics(speed)[key]
    assert lo <= value <= hi, f"{key} = {value:.2f} outside {lo}…{hi}"


@functools.cache
def _statistics_without_presag(speed_kmh: int) -> dict[str, float]:
    preset = get_preset("en50318-2002")
    catenary = dataclasses.replace(preset.catenary, max_presag_m=0.0)
    result = simulate(catenary, preset.pantograph, preset.settings(speed_kmh))
    return result.statistics().to_dict()


@pytest.mark.slow
@pytest.mark.parametrize("speed", [250, 300])
def test_en50318_ranges_without_presag(speed):
    """Sensitivity, not the preset: the one input REFERENCE.md marks "unsure" is the
    0.055 m pre-sag. Without it every quantity falls inside its range at both speeds
    (and close to the published simulation of REFERENCE.md §2), which points at the
    pre-sag as the input that differs from the standard's own table.

    Measured 2026-12-20 at 300 km/h: REFERENCE.md §2's independent implementation, with
    the 0.055 m, has σ 35.2 N and 61.4 mm of uplift; here the pre-sag seen by the
    pantograph gives 44.9 N and 49.6 mm, pre-sag 0.02 m 34.5 N and 57.9 mm, and the
    pre-sag kept in the dropper lengths but not in the profile the pantograph follows
    30.5 N and 64.5 mm. No handling of the 0.055 m tried here reproduces it; without
    pre-sag (33.7 N, 62.5 mm) this model comes nearest."""
    stats = _statistics_without_presag(speed)
    outside = {
        k: round(stats[k], 1) for k, (lo, hi) in RANGES[speed].items() if not lo <= stats[k] <= hi
    }
    assert not outside
