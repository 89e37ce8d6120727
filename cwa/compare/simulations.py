"""The runs of a comparison: the line and traffic, and the simulations on each measured wire.

:class:`CompareCase` holds what a comparison simulates; :func:`simulate_wires` runs
every requested pass on every interval's measured wire (year k's loss as the wear
offset, seed eq. 14) and turns it into wear per pass on the survey's bins;
:func:`interval_conditions` hands one interval's runs to the effects
(:class:`cwa.compare.effects.IntervalConditions`). The orchestration is
:func:`cwa.compare.run.compare_survey`.

A simulation is deterministic in its inputs, so the outcomes of this process's runs are
kept by the content of their inputs (:func:`run_key`; :data:`CACHE_SIZE` runs, least
recently used first out; :func:`clear_simulation_cache`): a comparison rerun from
Python with other effects or candidates on the same survey and line simulates only what
it has not run before. Within :func:`simulations_kept_in` they are also kept on disk
(:class:`cwa.compare.simulation_store.SimulationStore`), for the next process. The key
holds the inputs, not the code: after changing cwa's modules or constants at run time
(in a notebook, say), call :func:`clear_simulation_cache`.
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import pickle
import warnings
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from cwa.compare.effects import KNOWN_NEEDS, IntervalConditions, SimulatedPass
from cwa.compare.locations import model_position_m
from cwa.compare.wire_profile import WIRE_PROFILES
from cwa.errors import InputError
from cwa.sim.model import Catenary, ContactOffset, Pantograph, RunSettings
from cwa.sim.offsets import wear_offset
from cwa.sim.run import ensure_compiled, simulate
from cwa.wear.per_pass import PassWear, simulated_pass_wear
from cwa.wear.traffic import SpeedDistribution
from cwa.wire import WireType


@dataclass(frozen=True)
class CompareCase:
    """The line, the traffic and the inputs of a comparison.

    Attributes
    ----------
    catenary, pantograph : the simulated line and pantograph.
    run_settings : RunSettings
        Simulation settings; the speed is replaced by each speed of ``speeds``.
    speeds : SpeedDistribution
        Speeds of the base traffic [km/h] and their shares.
    passes_per_year : float or None
        Pantograph passes a year; None when not given.
    current_a : float or None
        Collected current [A]; None when not given (the runs then carry 0 A).
    survey_offset_m : float or None
        Model position of the survey's 0 m [m]; default the start of the analysed section.
    wires_per_contact : int
        Contact wires modelled as one.
    wire_profile : str
        How a campaign becomes the simulated wire (:mod:`cwa.compare.wire_profile`):
        ``pits`` (default) its own bins, pits put back from the bin minima; ``average``
        the bin averages on the common grid joined by straight lines.
    height_irregularity : ContactOffset or None
        Installation height irregularity of the contact wire along the model line [mm]
        (positive: underside higher), e.g. from the measuring coach's height record;
        every run carries it beside the wear offset (:func:`cwa.sim.run.simulate`).
    """

    catenary: Catenary
    pantograph: Pantograph
    run_settings: RunSettings
    speeds: SpeedDistribution
    passes_per_year: float | None = None
    current_a: float | None = None
    survey_offset_m: float | None = None
    wires_per_contact: int = 1
    wire_profile: str = "pits"
    height_irregularity: ContactOffset | None = None

    def __post_init__(self) -> None:
        if self.wire_profile not in WIRE_PROFILES:
            raise InputError(
                f"wire_profile must be one of {', '.join(WIRE_PROFILES)}, got {self.wire_profile!r}"
            )

    @property
    def available(self) -> tuple[str, ...]:
        """Inputs given, from :data:`cwa.compare.effects.KNOWN_NEEDS`."""
        have = {"passes": self.passes_per_year is not None, "current": self.current_a is not None}
        return tuple(n for n in KNOWN_NEEDS if have[n])


@dataclass(frozen=True, eq=False)
class _Job:
    catenary: Catenary
    pantograph: Pantograph
    settings: RunSettings
    offset: ContactOffset
    current_a: float
    edges_m: np.ndarray
    wires_per_contact: int
    height_irregularity: ContactOffset | None = None


@dataclass(frozen=True, eq=False)
class RunOutcome:
    """One simulated pass on one interval's wire.

    Attributes
    ----------
    wear : PassWear
        Per-bin force, current and contact loss of every strip, on the survey's bins.
    min_force_n : ndarray, shape (bins,)
        Lowest force of any strip in each bin [N] (NaN where not passed).
    force_position_m : ndarray
        Model positions of the leading pantograph's head [m].
    contact_force_n : ndarray
        Total contact force of the leading pantograph [N].
    """

    wear: PassWear
    min_force_n: np.ndarray
    force_position_m: np.ndarray
    contact_force_n: np.ndarray


def _run(job: _Job) -> RunOutcome:
    result = simulate(
        job.catenary,
        job.pantograph,
        job.settings,
        wear_offset=job.offset,
        height_irregularity=job.height_irregularity,
        progress=False,
    )
    wear = simulated_pass_wear(
        result, job.current_a, job.edges_m, wires_per_contact=job.wires_per_contact
    )
    n_bins = job.edges_m.size - 1
    index = np.searchsorted(job.edges_m, result.strip_position_m, side="right") - 1
    inside = (index >= 0) & (index < n_bins)
    min_force = np.full(n_bins, np.inf)
    np.minimum.at(min_force, index[inside], result.strip_force_n[inside] / job.wires_per_contact)
    min_force[~np.isfinite(min_force)] = np.nan
    lead = result.strip_pantograph == 0
    return RunOutcome(
        wear=wear,
        min_force_n=min_force,
        force_position_m=result.head_position_m[:, 0],
        contact_force_n=result.strip_force_n[:, lead].sum(axis=1),
    )


#: Outcomes kept by :func:`simulate_wires` (≈ 0.4 MB each on the Dutch line; a full
#: diagnosis of the example survey runs about 100).
CACHE_SIZE = 256
_outcomes: OrderedDict[bytes, RunOutcome] = OrderedDict()
_stores: list = []


def clear_simulation_cache() -> None:
    """Forget the outcomes kept in memory by :func:`simulate_wires`."""
    _outcomes.clear()


@contextlib.contextmanager
def simulations_kept_in(store):
    """Within the block, :func:`simulate_wires` also reads and writes ``store``.

    ``store`` is a :class:`cwa.compare.simulation_store.SimulationStore` (or None: the
    block changes nothing).
    """
    if store is not None:
        _stores.append(store)
    try:
        yield store
    finally:
        if store is not None:
            _stores.remove(store)


def run_key(job: _Job) -> bytes | None:
    """Digest of a run's inputs (None where they cannot be pickled: not kept)."""
    # equal inputs pickle alike; two pickles that differ only in layout just miss
    try:
        data = pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None  # not picklable (run in this process only): not kept
    return hashlib.blake2b(data).digest()


