"""Searched dynamic effects: unmodelled changes to the line itself.

The traffic variants of :mod:`cwa.compare.dynamic` are linear in their one fitted share.
The effects here change the line that is simulated, by parameters that enter the
simulation and so cannot be fitted linearly: ``concentrated_mass`` (an unmodelled point
mass on the contact wire) searches its position and mass (:class:`ConcentratedMass`),
``steady_arm_mass`` (an unmodelled mass at every steady arm) its mass
(:class:`SteadyArmMass`), ``presag`` (the contact wire's pre-sag as built) its pre-sag
(:class:`Presag`). Each point tried is a simulation variant at the nominal speed
(``variant_runs``) whose signature is the change of the wear-term loss; the comparison
(:mod:`cwa.compare.search`) keeps the point whose *training* fit has the lowest BIC
(the held-out interval plays no part in the search), and simulates it at every speed of
the traffic for the final signature. The penalised criterion counts the searched
parameters (:mod:`cwa.compare.calibration`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from cwa.compare.effects import EffectParameter, share_parameter
from cwa.errors import InputError
from cwa.sim.assembly import build_mesh
from cwa.sim.model import Catenary, RunSettings
from cwa.sim.statics import find_shape


def _line_wide_parameters(
    name: str, parameter: str, unit: str, first: tuple[float, ...], bounds: tuple[float, float]
) -> tuple[EffectParameter, EffectParameter]:
    """The share and the one searched parameter of a line-wide searched effect."""
    low, high = bounds
    tried = ", ".join(f"{v:g}" for v in first)
    return (
        share_parameter(name),
        EffectParameter(parameter, unit, True, f"searched from {tried} {unit} in {low:g}–{high:g}"),
    )


def _line_wide_points(position_m, values) -> tuple[tuple[float, float], ...]:
    """Grid points (survey's first bin, value) of an effect the same along the whole line.

    The searched interface's points carry a position; a line-wide effect (a mass at every
    steady arm, a pre-sag in every span) does not use it.
    """
    x = np.asarray(position_m, dtype=float)
    if x.size == 0:
        return ()
    return tuple((float(x[0]), float(v)) for v in values)


def _scaled_kg(mass_kg: float, factor: float) -> float:
    """``mass_kg · factor`` [kg] to 12 digits, so that ×√2 twice lands on the doubled mass."""
    return float(f"{mass_kg * factor:.12g}")


#: Masses ``steady_arm_mass`` tries first at every steady arm [kg] [assumed: a
#: registration arm of light alloy and its clamp weigh a few kilograms, of which about
#: half moves with the contact wire; the presets carry none, REFERENCE.md §2 gives none].
STEADY_ARM_MASSES_KG = (0.5, 1.0, 2.0, 4.0, 8.0)
#: Range the local search may reach [kg].
STEADY_ARM_RANGE_KG = (0.25, 16.0)


@dataclass(frozen=True)
class SteadyArmMass:
    """An unmodelled mass at every steady arm, its size searched.

    The loss change is far from linear in the mass (on the tiny test line the change of
    twice a mass fits as 1.5 times that of the mass, ``tests/test_steady_arm_mass.py``),
    so a fitted factor on one variant cannot stand for the mass: the mass is searched
    as :class:`ConcentratedMass` searches its point, by the training BIC. The first
    masses are :data:`STEADY_ARM_MASSES_KG`, then a local search (:meth:`refine_grid`:
    the mass × and ÷ √2) until the best mass stays. Every variant adds the mass at each
    support's contact-wire node at every speed of the traffic; the fitted factor s on
    its signature is then the share of the traffic that feels it (≈ the mechanical
    factor when the mass is right), as for the other dynamic effects.

    A grid point is (survey position, mass) as the searched interface has it; the
    position is the survey's first bin and is not used, the arms being at every support.

    Attributes
    ----------
    masses_kg : tuple of float
        Masses tried first [kg].
    mass_range_kg : (float, float)
        Masses the local search may reach [kg].
    rounds : int
        Rounds of the local search at most.
    """

    masses_kg: tuple[float, ...] = STEADY_ARM_MASSES_KG
    mass_range_kg: tuple[float, float] = STEADY_ARM_RANGE_KG
    rounds: int = 4
    name: str = "steady_arm_mass"
    physics: str = (
        "the steady (registration) arm holding the contact wire at each support has mass: "
        "the pantograph must lift it with the wire, so the wire is locally heavier where "
        "it is already held, and the contact force changes at and after every support"
    )
    signature: str = (
        "a change repeated span after span at the supports and the metres after them "
        "(the head's response to the heavier point), little at midspan"
    )
    without: str = "the steady arm is a spring without mass (the presets carry no mass)"
    needs: tuple[str, ...] = ("passes",)
    #: Parameters chosen by the search (the mass), counted in the criterion.
    n_searched: int = 1

    @property
    def parameters(self) -> tuple[EffectParameter, ...]:
        return _line_wide_parameters(self.name, "mass_kg", "kg", self.masses_kg, self.mass_range_kg)

    def search_grid(self, residual_mm, position_m) -> tuple[tuple[float, float], ...]:
        """First (unused position, mass [kg]) points: every mass of :attr:`masses_kg`."""
        return _line_wide_points(position_m, self.masses_kg)

    def refine_grid(self, point, bin_m: float) -> tuple[tuple[float, float], ...]:
        """The mass × and ÷ √2, inside :attr:`mass_range_kg`."""
        x_m, mass_kg = point
        low, high = self.mass_range_kg
        masses = (_scaled_kg(mass_kg, 1.0 / np.sqrt(2.0)), _scaled_kg(mass_kg, np.sqrt(2.0)))
        return tuple((x_m, m) for m in masses if low <= m <= high)

    def describe(self, point) -> dict[str, float]:
        """The searched parameter of a point: the mass at every steady arm [kg]."""
        return {"mass_kg": float(point[1])}

    def variant_runs(
        self, settings: RunSettings, model_position_m: float, mass_kg: float
    ) -> tuple[tuple[RunSettings, float], ...]:
        """The run with ``mass_kg`` added at every steady arm (the position is not used)."""
        added = settings.added_steady_arm_mass_kg + float(mass_kg)
        return ((dataclasses.replace(settings, added_steady_arm_mass_kg=added), 1.0),)


#: Pre-sags ``presag`` tries first [m] [assumed: design pre-sags run from none to about
#: 1/1000 of the span, 0.06 m in a 60 m span (REFERENCE.md §2: 0.055 m on the benchmark and
#: EN 50318 lines, none on C440); an as-built wire can sit either side of its design].
PRESAGS_M = (0.0, 0.03, 0.06, 0.09, 0.12)
#: Range the local search may reach [m].
PRESAG_RANGE_M = (0.0, 0.15)
#: Steps of the local search [m]: half and a quarter of the first grid's spacing.
PRESAG_STEPS_M = (0.015, 0.0075)


@dataclass(frozen=True)
class Presag:
    """The contact wire's pre-sag as built, searched in place of the design's.

    As :class:`SteadyArmMass`, a structural change that is not linear in its parameter,
    so the pre-sag is searched by the training BIC: first :data:`PRESAGS_M`, then a
    local search (:meth:`refine_grid`: steps of :data:`PRESAG_STEPS_M` either way) until
    the best stays. Every variant runs the traffic's speeds on the wire with that
    pre-sag in every span (``RunSettings.presag_m``); the fitted factor on its signature
    is then ≈ the mechanical factor when the pre-sag is right. A grid point is (survey
    position, pre-sag); the position is the survey's first bin and is not used.

    Attributes
    ----------
    presags_m : tuple of float
        Pre-sags tried first [m].
    presag_range_m : (float, float)
        Pre-sags the local search may reach [m].
    steps_m : tuple of float
        Steps of the local search [m].
    rounds : int
        Rounds of the local search at most.
    """

    presags_m: tuple[float, ...] = PRESAGS_M
    presag_range_m: tuple[float, float] = PRESAG_RANGE_M
    steps_m: tuple[float, ...] = PRESAG_STEPS_M
    rounds: int = 4
    name: str = "presag"
    physics: str = (
        "the contact wire hangs with another pre-sag than its design (dropper lengths set "
        "off, the wire crept, its tension off its design value): its height, and the "
        "stiffness the pantograph meets, vary otherwise from support to midspan"
    )
    signature: str = (
        "a change repeated span after span, at the droppers across the whole span and not "
        "at the supports alone: the pantograph meets the wire's rise and fall between "
        "support and midspan at other places, so the pattern of force peaks shifts"
    )
    without: str = "the contact wire hangs with its design pre-sag in every span"
    needs: tuple[str, ...] = ("passes",)
    #: Parameters chosen by the search (the pre-sag), counted in the criterion.
    n_searched: int = 1

    @property
    def parameters(self) -> tuple[EffectParameter, ...]:
        return _line_wide_parameters(
            self.name, "presag_m", "m", self.presags_m, self.presag_range_m
        )

    def search_grid(self, residual_mm, position_m) -> tuple[tuple[float, float], ...]:
        """First (unused position, pre-sag [m]) points: every pre-sag of :attr:`presags_m`."""
        return _line_wide_points(position_m, self.presags_m)

    def refine_grid(self, point, bin_m: float) -> tuple[tuple[float, float], ...]:
        """The pre-sag ± each step of :attr:`steps_m`, inside :attr:`presag_range_m`."""
        x_m, presag_m = point
        low, high = self.presag_range_m
        values = (round(presag_m + sign * step, 12) for step in self.steps_m for sign in (-1, 1))
        return tuple((x_m, v) for v in values if low <= v <= high)

    def admits(self, catenary: Catenary, settings: RunSettings, point) -> bool:
        """Whether the line can hang its contact wire with the point's pre-sag.

        A pre-sag the wire's weight cannot hold (about w·L²/(8T) at most, w the weight per
        length, L the span, T the tension: 0.30 m on the EN 50318 line, 0.03 m in a 20 m
        span) would put droppers in compression; the shape-finding of the run's own mesh
        decides.
        """
        built = dataclasses.replace(catenary, max_presag_m=float(point[1]))
        mesh = build_mesh(
            built,
            settings.element_length_m,
            settings.elements_per_interval,
            settings.mw_element_ratio,
        )
        try:
            find_shape(built, mesh)
        except InputError:
            return False
        return True

    def describe(self, point) -> dict[str, float]:
        """The searched parameter of a point: the contact wire's pre-sag at midspan [m]."""
        return {"presag_m": float(point[1])}

    def variant_runs(
        self, settings: RunSettings, model_position_m: float, presag_m: float
    ) -> tuple[tuple[RunSettings, float], ...]:
        """The run on a wire with ``presag_m`` in every span (the position is not used)."""
        return ((dataclasses.replace(settings, presag_m=float(presag_m)), 1.0),)


