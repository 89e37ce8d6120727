"""Dynamic effects: changes to the simulated traffic, behind an extension of the effect interface.

A wear-term effect (:mod:`cwa.compare.effects`) reads its signature off the passes that
are simulated anyway. A dynamic effect changes the passes themselves, so it needs
simulations of its own: a :class:`DynamicEffect` has the text attributes, ``parameters``
and ``needs`` of :class:`cwa.compare.effects.Effect`, and instead of ``loss_mm`` a
method ``runs(settings, speeds)`` naming the simulation runs of its traffic variant
(run settings and their share of the variant's passes).

Its **signature** is the change of the modelled loss when all traffic ran as the
variant: L_var − L_base, both the summed loss of the model's wear-term effects at their
published coefficients, on the variant's passes and on the base passes
(:func:`dynamic_signature_mm`). A fitted factor s ≥ 0 on it makes the prediction
L_base + s·(L_var − L_base) = (1 − s)·L_base + s·L_var: s is the share of the traffic
that runs as the variant (relative to the wear terms' published scale; with the
mechanical factor c fitted too, the share is s/c). The fit stays linear, as the
calibration needs.

Built in (:func:`dynamic_effects`): ``speed_spread`` (traffic at v ± Δ as well as v),
``second_pantograph`` (a second pantograph 200 m behind the first, REFERENCE.md §5),
``running_direction`` (traffic toward decreasing position; needs droppers placed
symmetrically in the span).

The **searched** dynamic effects, which change the line rather than the traffic
(``concentrated_mass``, ``steady_arm_mass``, ``presag``), are in
:mod:`cwa.compare.line_effects`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from cwa.compare.effects import Effect, EffectParameter, IntervalConditions, share_parameter
from cwa.compare.line_effects import ConcentratedMass, Presag, SteadyArmMass
from cwa.errors import InputError
from cwa.sim.model import RunSettings
from cwa.wear.traffic import SpeedDistribution

#: Half-range of the speeds of the ``speed_spread`` variant when the base model runs
#: at one speed [km/h] [assumed: a few per cent of line speed, as the seed's 200 ± 3].
DEFAULT_SPREAD_KMH = 10.0
#: Distance of the second pantograph behind the first [m] (REFERENCE.md §5, assumed).
SECOND_PANTOGRAPH_DISTANCE_M = 200.0


@runtime_checkable
class DynamicEffect(Protocol):
    """An effect that changes the simulated traffic.

    Attributes
    ----------
    name, physics, signature, without : str
        As :class:`cwa.compare.effects.Effect`.
    parameters : tuple of EffectParameter
    needs : tuple of str
    """

    name: str
    physics: str
    signature: str
    without: str
    parameters: tuple[EffectParameter, ...]
    needs: tuple[str, ...]

    def runs(
        self, settings: RunSettings, speeds: SpeedDistribution
    ) -> tuple[tuple[RunSettings, float], ...]:
        """Simulation runs of the variant and their shares (summing to 1)."""
        ...


def is_dynamic(effect: object) -> bool:
    """Whether an effect is dynamic (has ``runs``) rather than a wear term (``loss_mm``)."""
    return callable(getattr(effect, "runs", None)) and not callable(
        getattr(effect, "loss_mm", None)
    )


@dataclass(frozen=True)
class SpeedSpread:
    """Traffic at v − Δ and v + Δ as well as at the nominal speed v.

    Attributes
    ----------
    spread_kmh : float
        Half-range Δ [km/h], used when the base model runs at a single speed.
    """

    spread_kmh: float = DEFAULT_SPREAD_KMH
    name: str = "speed_spread"
    physics: str = (
        "trains do not all run at the timetable speed; the dynamic response (wave "
        "reflections, dropper impacts) shifts with speed"
    )
    signature: str = (
        "the force peaks of one speed are smeared over their neighbours: sharp loss "
        "peaks of the single-speed model are flattened and widened"
    )
    without: str = "all passes at one speed: force and loss peaks too sharp and too regular"
    needs: tuple[str, ...] = ("passes",)

    @property
    def parameters(self) -> tuple[EffectParameter, ...]:
        return (
            share_parameter(self.name),
            EffectParameter("spread_kmh", "km/h", False, f"half-range Δ = {self.spread_kmh:g}"),
        )

    def runs(self, settings, speeds):
        if len(speeds.speeds_kmh) > 1:
            raise InputError(
                "the base model already runs at several speeds (--speed-spread-kmh); "
                "speed_spread is part of it"
            )
        v = speeds.speeds_kmh[0]
        if not 0 < self.spread_kmh < v:
            raise InputError(f"speed_spread: Δ must lie in (0, {v:g}) km/h")
        return tuple(
            (dataclasses.replace(settings, speed_kmh=float(u)), 0.5)
            for u in (v - self.spread_kmh, v + self.spread_kmh)
        )


@dataclass(frozen=True)
class SecondPantograph:
    """Trains with a second raised pantograph behind the first."""

    distance_m: float = SECOND_PANTOGRAPH_DISTANCE_M
    name: str = "second_pantograph"
    physics: str = (
        "a trailing pantograph runs into the wave the leading one left in the wire, so "
        "its contact force differs (usually varies more)"
    )
    signature: str = (
        "extra loss where the trailing pantograph's force is high: stretches at the "
        "spacing of the wave left by the leading pantograph, not the same peaks as it"
    )
    without: str = "every pass is a lone pantograph on a wire at rest"
    needs: tuple[str, ...] = ("passes",)

    @property
    def parameters(self) -> tuple[EffectParameter, ...]:
        return (
            share_parameter(self.name),
            EffectParameter(
                "distance_m", "m", False, f"{self.distance_m:g} m behind (REFERENCE.md §5)"
            ),
        )

    def runs(self, settings, speeds):
        return tuple(
            (
                dataclasses.replace(
                    settings,
                    speed_kmh=float(v),
                    n_pantographs=2,
                    trailing_distance_m=self.distance_m,
                ),
                float(w),
            )
            for v, w in zip(speeds.speeds_kmh, speeds.weights, strict=True)
        )


@dataclass(frozen=True)
class RunningDirection:
    """A share of the traffic running toward decreasing position."""

    name: str = "running_direction"
    physics: str = (
        "the pantograph's force pattern is not symmetric in the span (the force rises "
        "behind a dropper or support in the running direction)"
    )
    signature: str = (
        "the mirror image in each span of the forward traffic's loss: peaks on the other "
        "side of droppers and supports"
    )
    without: str = "all traffic runs toward increasing position"
    needs: tuple[str, ...] = ("passes",)
    parameters: tuple[EffectParameter, ...] = (share_parameter("running_direction"),)

    def runs(self, settings, speeds):
        return tuple(
            (dataclasses.replace(settings, speed_kmh=float(v), reverse=True), float(w))
            for v, w in zip(speeds.speeds_kmh, speeds.weights, strict=True)
        )


def dynamic_effects() -> dict[str, DynamicEffect]:
    """The built-in dynamic effects by name; the last three are searched."""
    effects = (
        SpeedSpread(),
        SecondPantograph(),
        RunningDirection(),
        SteadyArmMass(),
        Presag(),
        ConcentratedMass(),
    )
    return {e.name: e for e in effects}


def dynamic_signature_mm(
    base: IntervalConditions, variant: IntervalConditions, wear_effects: Sequence[Effect]
) -> np.ndarray:
    """Change of the modelled loss [mm] when all traffic runs as the variant.

    Parameters
    ----------
    base, variant : IntervalConditions
        One survey interval with the base passes and with the variant's passes.
    wear_effects : sequence of Effect
        The model's wear-term effects, at their published coefficients.

    Returns
    -------
    ndarray, shape (bins,)
        Σ_e loss_e(variant) − loss_e(base).
    """
    if not wear_effects:
        raise InputError("a dynamic effect needs at least one wear-term effect in the model")
    total = np.zeros(base.position_m.shape)
    for effect in wear_effects:
        total = total + effect.loss_mm(variant) - effect.loss_mm(base)
    return total
