"""The seed's comparison of binarised contact force with the next year's thickness loss.

Seed eq. 15 marks abnormally high contact force, F_T = 1 where F_c ≥ mean(F_c) +
3·std(F_c); eq. 16 normalises the thickness loss of the following campaign to [0, 1],
L_N = (L − min L)/(max L − min L), with L from the minimum thickness (REFERENCE.md §1
and §5). The seed judged the overlap by eye (its Fig. 16); here it is scored: the share
of high-force points that lie within ±2 m of severe loss (the top 5 % of L_N), the share
of severe-loss bins with a high-force point that close (the rest is severe loss the
force does not explain — the seed blames arcing), and the occurrence rate of high force
(the seed: 1.4 %, 1.7 %, 2.1 % in years 1–3). L_N does not change when a constant is
added to L, so the loss may be taken from the nominal thickness or from any reference:
(max t − t)/(max t − min t) with t the minimum thickness of year k+1.
:func:`interval_overlap_scores` scores every interval of a survey as the comparison does.

The occurrence rate measures the tail of the force distribution, not its level: a
normal force gives 0.135 %. Measured on ``dutch-1.5kv`` at 120 km/h (raw strip force
every 0.05 m over the analysed section, 2026-12-24): 0.33 % on a new wire (skewness
0.15, excess kurtosis −0.16, so a tail no heavier than a normal's), 0.30–0.38 % on the
bundled example's campaigns (0.27 % in ``cwa compare``), 0.19–0.34 % with a white
bin-to-bin roughness of 0.05–0.3 mm RMS added to the wire, and 0.17–0.22 % over the
whole line with its lead-in spans. The seed's 1.4–2.1 % needs a much heavier tail than
this model gives on such wires; its force statistics (Tables 2–3) are held out, so the
difference cannot be traced. The rate is reported, not validated against the seed.

References
----------
Wang et al. 2018, ``seeds/thickness-analysis-wang.txt`` §6.3, eqs. 15–16, Fig. 16.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from cwa.analysis.alignment import AlignedSeries
from cwa.compare.locations import distance_to_nearest_m
from cwa.errors import InputError

HIGH_FORCE_SIGMAS = 3.0
DEFAULT_WINDOW_M = 2.0
DEFAULT_SEVERE_FRACTION = 0.05


@dataclass(frozen=True)
class BinarisedForce:
    """Contact force binarised by seed eq. 15.

    Attributes
    ----------
    high : ndarray of bool
        F_T: True where the force reaches the threshold.
    threshold_n : float
        mean(F_c) + 3·std(F_c) [N] (population standard deviation).
    occurrence_rate : float
        Share of the samples with high force (decimal).
    max_force_n : float
        Largest force [N]; below ``threshold_n`` when the force's upper tail is shorter
        than the rule expects, and eq. 15 then marks nothing.
    """

    high: np.ndarray
    threshold_n: float
    occurrence_rate: float
    max_force_n: float


@dataclass(frozen=True)
class OverlapScores:
    """How well high contact force and severe loss of the next year coincide.

    Attributes
    ----------
    threshold_n : float
        High-force threshold [N] (eq. 15).
    occurrence_rate : float
        Share of the force samples with high force (decimal).
    max_force_n : float
        Largest force [N] (below ``threshold_n`` when no sample is high).
    n_high : int
        Number of high-force samples.
    n_severe : int
        Number of severe-loss bins (top ``severe_fraction`` of L_N).
    high_near_severe : float
        Share of the high-force samples within ``window_m`` of a severe-loss bin
        (decimal; NaN without high force).
    severe_near_high : float
        Share of the severe-loss bins within ``window_m`` of a high-force sample
        (decimal; NaN without severe bins); 1 − this is severe loss the force does
        not explain.
    window_m : float
        Half-width of the neighbourhood [m].
    severe_fraction : float
        Share of the bins counted as severe (decimal).
    high_position_m : ndarray
        Positions of the high-force samples, in the coordinates of the loss [m] (for
        the seed's Fig. 16).
    normalised_loss : ndarray
        L_N of the loss bins [-] (eq. 16; NaN for gaps).
    severe_cut : float
        L_N at and above which a bin is severe [-].
    """

    threshold_n: float
    occurrence_rate: float
    max_force_n: float
    n_high: int
    n_severe: int
    high_near_severe: float
    severe_near_high: float
    window_m: float
    severe_fraction: float
    high_position_m: np.ndarray = field(repr=False, compare=False)
    normalised_loss: np.ndarray = field(repr=False, compare=False)
    severe_cut: float


def binarise_force(contact_force_n) -> BinarisedForce:
    """Mark abnormally high contact force, F_c ≥ mean + 3·std (seed eq. 15).

    Parameters
    ----------
    contact_force_n : array_like, shape (n,)
        Contact force along the pantograph's path [N].

    Returns
    -------
    BinarisedForce

    Raises
    ------
    InputError
        Fewer than two samples or non-finite values.
    """
    force = np.asarray(contact_force_n, dtype=float)
    if force.ndim != 1 or force.size < 2 or not np.all(np.isfinite(force)):
        raise InputError("contact_force_n must be a 1-D array of at least two finite values [N]")
    threshold = float(force.mean() + HIGH_FORCE_SIGMAS * force.std())
    high = force >= threshold
    return BinarisedForce(
        high=high,
        threshold_n=threshold,
        occurrence_rate=float(high.mean()),
        max_force_n=float(force.max()),
    )


def normalised_loss(thickness_loss_mm) -> np.ndarray:
    """Thickness loss scaled to [0, 1]: (L − min L)/(max L − min L) (seed eq. 16).

    Parameters
    ----------
    thickness_loss_mm : array_like
        Thickness loss per bin [mm] (nominal minus minimum thickness); NaN for gaps,
        which stay NaN.

    Returns
    -------
    ndarray
        L_N [-].

    Raises
    ------
    InputError
        Fewer than two finite values, or a constant loss (no range to normalise by).
    """
    loss = np.asarray(thickness_loss_mm, dtype=float)
    finite = np.isfinite(loss)
    if finite.sum() < 2:
        raise InputError("thickness_loss_mm needs at least two finite values to normalise")
    low, high = np.min(loss[finite]), np.max(loss[finite])
    if high <= low:
        raise InputError(f"thickness_loss_mm is constant ({low} mm); eq. 16 needs a range")
    return (loss - low) / (high - low)


def overlap_scores(
    force_position_m,
    contact_force_n,
    loss_position_m,
    thickness_loss_mm,
    window_m: float = DEFAULT_WINDOW_M,
    severe_fraction: float = DEFAULT_SEVERE_FRACTION,
) -> OverlapScores:
    """Score how high force of year k lines up with severe loss of year k+1.

    Parameters
    ----------
    force_position_m : array_like, shape (n,)
        Positions of the force samples, in the coordinates of the loss [m].
    contact_force_n : array_like, shape (n,)
        Contact force simulated on year k's wire [N].
    loss_position_m : array_like, shape (m,)
        Bin centres of the loss [m].
    thickness_loss_mm : array_like, shape (m,)
        Thickness loss of year k+1 (from the minimum thickness) [mm]; NaN for gaps.
    window_m : float
        Half-width of the neighbourhood that counts as "close" [m] (issue 5: ±2 m).
    severe_fraction : float
        Share of the bins with the largest L_N counted as severe (issue 5: 5 %).

    Returns
    -------
    OverlapScores

    Raises
    ------
    InputError
        Mismatched lengths, non-finite positions, a negative window or a severe
        fraction outside (0, 1).
    """
    x_force = np.asarray(force_position_m, dtype=float)
    x_loss = np.asarray(loss_position_m, dtype=float)
    loss = np.asarray(thickness_loss_mm, dtype=float)
    if x_force.shape != np.shape(contact_force_n) or x_loss.shape != loss.shape:
        raise InputError(
            "force_position_m and contact_force_n, loss_position_m and thickness_loss_mm "
            "must have matching lengths"
        )
    if not (np.all(np.isfinite(x_force)) and np.all(np.isfinite(x_loss))):
        raise InputError("force_position_m and loss_position_m must be finite [m]")
    if not (np.isfinite(window_m) and window_m >= 0):
        raise InputError(f"window_m must be >= 0 m, got {window_m}")
    if not 0 < severe_fraction < 1:
        raise InputError(f"severe_fraction must lie in (0, 1), got {severe_fraction}")
    force = binarise_force(contact_force_n)
    scaled = normalised_loss(loss)
    finite = np.isfinite(scaled)
    cut = np.quantile(scaled[finite], 1.0 - severe_fraction)
    severe = finite & (scaled >= cut)
    high_x = x_force[force.high]
    severe_x = x_loss[severe]
    close = window_m + 1e-9
    high_near = distance_to_nearest_m(high_x, severe_x) <= close
    severe_near = distance_to_nearest_m(severe_x, high_x) <= close
    return OverlapScores(
        threshold_n=force.threshold_n,
        occurrence_rate=force.occurrence_rate,
        max_force_n=force.max_force_n,
        n_high=int(high_x.size),
        n_severe=int(severe_x.size),
        high_near_severe=float(high_near.mean()) if high_x.size else float("nan"),
        severe_near_high=float(severe_near.mean()) if severe_x.size else float("nan"),
        window_m=float(window_m),
        severe_fraction=float(severe_fraction),
        high_position_m=high_x,
        normalised_loss=scaled,
        severe_cut=float(cut),
    )


def interval_overlap_scores(
    series: AlignedSeries, runs: Sequence, offset_m: float, nominal_mm: float
) -> list[OverlapScores]:
    """The seed's binarisation of each interval (eqs. 15–16): the force of ``runs[k]``
    (the nominal-speed run on year k's wire) within the survey's extent against the
    normalised minimum-thickness loss of year k+1. ``offset_m`` is the model position
    of survey 0 m."""
    position = np.asarray(series.position_m, dtype=float)
    dx = float(series.sampling_interval_m)
    overlap = []
    for k, run in enumerate(runs):
        x_force = run.force_position_m - offset_m
        keep = (x_force >= position[0] - dx / 2) & (x_force <= position[-1] + dx / 2)
        overlap.append(
            overlap_scores(
                x_force[keep],
                run.contact_force_n[keep],
                position,
                nominal_mm - series.min_thickness_mm[k + 1],
            )
        )
    return overlap
