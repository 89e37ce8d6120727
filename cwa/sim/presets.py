"""Named catenary + pantograph cases, every value with its source and confidence.

Values and confidence marks are those of REFERENCE.md §2 (``seed``, ``2 src``,
``1 src``, ``derived``, ``assumed``); ``Catenary.sources`` / ``Pantograph.sources``
keep them next to the numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

from cwa.errors import InputError
from cwa.sim.model import Catenary, Pantograph, RunSettings, Sourced

_REF = "REFERENCE.md §2"
_EN = f"{_REF}, EN 50318:2002 inputs (2 src that may share an origin; unverified)"
_BM = f"{_REF}, 2015 benchmark"
_SEED = f"{_REF}, seed Table 1 (thickness-analysis-wang §5)"
_C440 = f"{_REF}, C440 case (wear-model-bucca §5)"
_NOT_EN = (
    "not among the available EN 50318 inputs; none modelled, as the second "
    "implementation in REFERENCE.md that used exactly those inputs"
)


def _s(value, source: str, confidence: str) -> Sourced:
    return Sourced(value, source, confidence)


def _build(cls, name: str, params: dict[str, Sourced]):
    return cls(name=name, sources=params, **{k: p.value for k, p in params.items()})


@dataclass(frozen=True)
class Preset:
    """A named case: catenary, pantograph and the default run settings.

    Attributes
    ----------
    speed_kmh : default speed [km/h].
    element_length_m : largest element length [m].
    elements_per_interval : elements between neighbouring droppers/supports (0: by length).
    """

    name: str
    catenary: Catenary
    pantograph: Pantograph
    speed_kmh: float
    element_length_m: float = 0.25
    elements_per_interval: int = 0

    def settings(self, speed_kmh: float | None = None, **overrides) -> RunSettings:
        """Run settings of this preset, optionally at another speed [km/h]."""
        base = dict(
            speed_kmh=self.speed_kmh if speed_kmh is None else speed_kmh,
            element_length_m=self.element_length_m,
            elements_per_interval=self.elements_per_interval,
        )
        base.update(overrides)
        return RunSettings(**base)


def _en50318_support() -> dict[str, Sourced]:
    """Steady arm, MW support and damping of the EN 50318 inputs (reused by other presets)."""
    return dict(
        steady_arm_stiffness_n_per_m=_s(300.0, _EN + "; 'verify'", "2 src"),
        steady_arm_mass_kg=_s(0.0, _NOT_EN, "assumed"),
        mw_support_stiffness_n_per_m=_s(5.0e4, _EN, "2 src"),
        rayleigh_mass_per_s=_s(0.0125, _EN, "2 src"),
        rayleigh_stiffness_s=_s(1.0e-4, _EN, "2 src"),
    )


def _benchmark_droppers() -> dict[str, Sourced]:
    return dict(
        dropper_mass_kg_per_m=_s(0.117, _BM, "1 src"),
        cw_clamp_mass_kg=_s(0.165, _BM, "1 src"),
        mw_clamp_mass_kg=_s(0.195, _BM, "1 src"),
    )


def _one_strip(source: str) -> dict[str, Sourced]:
    return dict(
        n_strips=_s(1, source + ": one contact point", "assumed"),
        strip_spacing_m=_s(0.5, "unused with one strip", "assumed"),
    )


def _benchmark_pantograph_params() -> dict[str, Sourced]:
    return dict(
        masses_kg=_s((7.12, 6.0, 5.8), _BM + " (head first)", "2 src"),
        stiffness_n_per_m=_s((9430.0, 14100.0, 0.1), _BM, "2 src"),
        damping_ns_per_m=_s((0.0, 0.0, 70.0), _BM, "2 src"),
    )


def _en50318() -> Preset:
    cat = dict(
        n_spans=_s(10, _EN, "2 src"),
        span_m=_s(60.0, _EN, "2 src"),
        dropper_positions_m=_s((5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0), _EN, "2 src"),
        cw_tension_n=_s(20_000.0, _EN, "2 src"),
        mw_tension_n=_s(16_000.0, _EN, "2 src"),
        cw_mass_kg_per_m=_s(1.35, _EN, "2 src"),
        mw_mass_kg_per_m=_s(1.07, _EN, "2 src"),
        cw_bending_stiffness_nm2=_s(195.0, _EN, "2 src"),
        mw_bending_stiffness_nm2=_s(131.7, _EN, "2 src"),
        encumbrance_m=_s(1.2, "not among the inputs; the 2015 benchmark's value", "assumed"),
        max_presag_m=_s(
            0.055,
            _EN + " (unsure; without pre-sag this model meets every acceptance range, "
            "see tests/test_sim_en50318.py)",
            "2 src",
        ),
        dropper_stiffness_n_per_m=_s(1.0e5, _EN, "2 src"),
        dropper_axial_rigidity_n=_s(0.0, "stiffness given directly", "2 src"),
        analysed_spans=_s((5, 6), _REF + ": spans 5 and 6 of 10", "assumed"),
        nominal_thickness_mm=_s(12.0, "not part of the standard; AC-100 taken", "assumed"),
        wire_type=_s("AC-100", "not part of the standard", "assumed"),
        contact_wires=_s(1, "a single contact wire", "seed"),
        cw_point_masses=_s((), "no concentrated mass on the contact wire", "assumed"),
        dropper_mass_kg_per_m=_s(0.0, _NOT_EN, "assumed"),
        cw_clamp_mass_kg=_s(0.0, _NOT_EN, "assumed"),
        mw_clamp_mass_kg=_s(0.0, _NOT_EN, "assumed"),
        **_en50318_support(),
    )
    pan = dict(
        masses_kg=_s((7.2, 15.0), _REF + ", EN 50318 two-mass pantograph (head first)", "1 src"),
        stiffness_n_per_m=_s((4200.0, 50.0), _REF, "1 src"),
        damping_ns_per_m=_s((10.0, 90.0), _REF, "1 src"),
        static_force_n=_s(120.0, _REF + ": constant, no aerodynamic term", "assumed"),
        aerodynamic=_s(False, _REF, "assumed"),
        **_one_strip(_REF + ", EN 50318 lumped-mass pantograph"),
    )
    return Preset(
        "en50318-2002",
        _build(Catenary, "en50318-2002", cat),
        _build(Pantograph, "en50318", pan),
        speed_kmh=300.0,
        element_length_m=0.25,
    )


def _benchmark_catenary(n_spans: int, analysed: tuple[int, int]) -> dict:
    return dict(
        n_spans=_s(n_spans, "not in the table; 10 spans as the EN 50318 model", "assumed"),
        span_m=_s(55.0, _BM, "2 src"),
        dropper_positions_m=_s(tuple(4.5 + 5.75 * k for k in range(9)), _BM, "2 src"),
        cw_tension_n=_s(22_000.0, _BM, "2 src"),
        mw_tension_n=_s(16_000.0, _BM, "2 src"),
        cw_mass_kg_per_m=_s(1.35, _BM, "2 src"),
        mw_mass_kg_per_m=_s(1.08, _BM, "2 src"),
        cw_bending_stiffness_nm2=_s(195.0, _BM, "2 src"),
        mw_bending_stiffness_nm2=_s(131.7, _BM, "2 src"),
        encumbrance_m=_s(1.2, _BM, "2 src"),
        max_presag_m=_s(0.055, _BM, "2 src"),
        dropper_stiffness_n_per_m=_s(0.0, "given as EA instead", "1 src"),
        dropper_axial_rigidity_n=_s(2.0e5, _BM, "1 src"),
        analysed_spans=_s(analysed, "middle spans, as the EN 50318 model", "assumed"),
        nominal_thickness_mm=_s(14.8, _REF + " §3: 150 mm² wire, AC-150 diameter", "derived"),
        wire_type=_s("AC-150", _REF + " §3: 150 mm² contact wire", "derived"),
        contact_wires=_s(1, "a single contact wire", "seed"),
        cw_point_masses=_s((), "no concentrated mass on the contact wire", "assumed"),
        **_benchmark_droppers(),
        **{
            k: _s(v.value, "as the EN 50318 inputs", "assumed")
            for k, v in _en50318_support().items()
        },
    )


def _benchmark_2015() -> Preset:
    cat = _benchmark_catenary(10, (5, 6))
    pan = dict(
        **_benchmark_pantograph_params(),
        static_force_n=_s(120.0, "not in the table", "assumed"),
        aerodynamic=_s(False, "not in the table", "assumed"),
        **_one_strip(_BM),
    )
    return Preset(
        "benchmark-2015",
        _build(Catenary, "benchmark-2015", cat),
        _build(Pantograph, "benchmark-2015", pan),
        speed_kmh=320.0,
        element_length_m=0.25,
    )


def _dutch() -> Preset:
    cat = _benchmark_catenary(14, (3, 12))
    cat.update(
        n_spans=_s(14, _SEED, "seed"),
        span_m=_s(60.0, _SEED, "seed"),
        dropper_positions_m=_s(
            tuple(5.25 + 5.5 * k for k in range(10)),
            _SEED + "; 10 droppers ≈ 5.5 m apart, 5.25 m from the supports (spacing assumed)",
            "assumed",
        ),
        cw_tension_n=_s(10_000.0, _SEED, "seed"),
        mw_tension_n=_s(10_800.0, _SEED, "seed"),
        analysed_spans=_s((3, 12), _SEED + ": first and last two spans discarded", "seed"),
        nominal_thickness_mm=_s(12.0, _REF + " §1: 100 mm² wire, 12 mm new", "seed"),
        wire_type=_s("AC-100", _REF + " §1", "seed"),
        contact_wires=_s(1, _REF + " §2: one contact wire, as the seed modelled it", "seed"),
        cw_point_masses=_s((), "no concentrated mass on the contact wire", "assumed"),
    )
    pan = dict(
        **_benchmark_pantograph_params(),
        static_force_n=_s(140.0, _SEED, "seed"),
        aerodynamic=_s(True, _REF + ": F_a with v in km/h", "derived"),
        **_one_strip(_SEED),
    )
    return Preset(
        "dutch-1.5kv",
        _build(Catenary, "dutch-1.5kv", cat),
        _build(Pantograph, "dutch-1.5kv", pan),
        speed_kmh=120.0,
        elements_per_interval=24,
    )


def _c440() -> Preset:
    cw_ei = 87.0
    mw_ei = 131.7
    cat = dict(
        n_spans=_s(10, _C440, "seed"),
        span_m=_s(60.0, _C440, "seed"),
        dropper_positions_m=_s(
            tuple(4.5 + 51.0 / 8 * k for k in range(9)),
            _C440 + ": 9 droppers, first 4.5 m from the support, rest evenly spaced",
            "assumed",
        ),
        cw_tension_n=_s(20_000.0, _C440 + ": 2 × 10 kN as one equivalent wire", "seed"),
        mw_tension_n=_s(22_500.0, _C440 + ": 2 × 11.25 kN as one equivalent wire", "seed"),
        cw_mass_kg_per_m=_s(2 * 0.89, _C440 + ": 2 × 0.89 kg/m (100 mm² copper)", "derived"),
        mw_mass_kg_per_m=_s(2 * 1.07, _C440 + ": 2 × 1.07 kg/m (120 mm²)", "derived"),
        cw_bending_stiffness_nm2=_s(
            2 * cw_ei, _C440 + ": 2 × 87 N·m² (area-squared scaling)", "assumed"
        ),
        mw_bending_stiffness_nm2=_s(2 * mw_ei, _C440 + ": 2 × 131.7 N·m²", "assumed"),
        encumbrance_m=_s(1.4, _C440, "assumed"),
        max_presag_m=_s(0.0, _C440 + ": no pre-sag", "assumed"),
        dropper_stiffness_n_per_m=_s(1.0e5, "as the EN 50318 inputs", "assumed"),
        dropper_axial_rigidity_n=_s(0.0, "stiffness given directly", "assumed"),
        analysed_spans=_s((3, 8), _C440 + ": first and last two spans discarded", "seed"),
        nominal_thickness_mm=_s(12.0, _C440 + ": 100 mm² wires (AC-100, 12 mm)", "seed"),
        wire_type=_s("AC-100", _C440, "seed"),
        contact_wires=_s(2, _C440 + ": two CWs modelled as one equivalent wire", "seed"),
        cw_point_masses=_s((), "no concentrated mass on the contact wire", "assumed"),
        **{
            k: _s(v.value, "the 2015 benchmark's value", "assumed")
            for k, v in _benchmark_droppers().items()
        },
        **{
            k: _s(v.value, _C440 + ": as the EN 50318 model", "assumed")
            for k, v in _en50318_support().items()
        },
    )
    pan = dict(
        **{
            k: _s(v.value, "ATR95 not public: the 2015 benchmark's pantograph", "assumed")
            for k, v in _benchmark_pantograph_params().items()
        },
        static_force_n=_s(90.0, _C440, "assumed"),
        aerodynamic=_s(True, _C440, "assumed"),
        n_strips=_s(2, _C440 + ": two Kasperovski strips", "seed"),
        strip_spacing_m=_s(0.5, _C440, "assumed"),
    )
    return Preset(
        "c440-3kv",
        _build(Catenary, "c440-3kv", cat),
        _build(Pantograph, "c440-3kv", pan),
        speed_kmh=200.0,
        element_length_m=0.25,
    )


_FACTORIES = {
    "en50318-2002": _en50318,
    "benchmark-2015": _benchmark_2015,
    "dutch-1.5kv": _dutch,
    "c440-3kv": _c440,
}
PRESET_NAMES = tuple(_FACTORIES)


def get_preset(name: str) -> Preset:
    """The preset called ``name``; InputError listing the known names otherwise."""
    try:
        return _FACTORIES[name]()
    except KeyError:
        raise InputError(
            f"unknown preset {name!r}; known presets: {', '.join(PRESET_NAMES)}"
        ) from None
