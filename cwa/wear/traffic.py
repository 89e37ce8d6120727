"""Traffic on the wire: how many pantograph passes a month, and at which speeds.

Conventions (REFERENCE.md §5): a pass is one pantograph passing once; a month is 30 days
(the seed's 2 months = 6000 passes at 100 a day) and a year 12 months; the speed spread
±Δ means the speeds v−Δ, v, v+Δ equally weighted. :mod:`cwa.wear.evolution` runs the
wear loop on this traffic; the comparison and the truth model use it too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cwa.errors import InputError

DAYS_PER_MONTH = 30.0  # seed §5: 2 months = 6000 passes at 100 passes a day
MONTHS_PER_YEAR = 12.0


@dataclass(frozen=True)
class SpeedDistribution:
    """Train speeds of the traffic and their weights.

    Attributes
    ----------
    speeds_kmh : tuple of float
        Speeds [km/h], > 0.
    weights : tuple of float
        Share of the passes at each speed (sums to 1).
    """

    speeds_kmh: tuple[float, ...]
    weights: tuple[float, ...]

    def __post_init__(self) -> None:
        v = np.asarray(self.speeds_kmh, dtype=float)
        w = np.asarray(self.weights, dtype=float)
        if v.ndim != 1 or v.size < 1 or v.shape != w.shape:
            raise InputError("speeds_kmh and weights must be two non-empty lists of equal length")
        if not (np.all(np.isfinite(v)) and np.all(v > 0)):
            raise InputError(f"every speed must be a positive number of km/h, got {v.tolist()}")
        if not (np.all(np.isfinite(w)) and np.all(w > 0) and abs(w.sum() - 1.0) < 1e-9):
            raise InputError(f"speed weights must be positive and sum to 1, got {w.tolist()}")


def speed_spread(nominal_kmh: float, spread_kmh: float, n_speeds: int = 3) -> SpeedDistribution:
    """``n_speeds`` evenly spaced speeds from v−Δ to v+Δ, equally weighted, REFERENCE.md §5.

    The default three are the seed's v−Δ, v, v+Δ; one speed if Δ = 0.

    Parameters
    ----------
    nominal_kmh : float
        Nominal speed v [km/h].
    spread_kmh : float
        Half-range Δ [km/h], 0 ≤ Δ < v (the seed: 200 ± 3 km/h).
    n_speeds : int
        Number of speeds across the spread, odd and ≥ 3 (ignored when Δ = 0).
    """
    if not (math.isfinite(nominal_kmh) and nominal_kmh > 0):
        raise InputError(f"the speed must be a positive number of km/h, got {nominal_kmh:g}")
    if not (math.isfinite(spread_kmh) and 0 <= spread_kmh < nominal_kmh):
        raise InputError(
            f"the speed spread must lie in [0, {nominal_kmh:g}) km/h, got {spread_kmh:g}"
        )
    if not isinstance(n_speeds, int) or n_speeds < 3 or n_speeds % 2 == 0:
        raise InputError(f"the number of speeds must be an odd integer >= 3, got {n_speeds!r}")
    if spread_kmh == 0:
        return SpeedDistribution((float(nominal_kmh),), (1.0,))
    speeds = tuple(float(v) for v in nominal_kmh + spread_kmh * np.linspace(-1.0, 1.0, n_speeds))
    return SpeedDistribution(speeds, tuple(1.0 / n_speeds for _ in speeds))


def passes_per_month(
    passes_per_day: float | None = None, passes_per_year: float | None = None
) -> float:
    """Passes a month from a daily or a yearly count (exactly one of them), > 0."""
    if (passes_per_day is None) == (passes_per_year is None):
        raise InputError("give the traffic either as passes per day or as passes per year")
    value, unit = (
        (passes_per_day, "day") if passes_per_day is not None else (passes_per_year, "year")
    )
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"passes per {unit} must be a positive number, got {value:g}")
    if passes_per_day is not None:
        return float(passes_per_day) * DAYS_PER_MONTH
    return float(passes_per_year) / MONTHS_PER_YEAR
