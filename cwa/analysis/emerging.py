"""Regions of the scalograms whose significant power grows every year (seed §3.2, §4).

The seed follows, campaign after campaign, where along the wire and at which spatial
frequency the wavelet power of the wear rises: a local irregularity that deepens, or a
component that emerges (its ~30 m half-span component). Given one year's scalogram per
campaign on a common grid (:func:`cwa.analysis.wavelet.scalogram`), this finds the
connected regions that lie outside every year's cone of influence, are significant in
the latest years and whose mean power rises by a set ratio from each year to the next
(the rule is in :func:`emerging_components`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from cwa.analysis.wavelet import Scalogram, efolding_cycles
from cwa.errors import InputError


@dataclass(frozen=True)
class EmergingComponent:
    """A region of position x frequency whose significant wavelet power grows every year.

    Attributes
    ----------
    start_m, end_m : float
        First and last position of the region [m].
    centre_m : float
        Centroid of the power increase (latest minus first year) over the region [m].
    frequency_low_per_m, frequency_high_per_m : float
        Lowest and highest frequency of the region [1/m].
    peak_frequency_per_m : float
        Frequency of the largest power increase (latest minus first year) [1/m].
    years : tuple of int
        The survey years, oldest first.
    power_by_year_mm2 : tuple of float
        Mean wavelet power over the region in each year [mm^2].
    growth_ratio : float
        Mean power of the latest year over that of the first year [-].
    min_step_ratio : float
        Smallest year-to-year ratio of the mean power [-].
    excess_growth_ratio : float
        ``growth_ratio`` divided by the growth of the whole series' variance [-]: above 1 the
        region grows faster than the wire's irregularity as a whole.
    """

    start_m: float
    end_m: float
    centre_m: float
    frequency_low_per_m: float
    frequency_high_per_m: float
    peak_frequency_per_m: float
    years: tuple[int, ...]
    power_by_year_mm2: tuple[float, ...]
    growth_ratio: float
    min_step_ratio: float
    excess_growth_ratio: float


def _check_same_grid(scalograms: Sequence[Scalogram]) -> None:
    reference = scalograms[0]
    for k, other in enumerate(scalograms[1:], start=1):
        same = (
            other.position_m.shape == reference.position_m.shape
            and other.frequency_per_m.shape == reference.frequency_per_m.shape
            and np.allclose(other.position_m, reference.position_m)
            and np.allclose(other.frequency_per_m, reference.frequency_per_m)
            and other.wavelet == reference.wavelet
        )
        if not same:
            raise InputError(
                f"scalogram {k} is not on the grid of scalogram 0: positions, frequencies "
                "and wavelet must be the same in every year"
            )


def emerging_components(
    years: Sequence[int],
    scalograms: Sequence[Scalogram],
    min_step_growth: float = 1.2,
    min_length_m: float | None = None,
    min_octaves: float = 1.0 / 3.0,
    merge_gap_m: float = 5.0,
    max_components: int = 10,
) -> list[EmergingComponent]:
    """Regions of position x frequency whose significant wavelet power grows every year.

    Rule, applied on the common grid of all years:

    1. A pixel is a candidate when it is outside the cone of influence of every year, is
       significant (95 %) in the latest two years (in the latest one if only two are given,
       so that one year's chance peak cannot start a component), its power rose from each
       year to the next and grew over the whole period by at least
       ``min_step_growth ** (n_years - 1)``.
    2. Candidates connected in position x frequency (8-neighbourhood) form regions; regions at
       overlapping frequencies less than ``merge_gap_m`` apart in position are merged (a
       dilation along position before labelling), since one irregularity seen through noise
       often breaks into pieces.
    3. A region is kept when its mean power grew by at least ``min_step_growth`` between
       every pair of consecutive years, it spans at least ``min_length_m`` in position
       (default: the wavelet's e-folding distance at the peak frequency, about 1.25
       wavelengths for cmor1.5-1.0; a feature of any size looks at least that wide through
       the wavelet, so narrower regions are fragments of chance threshold crossings) and at
       least ``min_octaves`` between its lowest and highest frequency.
    4. The kept regions are ranked by the increase of their mean power (latest minus first
       year, in mm^2), largest first, and at most ``max_components`` are returned.

    Growth is judged on absolute power [mm^2], as an engineer would; because the series' mean
    is removed, power everywhere also grows when the wear becomes more uneven overall, so
    each component also reports ``excess_growth_ratio``, its growth relative to that of the
    series' variance. Significance is each year's own variance-normalised red-noise test.

    Parameters
    ----------
    years : sequence of int
        Survey years, strictly increasing.
    scalograms : sequence of Scalogram
        One scalogram per year on the same positions, frequencies and wavelet.
    min_step_growth : float
        Least year-to-year ratio of the region's mean power [-]; 1.2 is +20 % power a year
        (about +10 % amplitude).
    min_length_m : float, optional
        Least extent in position [m]; default the e-folding distance at the peak frequency.
    min_octaves : float
        Least extent in frequency [octaves]. The default third of an octave is below the
        half-power bandwidth of cmor1.5-1.0 (about 0.43 octave), so a real feature of one
        frequency passes, while chance crossings in the top band (0.84-1.0 of Nyquist, where
        the sampled wavelet is broadband and neighbouring rows move together) do not.
    merge_gap_m : float
        Regions closer than this in position are merged [m]; 5 m is about one dropper
        spacing (REFERENCE.md §1).
    max_components : int
        Longest list returned.

    Returns
    -------
    list of EmergingComponent
        Ranked by power increase, largest first; empty when nothing grows.

    References
    ----------
    Wang et al. 2018, §4, Fig. 5 (emerging component near 0.034 1/m and local irregularities
    growing year by year).
    """
    years = [int(y) for y in years]
    if len(years) != len(scalograms):
        raise InputError(f"got {len(years)} years but {len(scalograms)} scalograms")
    if len(years) < 2:
        raise InputError("emerging components need scalograms of at least two years")
    if any(b <= a for a, b in zip(years[:-1], years[1:], strict=True)):
        raise InputError(f"years must be strictly increasing, got {years}")
    if min_step_growth <= 1.0:
        raise InputError(f"min_step_growth must be above 1, got {min_step_growth}")
    if merge_gap_m < 0 or min_octaves < 0 or max_components < 1:
        raise InputError("merge_gap_m and min_octaves must be >= 0 and max_components >= 1")
    _check_same_grid(scalograms)
    spread_cycles = efolding_cycles(scalograms[0].wavelet)

    latest, first = scalograms[-1], scalograms[0]
    frequency = latest.frequency_per_m
    position = latest.position_m
    dx = float(position[1] - position[0]) if position.size > 1 else 1.0
    coi = np.max([sc.coi_frequency_per_m for sc in scalograms], axis=0)
    n_steps = len(years) - 1
    candidate = (
        (frequency[:, None] >= coi[None, :])
        & (latest.significance > 1.0)
        & (latest.power_mm2 >= first.power_mm2 * min_step_growth**n_steps)
    )
    if len(scalograms) > 2:
        candidate &= scalograms[-2].significance > 1.0
    for older, newer in zip(scalograms[:-1], scalograms[1:], strict=True):
        candidate &= newer.power_mm2 > older.power_mm2
    if not candidate.any():
        return []

    reach = int(round(merge_gap_m / (2.0 * dx)))
    grown = ndimage.binary_dilation(candidate, structure=np.ones((1, 2 * reach + 1), bool))
    labels, n_labels = ndimage.label(grown, structure=np.ones((3, 3), bool))
    labels = np.where(candidate, labels, 0)
    ids = np.arange(1, n_labels + 1)
    boxes = ndimage.find_objects(labels, max_label=n_labels)
    mean_power = np.array(
        [ndimage.mean(sc.power_mm2, labels=labels, index=ids) for sc in scalograms]
    )
    increase = latest.power_mm2 - first.power_mm2
    peaks = ndimage.maximum_position(increase, labels=labels, index=ids)
    # Candidates grew, so the increase is a positive weight on every labelled pixel.
    centres = ndimage.center_of_mass(increase, labels=labels, index=ids)
    variance_growth = latest.variance_mm2 / first.variance_mm2

    found = []
    for k, box in enumerate(boxes):
        if box is None:
            continue
        rows, cols = box
        power_by_year = mean_power[:, k]
        steps = power_by_year[1:] / power_by_year[:-1]
        peak_row = peaks[k][0]
        peak_frequency = float(frequency[peak_row])
        length_m = (cols.stop - cols.start) * dx
        needed_m = spread_cycles / peak_frequency if min_length_m is None else min_length_m
        octaves = math.log2(frequency[rows.stop - 1] / frequency[rows.start])
        if steps.min() < min_step_growth or length_m < needed_m or octaves < min_octaves:
            continue
        growth = float(power_by_year[-1] / power_by_year[0])
        found.append(
            EmergingComponent(
                start_m=float(position[cols.start]),
                end_m=float(position[cols.stop - 1]),
                centre_m=float(np.interp(centres[k][1], np.arange(position.size), position)),
                frequency_low_per_m=float(frequency[rows.start]),
                frequency_high_per_m=float(frequency[rows.stop - 1]),
                peak_frequency_per_m=peak_frequency,
                years=tuple(years),
                power_by_year_mm2=tuple(float(p) for p in power_by_year),
                growth_ratio=growth,
                min_step_ratio=float(steps.min()),
                excess_growth_ratio=growth / variance_growth,
            )
        )
    found.sort(key=lambda c: c.power_by_year_mm2[-1] - c.power_by_year_mm2[0], reverse=True)
    return found[:max_components]
