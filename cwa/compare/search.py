"""The search of the effects with a position or a size to find (mass, pre-sag).

A searched effect (:func:`cwa.compare.line_effects.is_searched`) has a grid of points to
try, each a variant of the line; :func:`search_effects` simulates them, keeps the point
with the lowest training BIC and returns its signature at every speed of the traffic.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from cwa.compare.calibration import InSampleWarning, held_out_evaluation
from cwa.compare.dynamic import RunningDirection, dynamic_signature_mm
from cwa.compare.effects import IntervalConditions
from cwa.compare.simulations import CompareCase, RunOutcome, simulate_wires
from cwa.sim.model import RunSettings


def fitted_reverse_share(
    fit, signatures: Mapping[str, np.ndarray], wear_names: Sequence[str], rows: slice
) -> float:
    """Share of the traffic a fitted model runs reversed [-] (0 without ``running_direction``).

    The model's prediction is Σ c_e·L_e + c_r·(L_rev − L_fwd), L at the published
    coefficients (:mod:`cwa.compare.dynamic`), so the share is c_r over the wear terms'
    mean factor, weighted by their loss over the fitted intervals ``rows``; clipped to
    0…1.
    """
    name = RunningDirection.name
    if name not in fit.effects:
        return 0.0
    coefficient = dict(zip(fit.effects, np.asarray(fit.coefficients, dtype=float), strict=True))
    terms = [n for n in wear_names if n in coefficient]
    published = sum(np.nansum(signatures[n][rows]) for n in terms)
    fitted = sum(coefficient[n] * np.nansum(signatures[n][rows]) for n in terms)
    if not (published > 0 and fitted > 0):
        return 0.0
    return float(np.clip(coefficient[name] / (fitted / published), 0.0, 1.0))


def search_effects(
    searching: Mapping[str, object],
    signatures: Mapping[str, np.ndarray],
    reference: Sequence[str],
    measured: np.ndarray,
    base_runs: Sequence[tuple[RunSettings, float]],
    model_x: np.ndarray,
    position: np.ndarray,
    wires: Sequence[tuple[np.ndarray, np.ndarray]],
    by_settings: list[dict[RunSettings, RunOutcome]],
    conditions: Callable[[int, Sequence[tuple[RunSettings, float]]], IntervalConditions],
    wear_terms: Sequence[object],
    case: CompareCase,
    max_workers: int,
    progress: Callable[[int, int], None],
    not_tried: dict[str, str],
) -> tuple[dict[str, dict], dict[str, np.ndarray]]:
    """Search the grid of every searched effect; keep the point with the lowest training BIC.

    The grid comes from the training residual of the ``reference`` model (the chosen
    effects without the searched ones): what the model misses is where to look. During
    the search a point's signature is the change of the wear-term loss when its variant
    runs at the nominal speed instead of the nominal run
    (:func:`cwa.compare.dynamic.dynamic_signature_mm`); the point kept is simulated at
    every speed of the traffic for the final signature, against the base runs.

    Where the ``reference`` model has traffic both ways (``running_direction`` with a
    fitted share S, :func:`fitted_reverse_share`), every run of the search, the point's
    variant and what it is compared with alike, runs as that mix: a share 1 − S as it
    is and S reversed. A mass at the steady arms wears the wire after each arm in the
    running direction, so its signature on a line run both ways is not that of one
    direction. The dynamic candidates that are not searched (``speed_spread``,
    ``second_pantograph``) are signed before any fit, on the base runs as they are.

    Parameters
    ----------
    searching : mapping of str to effect
        The searched effects (:func:`cwa.compare.line_effects.is_searched`), by name.
    signatures : mapping of str to ndarray, shape (intervals, bins)
        Signatures of the effects already signed [mm]; ``reference`` among them.
    reference : sequence of str
        The model the residual is taken from.
    measured : ndarray, shape (intervals, bins)
        Measured yearly loss [mm].
    base_runs : sequence of (RunSettings, float)
        The base traffic: runs and their shares.
    model_x, position : ndarray, shape (bins,)
        Bin centres in model and in survey coordinates [m].
    wires : sequence of (ndarray, ndarray)
        Each interval's simulated wire (:func:`cwa.compare.simulations.simulate_wires`).
    by_settings : list of dict
        Outcomes of the runs simulated so far, one dict per interval; the search adds
        its own runs to it.
    conditions : callable
        ``conditions(k, runs)``: interval k's :class:`~cwa.compare.effects.IntervalConditions`
        for the given runs.
    wear_terms : sequence of effects
        The base model's wear terms, which every signature is counted with.
    case : CompareCase
    max_workers : int
        Processes running the simulations.
    progress : callable
        Called with (simulations done, simulations planned) by the search.
    not_tried : dict of str to str
        Filled with the searched effects that are not tried, and why.

    Returns
    -------
    kept : dict of str to dict
        The point each searched effect kept (:meth:`describe` of the effect).
    found : dict of str to ndarray, shape (intervals, bins)
        The kept point's signature at every speed of the traffic [mm].
    """
    n_intervals = measured.shape[0]
    nominal = base_runs[len(base_runs) // 2][0]
    train = slice(0, max(n_intervals - 1, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InSampleWarning)
        fit = held_out_evaluation(
            np.stack([signatures[n] for n in reference], axis=-1), measured, reference
        )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN bins stay NaN
        residual = np.nanmean(measured[train] - fit.predicted_mm[train], axis=0)
    dx = float(np.median(np.diff(position))) if position.size > 1 else 1.0
    done = [0]
    reverse_share = fitted_reverse_share(fit, signatures, [e.name for e in wear_terms], train)

    def both_ways(runs):
        """The runs as the reference model's traffic: a share of them reversed."""
        if reverse_share <= 0.0:
            return tuple(runs)
        return tuple((r, w * (1.0 - reverse_share)) for r, w in runs) + tuple(
            (dataclasses.replace(r, reverse=True), w * reverse_share) for r, w in runs
        )

    def simulate_points(points, runs_of, reference_runs):
        """Signatures of grid points against ``reference_runs``; runs simulated first."""
        plan = [(point, runs_of(point)) for point in points]
        new = [s for _, runs in plan for s, _ in runs if s not in by_settings[0]]
        new = list(dict.fromkeys(new))
        if new:
            offset = done[0]

            def report(d: int, t: int) -> None:
                progress(offset + d, offset + t)

            more = simulate_wires(case, position, wires, new, max_workers, report)
            done[0] += len(new) * n_intervals
            for k in range(n_intervals):
                by_settings[k].update(more[k])
        out = []
        for point, runs in plan:
            signature = np.stack(
                [
                    dynamic_signature_mm(
                        conditions(k, reference_runs), conditions(k, runs), wear_terms
                    )
                    for k in range(n_intervals)
                ]
            )
            out.append((point, signature))
        return out

    def training_bic(name, signature):
        names = (*reference, name)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InSampleWarning)
            return held_out_evaluation(
                np.stack([*(signatures[n] for n in reference), signature], axis=-1),
                measured,
                names,
            ).bic

    def at_nominal(effect):
        def runs_of(point):
            return both_ways(
                effect.variant_runs(
                    nominal, float(np.interp(point[0], position, model_x)), point[1]
                )
            )

        return runs_of

    def admitted(effect, points):
        admits = getattr(effect, "admits", None)
        if admits is None:
            return tuple(points)
        return tuple(p for p in points if admits(case.catenary, nominal, p))

    kept, found = {}, {}
    for name, effect in searching.items():
        coarse = effect.search_grid(residual, position)
        if not coarse:
            not_tried[name] = "the training residual has no local feature for it to explain"
            continue
        coarse = admitted(effect, coarse)
        if not coarse:
            not_tried[name] = "the line can take none of its first points"
            continue
        at_one_speed = both_ways(((nominal, 1.0),))
        tried = simulate_points(coarse, at_nominal(effect), at_one_speed)
        best = min(tried, key=lambda item: training_bic(name, item[1]))
        for _ in range(int(getattr(effect, "rounds", 1))):
            near = simulate_points(
                admitted(effect, effect.refine_grid(best[0], dx)), at_nominal(effect), at_one_speed
            )
            better = min([best, *near], key=lambda item: training_bic(name, item[1]))
            if better[0] == best[0]:
                break
            best = better
        point = best[0]

        def every_speed(point, effect=effect):
            at = float(np.interp(point[0], position, model_x))
            return both_ways(
                tuple(
                    (r, w * share)
                    for s, w in base_runs
                    for r, share in effect.variant_runs(s, at, point[1])
                )
            )

        ((_, signature),) = simulate_points([point], every_speed, both_ways(base_runs))
        kept[name] = effect.describe(point)
        found[name] = signature
    return kept, found
