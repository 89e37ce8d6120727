"""The truth model of a synthetic survey: what wears the wire, and how it departs from a fit.

A truth model is the wear-evolution loop (:func:`cwa.wear.evolution.evolve_wear`) run
with a chosen set of wear terms (names from the effect catalogue,
:func:`cwa.compare.effects.builtin_effects`) and optional dynamic truths on the line.
:mod:`cwa.synth` runs it and measures the wire it leaves; this module holds the
settings and what they do to the line, the pantograph and the traffic.

The truth is deliberately not an identity with a model a user would fit:

* **speeds** are drawn uniformly inside the spread v ± Δ (not v−Δ, v, v+Δ); with no
  spread all passes run at v;
* **uplift** (the pantograph's static force) and **current** are scaled by a factor
  1 ± (1…4) %, sign and size drawn;
* the **measurement noise** is its own seeded realisation.

Choices:

* **Arcing.** With the Table 2 value k3 = 0.4 the arc term is ≈ 1e-7 of the others
  (REFERENCE.md §3), so a hidden arc effect would be invisible. The truth multiplies k3
  by ``arc_k3_factor`` (default :data:`ARC_K3_FACTOR` = 1e6, recorded): at a bin
  contact-loss fraction u = 0.1, 1000 A and 200 km/h the arc term is then
  ≈ 4 mm³/km, the order of the mechanical term under current. Only the truth is
  scaled; the catalogue keeps Table 2.
* **Second pantograph** (``second_pantograph``): every train raises two pantographs,
  the second :data:`cwa.sim.model.RunSettings.trailing_distance_m` behind (200 m,
  REFERENCE.md §5). The traffic is counted in pantograph passes (REFERENCE.md §5), so
  the evolution runs half as many two-pantograph trains.
* **Running direction** (``reverse_share`` S): a share S of the passes runs toward
  decreasing position (``RunSettings.reverse``, span-symmetric droppers only), at
  speeds drawn independently of the forward ones; their weights are S/n each. With no
  spread the reversed passes run at v + :data:`REVERSE_SPEED_KEY_KMH`, a difference of
  10⁻⁶ km/h whose only role is to let the simulator tell the two directions apart.
* **Line changes** (``point_masses``, ``steady_arm_mass_kg``, ``presag_m``): a
  concentrated mass on the contact wire, a mass added at every steady arm, and a
  contact wire whose pre-sag as built is not the design's (:func:`truth_catenary`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from cwa.compare.catalogue import select_effects
from cwa.compare.effects import WearTermEffect, builtin_effects
from cwa.errors import InputError
from cwa.sim.assembly import build_mesh
from cwa.sim.model import Catenary, ContactOffset, RunSettings, changed_line, point_masses
from cwa.sim.results import SimulationResult
from cwa.sim.run import simulate
from cwa.sim.statics import find_shape
from cwa.survey import CALENDAR_YEARS
from cwa.wear.irregularity import installation_irregularity
from cwa.wear.terms import ArcingWear, WearTerm
from cwa.wear.traffic import SpeedDistribution

#: Factor on k3 of the arc term in the truth (see the module docstring) [-].
ARC_K3_FACTOR = 1.0e6
#: Range of the relative perturbation of uplift and current, drawn with a random sign [-].
PERTURBATION_RANGE = (0.01, 0.04)
#: Speeds the truth draws inside a spread by default [-].
N_TRUTH_SPEEDS = 3
#: Speed difference that marks a reversed pass when there is no spread [km/h].
REVERSE_SPEED_KEY_KMH = 1.0e-6


@dataclass(frozen=True)
class TruthSettings:
    """The truth model of a synthetic survey.

    Attributes
    ----------
    effects : tuple of str
        Wear terms of the truth, names from the effect catalogue (e.g.
        ``("mechanical", "arcing")``).
    speed_kmh : float
        Nominal speed v [km/h].
    years : int
        Campaigns, one after every year of traffic, >= 1.
    passes_per_month : float
        Pantograph passes a month (:func:`cwa.wear.traffic.passes_per_month`), > 0.
    speed_spread_kmh : float
        Half-range Δ of the speeds [km/h]; the truth draws its speeds inside v ± Δ.
    current_a : float or None
        Nominal collected current [A]; None when no effect needs one (then 0 A).
    second_pantograph : bool
        Trains raise a second pantograph (see the module docstring).
    reverse_share : float
        Share of the passes running toward decreasing position, in [0, 1].
    arc_k3_factor : float
        Factor on k3 of the arc term in the truth [-].
    point_masses : tuple of (float, float)
        Concentrated masses on the contact wire in the truth, as (survey position [m],
        mass [kg]) pairs (``concentrated_mass``; survey 0 m is the start of the
        analysed section).
    steady_arm_mass_kg : float
        Mass added to every steady arm's in the truth [kg] (``steady_arm_mass``), >= 0.
    presag_m : float or None
        Pre-sag of the contact wire at midspan as built in the truth [m], >= 0, in place
        of the catenary's design value (``presag``); None: as designed.
    height_irregularity_rms_mm : float
        RMS of the line's installation height irregularity [mm], >= 0 (0: none), the
        documented profile of :func:`cwa.wear.irregularity.installation_irregularity`
        with its default seed (:func:`truth_height_irregularity`). Part of the line,
        not a hidden effect: a comparison is given the same profile, as a user would
        take it from the measuring coach's height record (``cwa compare
        --height-irregularity RMS``).
    first_year : int
        Year label of the first campaign.
    speed_count : int
        Speeds the truth draws inside its spread, >= 1 (default
        :data:`N_TRUTH_SPEEDS`; the evolution runs one simulation per speed and year).
        Contact loss is so sensitive to speed that a few speeds leave a pattern of arcs
        of their own (:mod:`cwa.trial_scenarios`).
    """

    effects: tuple[str, ...]
    speed_kmh: float
    years: int
    passes_per_month: float
    speed_spread_kmh: float = 0.0
    current_a: float | None = None
    second_pantograph: bool = False
    reverse_share: float = 0.0
    arc_k3_factor: float = ARC_K3_FACTOR
    point_masses: tuple[tuple[float, float], ...] = ()
    steady_arm_mass_kg: float = 0.0
    presag_m: float | None = None
    height_irregularity_rms_mm: float = 0.0
    first_year: int = 2021
    speed_count: int = N_TRUTH_SPEEDS

    def __post_init__(self) -> None:
        if not self.effects:
            raise InputError("the truth needs at least one effect")
        if not (math.isfinite(self.speed_kmh) and self.speed_kmh > 0):
            raise InputError(f"the speed must be a positive number of km/h, got {self.speed_kmh}")
        if not (math.isfinite(self.speed_spread_kmh) and 0 <= self.speed_spread_kmh):
            raise InputError(f"the speed spread must be >= 0 km/h, got {self.speed_spread_kmh}")
        if self.speed_spread_kmh >= self.speed_kmh:
            raise InputError(
                f"the speed spread ({self.speed_spread_kmh:g} km/h) must be below the speed "
                f"({self.speed_kmh:g} km/h)"
            )
        if not isinstance(self.speed_count, int) or self.speed_count < 1:
            raise InputError(
                f"the truth's speed count must be an integer >= 1, got {self.speed_count!r}"
            )
        if not isinstance(self.years, int) or self.years < 1:
            raise InputError(f"years must be an integer >= 1, got {self.years!r}")
        first, last = CALENDAR_YEARS
        if not (first <= self.first_year and self.first_year + self.years - 1 <= last):
            # a survey carries calendar years (cwa.survey refuses others)
            raise InputError(
                f"the campaigns {self.first_year}–{self.first_year + self.years - 1} must lie "
                f"in the calendar years {first}–{last} a survey may carry"
            )
        if not (math.isfinite(self.passes_per_month) and self.passes_per_month > 0):
            raise InputError(f"the traffic must be > 0 passes, got {self.passes_per_month:g}")
        if self.current_a is not None and not (
            math.isfinite(self.current_a) and self.current_a >= 0
        ):
            raise InputError(f"the current must be >= 0 A, got {self.current_a:g}")
        if not (math.isfinite(self.reverse_share) and 0 <= self.reverse_share <= 1):
            raise InputError(f"the reverse share must lie in [0, 1], got {self.reverse_share}")
        if not (math.isfinite(self.arc_k3_factor) and self.arc_k3_factor > 0):
            raise InputError(f"arc_k3_factor must be > 0, got {self.arc_k3_factor}")
        if not (math.isfinite(self.steady_arm_mass_kg) and self.steady_arm_mass_kg >= 0):
            raise InputError(f"the steady-arm mass must be >= 0 kg, got {self.steady_arm_mass_kg}")
        if self.presag_m is not None and not (math.isfinite(self.presag_m) and self.presag_m >= 0):
            raise InputError(f"the pre-sag must be >= 0 m, got {self.presag_m}")
        rms = self.height_irregularity_rms_mm
        if not (math.isfinite(rms) and rms >= 0):
            raise InputError(f"the height irregularity's RMS must be >= 0 mm, got {rms}")
        # positions are checked against the line in :func:`truth_catenary`
        object.__setattr__(self, "point_masses", point_masses(self.point_masses, math.inf))


@dataclass(frozen=True)
class DirectionalSimulator:
    """:func:`cwa.sim.simulate` with the passes at some speeds run in reverse.

    The evolution runs one simulation per speed; this tells it the direction of each.

    Attributes
    ----------
    reverse_speeds_kmh : tuple of float
        Speeds [km/h] whose passes run toward decreasing position.
    simulator : callable
        The simulation to call (picklable when the evolution runs in processes).
    """

    reverse_speeds_kmh: tuple[float, ...]
    simulator: Callable[..., SimulationResult] = simulate

    def __call__(self, catenary, pantograph, settings: RunSettings, **kwargs) -> SimulationResult:
        reverse = settings.speed_kmh in self.reverse_speeds_kmh
        return self.simulator(
            catenary, pantograph, dataclasses.replace(settings, reverse=reverse), **kwargs
        )


def truth_terms(
    effects: Sequence[str], arc_k3_factor: float = ARC_K3_FACTOR
) -> tuple[WearTerm, ...]:
    """Wear terms of the named catalogue effects, the arc term's k3 scaled.

    Raises
    ------
    InputError
        An unknown or repeated name, or an effect that is not a wear term.
    """
    chosen = select_effects(effects, builtin_effects())
    terms = []
    for effect in chosen:
        if not isinstance(effect, WearTermEffect):
            raise InputError(
                f"effect {effect.name!r} is not a wear term; the dynamic truths are the "
                "second pantograph and the reverse share"
            )
        term = effect.term
        if isinstance(term, ArcingWear):
            term = dataclasses.replace(term, k3=term.k3 * arc_k3_factor)
        terms.append(term)
    return tuple(terms)


def perturbation(rng: np.random.Generator) -> float:
    """A factor 1 ± (1…4) % [-], sign and size drawn (:data:`PERTURBATION_RANGE`)."""
    lo, hi = PERTURBATION_RANGE
    return float(1.0 + rng.choice((-1.0, 1.0)) * rng.uniform(lo, hi))


def _draw_speeds(rng: np.random.Generator, truth: TruthSettings) -> np.ndarray:
    v, d = truth.speed_kmh, truth.speed_spread_kmh
    if d == 0:
        return np.array([v])
    return np.sort(rng.uniform(v - d, v + d, truth.speed_count))


def speed_mix(
    rng: np.random.Generator, truth: TruthSettings
) -> tuple[SpeedDistribution, tuple[float, ...]]:
    """Speeds and weights of the truth and the speeds that run in reverse."""
    forward = _draw_speeds(rng, truth)
    share = truth.reverse_share
    speeds, weights, reverse = [], [], []
    if share < 1:
        speeds += forward.tolist()
        weights += [(1 - share) / forward.size] * forward.size
    if share > 0:
        backward = _draw_speeds(rng, truth)
        if truth.speed_spread_kmh == 0:
            backward = backward + REVERSE_SPEED_KEY_KMH
        speeds += backward.tolist()
        weights += [share / backward.size] * backward.size
        reverse = backward.tolist()
    total = sum(weights)
    return SpeedDistribution(tuple(speeds), tuple(w / total for w in weights)), tuple(reverse)


def truth_catenary(catenary: Catenary, truth: TruthSettings, run_settings: RunSettings) -> Catenary:
    """The line as the truth builds it: its point masses, steady-arm mass and pre-sag.

    ``truth.point_masses`` are at survey positions; survey 0 m is the start of the
    analysed section (REFERENCE.md §5).

    Raises
    ------
    InputError
        A point mass outside the survey, or a pre-sag the line cannot hang with.
    """
    start_m, stop_m = catenary.analysed_section_m
    for x_m, _ in truth.point_masses:
        if not 0.0 <= x_m <= stop_m - start_m:
            raise InputError(
                f"a truth point mass at {x_m:g} m lies outside the survey's 0–"
                f"{stop_m - start_m:g} m"
            )
    catenary = changed_line(
        catenary,
        tuple((start_m + x_m, m) for x_m, m in truth.point_masses),
        truth.steady_arm_mass_kg,
        truth.presag_m,
    )
    if truth.presag_m is not None:
        # checked before any simulation, in the words of the truth's setting
        mesh = build_mesh(
            catenary,
            run_settings.element_length_m,
            run_settings.elements_per_interval,
            run_settings.mw_element_ratio,
        )
        try:
            find_shape(catenary, mesh)
        except InputError as exc:
            raise InputError(
                f"the truth's pre-sag of {truth.presag_m:g} m cannot hang on this line ({exc})"
            ) from None
    return catenary


def truth_height_irregularity(catenary: Catenary, truth: TruthSettings) -> ContactOffset | None:
    """The truth's installation height irregularity along the line [mm], or None."""
    if truth.height_irregularity_rms_mm == 0:
        return None
    return installation_irregularity(
        catenary.length_m, catenary.span_m, truth.height_irregularity_rms_mm
    )


def term_parameters(term: WearTerm) -> dict:
    """The numeric and text fields of a wear term (nested terms by their fields)."""
    out = {}
    for f in dataclasses.fields(term):
        value = getattr(term, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = term_parameters(value)
        elif isinstance(value, (int, float, str, bool)):
            out[f.name] = value
    return out
