"""The effect catalogue: physical effects as named, documented components of one interface.

An effect turns what the simulation of one survey interval shows (per bin: force,
current and contact loss of every strip, at every simulated speed, and the wire's state
at the start) into its **loss signature**: the thickness loss [mm] it alone produces
over the interval, with its published coefficients. The calibration then scales each
signature by a fitted non-negative coefficient (:mod:`cwa.compare.calibration`), so
"add the missing effect" is appending one item to the list.

Besides the signature an effect states in words what physics it stands for, what it
leaves in the wear, what the model does without it, which parameters it adds (and
whether they are fitted) and which inputs it needs. The built-in effects are the
additive wear terms of seed eq. 2 (:mod:`cwa.wear.terms`); a user writes a new effect
in a Python file of their own (:func:`cwa.compare.catalogue.load_effect_file`), either as a
:class:`WearTermEffect` around any wear term, as any object with the attributes and
the method of :class:`Effect`, or as a dynamic effect that changes the simulated
traffic instead (``runs(settings, speeds)`` in place of ``loss_mm``,
:class:`cwa.compare.dynamic.DynamicEffect`).

From worn area to thickness loss: a term's worn area over the interval, ΔA = passes ×
area per pass, is turned into thickness through the circular segment of the round wire
starting from the interval's initial loss h0, Δh = h(A0 + |ΔA|) − h0 with the sign of
ΔA (a negative term such as current lubrication removes loss). This is the exact loss
of the term acting alone; the sum over terms is exact to first order in ΔA, which is
what a linear calibration needs.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from cwa.errors import InputError
from cwa.wear.per_pass import MM2_PER_NWR_PASS, PassWear
from cwa.wear.terms import (
    ArcingWear,
    ContactConditions,
    CurrentLubrication,
    JouleWear,
    MechanicalWear,
    WearTerm,
)
from cwa.wire import WireType, segment_area_mm2, thickness_loss_from_area_mm

#: Inputs an effect may need beyond the simulated force.
KNOWN_NEEDS = ("passes", "current")
#: The command-line options that give them.
_OPTION_FOR_NEED = {"passes": "--passes-per-day or --passes-per-year", "current": "--current-a"}


@dataclass(frozen=True)
class EffectParameter:
    """One parameter an effect adds.

    Attributes
    ----------
    name : str
    unit : str
        Unit in brackets style, e.g. ``"-"`` or ``"mm³/km"``.
    fitted : bool
        Whether the calibration fits it (True) or it stays at its published value.
    description : str
    """

    name: str
    unit: str
    fitted: bool
    description: str


def share_parameter(name: str) -> EffectParameter:
    """The fitted factor on a dynamic effect's signature, the share of the traffic that
    runs as its variant (:mod:`cwa.compare.dynamic`)."""
    return EffectParameter(
        f"s_{name}",
        "-",
        True,
        "share of the traffic running as the variant (times the wear terms' scale)",
    )


@dataclass(frozen=True)
class SimulatedPass:
    """One simulated pass of an interval and the share of the traffic it stands for.

    Attributes
    ----------
    wear : PassWear
        Per-bin means of force, current and contact loss of every strip
        (:func:`cwa.wear.per_pass.wear_per_pass`), on the interval's bins.
    speed_m_s : float
        Sliding speed of this pass [m/s].
    share : float
        Share of the interval's passes it stands for (decimal).
    """

    wear: PassWear
    speed_m_s: float
    share: float


@dataclass(frozen=True)
class IntervalConditions:
    """What the simulation of one survey interval k → k+1 gives every effect.

    Attributes
    ----------
    position_m : ndarray, shape (nb,)
        Bin centres in survey coordinates [m]; the passes' bins are the same bins in
        model coordinates.
    passes : float
        Pantograph passes over the interval (REFERENCE.md §5).
    initial_loss_mm : ndarray, shape (nb,)
        Thickness loss at the start of the interval (measured at year k) [mm].
    wire : WireType
        The contact wire (its nominal diameter turns area into thickness).
    simulated : tuple of SimulatedPass
        The simulated passes, shares summing to 1 (e.g. the three speeds of a spread).
    """

    position_m: np.ndarray
    passes: float
    initial_loss_mm: np.ndarray
    wire: WireType
    simulated: tuple[SimulatedPass, ...]

    def __post_init__(self) -> None:
        position = np.asarray(self.position_m, dtype=float)
        initial = np.asarray(self.initial_loss_mm, dtype=float)
        if position.ndim != 1 or initial.shape != position.shape:
            raise InputError(
                f"position_m {position.shape} and initial_loss_mm {initial.shape} must be "
                "1-D arrays of one length"
            )
        if not (np.isfinite(self.passes) and self.passes >= 0):
            raise InputError(f"passes must be a finite number >= 0, got {self.passes}")
        if not self.simulated:
            raise InputError("an interval needs at least one simulated pass")
        for sim in self.simulated:
            if sim.wear.position_m.shape != position.shape:
                raise InputError(
                    f"a simulated pass has {sim.wear.position_m.size} bins, the interval "
                    f"{position.size}; simulate on the survey's bins"
                )
        shares = sum(sim.share for sim in self.simulated)
        if abs(shares - 1.0) > 1e-9 or any(sim.share < 0 for sim in self.simulated):
            raise InputError(
                f"the shares of the simulated passes must be >= 0 and sum to 1, got {shares}"
            )
        object.__setattr__(self, "position_m", position)
        object.__setattr__(self, "initial_loss_mm", initial)
        object.__setattr__(self, "simulated", tuple(self.simulated))


@runtime_checkable
class Effect(Protocol):
    """The interface every effect follows.

    Attributes
    ----------
    name : str
        Identifier used on the command line (``--effects mechanical,+arcing``).
    physics : str
        What physical mechanism it stands for.
    signature : str
        What it leaves in the wear along the line.
    without : str
        What the model does without it.
    parameters : tuple of EffectParameter
        The parameters it adds.
    needs : tuple of str
        Inputs from :data:`KNOWN_NEEDS` it cannot do without.
    """

    name: str
    physics: str
    signature: str
    without: str
    parameters: tuple[EffectParameter, ...]
    needs: tuple[str, ...]

    def loss_mm(self, interval: IntervalConditions) -> np.ndarray:
        """Thickness loss per bin over the interval from this effect alone [mm]."""
        ...


def term_area_per_pass_mm2(term: WearTerm, interval: IntervalConditions) -> np.ndarray:
    """Worn area per pass [mm²] of one wear term, traffic-weighted over the passes.

    Bins a strip did not pass contribute nothing for that strip; a bin no strip passed
    in a simulated pass is NaN.
    """
    total = np.zeros(interval.position_m.shape)
    for sim in interval.simulated:
        wear = sim.wear
        sampled = wear.sample_count > 0
        contact = ContactConditions(
            contact_force_n=wear.mean_contact_force_n[sampled],
            current_a=wear.mean_current_a[sampled],
            speed_m_s=sim.speed_m_s,
            contact_loss_fraction=wear.contact_loss_fraction[sampled],
            arc_current_a=None if wear.arc_current_a is None else wear.arc_current_a[sampled],
        )
        nwr = np.zeros(sampled.shape)
        nwr[sampled] = term(contact)
        area = MM2_PER_NWR_PASS * nwr.sum(axis=1)
        area[~sampled.any(axis=1)] = np.nan
        total = total + sim.share * area
    return total


def area_to_thickness_loss_mm(worn_area_mm2, initial_loss_mm, diameter_mm: float) -> np.ndarray:
    """Thickness loss [mm] added by a worn area [mm²] to a wire already worn by h0 [mm].

    Δh = sign(ΔA)·(h(A0 + |ΔA|) − h0), the circular segment of the round wire.
    """
    added = np.asarray(worn_area_mm2, dtype=float)
    h0 = np.clip(np.asarray(initial_loss_mm, dtype=float), 0.0, diameter_mm)
    a0 = np.asarray(segment_area_mm2(h0, diameter_mm), dtype=float)
    full = np.pi * diameter_mm**2 / 4.0
    h1 = np.asarray(
        thickness_loss_from_area_mm(np.minimum(a0 + np.abs(added), full), diameter_mm),
        dtype=float,
    )
    return np.sign(added) * (h1 - h0)


@dataclass(frozen=True)
class WearTermEffect:
    """An effect that is one additive wear term (:class:`cwa.wear.terms.WearTerm`).

    Attributes
    ----------
    term : WearTerm
        ``term(ContactConditions) -> NWR [mm³/km]``; its ``name`` names the effect.
    physics, signature, without : str
        See :class:`Effect`.
    parameters : tuple of EffectParameter
    needs : tuple of str
    """

    term: WearTerm
    physics: str
    signature: str
    without: str
    parameters: tuple[EffectParameter, ...] = ()
    needs: tuple[str, ...] = ("passes",)

    @property
    def name(self) -> str:
        return self.term.name

    def loss_mm(self, interval: IntervalConditions) -> np.ndarray:
        """Thickness loss per bin over the interval from this term alone [mm]."""
        area = interval.passes * term_area_per_pass_mm2(self.term, interval)
        return area_to_thickness_loss_mm(
            area, interval.initial_loss_mm, interval.wire.nominal_diameter_mm
        )


def _scale(name: str, published: str) -> EffectParameter:
    return EffectParameter(
        f"c_{name}",
        "-",
        True,
        f"non-negative factor on the term with its published coefficient ({published})",
    )


def builtin_effects() -> dict[str, Effect]:
    """The built-in effects: the four additive terms of seed eq. 2, Table 2 values."""
    mechanical = MechanicalWear()
    return {
        "mechanical": WearTermEffect(
            term=mechanical,
            physics=(
                "abrasion by the sliding strip, growing faster than the contact force "
                "(k1·(F/F0)^β·F/H, seed eq. 2 at zero current)"
            ),
            signature=(
                "follows the contact force: more loss where the force is high (dropper "
                "clamps, supports, just behind irregularities), little where it is low"
            ),
            without="the model has no mechanical wear at all; it is the baseline term",
            parameters=(
                _scale("mechanical", "k1 = 22.4"),
                EffectParameter("beta", "-", False, "force exponent β = 1.8 (Table 2)"),
            ),
        ),
        "current_lubrication": WearTermEffect(
            term=CurrentLubrication(mechanical=mechanical),
            physics=(
                "current through the contact lubricates it and lowers the mechanical wear "
                "by the factor (1 + I/I0)^(−α) (seed eq. 2)"
            ),
            signature=(
                "a negative copy of the mechanical signature, deepest where force and "
                "current are both high; it lowers the mechanical loss by the same share "
                "everywhere the current is the same"
            ),
            without=(
                "mechanical wear as at zero current: with current flowing the model "
                "over-predicts the loss, most where the force is high"
            ),
            parameters=(
                _scale("current_lubrication", "α = 4.5, I0 = 500 A"),
                EffectParameter("alpha", "-", False, "lubrication exponent α = 4.5 (Table 2)"),
            ),
            needs=("passes", "current"),
        ),
        "joule": WearTermEffect(
            term=JouleWear(),
            physics=(
                "heating of the contact by the current through the contact resistance, "
                "k2·R_c(F)·I²/(H·V)·(1 − u); R_c rises steeply at low force (seed eq. 2–3)"
            ),
            signature=(
                "loss where the contact force is low (midspan, lifted stretches) and the "
                "current high; unlike friction it does not peak at high force"
            ),
            without="low-force stretches under current get too little predicted loss",
            parameters=(_scale("joule", "k2 = 10.3, R_c(F) of eq. 3"),),
            needs=("passes", "current"),
        ),
        "arcing": WearTermEffect(
            term=ArcingWear(),
            physics=(
                "arcs that melt copper while the strip is off the wire and the current "
                "keeps flowing, k3·u·V_a·I/(V·H_m·ρ) (seed eq. 2), u·I the time-mean "
                "current through the arc"
            ),
            signature=(
                "loss only where contact is lost (u > 0) and the arc carries current: "
                "where the whole pantograph leaves the wire (a strip flying alone hands "
                "its current to the other within a fraction of a millisecond), isolated "
                "spots after force peaks and at irregularities; the seed blames the "
                "severe loss its force does not explain on it"
            ),
            without="spots with contact loss show loss the model cannot explain",
            parameters=(_scale("arcing", "k3 = 0.4, ≈ 1e-7 of the others in Table 2 units"),),
            needs=("passes", "current"),
        ),
    }


def check_needs(effects: Iterable[Effect], available: Iterable[str]) -> None:
    """Raise unless every input the effects need is available.

    Parameters
    ----------
    effects : iterable of Effect
    available : iterable of str
        Inputs the user gave, from :data:`KNOWN_NEEDS` (e.g. ``{"passes"}`` without a
        current).

    Raises
    ------
    InputError
        Naming the first effect and the inputs it lacks.
    """
    have = set(available)
    for effect in effects:
        missing = [n for n in effect.needs if n not in have]
        if missing:
            options = " and ".join(_OPTION_FOR_NEED[n] for n in missing)
            raise InputError(
                f"effect {effect.name!r} needs {' and '.join(missing)}; give {options}"
            )


def signature_matrix(
    effects: Sequence[Effect], intervals: Sequence[IntervalConditions]
) -> np.ndarray:
    """Loss signatures of every effect over every interval [mm].

    Parameters
    ----------
    effects : sequence of Effect
    intervals : sequence of IntervalConditions
        The survey intervals k → k+1 in order, all on the same bins.

    Returns
    -------
    ndarray, shape (intervals, bins, effects)

    Raises
    ------
    InputError
        No effect or interval, intervals on different bins, or an effect returning the
        wrong shape.
    """
    if not effects or not intervals:
        raise InputError("need at least one effect and one interval")
    n_bins = intervals[0].position_m.size
    out = np.empty((len(intervals), n_bins, len(effects)))
    for i, interval in enumerate(intervals):
        if interval.position_m.size != n_bins:
            raise InputError(
                f"interval {i} has {interval.position_m.size} bins, interval 0 has {n_bins}"
            )
        for j, effect in enumerate(effects):
            loss = np.asarray(effect.loss_mm(interval), dtype=float)
            if loss.shape != (n_bins,):
                raise InputError(
                    f"effect {effect.name!r} returned a loss of shape {loss.shape}, "
                    f"expected ({n_bins},)"
                )
            out[i, :, j] = loss
    return out
