"""The measuring coach: how a survey campaign degrades the true wire profile.

The synthetic surveys (:mod:`cwa.synth`) measure a noise-free wire, given on a fine
grid, as a coach does (REFERENCE.md §1): bins of 0.5 m reported with the bin average
and the bin minimum, a rough worn face that puts the minimum below the average, the
coach's own noise, rounding to 0.1 mm, a GPS position offset per campaign, empty cells
and one missing stretch. This module holds those artefacts and nothing of the truth.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from cwa.errors import InputError


@dataclass(frozen=True)
class SurveyArtefacts:
    """How the measuring coach degrades the true wire profile.

    Attributes
    ----------
    bin_length_m : float
        Survey bin [m] (0.5 m, REFERENCE.md §1).
    fine_per_bin : int
        Points of the true profile per bin (the evolution's bins are this much finer).
    resolution_mm : float
        Rounding of the reported thickness [mm] (0.1 mm).
    shift_range_m : (float, float)
        Range of the size of a campaign's position offset [m], sign drawn.
    noise_mm : float
        Standard deviation of the coach's own error per bin value [mm].
    roughness_mm : float
        Scale of the worn face's roughness, new every campaign [mm]: each fine point is
        thinner by |N(0, roughness_mm)|, which puts a bin's minimum below its average.
    dropout_fraction : float
        Share of the bins of a campaign whose cells are empty [-].
    gap_m : float
        One campaign (the last) also misses a stretch of this length entirely [m].
    """

    bin_length_m: float = 0.5
    fine_per_bin: int = 5
    resolution_mm: float = 0.1
    shift_range_m: tuple[float, float] = (0.5, 2.0)
    noise_mm: float = 0.015
    roughness_mm: float = 0.04
    dropout_fraction: float = 0.004
    gap_m: float = 2.0

    def __post_init__(self) -> None:
        positive = ("bin_length_m", "resolution_mm")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be > 0, got {value}")
        if not isinstance(self.fine_per_bin, int) or self.fine_per_bin < 1:
            raise InputError(f"fine_per_bin must be a positive integer, got {self.fine_per_bin!r}")
        lo, hi = self.shift_range_m
        if not (0 <= lo <= hi):
            raise InputError(f"shift_range_m must be 0 <= low <= high, got {self.shift_range_m}")
        for name in ("noise_mm", "roughness_mm", "gap_m"):
            if not getattr(self, name) >= 0:
                raise InputError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not 0 <= self.dropout_fraction < 1:
            raise InputError(f"dropout_fraction must lie in [0, 1), got {self.dropout_fraction}")


#: The bundled example's coach (REFERENCE.md §1).
DEFAULT_ARTEFACTS = SurveyArtefacts()


def bin_profile(
    fine_position_m: np.ndarray,
    fine_thickness_mm: np.ndarray,
    bin_start_m: np.ndarray,
    artefacts: SurveyArtefacts,
    roughness_mm: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Bin average and bin minimum [mm] of the profile over bins starting at ``bin_start_m``.

    Each bin is sampled at ``fine_per_bin`` points at the centres of its sub-bins
    (linear interpolation of the profile); ``roughness_mm`` (bins, points) is taken off.
    """
    step = artefacts.bin_length_m / artefacts.fine_per_bin
    points = bin_start_m[:, None] + step * (np.arange(artefacts.fine_per_bin) + 0.5)[None, :]
    window = np.interp(points, fine_position_m, fine_thickness_mm)
    if roughness_mm is not None:
        window = window - roughness_mm
    return window.mean(axis=1), window.min(axis=1)


def measure_campaigns(
    fine_position_m: np.ndarray,
    thickness_mm: np.ndarray,
    years: Sequence[int],
    bin_start_m: np.ndarray,
    survey_position_m: np.ndarray,
    artefacts: SurveyArtefacts,
    rng: np.random.Generator,
) -> tuple[pd.DataFrame, list[float]]:
    """Measure the wire once a campaign, with the coach's artefacts.

    Parameters
    ----------
    fine_position_m : ndarray, shape (n_fine,)
        Positions of the true profile along the line [m].
    thickness_mm : ndarray, shape (n_campaigns, n_fine)
        True thickness at each campaign [mm].
    years : sequence of int
        Campaign years, one per row of ``thickness_mm``.
    bin_start_m : ndarray, shape (n_bins,)
        Start of each true bin along the line [m].
    survey_position_m : ndarray, shape (n_bins,)
        Reported centre of each bin in survey coordinates [m].
    artefacts : SurveyArtefacts
    rng : numpy.random.Generator
        The measurement's own random draws (offsets first, then campaign by campaign).

    Returns
    -------
    survey : pandas.DataFrame
        Long table ``year``, ``position_m``, ``avg_thickness_mm``, ``min_thickness_mm``
        (NaN for empty cells; the last campaign misses ``gap_m`` entirely).
    shifts_m : list of float
        Each campaign's offset [m]: the distance added to its reported positions to
        bring them onto the true ones (0 for the first).
    """
    n_campaigns = len(years)
    n_bins = bin_start_m.size
    dx = artefacts.bin_length_m
    lo, hi = artefacts.shift_range_m
    shifts = [0.0] + [
        float(rng.choice((-1.0, 1.0)) * rng.uniform(lo, hi)) for _ in range(n_campaigns - 1)
    ]
    q = artefacts.resolution_mm
    rows = []
    for k, year in enumerate(years):
        rough = (
            np.abs(rng.normal(0.0, 1.0, (n_bins, artefacts.fine_per_bin))) * artefacts.roughness_mm
        )
        a, m = bin_profile(
            fine_position_m, thickness_mm[k], bin_start_m + shifts[k], artefacts, rough
        )
        a = a + rng.normal(0.0, artefacts.noise_mm, n_bins)
        m = np.minimum(m + rng.normal(0.0, artefacts.noise_mm, n_bins), a)
        a = np.round(a / q) * q
        m = np.minimum(np.round(m / q) * q, a)
        drop = rng.random(n_bins) < artefacts.dropout_fraction
        a[drop] = np.nan
        # an empty average cell mostly comes with an empty minimum, not always
        m[drop & (rng.random(n_bins) < 0.7)] = np.nan
        keep = np.ones(n_bins, dtype=bool)
        n_gap = int(round(artefacts.gap_m / dx))
        if k == n_campaigns - 1 and n_campaigns > 1 and n_gap > 0:
            first = int(rng.integers(n_bins // 4, 3 * n_bins // 4))
            keep[first : first + n_gap] = False
        rows.append(
            pd.DataFrame(
                {
                    "year": int(year),
                    "position_m": np.round(survey_position_m[keep], 6),
                    "avg_thickness_mm": np.round(a[keep], 6),
                    "min_thickness_mm": np.round(m[keep], 6),
                }
            )
        )
    return pd.concat(rows, ignore_index=True), shifts