def _kept(key: bytes | None) -> RunOutcome | None:
    if key is None:
        return None
    outcome = _outcomes.get(key)
    if outcome is not None:
        _outcomes.move_to_end(key)
        for store in _stores:  # every run of the block in its store, whence it came
            if not store.holds(key):
                store.put(key, outcome)
        # a copy, so that a caller writing into its arrays cannot change a later run's
        return copy.deepcopy(outcome)
    for store in _stores:
        outcome = store.get(key)
        if outcome is not None:
            _remember(key, outcome)
            return outcome
    return None


def _remember(key: bytes, outcome: RunOutcome) -> None:
    _outcomes[key] = copy.deepcopy(outcome)
    while len(_outcomes) > CACHE_SIZE:
        _outcomes.popitem(last=False)


def _keep(key: bytes | None, outcome: RunOutcome) -> None:
    if key is None:
        return
    _remember(key, outcome)
    for store in _stores:
        store.put(key, outcome)


def simulate_wires(
    case: CompareCase,
    position_m,
    wires: Sequence[tuple[np.ndarray, np.ndarray]],
    settings: Sequence[RunSettings],
    max_workers: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[RunSettings, RunOutcome]]:
    """Simulate every run on every measured wire, as wear per pass on the survey's bins.

    A run simulated before on the same inputs (in this process, or in a store of
    :func:`simulations_kept_in`) is taken from there (module docstring) instead of
    simulated again.

    Parameters
    ----------
    case : CompareCase
    position_m : array_like, shape (bins,)
        Uniform bin centres in survey coordinates [m]: the bins the wear is counted on.
    wires : sequence of (ndarray, ndarray)
        Each wire as (position [m] in survey coordinates, thickness loss [mm]), NaN for
        gaps (:mod:`cwa.compare.wire_profile`); the wear offset of its runs
        (:func:`wear_offset`).
    settings : sequence of RunSettings
        The runs, each simulated on every wire.
    max_workers : int
        Processes (1: in this process).
    progress : callable, optional
        Called with (simulations done, simulations planned).

    Returns
    -------
    list of dict
        One per wire: the outcome of every run.
    """
    position = np.asarray(position_m, dtype=float)
    model_x = model_position_m(position, case.catenary, case.survey_offset_m)
    shift = float(model_x[0] - position[0]) if position.size else 0.0
    dx = float(np.median(np.diff(position))) if position.size > 1 else 1.0
    edges = np.concatenate([model_x - dx / 2, [model_x[-1] + dx / 2]])
    current = 0.0 if case.current_a is None else float(case.current_a)
    settings = list(settings)
    offsets = [_wire_offset(x, loss, shift, case.catenary.length_m) for x, loss in wires]
    jobs = [
        _Job(
            case.catenary,
            case.pantograph,
            s,
            offset,
            current,
            edges,
            case.wires_per_contact,
            case.height_irregularity,
        )
        for offset in offsets
        for s in settings
    ]
    keys = [run_key(job) for job in jobs]
    outcomes: list[RunOutcome | None] = [_kept(key) for key in keys]
    todo = [k for k, outcome in enumerate(outcomes) if outcome is None]
    done = len(jobs) - len(todo)
    if progress is not None and done:
        progress(done, len(jobs))
    workers = min(max_workers, len(todo))
    if workers > 1:
        # forked workers inherit the kernels compiled here instead of each loading them
        ensure_compiled()
    executor = ProcessPoolExecutor(max_workers=workers) if workers > 1 else None
    try:
        todo_jobs = [jobs[k] for k in todo]
        mapped = executor.map(_run, todo_jobs) if executor else map(_run, todo_jobs)
        for k, outcome in zip(todo, mapped, strict=True):
            outcomes[k] = outcome
            _keep(keys[k], outcome)
            done += 1
            if progress is not None:
                progress(done, len(jobs))
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)
    n = len(settings)
    return [
        dict(zip(settings, outcomes[k * n : (k + 1) * n], strict=True)) for k in range(len(wires))
    ]


