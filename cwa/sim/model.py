"""Descriptions of the catenary, the pantograph and a simulation run.

Thin frozen dataclasses in SI units (names carry the unit). They hold no physics;
:mod:`cwa.sim.assembly`, :mod:`cwa.sim.statics` and :mod:`cwa.sim.run` turn them into
matrices and results. Every constructor checks its values and raises
:class:`cwa.errors.InputError` with a one-line message on bad input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from cwa.errors import InputError

GRAVITY_M_PER_S2 = 9.81


@dataclass(frozen=True)
class Sourced:
    """A parameter value with where it comes from and how sure it is.

    ``confidence`` uses the marks of REFERENCE.md: ``seed``, ``2 src``, ``1 src``,
    ``derived`` or ``assumed``.
    """

    value: object
    source: str
    confidence: str


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise InputError(f"{name} must be a positive number, got {value!r}")


def _non_negative(name: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
        raise InputError(f"{name} must be a non-negative number, got {value!r}")


def point_masses(pairs, length_m: float) -> tuple[tuple[float, float], ...]:
    """Check and normalise (position [m], mass [kg]) pairs of masses on the contact wire.

    Raises
    ------
    InputError
        A pair that is not two numbers, a position outside the inner line (0, length),
        or a mass that is not positive.
    """
    out = []
    for pair in pairs:
        try:
            x, m = (float(v) for v in pair)
        except (TypeError, ValueError):
            raise InputError(
                f"a contact-wire point mass must be (position_m, mass_kg), got {pair!r}"
            ) from None
        if not (math.isfinite(x) and 0.0 < x < length_m):
            raise InputError(
                f"a contact-wire point mass must lie inside the line (0, {length_m:g}) m, got {x!r}"
            )
        _positive("contact-wire point mass_kg", m)
        out.append((x, m))
    return tuple(out)


@dataclass(frozen=True)
class Catenary:
    """A simple catenary: one contact wire (CW) hung from one messenger wire (MW).

    Heights are vertical positions [m] with 0 at the contact-wire support height.
    The line starts at the first support (``position_m`` = 0) and has ``n_spans``
    equal spans; both wires are pinned at the first and last support (tensioned
    anchorage) and the end spans are meant to be left out of statistics.

    Parameters
    ----------
    n_spans : number of spans.
    span_m : span length [m].
    dropper_positions_m : dropper positions within a span, from its left support [m].
    cw_tension_n, mw_tension_n : wire tensions [N].
    cw_mass_kg_per_m, mw_mass_kg_per_m : wire masses per length [kg/m].
    cw_bending_stiffness_nm2, mw_bending_stiffness_nm2 : EI [N·m²].
    encumbrance_m : MW height above the CW at the supports [m].
    max_presag_m : design pre-sag of the CW at midspan (parabola per span) [m].
    dropper_stiffness_n_per_m : axial stiffness of every dropper [N/m]; if 0, it is
        ``dropper_axial_rigidity_n`` divided by the dropper's length.
    dropper_axial_rigidity_n : EA of the dropper wire [N] (used when the stiffness is 0).
    dropper_mass_kg_per_m : dropper wire mass per length [kg/m].
    cw_clamp_mass_kg, mw_clamp_mass_kg : dropper clamp masses on each wire [kg].
    steady_arm_stiffness_n_per_m, steady_arm_mass_kg : steady (registration) arm
        at every intermediate CW support, vertical stiffness [N/m] and mass [kg].
    mw_support_stiffness_n_per_m : vertical stiffness of every intermediate MW support [N/m].
    rayleigh_mass_per_s, rayleigh_stiffness_s : Rayleigh damping C = α M + β K,
        α [1/s] and β [s].
    analysed_spans : first and last analysed span, 1-based and inclusive.
    nominal_thickness_mm, wire_type : new-wire thickness [mm] and EN 50149 type, for
        turning a thickness survey into a wear offset.
    contact_wires : real contact wires the modelled CW stands for (2 for a twin-wire
        line modelled as one equivalent wire, REFERENCE.md §2); force and current are
        shared equally between them for the wear.
    cw_point_masses : concentrated masses on the contact wire (a section insulator, a
        splice, a heavy clamp) as (position along the line [m], mass [kg]) pairs; each
        sits at the nearest contact-wire node, adds its inertia and its weight (carried
        by the droppers in shape finding, as clamp masses are).
    sources : parameter name -> :class:`Sourced` (provenance of the preset values).
    """

    n_spans: int
    span_m: float
    dropper_positions_m: tuple[float, ...]
    cw_tension_n: float
    mw_tension_n: float
    cw_mass_kg_per_m: float
    mw_mass_kg_per_m: float
    cw_bending_stiffness_nm2: float
    mw_bending_stiffness_nm2: float
    encumbrance_m: float
    max_presag_m: float
    dropper_stiffness_n_per_m: float
    dropper_axial_rigidity_n: float
    dropper_mass_kg_per_m: float
    cw_clamp_mass_kg: float
    mw_clamp_mass_kg: float
    steady_arm_stiffness_n_per_m: float
    steady_arm_mass_kg: float
    mw_support_stiffness_n_per_m: float
    rayleigh_mass_per_s: float
    rayleigh_stiffness_s: float
    analysed_spans: tuple[int, int]
    nominal_thickness_mm: float = 12.0
    wire_type: str = "AC-100"
    contact_wires: int = 1
    cw_point_masses: tuple[tuple[float, float], ...] = ()
    name: str = "custom"
    sources: dict = field(default_factory=dict, compare=False, hash=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.n_spans, int) or self.n_spans < 1:
            raise InputError(f"n_spans must be a positive integer, got {self.n_spans!r}")
        if not isinstance(self.contact_wires, int) or self.contact_wires < 1:
            raise InputError(
                f"catenary contact_wires must be a positive integer, got {self.contact_wires!r}"
            )
        for name in (
            "span_m",
            "cw_tension_n",
            "mw_tension_n",
            "cw_mass_kg_per_m",
            "mw_mass_kg_per_m",
            "cw_bending_stiffness_nm2",
            "mw_bending_stiffness_nm2",
            "encumbrance_m",
            "mw_support_stiffness_n_per_m",
            "nominal_thickness_mm",
        ):
            _positive(f"catenary {name}", getattr(self, name))
        for name in (
            "max_presag_m",
            "dropper_stiffness_n_per_m",
            "dropper_axial_rigidity_n",
            "dropper_mass_kg_per_m",
            "cw_clamp_mass_kg",
            "mw_clamp_mass_kg",
            "steady_arm_stiffness_n_per_m",
            "steady_arm_mass_kg",
            "rayleigh_mass_per_s",
            "rayleigh_stiffness_s",
        ):
            _non_negative(f"catenary {name}", getattr(self, name))
        if self.dropper_stiffness_n_per_m == 0 and self.dropper_axial_rigidity_n == 0:
            raise InputError(
                "catenary needs dropper_stiffness_n_per_m or dropper_axial_rigidity_n > 0"
            )
        d = self.dropper_positions_m
        if any(not (0 < p < self.span_m) for p in d) or list(d) != sorted(set(d)):
            raise InputError(
                "catenary dropper_positions_m must be increasing and strictly inside the span "
                f"(0, {self.span_m}) m, got {list(d)}"
            )
        object.__setattr__(
            self, "cw_point_masses", point_masses(self.cw_point_masses, self.length_m)
        )
        first, last = self.analysed_spans
        if not (1 <= first <= last <= self.n_spans):
            raise InputError(
                f"catenary analysed_spans must satisfy 1 <= first <= last <= {self.n_spans}, "
                f"got {list(self.analysed_spans)}"
            )

    @property
    def length_m(self) -> float:
        """Length of the line, first to last support [m]."""
        return self.n_spans * self.span_m

    @property
    def analysed_section_m(self) -> tuple[float, float]:
        """Start and end of the analysed section [m]."""
        return ((self.analysed_spans[0] - 1) * self.span_m, self.analysed_spans[1] * self.span_m)

    @property
    def is_mirror_symmetric(self) -> bool:
        """Whether every span looks the same seen from either end."""
        d = np.asarray(self.dropper_positions_m, float)
        return bool(np.allclose(np.sort(self.span_m - d), d, atol=1e-9))

    @property
    def cw_wave_speed_m_per_s(self) -> float:
        """Transverse wave speed of the contact wire √(T/ρA) [m/s]."""
        return math.sqrt(self.cw_tension_n / self.cw_mass_kg_per_m)


def changed_line(
    catenary: Catenary,
    added_cw_masses: tuple[tuple[float, float], ...] = (),
    added_steady_arm_mass_kg: float = 0.0,
    presag_m: float | None = None,
) -> Catenary:
    """The line with masses added on its contact wire and at every steady arm, and its
    contact wire hung with another pre-sag.

    Parameters
    ----------
    catenary : the line.
    added_cw_masses : (model position [m], mass [kg]) pairs added to its point masses.
    added_steady_arm_mass_kg : mass added to every steady arm's [kg].
    presag_m : pre-sag at midspan [m] in place of the line's; None keeps it.
    """
    if added_cw_masses:
        catenary = replace(
            catenary,
            cw_point_masses=catenary.cw_point_masses + tuple(added_cw_masses),
            sources=catenary.sources,
        )
    if added_steady_arm_mass_kg > 0:
        catenary = replace(
            catenary,
            steady_arm_mass_kg=catenary.steady_arm_mass_kg + added_steady_arm_mass_kg,
            sources=catenary.sources,
        )
    if presag_m is not None:
        catenary = replace(catenary, max_presag_m=presag_m, sources=catenary.sources)
    return catenary


@dataclass(frozen=True)
class Pantograph:
    """A lumped-mass pantograph, masses listed from the head down.

    Mass i is joined to mass i+1 by spring ``stiffness_n_per_m[i]`` and damper
    ``damping_ns_per_m[i]``; the last spring and damper join the lowest mass to the
    car roof. The uplift acts on the lowest mass. The head (mass 0) carries
    ``n_strips`` collector strips ``strip_spacing_m`` apart; with two strips the
    head mass, spring and damper are split equally between them.

    Parameters
    ----------
    masses_kg : lumped masses [kg], head first.
    stiffness_n_per_m : springs [N/m], same length as ``masses_kg``.
    damping_ns_per_m : dampers [N·s/m], same length as ``masses_kg``.
    static_force_n : static uplift [N].
    aerodynamic : add F_a = 0.00095 v² + 0.0017 v − 0.2 [N] with v in km/h
        (REFERENCE.md §2).
    n_strips : 1 or 2 collector strips.
    strip_spacing_m : distance between the strips [m].
    """

    masses_kg: tuple[float, ...]
    stiffness_n_per_m: tuple[float, ...]
    damping_ns_per_m: tuple[float, ...]
    static_force_n: float
    aerodynamic: bool = False
    n_strips: int = 1
    strip_spacing_m: float = 0.5
    name: str = "custom"
    sources: dict = field(default_factory=dict, compare=False, hash=False, repr=False)

    def __post_init__(self) -> None:
        n = len(self.masses_kg)
        if n < 1 or len(self.stiffness_n_per_m) != n or len(self.damping_ns_per_m) != n:
            raise InputError(
                "pantograph masses_kg, stiffness_n_per_m and damping_ns_per_m must be "
                f"non-empty lists of equal length, got {n}, {len(self.stiffness_n_per_m)}, "
                f"{len(self.damping_ns_per_m)}"
            )
        for i, m in enumerate(self.masses_kg):
            _positive(f"pantograph masses_kg[{i}]", m)
        for i in range(n):
            _non_negative(f"pantograph stiffness_n_per_m[{i}]", self.stiffness_n_per_m[i])
            _non_negative(f"pantograph damping_ns_per_m[{i}]", self.damping_ns_per_m[i])
        if self.stiffness_n_per_m[-1] == 0:
            raise InputError("pantograph: the lowest spring (to the roof) must be positive")
        _positive("pantograph static_force_n", self.static_force_n)
        if self.n_strips not in (1, 2):
            raise InputError(f"pantograph n_strips must be 1 or 2, got {self.n_strips!r}")
        _positive("pantograph strip_spacing_m", self.strip_spacing_m)

    def uplift_force_n(self, speed_kmh: float) -> float:
        """Total mean uplift: static force plus the aerodynamic term if any [N]."""
        if not self.aerodynamic:
            return float(self.static_force_n)
        v = speed_kmh
        return float(self.static_force_n + 0.00095 * v * v + 0.0017 * v - 0.2)


@dataclass(frozen=True)
class RunSettings:
    """How to run one simulation.

    Parameters
    ----------
    speed_kmh : train speed [km/h].
    output_spacing_m : travel between output samples [m] (0.05 m in the seed).
    steps_per_output : time steps per output sample (1: dt = spacing / speed).
    element_length_m : maximum element length [m]; intervals between supports and
        droppers are split into equal elements no longer than this.
    elements_per_interval : if > 0, this many elements in every interval instead.
    mw_element_ratio : contact-wire elements per messenger-wire element (1 or 2).
    contact_stiffness_n_per_m : penalty contact stiffness K_c [N/m] (seed: 50 000).
    n_pantographs : 1 or 2.
    trailing_distance_m : distance of the second pantograph behind the first [m].
    reverse : traffic toward decreasing position (the line must be mirror-symmetric
        within each span; it is then run forward on the mirrored offsets).
    added_cw_masses : point masses added to the catenary's own for this run, as
        (position along the line [m], mass [kg]) pairs. Structural, but carried by the
        run so that a comparison (the ``concentrated_mass`` effect) or a synthetic truth
        can try a mass as one more variant of the traffic.
    added_steady_arm_mass_kg : mass added to every steady arm's for this run [kg]
        (>= 0). Structural too, carried by the run for the same reason (the
        ``steady_arm_mass`` effect).
    presag_m : pre-sag of the contact wire at midspan for this run [m] (>= 0), in place of
        the catenary's design ``max_presag_m``; None keeps the design. Structural too,
        carried by the run for the same reason (the ``presag`` effect: the wire as built).
    """

    speed_kmh: float
    output_spacing_m: float = 0.05
    steps_per_output: int = 1
    element_length_m: float = 0.25
    elements_per_interval: int = 0
    mw_element_ratio: int = 2
    contact_stiffness_n_per_m: float = 50_000.0
    n_pantographs: int = 1
    trailing_distance_m: float = 200.0
    reverse: bool = False
    added_cw_masses: tuple[tuple[float, float], ...] = ()
    added_steady_arm_mass_kg: float = 0.0
    presag_m: float | None = None

    def __post_init__(self) -> None:
        _positive("speed_kmh", self.speed_kmh)
        _positive("output_spacing_m", self.output_spacing_m)
        _positive("element_length_m", self.element_length_m)
        _positive("contact_stiffness_n_per_m", self.contact_stiffness_n_per_m)
        if not isinstance(self.steps_per_output, int) or self.steps_per_output < 1:
            raise InputError(
                f"steps_per_output must be a positive integer, got {self.steps_per_output!r}"
            )
        if not isinstance(self.elements_per_interval, int) or self.elements_per_interval < 0:
            raise InputError(
                "elements_per_interval must be a non-negative integer, "
                f"got {self.elements_per_interval!r}"
            )
        if self.mw_element_ratio not in (1, 2):
            raise InputError(f"mw_element_ratio must be 1 or 2, got {self.mw_element_ratio!r}")
        if self.n_pantographs not in (1, 2):
            raise InputError(f"n_pantographs must be 1 or 2, got {self.n_pantographs!r}")
        _positive("trailing_distance_m", self.trailing_distance_m)
        # the line's length is not known here: positions are checked against it when the
        # masses join the catenary (:func:`cwa.sim.run.simulate`)
        object.__setattr__(self, "added_cw_masses", point_masses(self.added_cw_masses, math.inf))
        _non_negative("added_steady_arm_mass_kg", self.added_steady_arm_mass_kg)
        if self.presag_m is not None:
            _non_negative("presag_m", self.presag_m)

    @property
    def speed_m_per_s(self) -> float:
        """Train speed [m/s]."""
        return self.speed_kmh / 3.6

    @property
    def time_step_s(self) -> float:
        """Integration time step [s]."""
        return self.output_spacing_m / self.speed_m_per_s / self.steps_per_output


@dataclass(frozen=True, eq=False)
class ContactOffset:
    """A height offset of the contact-wire underside along the line (seed eq. 14).

    Positive values raise the underside (a worn wire's underside is higher), so they
    reduce the penetration. Used for the thickness loss z_w(x) and, separately, for an
    installation height irregularity. Linear interpolation between samples, zero
    outside them.

    Parameters
    ----------
    position_m : increasing model positions [m].
    offset_mm : offset at those positions [mm].
    """

    position_m: np.ndarray
    offset_mm: np.ndarray

    def __post_init__(self) -> None:
        x = np.asarray(self.position_m, dtype=float)
        z = np.asarray(self.offset_mm, dtype=float)
        if x.ndim != 1 or x.shape != z.shape or x.size < 2:
            raise InputError("contact offset needs two equal 1-D arrays of at least 2 samples")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
            raise InputError("contact offset positions and values must be finite")
        if np.any(np.diff(x) <= 0):
            raise InputError("contact offset positions must be strictly increasing")
        object.__setattr__(self, "position_m", x)
        object.__setattr__(self, "offset_mm", z)
