"""Local irregularities of the contact wire: detection, tracking over years, decisions.

The seed (Wang et al. 2018, §2 and §4; REFERENCE.md §1) sees localised severe wear,
1–3 m long, about two spans apart at registration arms, growing year by year and
better seen in the minimum thickness than in the average. This module finds such
spots on aligned yearly surveys, follows each one's minimum thickness over the
campaigns, fits its loss rate (:mod:`cwa.analysis.trends`) and decides
``replace_now`` / ``plan`` / ``monitor`` against the replacement threshold
(REFERENCE.md §3, :func:`cwa.wire.replacement_threshold_mm`).

Missing bins (NaN) are never filled: a running median or a minimum simply skips them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from cwa.analysis.trends import NOTE_TWO_POINTS, loss_rate
from cwa.errors import InputError
from cwa.wire import DEFAULT_WIRE_TYPE, replacement_threshold_mm, wire_type

ACTIONS = ("replace_now", "plan", "monitor")

RATE_BASIS_CI = "ci95_high"
RATE_BASIS_POINT = "point_rate_ci_undefined"
RATE_BASIS_NONE = "none"

#: RMS error of a value rounded to the 0.1 mm resolution of the surveys [mm].
ROUNDING_NOISE_MM = 0.1 / np.sqrt(12.0)

# Robust sigma of a Gaussian from the median absolute deviation.
MAD_TO_SIGMA = 1.4826
# Residuals beyond this many MAD-sigmas are left out of the scale; the RMS of a
# Gaussian truncated at ±3 sigma is 0.98658 sigma (scipy.stats.truncnorm(-3, 3).std()).
CLIP_SIGMAS = 3.0
CLIPPED_SD_FRACTION = 0.98658


@dataclass(frozen=True)
class DetectionSettings:
    """Parameters of the local-wear detector and the tracking windows.

    Attributes
    ----------
    baseline_window_m : float
        Length of the centred running median of the minimum thickness that serves as
        the span-scale baseline [m]; default 20 m, a third of a 60 m span: long
        against a 1–3 m spot (which the median ignores), short enough to follow the
        span-scale pattern.
    scale_window_m : float
        Length of the consecutive blocks in which the robust scale of the residual
        (baseline − minimum thickness) is estimated [m]; default 500 m. The scale is
        the RMS of the residuals within ±3 × 1.4826 × MAD of their median, divided by
        0.98658 (the RMS of a Gaussian truncated at ±3 sigma). A section shorter than
        1.5 blocks is one block.
    sigma_floor_mm : float
        Lower bound of the robust scale [mm]; default 0.05 mm, half the 0.1 mm
        resolution, because the MAD of values rounded to 0.1 mm can be zero.
    k_sigma : float
        A bin is flagged where its deficit below the baseline is at least
        ``k_sigma`` robust sigmas; default 4.5. The residual is skewed (the
        minimum of a bin lies below its average by a positive, variable amount), so
        its tail is heavier than a Gaussian's; with four campaigns combined, 4.5
        keeps false alarms well below one per km on the synthetic surveys of the
        tests, where 4 gives one to two.
    min_depth_mm : float
        ... and at least this absolute deficit [mm]; default 0.3 mm (three
        resolution steps, well above the ≈ 0.13–0.2 mm in-motion accuracy of the
        measuring systems, REFERENCE.md §1).
    merge_gap_m : float
        Flagged bins closer than this (centre to centre) form one irregularity [m];
        default 1.0 m.
    rate_noise_floor_mm : float
        Smallest residual SD [mm] assumed for the loss-rate interval; default the RMS
        error of rounding to 0.1 mm, 0.1/sqrt(12) ≈ 0.029 mm, so that minima that happen
        to fall on a line after rounding do not get a zero-width interval.
    track_tolerance_m : float
        Each irregularity's window is widened by this much on both sides when its
        minimum is read in every year, for the residual alignment error of the
        GPS positions [m]; default 1.0 m.
    """

    baseline_window_m: float = 20.0
    scale_window_m: float = 500.0
    sigma_floor_mm: float = 0.05
    k_sigma: float = 4.5
    min_depth_mm: float = 0.3
    merge_gap_m: float = 1.0
    track_tolerance_m: float = 1.0
    rate_noise_floor_mm: float = ROUNDING_NOISE_MM

    def __post_init__(self) -> None:
        for name in (
            "baseline_window_m",
            "scale_window_m",
            "sigma_floor_mm",
            "k_sigma",
            "merge_gap_m",
        ):
            if not getattr(self, name) > 0:
                raise InputError(f"detection setting {name} must be > 0, got {getattr(self, name)}")
        for name in ("min_depth_mm", "track_tolerance_m", "rate_noise_floor_mm"):
            if not getattr(self, name) >= 0:
                raise InputError(
                    f"detection setting {name} must be >= 0, got {getattr(self, name)}"
                )


@dataclass(frozen=True)
class LocalWear:
    """Per-bin result of the local-wear detector.

    Attributes
    ----------
    baseline_mm : ndarray, shape (n_years, n_bins)
        Running-median baseline of the minimum thickness [mm] (NaN where no data).
    deficit_mm : ndarray, shape (n_years, n_bins)
        Baseline − minimum thickness [mm]; positive = thinner than the surroundings.
    sigma_mm : ndarray, shape (n_years, n_bins)
        Robust scale of the residual in the bin's block [mm].
    flagged : ndarray of bool, shape (n_years, n_bins)
        Bins flagged as localised severe wear in each year.
    """

    baseline_mm: np.ndarray
    deficit_mm: np.ndarray
    sigma_mm: np.ndarray
    flagged: np.ndarray


@dataclass(frozen=True)
class Irregularity:
    """One tracked irregularity and the decision on it.

    Attributes
    ----------
    position_m : float
        Position of the lowest current minimum thickness in the irregularity [m].
    start_m, end_m : float
        Centres of the first and last flagged bins [m], widened to include
        ``position_m`` when the lowest value lies in the tracking tolerance.
    min_thickness_mm : float
        Current minimum thickness in the tracking window [mm]: the lowest over its
        bins of each bin's latest measured value (equal to the latest campaign's
        minimum when that campaign covers the window).
    measured_year : int
        Campaign of ``min_thickness_mm``: the latest with a value at ``position_m``,
        earlier than the survey's latest where that campaign did not measure the spot
        (a part of the line left out).
    min_thickness_by_year_mm : dict[int, float]
        Minimum thickness in the tracking window per campaign [mm]; NaN where the
        campaign misses a bin within ``track_tolerance_m`` of ``position_m`` (its
        window minimum could be too high) or has no data in the window.
    depth_mm : float
        Deficit below the running-median baseline at ``position_m`` in the latest
        campaign with data there [mm].
    loss_rate_mm_per_year : float or None
        OLS loss rate of the window minimum [mm/year], positive = thinning; None with
        fewer than two campaigns with data.
    loss_rate_ci95 : tuple of (float or None)
        95 % interval of the loss rate [mm/year]; (None, None) with fewer than three
        campaigns with data.
    year_reaching_threshold : float or None
        Reference year + (current minimum − threshold) / loss rate, with the point
        rate; None if the rate is undefined or ≤ 0. The reference year is the latest
        campaign with data in the window.
    year_reaching_threshold_pessimistic : float or None
        The same with the rate used for the decision (``rate_basis``).
    action : str
        ``"replace_now"`` (current minimum at or below the threshold), ``"plan"``
        (expected there within the planning horizon by the pessimistic rate) or
        ``"monitor"``.
    rate_basis : str
        Rate behind ``plan``: ``"ci95_high"`` (pessimistic end of the interval),
        ``"point_rate_ci_undefined"`` (two campaigns: the interval does not exist) or
        ``"none"`` (fewer than two campaigns: no projection).
    n_years_fitted : int
        Campaigns with data in the window.
    n_bins_at_or_below_threshold : int
        Bins of the window whose latest measured minimum is at or below the threshold.
    detected_by : str
        ``"local_wear"``, ``"threshold"`` or ``"local_wear+threshold"``.
    threshold_mm : float
        Replacement threshold used [mm].
    """

    position_m: float
    start_m: float
    end_m: float
    min_thickness_mm: float
    measured_year: int
    min_thickness_by_year_mm: dict[int, float]
    depth_mm: float
    loss_rate_mm_per_year: float | None
    loss_rate_ci95: tuple[float | None, float | None]
    year_reaching_threshold: float | None
    year_reaching_threshold_pessimistic: float | None
    action: str
    rate_basis: str
    n_years_fitted: int
    n_bins_at_or_below_threshold: int
    detected_by: str
    threshold_mm: float


def _sampling_interval_m(position_m: np.ndarray) -> float:
    steps = np.diff(position_m)
    if steps.size == 0:
        raise InputError("position_m needs at least two bins")
    if not np.all(steps > 0):
        raise InputError("position_m must be strictly increasing")
    dx = float(np.median(steps))
    if np.max(np.abs(steps - dx)) > 1e-6 * max(dx, 1.0) + 1e-9:
        raise InputError(
            f"position_m must be a uniform grid; steps range {steps.min()}–{steps.max()} m"
        )
    return dx


def _check_surveys(position_m, years, min_thickness_mm):
    pos = np.asarray(position_m, dtype=float)
    yrs = np.asarray(years)
    thick = np.asarray(min_thickness_mm, dtype=float)
    if pos.ndim != 1:
        raise InputError(f"position_m must be one-dimensional, got shape {pos.shape}")
    if yrs.ndim != 1 or yrs.size == 0:
        raise InputError(f"years must be a non-empty one-dimensional array, got shape {yrs.shape}")
    if not np.issubdtype(yrs.dtype, np.integer):
        if not np.all(np.isfinite(yrs.astype(float))) or np.any(yrs != np.round(yrs)):
            raise InputError("years must be whole campaign years (integers)")
        yrs = yrs.astype(int)
    if np.any(np.diff(yrs) <= 0):
        raise InputError("years must be strictly increasing")
    if thick.ndim == 1 and yrs.size == 1:
        thick = thick[None, :]
    if thick.shape != (yrs.size, pos.size):
        raise InputError(
            f"min_thickness_mm must have shape (n_years, n_bins) = ({yrs.size}, {pos.size}), "
            f"got {thick.shape}"
        )
    dx = _sampling_interval_m(pos)
    return pos, yrs, thick, dx


def _odd_bins(length_m: float, dx: float) -> int:
    return 2 * max(1, int(round(0.5 * length_m / dx))) + 1


def detect_local_wear(
    position_m,
    min_thickness_mm,
    settings: DetectionSettings | None = None,
) -> LocalWear:
    """Flag bins of localised severe wear in each campaign.

    Method: per campaign, the baseline is the centred running median of the minimum
    thickness over ``baseline_window_m`` (NaN skipped; at least a quarter of the
    window must hold data); the residual is baseline − value (the deficit); its
    robust scale is a 3-sigma-clipped RMS in consecutive blocks of
    ``scale_window_m`` (see :class:`DetectionSettings`), not below
    ``sigma_floor_mm``. A bin is flagged where the deficit is at least
    ``max(k_sigma · sigma, min_depth_mm)``. Only thinning counts.

    Parameters
    ----------
    position_m : array_like, shape (n_bins,)
        Bin centres on a uniform grid [m].
    min_thickness_mm : array_like, shape (n_years, n_bins)
        Minimum thickness per bin and campaign [mm], NaN where missing.
    settings : DetectionSettings, optional
        Detector parameters (defaults documented there).

    Returns
    -------
    LocalWear
        Baseline, deficit, scale and flags, each (n_years, n_bins).
    """
    s = settings or DetectionSettings()
    pos = np.asarray(position_m, dtype=float)
    thick = np.atleast_2d(np.asarray(min_thickness_mm, dtype=float))
    if thick.shape[-1] != pos.size:
        raise InputError(
            f"min_thickness_mm has {thick.shape[-1]} bins but position_m has {pos.size}"
        )
    dx = _sampling_interval_m(pos)
    window = _odd_bins(s.baseline_window_m, dx)
    # One pandas rolling median per campaign: O(n log w), NaN-aware.
    baseline = (
        pd.DataFrame(thick.T)
        .rolling(window, center=True, min_periods=max(1, window // 4))
        .median()
        .to_numpy()
        .T
    )
    deficit = baseline - thick

    length_m = pos[-1] - pos[0] + dx
    n_blocks = max(1, int(np.floor(length_m / s.scale_window_m + 0.5 - 1e-12)))
    block = np.minimum(((pos - pos[0]) / length_m * n_blocks).astype(int), n_blocks - 1)
    frame = pd.DataFrame(deficit.T)
    spread = frame - frame.groupby(block).transform("median")
    mad_sigma = MAD_TO_SIGMA * spread.abs().groupby(block).transform("median")
    # The MAD of values rounded to 0.1 mm jumps in steps of 0.05 mm; the RMS of the
    # residuals inside ±3 MAD-sigmas is as robust and varies smoothly.
    clipped = spread.where(spread.abs() <= CLIP_SIGMAS * mad_sigma.clip(lower=s.sigma_floor_mm))
    rms = np.sqrt((clipped**2).groupby(block).transform("mean")) / CLIPPED_SD_FRACTION
    sigma = np.fmax(rms.to_numpy().T, s.sigma_floor_mm)
    with np.errstate(invalid="ignore"):
        # The tolerance keeps a deficit of exactly min_depth_mm in 0.1 mm steps flagged.
        flagged = deficit >= np.maximum(s.k_sigma * sigma, s.min_depth_mm) - 1e-9
    return LocalWear(baseline_mm=baseline, deficit_mm=deficit, sigma_mm=sigma, flagged=flagged)


def _runs(flag_idx: np.ndarray, pos: np.ndarray, gap_m: float) -> list[tuple[int, int]]:
    """Index ranges [first, last] of flagged bins closer than ``gap_m``."""
    if flag_idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(pos[flag_idx]) >= gap_m + 1e-9)
    firsts = np.concatenate(([0], breaks + 1))
    lasts = np.concatenate((breaks, [flag_idx.size - 1]))
    return list(zip(flag_idx[firsts].tolist(), flag_idx[lasts].tolist(), strict=True))


def _projection(ref_year: float, current_mm: float, threshold_mm: float, rate: float):
    if not np.isfinite(rate) or rate <= 0:
        return None
    return float(ref_year + max(current_mm - threshold_mm, 0.0) / rate)


def urgency_key(irr: Irregularity):
    """Replace-now thinnest first; plan and monitor by the pessimistic year, unknown last."""
    if irr.action == "replace_now":
        return (0, 0.0, irr.min_thickness_mm, irr.position_m)
    year = irr.year_reaching_threshold_pessimistic
    rank = ACTIONS.index(irr.action)
    return (rank, np.inf if year is None else year, irr.min_thickness_mm, irr.position_m)


def find_irregularities(
    position_m,
    years,
    min_thickness_mm,
    *,
    threshold_mm: float | None = None,
    planning_horizon_years: float = 3.0,
    settings: DetectionSettings | None = None,
) -> list[Irregularity]:
    """Detect, track and decide on local irregularities of aligned yearly surveys.

    Steps: (1) :func:`detect_local_wear` per campaign; a bin flagged in any campaign
    is flagged for all. (2) Every bin whose latest measured minimum thickness is at or
    below the threshold is flagged too, local or not, so that no bin below the limit
    is missed; without maintenance the thickness only decreases, so an older value
    bounds a missing newer one from above. (3) Flagged bins closer than
    ``merge_gap_m`` merge into one irregularity. (4) In the window widened by
    ``track_tolerance_m``, the minimum per campaign (left out where a bin near
    the lowest point is missing) gives the loss rate with its 95 %
    interval (:func:`cwa.analysis.trends.loss_rate`) and the year the threshold is
    reached. (5) Decision: ``replace_now`` if the current minimum is at or below the
    threshold; ``plan`` if the pessimistic rate (upper end of the interval; the point
    rate with two campaigns, noted in ``rate_basis``) reaches the threshold within
    ``planning_horizon_years`` of the reference year; else ``monitor``. With one
    campaign there is no rate and only ``replace_now`` / ``monitor`` occur.

    Parameters
    ----------
    position_m : array_like, shape (n_bins,)
        Common uniform grid of bin centres [m].
    years : array_like of int, shape (n_years,)
        Campaign years, strictly increasing.
    min_thickness_mm : array_like, shape (n_years, n_bins)
        Minimum thickness per bin [mm], NaN where missing (never filled).
    threshold_mm : float, optional
        Replacement threshold [mm]; default the DB minimum of an AC-100 wire,
        9.2 mm (REFERENCE.md §3).
    planning_horizon_years : float
        Horizon of ``plan`` [years]; default 3.
    settings : DetectionSettings, optional
        Detector and tracking parameters.

    Returns
    -------
    list of Irregularity
        Sorted by urgency: ``replace_now`` (thinnest first), then ``plan`` by the
        pessimistic year reaching the threshold, then ``monitor``.
    """
    s = settings or DetectionSettings()
    pos, yrs, thick, dx = _check_surveys(position_m, years, min_thickness_mm)
    if threshold_mm is None:
        threshold_mm = replacement_threshold_mm(wire_type(DEFAULT_WIRE_TYPE))
    if not np.isfinite(threshold_mm) or threshold_mm <= 0:
        raise InputError(f"threshold_mm must be a positive number, got {threshold_mm}")
    if not planning_horizon_years >= 0:
        raise InputError(f"planning_horizon_years must be >= 0, got {planning_horizon_years}")

    local = detect_local_wear(pos, thick, s)
    local_any = local.flagged.any(axis=0)
    # Latest measured value per bin: forward fill along the campaigns.
    current = pd.DataFrame(thick).ffill(axis=0).to_numpy()[-1]
    with np.errstate(invalid="ignore"):
        below = current <= threshold_mm
    flag_idx = np.flatnonzero(local_any | below)
    pad = int(round(s.track_tolerance_m / dx))
    years_f = yrs.astype(float)

    found: list[Irregularity] = []
    for first, last in _runs(flag_idx, pos, s.merge_gap_m):
        lo, hi = max(first - pad, 0), min(last + pad, pos.size - 1) + 1
        cur_window = current[lo:hi]
        i_low = lo + int(np.nanargmin(cur_window))
        current_min = float(current[i_low])
        window = thick[:, lo:hi]
        # A campaign missing a bin near the lowest point could show a window
        # minimum that is too high, so it counts as missing for this irregularity.
        core = thick[:, max(i_low - pad, 0) : i_low + pad + 1]
        has_data = np.isfinite(window).any(axis=1) & np.isfinite(core).all(axis=1)
        lowest = np.min(np.where(np.isfinite(window), window, np.inf), axis=1)
        by_year = np.where(has_data, lowest, np.nan)
        ref_year = float(yrs[has_data][-1]) if has_data.any() else float(yrs[-1])
        measured = np.flatnonzero(np.isfinite(thick[:, i_low]))
        measured_year = int(yrs[measured[-1]]) if measured.size else int(ref_year)
        latest_at_low = np.flatnonzero(np.isfinite(local.deficit_mm[:, i_low]))
        depth = float(local.deficit_mm[latest_at_low[-1], i_low]) if latest_at_low.size else np.nan

        fit = loss_rate(years_f, by_year, noise_floor_mm=s.rate_noise_floor_mm)
        rate = fit.rate_mm_per_year if np.isfinite(fit.rate_mm_per_year) else None
        ci = (fit.ci95_low, fit.ci95_high) if fit.ci_defined else (None, None)
        if fit.ci_defined:
            basis, decision_rate = RATE_BASIS_CI, fit.ci95_high
        elif rate is not None and fit.note == NOTE_TWO_POINTS:
            basis, decision_rate = RATE_BASIS_POINT, fit.rate_mm_per_year
        else:
            basis, decision_rate = RATE_BASIS_NONE, np.nan
        year_point = _projection(ref_year, current_min, threshold_mm, fit.rate_mm_per_year)
        year_pess = _projection(ref_year, current_min, threshold_mm, decision_rate)

        n_below = int(np.count_nonzero(below[lo:hi]))
        if current_min <= threshold_mm:
            action = "replace_now"
        elif year_pess is not None and year_pess - ref_year <= planning_horizon_years:
            action = "plan"
        else:
            action = "monitor"
        sources = []
        if local_any[first : last + 1].any():
            sources.append("local_wear")
        if below[first : last + 1].any():
            sources.append("threshold")

        found.append(
            Irregularity(
                position_m=float(pos[i_low]),
                start_m=float(pos[min(first, i_low)]),
                end_m=float(pos[max(last, i_low)]),
                min_thickness_mm=current_min,
                measured_year=measured_year,
                min_thickness_by_year_mm={
                    int(y): float(v) for y, v in zip(yrs, by_year, strict=True)
                },
                depth_mm=depth,
                loss_rate_mm_per_year=rate,
                loss_rate_ci95=ci,
                year_reaching_threshold=year_point,
                year_reaching_threshold_pessimistic=year_pess,
                action=action,
                rate_basis=basis,
                n_years_fitted=fit.n_years,
                n_bins_at_or_below_threshold=n_below,
                detected_by="+".join(sources),
                threshold_mm=float(threshold_mm),
            )
        )
    return sorted(found, key=urgency_key)


TABLE_COLUMNS = (
    "action",
    "position_m",
    "start_m",
    "end_m",
    "length_m",
    "min_thickness_mm",
    "measured_year",
    "depth_mm",
    "loss_rate_mm_per_year",
    "loss_rate_ci95_low_mm_per_year",
    "loss_rate_ci95_high_mm_per_year",
    "year_reaching_threshold",
    "year_reaching_threshold_pessimistic",
    "rate_basis",
    "n_years_fitted",
    "n_bins_at_or_below_threshold",
    "detected_by",
    "threshold_mm",
)


def irregularities_table(irregularities: list[Irregularity]) -> pd.DataFrame:
    """Tabulate irregularities for ``irregularities.csv`` with unit-carrying columns.

    Parameters
    ----------
    irregularities : list of Irregularity
        As returned by :func:`find_irregularities` (order kept).

    Returns
    -------
    pandas.DataFrame
        One row per irregularity, columns :data:`TABLE_COLUMNS` then the yearly
        minima ``min_thickness_mm_<year>`` [mm]; undefined rates and years are NaN.
        An empty list gives an empty table with the fixed columns.
    """
    if not irregularities:
        return pd.DataFrame(columns=list(TABLE_COLUMNS))
    rows = []
    for irr in irregularities:
        low, high = irr.loss_rate_ci95
        row = {
            "action": irr.action,
            "position_m": irr.position_m,
            "start_m": irr.start_m,
            "end_m": irr.end_m,
            "length_m": irr.end_m - irr.start_m,
            "min_thickness_mm": irr.min_thickness_mm,
            "measured_year": irr.measured_year,
            "depth_mm": irr.depth_mm,
            "loss_rate_mm_per_year": _nan(irr.loss_rate_mm_per_year),
            "loss_rate_ci95_low_mm_per_year": _nan(low),
            "loss_rate_ci95_high_mm_per_year": _nan(high),
            "year_reaching_threshold": _nan(irr.year_reaching_threshold),
            "year_reaching_threshold_pessimistic": _nan(irr.year_reaching_threshold_pessimistic),
            "rate_basis": irr.rate_basis,
            "n_years_fitted": irr.n_years_fitted,
            "n_bins_at_or_below_threshold": irr.n_bins_at_or_below_threshold,
            "detected_by": irr.detected_by,
            "threshold_mm": irr.threshold_mm,
        }
        for year, value in irr.min_thickness_by_year_mm.items():
            row[f"min_thickness_mm_{year}"] = value
        rows.append(row)
    return pd.DataFrame(rows)


def _nan(value: float | None) -> float:
    return np.nan if value is None else float(value)