#: First mass tried by ``concentrated_mass`` [kg] [assumed: between a heavy clamp or
#: splice (≈ 2 kg) and a section insulator (≈ 10 kg and more)].
SEARCH_START_MASS_KG = 5.0
#: Range of masses the local search may reach [kg].
SEARCH_MASS_RANGE_KG = (1.0, 40.0)
#: Window in which the training residual's energy locates a mass [m], and the step of
#: the first positions tried across it [m]. A mass reflects the wave the pantograph
#: sends ahead, so its loss signature starts metres before it and rings after it: the
#: largest single residual is not where the mass is, the residual's energy is around it.
SEARCH_WINDOW_M = 12.0
SEARCH_STEP_M = 1.5
#: Rounds of the local search at most.
SEARCH_ROUNDS = 4
#: A mass is looked for only where the residual has a local feature: the window's
#: energy must be this many times the median window's [-]. Measured on the Dutch line
#: (2000 passes a month, four campaigns): 27 with a hidden 10 kg mass, 6.4 without.
SEARCH_MIN_CONTRAST = 10.0


def is_searched(effect: object) -> bool:
    """Whether an effect searches parameters of the simulation.

    A searched effect has ``search_grid(residual_mm, position_m)`` (first points),
    ``refine_grid(point, bin_m)`` (neighbours of a point), ``variant_runs(settings,
    model_position_m, value)`` (the runs of a point) and ``describe(point)`` (its
    parameters by name), as :class:`ConcentratedMass`; optionally ``admits(catenary,
    settings, point)``, whether the line can take a point at all (:class:`Presag`: a
    pre-sag its droppers can hold), points it refuses being left out of the search.
    """
    return all(
        callable(getattr(effect, method, None))
        for method in ("search_grid", "refine_grid", "variant_runs", "describe")
    )


