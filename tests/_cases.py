"""Small catenaries shared by the tests (EN 50318-like wires, short spans)."""

from __future__ import annotations

import dataclasses

from cwa.sim.model import Catenary

#: Three 20 m spans with three droppers each; EN 50318-like wires and damping.
TINY = Catenary(
    n_spans=3,
    span_m=20.0,
    dropper_positions_m=(4.0, 10.0, 16.0),
    cw_tension_n=20_000.0,
    mw_tension_n=16_000.0,
    cw_mass_kg_per_m=1.35,
    mw_mass_kg_per_m=1.07,
    cw_bending_stiffness_nm2=195.0,
    mw_bending_stiffness_nm2=131.7,
    encumbrance_m=1.2,
    max_presag_m=0.0,
    dropper_stiffness_n_per_m=1e5,
    dropper_axial_rigidity_n=0.0,
    dropper_mass_kg_per_m=0.0,
    cw_clamp_mass_kg=0.0,
    mw_clamp_mass_kg=0.0,
    steady_arm_stiffness_n_per_m=300.0,
    steady_arm_mass_kg=0.0,
    mw_support_stiffness_n_per_m=5e4,
    rayleigh_mass_per_s=0.0125,
    rayleigh_stiffness_s=1e-4,
    analysed_spans=(2, 2),
)


def tiny_catenary(**changes) -> Catenary:
    """:data:`TINY` with some fields changed (e.g. ``n_spans=5``)."""
    return dataclasses.replace(TINY, **changes)


def tiny_en50318_line() -> Catenary:
    """The EN 50318 preset's wires on three 20 m spans (the ``TINY`` TOML of the CLI tests:
    3 droppers a span, the middle span analysed, 10 mm pre-sag)."""
    from cwa.sim.presets import get_preset

    preset = get_preset("en50318-2002").catenary
    changes = dict(
        n_spans=3,
        span_m=20.0,
        dropper_positions_m=(4.0, 10.0, 16.0),
        analysed_spans=(2, 2),
        max_presag_m=0.01,
    )
    # the changed values no longer come from the preset's sources
    sources = {k: v for k, v in preset.sources.items() if k not in changes}
    return dataclasses.replace(preset, name="tiny", sources=sources, **changes)