def _wire_offset(position_m, loss_mm, shift_m: float, line_length_m: float) -> ContactOffset:
    """:func:`wear_offset` of a wire given in survey coordinates, moved by ``shift_m``."""
    x = np.asarray(position_m, dtype=float) + shift_m
    loss = np.asarray(loss_mm, dtype=float)
    inside = (x >= 0.0) & (x <= line_length_m)
    return wear_offset(x[inside], loss[inside], line_length_m)


def interval_conditions(
    position_m,
    passes: float,
    initial_loss_mm,
    wire: WireType,
    outcomes: Mapping[RunSettings, RunOutcome],
    runs: Sequence[tuple[RunSettings, float]],
) -> IntervalConditions:
    """What one interval's runs give the effects.

    ``passes`` are pantograph passes (REFERENCE.md §5): a run of two pantographs stands
    for two of them, so its interval counts half as many runs.
    """
    simulated = tuple(SimulatedPass(outcomes[s].wear, s.speed_m_per_s, float(w)) for s, w in runs)
    return IntervalConditions(
        np.asarray(position_m, dtype=float),
        passes / runs[0][0].n_pantographs,
        initial_loss_mm,
        wire,
        simulated,
    )


def simulated_bin_means(
    outcomes: Sequence[RunOutcome], shares: Sequence[float]
) -> dict[str, np.ndarray]:
    def weighted(values):
        return sum(w * v for w, v in zip(shares, values, strict=True))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # bins no strip passed stay NaN
        return {
            "mean_force_n": weighted(
                [np.nanmean(o.wear.mean_contact_force_n, 1) for o in outcomes]
            ),
            "min_force_n": np.nanmin(np.stack([o.min_force_n for o in outcomes]), axis=0),
            "contact_loss_fraction": weighted(
                [np.nanmean(o.wear.contact_loss_fraction, 1) for o in outcomes]
            ),
            "current_a": weighted([np.nanmean(o.wear.mean_current_a, 1) for o in outcomes]),
        }
