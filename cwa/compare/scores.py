"""The one model-versus-measurement error, the measured yearly loss, and block means.

Every number of a comparison (the baseline, each rung of the error ladder, each
diagnosed candidate) comes from :func:`loss_scores`, so that they are comparable. The
noise floor those numbers are judged against is in :mod:`cwa.compare.noise_floor`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cwa.analysis.alignment import AlignedSeries, one_stretch
from cwa.errors import InputError


@dataclass(frozen=True)
class LossScores:
    """Agreement of a predicted with a measured thickness loss.

    Attributes
    ----------
    rmse_mm : float
        Root mean square of (measured − predicted) over the compared bins [mm].
    r2 : float
        Coefficient of determination 1 − SS_res/SS_tot, SS_tot about the mean of the
        measured loss [-]; NaN when the measured loss is constant.
    bias_mm : float
        Mean of (measured − predicted) [mm].
    noise_floor_mm : float
        RMS measurement error of the measured loss [mm] (NaN when not given); an RMSE
        near it means the model explains all that the survey can resolve.
    n_bins : int
        Number of compared values (finite in both).
    """

    rmse_mm: float
    r2: float
    bias_mm: float
    noise_floor_mm: float
    n_bins: int

    @property
    def rmse_over_noise(self) -> float:
        """RMSE in units of the noise floor [-] (NaN without a noise floor)."""
        return self.rmse_mm / self.noise_floor_mm if self.noise_floor_mm > 0 else float("nan")


def loss_scores(measured_mm, predicted_mm, noise_floor_mm: float = float("nan")) -> LossScores:
    """Error of a predicted against a measured thickness loss: RMSE, R², bias.

    This is the single function that scores a model against measurements.

    Parameters
    ----------
    measured_mm, predicted_mm : array_like
        Thickness loss per bin [mm], any shape (e.g. (year pairs, bins)), the same for
        both; bins where either is NaN are left out.
    noise_floor_mm : float
        The measurement's noise floor [mm]
        (:func:`cwa.compare.noise_floor.yearly_loss_noise_floor`), carried along for the
        report.

    Returns
    -------
    LossScores

    Raises
    ------
    InputError
        Shapes differ or fewer than two bins are finite in both.
    """
    measured = np.asarray(measured_mm, dtype=float)
    predicted = np.asarray(predicted_mm, dtype=float)
    if measured.shape != predicted.shape:
        raise InputError(
            f"measured {measured.shape} and predicted {predicted.shape} loss must have one shape"
        )
    both = np.isfinite(measured) & np.isfinite(predicted)
    n = int(both.sum())
    if n < 2:
        raise InputError(f"need at least 2 bins with a measured and a predicted loss, got {n}")
    residual = measured[both] - predicted[both]
    ss_res = float(np.sum(residual**2))
    ss_tot = float(np.sum((measured[both] - measured[both].mean()) ** 2))
    return LossScores(
        rmse_mm=float(np.sqrt(ss_res / n)),
        r2=1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan"),
        bias_mm=float(residual.mean()),
        noise_floor_mm=float(noise_floor_mm),
        n_bins=n,
    )


def yearly_loss_mm(series: AlignedSeries) -> np.ndarray:
    """Measured loss of average thickness between consecutive campaigns [mm].

    Returns
    -------
    ndarray, shape (campaigns − 1, bins)
        t_k − t_{k+1} on the aligned grid, NaN where either campaign has no value;
        the quantity the wear model is scored on and
        :func:`cwa.compare.noise_floor.yearly_loss_noise_floor` describes.
    """
    thickness = series.avg_thickness_mm
    return thickness[:-1] - thickness[1:]


def loss_coverage_notes(series: AlignedSeries, measured_mm: np.ndarray) -> list[str]:
    """Notes naming the yearly losses measured on a shorter stretch than the others.

    A loss exists where both campaigns of its pair measured; a campaign of part of the
    line leaves its pairs with part of it. Their calibration weighs that part alone,
    and where it is the held-out pair, its scores, residual and failures are of that
    stretch. A pair counts as shorter where it is not one stretch with all the losses
    (:func:`cwa.analysis.alignment.one_stretch`: the offsets move every pair's ends).
    """
    position = np.asarray(series.position_m, dtype=float)
    extents = []
    for row in np.asarray(measured_mm, dtype=float):
        ok = np.flatnonzero(np.isfinite(row))
        extents.append((position[ok[0]], position[ok[-1]]) if ok.size else None)
    spans = [e for e in extents if e is not None]
    if len(spans) < 2:
        return []
    lo, hi = min(a for a, _ in spans), max(b for _, b in spans)
    years = [int(y) for y in series.years]
    notes = []
    for k, extent in enumerate(extents):
        if extent is None or one_stretch([extent, (lo, hi)], series):
            continue
        use = (
            "it is the held-out pair, so its scores, residual and failures are of that stretch"
            if k == len(extents) - 1
            else "the calibration weighs that stretch alone for it"
        )
        notes.append(
            f"the {years[k]}→{years[k + 1]} loss is measured on {extent[0]:.1f} to "
            f"{extent[1]:.1f} m only, where both campaigns measured (the losses cover "
            f"{lo:.1f} to {hi:.1f} m): {use}"
        )
    return notes


def block_means(values, n_bins: int) -> np.ndarray:
    """Mean of every block of ``n_bins`` consecutive bins over its finite bins.

    Blocks start at the first bin; a last block shorter than ``n_bins`` is left out.
    Works along the last axis; a block with no finite bin is NaN.

    Parameters
    ----------
    values : array_like, shape (..., bins)
    n_bins : int
        Bins a block, >= 1.

    Returns
    -------
    ndarray, shape (..., bins // n_bins)
    """
    x = np.asarray(values, dtype=float)
    n = int(n_bins)
    if n < 1:
        raise InputError(f"n_bins must be >= 1, got {n_bins}")
    count = x.shape[-1] // n
    blocks = x[..., : count * n].reshape(*x.shape[:-1], count, n)
    finite = np.isfinite(blocks)
    total = np.where(finite, blocks, 0.0).sum(axis=-1)
    k = finite.sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(k > 0, total / k, np.nan)
