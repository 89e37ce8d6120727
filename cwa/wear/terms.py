"""Wear terms of the contact wire: normal wear rate (NWR) per physical effect.

Every term is a small frozen dataclass holding its coefficients and called with one
:class:`ContactConditions`; it returns the normal wear rate of the wire [mm³/km] (worn
volume per sliding distance, seed eq. 1). Terms are additive, so a model is a tuple of
terms and "add the missing effect" is appending one item; :func:`total_nwr` sums them.

Unit convention of the heuristic model (seed eq. 2, Table 2). The seed does not state
the units of its terms; the k coefficients absorb them. Plain numbers are inserted with
F [N], I [A], V [m/s], H [N/mm²], R_c [Ω], V_a [V], H_m [kJ/kg] and ρ [kg/m³]; this is
the convention that reproduces the seed's Fig. 8 (REFERENCE.md §3): at F = 70 N and
200 km/h the mechanical term is ≈ 32 mm³/km at 0 A, ≈ 1.4 at 500 A, ≈ 0.23 at 1000 A and
the Joule term ≈ 0.9 at 500 A, ≈ 3.6 at 1000 A. In the same convention the arc term is
≈ 10⁻⁷ of the others (the seed only calls it "very low"). Every coefficient is a field a
calibration may refit.

The mechanical term with current lubrication is split in two additive terms:
:class:`MechanicalWear` is the dry (zero-current) abrasion and
:class:`CurrentLubrication` the (negative) reduction that the current brings; their sum
is exactly the first term of eq. 2. A model without the lubrication effect is the same
tuple without that item.

References
----------
Bucca, Collina et al., Tribology International 2015 (``seeds/wear-model-bucca.txt``),
eq. 1–3 and Table 2; Bruni, Bucca, Collina, Facchinetti, PACIFIC 2011 slides
(``seeds/simulation-slides-polimi.txt``) for the variant with V/V0 and R = k_R/√F.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from cwa.errors import InputError

KMH_PER_M_S = 3.6

# Test-rig conditions the Table 2 coefficients were fitted on (seed §2, Table 1).
FITTED_SPEED_KMH = (160.0, 200.0)
FITTED_STATIC_FORCE_N = (60.0, 90.0)
FITTED_CURRENT_PER_STRIP_A = (0.0, 1000.0)


class ExtrapolationWarning(UserWarning):
    """A wear term is evaluated outside the conditions its coefficients were fitted on."""


def _as_float_array(name: str, values) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} contains NaN or infinite values; every value must be finite")
    return arr


@dataclass(frozen=True)
class ContactConditions:
    """Mean conditions of one strip sliding on one contact wire.

    All fields broadcast against each other (scalars or arrays of one shape).

    Attributes
    ----------
    contact_force_n : ndarray
        Mean contact force F [N], ≥ 0 (contact losses count as zero force).
    current_a : ndarray
        Mean current through the contact I [A], ≥ 0.
    speed_m_s : ndarray
        Sliding speed V [m/s], > 0.
    contact_loss_fraction : ndarray
        Share u of the time without mechanical contact, as a decimal in [0, 1].
    arc_current_a : ndarray, optional
        Mean over the time of the current carried by an arc, 0 while in contact [A]:
        (1/n)·Σ [F_i ≤ 0]·I_i over the samples. It is u·I for a steady current, as on
        the seed's rig; in a pass the current of a strip that loses contact decays
        through the inductance while the other strip takes it over, so the arc carries
        less than the bin's mean current. None: u·I.
    """

    contact_force_n: np.ndarray
    current_a: np.ndarray
    speed_m_s: np.ndarray
    contact_loss_fraction: np.ndarray = 0.0
    arc_current_a: np.ndarray | None = None

    def __post_init__(self) -> None:
        force = _as_float_array("contact_force_n", self.contact_force_n)
        current = _as_float_array("current_a", self.current_a)
        speed = _as_float_array("speed_m_s", self.speed_m_s)
        loss = _as_float_array("contact_loss_fraction", self.contact_loss_fraction)
        if np.any(force < 0):
            raise InputError(
                f"contact_force_n must be >= 0 N (mean force, losses as 0), got min {force.min()}"
            )
        if np.any(current < 0):
            raise InputError(f"current_a must be >= 0 A, got min {current.min()}")
        if np.any(speed <= 0):
            raise InputError(f"speed_m_s must be > 0 m/s, got min {speed.min()}")
        if np.any((loss < 0) | (loss > 1)):
            raise InputError("contact_loss_fraction must be a decimal fraction in [0, 1]")
        try:
            np.broadcast_shapes(force.shape, current.shape, speed.shape, loss.shape)
        except ValueError as exc:
            raise InputError(
                "contact_force_n, current_a, speed_m_s and contact_loss_fraction have "
                f"shapes {force.shape}, {current.shape}, {speed.shape}, {loss.shape} "
                "that do not broadcast"
            ) from exc
        object.__setattr__(self, "contact_force_n", force)
        object.__setattr__(self, "current_a", current)
        object.__setattr__(self, "speed_m_s", speed)
        object.__setattr__(self, "contact_loss_fraction", loss)
        if self.arc_current_a is not None:
            arc = _as_float_array("arc_current_a", self.arc_current_a)
            if np.any(arc < 0):
                raise InputError(f"arc_current_a must be >= 0 A, got min {arc.min()}")
            object.__setattr__(self, "arc_current_a", arc)

    @property
    def arc_current_mean_a(self) -> np.ndarray:
        """Time-mean arc current [A]: ``arc_current_a``, or u·I when it is not given."""
        if self.arc_current_a is not None:
            return self.arc_current_a
        return self.contact_loss_fraction * self.current_a


class WearTerm(Protocol):
    """One additive effect: ``term(contact) -> NWR [mm³/km]``; ``name`` labels it."""

    name: str

    def __call__(self, contact: ContactConditions) -> np.ndarray: ...


class ContactResistance(Protocol):
    """Electrical contact resistance of a strip against the wire, ``law(force_n) -> [Ω]``."""

    def __call__(self, contact_force_n) -> np.ndarray: ...


@dataclass(frozen=True)
class ExponentialContactResistance:
    """R_c(F) = r_inf + amplitude · exp(−(F − force_offset) / force_scale) [Ω] (seed eq. 3).

    The seed prints the exponent without the minus sign, which gives ≈ 90 Ω at 90 N;
    the minus sign is taken as intended (REFERENCE.md §3). Cu-ETP wire against a
    Kasperovski strip; F [N].
    """

    r_inf_ohm: float = 0.013
    amplitude_ohm: float = 0.09
    force_offset_n: float = 14.0
    force_scale_n: float = 11.0

    def __call__(self, contact_force_n) -> np.ndarray:
        f = np.asarray(contact_force_n, dtype=float)
        return self.r_inf_ohm + self.amplitude_ohm * np.exp(
            -(f - self.force_offset_n) / self.force_scale_n
        )


@dataclass(frozen=True)
class InverseSqrtContactResistance:
    """R(F) = k_R / √F [Ω] with F [N], the slides' fit (k_R = 4.97·10⁻² Ω·N^½).

    The slides' typesetting is garbled; an alternative to eq. 3 only (REFERENCE.md §3).
    Unbounded as F → 0, so only meaningful for positive forces.
    """

    k_r_ohm_sqrt_n: float = 4.97e-2

    def __call__(self, contact_force_n) -> np.ndarray:
        f = np.asarray(contact_force_n, dtype=float)
        with np.errstate(divide="ignore"):
            return self.k_r_ohm_sqrt_n / np.sqrt(f)


@dataclass(frozen=True)
class ArchardWear:
    """Archard's law V = K·F·s/H as NWR = K·F/H·10⁶ [mm³/km] (s = 1 km = 10⁶ mm).

    Attributes
    ----------
    wear_coefficient : float
        Dimensionless K. The default 2.24·10⁻⁵ = k1·10⁻⁶ makes it equal to the
        heuristic mechanical term at its reference point (F = F0, I = I0) [derived].
    hardness_n_mm2 : float
        Hardness H of the wire [N/mm²].
    """

    wear_coefficient: float = 2.24e-5
    hardness_n_mm2: float = 700.0
    name: str = "archard"

    def __call__(self, contact: ContactConditions) -> np.ndarray:
        return self.wear_coefficient * contact.contact_force_n / self.hardness_n_mm2 * 1e6


@dataclass(frozen=True)
class MechanicalWear:
    """Dry abrasion: c0 · k1 · (F/F0)^β · (V/V0)^γ · F/H [mm³/km], the zero-current case.

    With the defaults this is the mechanical term of seed eq. 2 at I = 0, where the
    lubrication factor (½(1 + I/I0))^(−α) equals ``zero_current_factor`` = 2^α; add
    :class:`CurrentLubrication` for the reduction at I > 0. The slides' variant has
    no ½ (``zero_current_factor = 1``) and a speed factor V/V0 (``speed_exponent = 1``).

    Attributes
    ----------
    k1 : float
        Weight of the mechanical contribution (Table 2: 22.4; units absorbed, see module).
    zero_current_factor : float
        (½)^(−α): the eq. 2 lubrication factor at zero current (2^4.5 with Table 2's α);
        change it with α (:func:`heuristic_terms` pairs them).
    force_exponent : float
        β (Table 2: 1.8).
    reference_force_n : float
        F0 [N] (Table 2: 90 N).
    hardness_n_mm2 : float
        H [N/mm²] (Table 2: 700).
    speed_exponent : float
        γ: 0 in eq. 2, 1 in the slides' variant.
    reference_speed_m_s : float
        V0 [m/s] (Table 2: 44.4 m/s; unused when γ = 0).
    """

    k1: float = 22.4
    zero_current_factor: float = 2.0**4.5
    force_exponent: float = 1.8
    reference_force_n: float = 90.0
    hardness_n_mm2: float = 700.0
    speed_exponent: float = 0.0
    reference_speed_m_s: float = 44.4
    name: str = "mechanical"

    def __call__(self, contact: ContactConditions) -> np.ndarray:
        f = contact.contact_force_n
        speed_factor = (contact.speed_m_s / self.reference_speed_m_s) ** self.speed_exponent
        return (
            self.k1
            * self.zero_current_factor
            * (f / self.reference_force_n) ** self.force_exponent
            * speed_factor
            * f
            / self.hardness_n_mm2
        )


@dataclass(frozen=True)
class CurrentLubrication:
    """Reduction of the mechanical wear by current: m(F, V) · ((1 + I/I0)^(−α) − 1) [mm³/km].

    ``m`` is the dry term it refers to, so that m + this term is m · (1 + I/I0)^(−α),
    i.e. the first term of seed eq. 2 with the eq. 2 defaults of :class:`MechanicalWear`.
    The value is ≤ 0 and meaningful only together with that mechanical term.

    Attributes
    ----------
    mechanical : MechanicalWear
        The dry term being lubricated (share it with the model's mechanical item).
    reference_current_a : float
        I0 [A] (Table 2: 500 A).
    exponent : float
        α (Table 2: 4.5).
    """

    mechanical: MechanicalWear = field(default_factory=MechanicalWear)
    reference_current_a: float = 500.0
    exponent: float = 4.5
    name: str = "current_lubrication"

    def factor(self, current_a) -> np.ndarray:
        """Lubrication factor (1 + I/I0)^(−α) (1 at zero current, falls with I [A])."""
        return (1.0 + np.asarray(current_a, dtype=float) / self.reference_current_a) ** (
            -self.exponent
        )

    def __call__(self, contact: ContactConditions) -> np.ndarray:
        return self.mechanical(contact) * (self.factor(contact.current_a) - 1.0)


@dataclass(frozen=True)
class JouleWear:
    """Joule heating: k2 · R_c(F) · I² / (H · V) · (1 − u) [mm³/km] (seed eq. 2).

    Attributes
    ----------
    k2 : float
        Weight of the electrical contribution (Table 2: 10.3; units absorbed).
    hardness_n_mm2 : float
        H [N/mm²].
    resistance : ContactResistance
        R_c(F) [Ω]; eq. 3 by default, :class:`InverseSqrtContactResistance` as the
        slides' alternative.
    in_contact_only : bool
        Weight by the share in contact (1 − u), as eq. 2; the slides' variant omits it.
    """

    k2: float = 10.3
    hardness_n_mm2: float = 700.0
    resistance: ContactResistance = field(default_factory=ExponentialContactResistance)
    in_contact_only: bool = True
    name: str = "joule"

    def __call__(self, contact: ContactConditions) -> np.ndarray:
        share = 1.0 - contact.contact_loss_fraction if self.in_contact_only else 1.0
        return (
            self.k2
            * self.resistance(contact.contact_force_n)
            * contact.current_a**2
            / (self.hardness_n_mm2 * contact.speed_m_s)
            * share
        )


@dataclass(frozen=True)
class ArcingWear:
    """Arc melting: k3 · u · V_a · I / (V · H_m · ρ) [mm³/km] (seed eq. 2).

    With H_m in kJ/kg and ρ in kg/m³ (Table 2) the term is ≈ 10⁻⁷ of the others;
    k3 is kept as published and left to calibration.

    u·I is the time-mean current through the arc
    (:attr:`ContactConditions.arc_current_mean_a`): the seed's rig ran a steady
    current, where the two agree; in a simulated pass the arc carries the strip's own,
    decaying current. Taken sample by sample, the arc energy of a bin is the sum of
    that of its parts, so the term does not depend on the bin length.

    Attributes
    ----------
    k3 : float
        Weight of the arc contribution (Table 2: 0.4; units absorbed).
    arc_voltage_v : float
        V_a [V] (50 V).
    latent_heat_kj_kg : float
        H_m, latent heat of fusion of copper [kJ/kg] (205).
    density_kg_m3 : float
        ρ of copper [kg/m³] (8940).
    """

    k3: float = 0.4
    arc_voltage_v: float = 50.0
    latent_heat_kj_kg: float = 205.0
    density_kg_m3: float = 8940.0
    name: str = "arcing"

    def __call__(self, contact: ContactConditions) -> np.ndarray:
        return (
            self.k3
            * contact.arc_current_mean_a
            * self.arc_voltage_v
            / (contact.speed_m_s * self.latent_heat_kj_kg * self.density_kg_m3)
        )


def heuristic_terms(
    k1: float = 22.4,
    k2: float = 10.3,
    k3: float = 0.4,
    alpha: float = 4.5,
    beta: float = 1.8,
) -> tuple[MechanicalWear, CurrentLubrication, JouleWear, ArcingWear]:
    """The four additive terms of seed eq. 2: mechanical, current_lubrication, joule, arcing.

    Defaults are Table 2 (Cu-ETP wire, Kasperovski strip). The dry factor 2^α of the
    mechanical term follows ``alpha``, so a refit of α keeps the eq. 2 form.

    The seed compared the fit with the rig only for currents ≥ 300 A (seed §3): below
    200 A the rig measured very low wire wear, while eq. 2 gives its largest values
    there (≈ 65 mm³/km at 90 N, 0 A, against ≈ 8 at 300 A).
    """
    mechanical = MechanicalWear(k1=k1, zero_current_factor=2.0**alpha, force_exponent=beta)
    return (
        mechanical,
        CurrentLubrication(mechanical=mechanical, exponent=alpha),
        JouleWear(k2=k2),
        ArcingWear(k3=k3),
    )


def slides_terms(
    k1: float = 22.4, k2: float = 10.3, alpha: float = 4.5, beta: float = 1.8
) -> tuple[MechanicalWear, CurrentLubrication, JouleWear]:
    """The slides' variant A = k1(1 + i/i0)^(−α)(F/F0)^β(V/V0)F/H + k2 R(F) i²/(H V).

    The slides publish no coefficients for this form; the defaults are Table 2's
    (fitted on eq. 2, so only a starting point for a refit). R(F) = k_R/√F.
    """
    mechanical = MechanicalWear(
        k1=k1, zero_current_factor=1.0, force_exponent=beta, speed_exponent=1.0
    )
    return (
        mechanical,
        CurrentLubrication(mechanical=mechanical, exponent=alpha),
        JouleWear(k2=k2, resistance=InverseSqrtContactResistance(), in_contact_only=False),
    )


def total_nwr(terms: Sequence[WearTerm], contact: ContactConditions) -> np.ndarray:
    """Sum of the terms' normal wear rates [mm³/km]."""
    shape = np.broadcast_shapes(
        contact.contact_force_n.shape,
        contact.current_a.shape,
        contact.speed_m_s.shape,
        contact.contact_loss_fraction.shape,
    )
    total = np.zeros(shape)
    for term in terms:
        total = total + term(contact)
    return total


def _warn_outside(quantity: str, values: np.ndarray, fitted: tuple[float, float], unit: str):
    low, high = fitted
    outside = (values < low) | (values > high)
    if np.any(outside):
        lo, hi = float(values.min()), float(values.max())
        value = f"{lo:g}" if lo == hi else f"{lo:g}–{hi:g}"
        warnings.warn(
            f"{quantity} {value} {unit} lies outside the "
            f"{low:g}–{high:g} {unit} range the Table 2 wear coefficients were fitted on; "
            "the wear terms are extrapolated there",
            ExtrapolationWarning,
            stacklevel=3,
        )


def check_fitted_range(
    *,
    speed_kmh=None,
    static_force_n=None,
    current_per_strip_a=None,
) -> None:
    """Warn (:class:`ExtrapolationWarning`) for conditions outside the test-rig range.

    The Table 2 coefficients were fitted at 160–200 km/h, 60–90 N static preload and
    0–1000 A per strip contact (one strip on one wire). Impossible values raise.

    Parameters
    ----------
    speed_kmh : float or ndarray, optional
        Train speed [km/h], > 0.
    static_force_n : float or ndarray, optional
        Static (pre)load of the pantograph per strip contact [N], > 0.
    current_per_strip_a : float or ndarray, optional
        Current through one strip on one wire [A], ≥ 0.

    Raises
    ------
    InputError
        NaN, non-positive speed or static force, negative current.
    """
    if speed_kmh is not None:
        speed = _as_float_array("speed_kmh", speed_kmh)
        if np.any(speed <= 0):
            raise InputError(f"speed_kmh must be > 0 km/h, got {speed.min():g}")
        _warn_outside("speed", speed, FITTED_SPEED_KMH, "km/h")
    if static_force_n is not None:
        force = _as_float_array("static_force_n", static_force_n)
        if np.any(force <= 0):
            raise InputError(f"static_force_n must be > 0 N, got {force.min():g}")
        _warn_outside("static force per strip contact", force, FITTED_STATIC_FORCE_N, "N")
    if current_per_strip_a is not None:
        current = _as_float_array("current_per_strip_a", current_per_strip_a)
        if np.any(current < 0):
            raise InputError(f"current_per_strip_a must be >= 0 A, got {current.min():g}")
        _warn_outside("current per strip contact", current, FITTED_CURRENT_PER_STRIP_A, "A")
