"""Seeded generator of a realistic synthetic thickness survey (the bundled example).

The survey imitates the features the seed reports for a 600 m Dutch section over four
yearly campaigns (thickness-analysis-wang §2 and §4; REFERENCE.md §1):

* a 12 mm (AC-100) wire, already ~9 years in service at the first campaign, losing
  on average 0.09 mm/year;
* a periodic wear pattern at the dropper spacing (5.5 m) and a span-scale pattern
  (60 m spans, more wear under the suspension than at midspan), plus a half-span
  (30 m) component that emerges in the later years;
* local irregularities about two spans apart, near registration arms, 1–3 m long and
  growing 0.1–0.3 mm/year, more visible in the minimum than in the average thickness;
* one severe spot near the start of the section, already below the replacement limit;
* bin statistics (the minimum of a bin lies below its average), 0.1 mm resolution,
  campaign position offsets of ±0.5…2 m (GPS) and a few dropouts.

Coordinates: survey 0 m is a support; supports every 60 m; traffic runs toward
increasing position. :func:`make_example_survey` returns the survey as it would be
delivered and the noise-free truth used to make it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

NOMINAL_THICKNESS_MM = 12.0
SPAN_M = 60.0
DROPPER_SPACING_M = 5.5
RESOLUTION_MM = 0.1
FINE_SAMPLES_PER_BIN = 10


@dataclass(frozen=True)
class PlantedIrregularity:
    """A local irregularity put into the synthetic survey.

    Attributes
    ----------
    position_m : float
        Centre [m] in survey (true, reference-grid) coordinates.
    length_m : float
        Length over which the wire is locally worn [m].
    depth_mm : float
        Extra thickness loss at the centre at the first campaign [mm].
    rate_mm_per_year : float
        Growth of the extra loss at the centre [mm/year].
    """

    position_m: float
    length_m: float
    depth_mm: float
    rate_mm_per_year: float


@dataclass
class ExampleTruth:
    """Noise-free truth behind a synthetic survey (all on the true position grid)."""

    position_m: np.ndarray
    years: np.ndarray
    avg_thickness_mm: np.ndarray  # (n_years, n_bins), before rounding and dropouts
    min_thickness_mm: np.ndarray
    shift_m: dict[int, float]
    irregularities: list[PlantedIrregularity]
    mean_loss_rate_mm_per_year: float
    metadata: dict = field(default_factory=dict)


DEFAULT_IRREGULARITIES = (
    # The severe spot near the start, already below the 9.2 mm AC-100 limit; with the
    # mean loss its thickness falls 0.27 mm/year, as the seed's lowest value.
    PlantedIrregularity(12.0, 3.0, 2.0, 0.22),
    # About two spans apart near registration arms (the seed: ~61, 181, 298 m).
    PlantedIrregularity(61.0, 2.5, 0.8, 0.25),
    PlantedIrregularity(181.0, 2.0, 0.6, 0.20),
    PlantedIrregularity(298.0, 3.0, 0.5, 0.15),
    PlantedIrregularity(421.0, 1.5, 0.5, 0.30),
    PlantedIrregularity(540.0, 1.0, 0.45, 0.10),
)


def _add_bump(
    profile: np.ndarray, position_m: np.ndarray, centre_m: float, length_m: float, height: float
) -> None:
    """Add a raised cosine of ``height`` and total length ``length_m`` to ``profile``.

    Only the samples under the bump are touched (``position_m`` is sorted), so planting
    thousands of droppers along 100 km stays linear in the length.
    """
    lo, hi = np.searchsorted(position_m, [centre_m - 0.5 * length_m, centre_m + 0.5 * length_m])
    u = (position_m[lo:hi] - centre_m) / (0.5 * length_m)
    profile[lo:hi] += height * np.where(np.abs(u) < 1.0, 0.5 * (1.0 + np.cos(np.pi * u)), 0.0)


def make_example_survey(
    seed: int = 2018,
    length_m: float = 600.0,
    first_year: int = 2021,
    n_years: int = 4,
    sampling_interval_m: float = 0.5,
    shifts_m: tuple[float, ...] = (0.0, 0.8, -1.3, 1.7),
    irregularities: tuple[PlantedIrregularity, ...] = DEFAULT_IRREGULARITIES,
    mean_loss_rate_mm_per_year: float = 0.09,
    initial_mean_loss_mm: float = 0.85,
    dropout_fraction: float = 0.004,
) -> tuple[pd.DataFrame, ExampleTruth]:
    """Make a synthetic thickness survey with known truth.

    Parameters
    ----------
    seed : int
        Seed of the random generator; the same seed gives the same survey.
    length_m : float
        Section length [m].
    first_year, n_years : int
        Campaign years ``first_year … first_year + n_years − 1``.
    sampling_interval_m : float
        Bin length [m].
    shifts_m : tuple of float
        Per campaign, the distance [m] that must be added to the reported positions
        to bring them onto the first campaign's grid (the first must be 0).
    irregularities : tuple of PlantedIrregularity
    mean_loss_rate_mm_per_year : float
        Mean thickness loss per year over the section [mm/year].
    initial_mean_loss_mm : float
        Mean thickness loss at the first campaign [mm].
    dropout_fraction : float
        Share of bins per campaign whose cells are empty; one campaign also misses a
        2 m stretch of rows entirely.

    Returns
    -------
    survey : pandas.DataFrame
        Columns ``year``, ``position_m``, ``avg_thickness_mm``, ``min_thickness_mm``,
        rounded to 0.1 mm, positions as reported (offset by ``-shifts_m``).
    truth : ExampleTruth
    """
    if len(shifts_m) < n_years:
        raise ValueError("need one shift per campaign")
    rng = np.random.default_rng(seed)
    n_bins = int(round(length_m / sampling_interval_m))
    # Extend the truth beyond the section so shifted campaigns still see wire (4 m, as
    # the bundled survey was made with, or more for larger offsets).
    pad = max(4.0, max(abs(float(s)) for s in shifts_m[:n_years]) + 1.0)
    # The wire is modelled on a fine grid; the coach's bins average and minimise it.
    fine_step = sampling_interval_m / FINE_SAMPLES_PER_BIN
    x = np.arange(-pad, length_m + pad, fine_step)
    years = np.arange(first_year, first_year + n_years)
    age = np.arange(n_years, dtype=float)  # years since the first campaign

    # Persistent texture formed in the first years (manufacture, installation), about
    # a bin long: it is what lets campaigns be aligned by correlation.
    kernel = np.hanning(2 * FINE_SAMPLES_PER_BIN + 1)
    texture = (
        np.convolve(rng.normal(0.0, 1.0, x.size), kernel / np.sqrt(np.sum(kernel**2)), mode="same")
        * 0.03
    )
    span_phase = 2.0 * np.pi * x / SPAN_M
    # No two spans or droppers are alike: the span pattern's amplitude varies from span
    # to span, and wear peaks at each dropper (a hard point) with its own size and a
    # position error of a few decimetres, so the spectral lines have a finite width.
    span_index = np.floor(x / SPAN_M).astype(int)
    span_gain = rng.uniform(0.8, 1.2, span_index.max() - span_index.min() + 1)
    span_shape = np.cos(span_phase) * span_gain[span_index - span_index.min()]
    first_dropper = 0.5 * (SPAN_M - 9 * DROPPER_SPACING_M)
    dropper_shape = np.zeros_like(x)
    for start in np.arange(np.floor(x[0] / SPAN_M) * SPAN_M, x[-1], SPAN_M):
        for d in start + first_dropper + DROPPER_SPACING_M * np.arange(10):
            if d - start < SPAN_M:
                centre = d + rng.normal(0.0, 0.15)
                _add_bump(dropper_shape, x, centre, 3.0, rng.uniform(0.8, 1.2))
    dropper_shape -= dropper_shape.mean()

    thickness = np.empty((n_years, x.size))
    for k in range(n_years):
        worn = initial_mean_loss_mm + mean_loss_rate_mm_per_year * age[k]
        growth = worn / initial_mean_loss_mm
        # Wear under the suspension above midspan; zero-mean over a span.
        span_pattern = 0.12 * growth * span_shape
        dropper_pattern = 0.12 * growth * dropper_shape
        # The half-span component emerges after the first campaign (seed §4).
        half_span = 0.04 * age[k] * np.cos(2.0 * span_phase + 0.7)
        local = np.zeros_like(x)
        for irr in irregularities:
            depth = irr.depth_mm + irr.rate_mm_per_year * age[k]
            _add_bump(local, x, irr.position_m, irr.length_m, depth)
        # Fine roughness of the worn face (new each year): it puts a bin's minimum
        # below its average.
        roughness = np.abs(rng.normal(0.0, 0.04, x.size))
        loss = worn + span_pattern + dropper_pattern + half_span + texture * growth + local
        thickness[k] = NOMINAL_THICKNESS_MM - loss - roughness

    def bins(profile: np.ndarray, centres_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        first = np.round((centres_m - 0.5 * sampling_interval_m - x[0]) / fine_step).astype(int)
        idx = first[:, None] + np.arange(FINE_SAMPLES_PER_BIN)[None, :]
        window = profile[idx]
        return window.mean(axis=1), window.min(axis=1)

    centres = np.arange(n_bins) * sampling_interval_m
    truth_bins = [bins(thickness[k], centres) for k in range(n_years)]
    truth = ExampleTruth(
        position_m=centres,
        years=years,
        avg_thickness_mm=np.array([b[0] for b in truth_bins]),
        min_thickness_mm=np.array([b[1] for b in truth_bins]),
        shift_m={int(y): float(s) for y, s in zip(years, shifts_m, strict=False)},
        irregularities=list(irregularities),
        mean_loss_rate_mm_per_year=mean_loss_rate_mm_per_year,
        metadata={"seed": seed, "span_m": SPAN_M, "dropper_spacing_m": DROPPER_SPACING_M},
    )

    rows = []
    for k, year in enumerate(years):
        # The coach reports bins on its own grid; the true position of a reported bin
        # is reported + shift.
        a, m = bins(thickness[k], centres + shifts_m[k])
        a = a + rng.normal(0.0, 0.015, n_bins)
        m = np.minimum(m + rng.normal(0.0, 0.015, n_bins), a)
        a = np.round(a / RESOLUTION_MM) * RESOLUTION_MM
        m = np.minimum(np.round(m / RESOLUTION_MM) * RESOLUTION_MM, a)
        drop = rng.random(n_bins) < dropout_fraction
        a[drop] = np.nan
        m[drop & (rng.random(n_bins) < 0.7)] = np.nan
        keep = np.ones(n_bins, dtype=bool)
        if k == n_years - 1:
            start = int(rng.integers(n_bins // 4, 3 * n_bins // 4))
            keep[start : start + int(round(2.0 / sampling_interval_m))] = False
        rows.append(
            pd.DataFrame(
                {
                    "year": year,
                    "position_m": np.round(centres[keep], 3),
                    "avg_thickness_mm": np.round(a[keep], 1),
                    "min_thickness_mm": np.round(m[keep], 1),
                }
            )
        )
    return pd.concat(rows, ignore_index=True), truth


def write_example_survey(path, **kwargs) -> ExampleTruth:
    """Write :func:`make_example_survey` to a CSV file and return the truth."""
    survey, truth = make_example_survey(**kwargs)
    survey.to_csv(path, index=False)
    return truth