@dataclass(frozen=True)
class ConcentratedMass:
    """An unmodelled point mass on the contact wire, position and mass searched.

    The search (run by :func:`cwa.compare.run.compare_survey`): the window of
    :data:`SEARCH_WINDOW_M` where the training residual of the model without the mass
    has the most energy, positions across it every :data:`SEARCH_STEP_M` with
    :data:`SEARCH_START_MASS_KG` (:meth:`search_grid`); then a local search from the
    best point (:meth:`refine_grid`: half a bin and a bin either side, the mass × and ÷
    √2 and 2) until the best point stays, at most :data:`SEARCH_ROUNDS` rounds. On a
    survey of at least four windows the window must stand out, its energy
    :data:`SEARCH_MIN_CONTRAST` times the median window's; otherwise the effect is not
    tried.

    Attributes
    ----------
    start_mass_kg : float
        Mass of the first positions tried [kg].
    window_m, step_m : float
        Window located by the residual's energy and the step across it [m].
    min_contrast : float
        Energy of the window against the median window needed to search [-].
    mass_range_kg : (float, float)
        Masses the local search may reach [kg].
    rounds : int
        Rounds of the local search at most.
    """

    start_mass_kg: float = SEARCH_START_MASS_KG
    window_m: float = SEARCH_WINDOW_M
    step_m: float = SEARCH_STEP_M
    mass_range_kg: tuple[float, float] = SEARCH_MASS_RANGE_KG
    rounds: int = SEARCH_ROUNDS
    min_contrast: float = SEARCH_MIN_CONTRAST
    name: str = "concentrated_mass"
    physics: str = (
        "a section insulator, splice or heavy clamp adds inertia and weight at one point "
        "of the contact wire: the wire sags there, the wave the pantograph sends ahead "
        "is reflected back to it, and the pantograph must accelerate the mass, so the "
        "contact force changes sharply and the head rings after it"
    )
    signature: str = (
        "a local feature about ten metres wide at one place on the line, not repeated "
        "span after span: loss changes from a few metres before the mass (the reflected "
        "wave) to a few metres after it (the ringing)"
    )
    without: str = "the contact wire has the same mass everywhere but at the droppers' clamps"
    needs: tuple[str, ...] = ("passes",)
    #: Parameters chosen by the search (position and mass), counted in the criterion.
    n_searched: int = 2

    @property
    def parameters(self) -> tuple[EffectParameter, ...]:
        low, high = self.mass_range_kg
        return (
            share_parameter(self.name),
            EffectParameter(
                "position_m",
                "m",
                True,
                f"searched in the {self.window_m:g} m where the training residual is largest",
            ),
            EffectParameter(
                "mass_kg",
                "kg",
                True,
                f"searched from {self.start_mass_kg:g} kg in {low:g}–{high:g}",
            ),
        )

    def search_grid(self, residual_mm, position_m) -> tuple[tuple[float, float], ...]:
        """First (survey position [m], mass [kg]) points to try.

        Parameters
        ----------
        residual_mm : array_like, shape (bins,)
            Training residual (measured − predicted loss) of the model without the
            effect [mm], NaN for gaps.
        position_m : array_like, shape (bins,)
            Bin centres in survey coordinates [m].
        """
        r = np.nan_to_num(np.asarray(residual_mm, dtype=float))
        x = np.asarray(position_m, dtype=float)
        if x.size < 2 or not np.any(r):
            return ()
        dx = float(np.median(np.diff(x)))
        width = max(1, int(round(self.window_m / dx)))
        energy = np.convolve(r**2, np.ones(width), mode="same")
        # on a survey of a few windows every window is local: no contrast to ask for
        long_enough = x[-1] - x[0] >= 4.0 * self.window_m
        if long_enough and energy.max() < self.min_contrast * np.median(energy):
            return ()  # no local feature stands out: nothing for a point mass to explain
        centre = float(x[int(np.argmax(energy))])
        half = 0.5 * self.window_m
        positions = np.arange(centre - half, centre + half + 1e-9, self.step_m)
        positions = positions[(positions >= x[0]) & (positions <= x[-1])]
        return tuple((float(p), float(self.start_mass_kg)) for p in positions)

    def refine_grid(self, point, bin_m: float) -> tuple[tuple[float, float], ...]:
        """Neighbours of ``point``: half a bin and a bin either side; the mass × and ÷ √2 and 2.

        The signature is tied to where the mass is, so a position a bin off misplaces
        the whole pattern. Steps of 2 reach a far mass in few rounds but can land up to
        √2 off; the √2 steps resolve the mass on a clean survey (7 kg kept as 7.07 kg,
        not 5 kg). On a noisy one the training BIC is flat in mass and may still keep
        a mass √2 off (15 kg kept as 10 kg on the concentrated_mass trial).
        """
        x_m, mass_kg = point
        low, high = self.mass_range_kg
        moves = tuple((x_m + f * bin_m, mass_kg) for f in (-1.0, -0.5, 0.5, 1.0))
        factors = (0.5, 1.0 / np.sqrt(2.0), np.sqrt(2.0), 2.0)
        masses = tuple((x_m, _scaled_kg(mass_kg, f)) for f in factors)
        masses = tuple(point for point in masses if low <= point[1] <= high)
        return moves + masses

    def describe(self, point) -> dict[str, float]:
        """The searched parameters of a point, by name (survey position [m], mass [kg])."""
        return {"position_m": float(point[0]), "mass_kg": float(point[1])}

    def variant_runs(
        self, settings: RunSettings, model_position_m: float, mass_kg: float
    ) -> tuple[tuple[RunSettings, float], ...]:
        """The run with the mass added at ``model_position_m`` (line coordinates) [m]."""
        return (
            (
                dataclasses.replace(
                    settings,
                    added_cw_masses=settings.added_cw_masses
                    + ((float(model_position_m), float(mass_kg)),),
                ),
                1.0,
            ),
        )
