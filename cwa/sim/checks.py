"""Checks that a run can be computed, and computed right, before it starts.

Each refuses in one line a case whose numbers would otherwise run for hours, exhaust the
memory or give a force that is numerical noise: a unit slip in an element length or an
output spacing, or a penalty contact too stiff for the time step.
"""

from __future__ import annotations

import math

from cwa.errors import InputError
from cwa.sim.model import Catenary, Pantograph, RunSettings

#: Most contact-wire elements a run may have. The presets use 3 000–4 000 (0.25 m); a
#: million is 0.84 mm elements on the seed's 840 m line, far finer than any convergence
#: study needs, so more is a unit slip.
MAX_ELEMENTS = 1_000_000
#: Most time steps a run may take: 16 800 on the seed case (0.05 m at 120 km/h, 1.4 s
#: on this machine); twenty million would take about half an hour at the seed's mesh.
MAX_TIME_STEPS = 20_000_000
#: Largest ω_c·Δt of the penalty contact, ω_c = √(K_c / m) with m the head mass per
#: strip: at least 2π time steps per period of the contact spring. Past it the raw force
#: carries the integrator's error, and then contact loss that is not there. Measured on a
#: 60 m EN 50318 line (0.25 m elements, 150 km/h), raw force SD in the middle span:
#: 16.8–19.0 N wherever ω_c·Δt ≤ 0.61 (K_c from 50 000 to 3·10⁷ N/m), 20.1 N at 0.89,
#: 27.8 N at 1.41, 74 N with 7.5 % contact loss at 2.45. The seed's 50 000 N/m at the
#: presets' steps gives 0.05–0.13.
MAX_CONTACT_OMEGA_DT = 1.0


def _elements(catenary: Catenary, settings: RunSettings) -> int:
    """Contact-wire elements of the mesh (as :func:`cwa.sim.assembly.build_mesh` counts)."""
    intervals = catenary.n_spans * (1 + len(catenary.dropper_positions_m))
    if settings.elements_per_interval > 0:
        return intervals * settings.elements_per_interval
    return intervals + int(catenary.length_m / settings.element_length_m)


def check_run_size(catenary: Catenary, settings: RunSettings) -> None:
    """Refuse a mesh or a number of time steps no machine runs in useful time.

    Raises
    ------
    InputError
        More than :data:`MAX_ELEMENTS` contact-wire elements or :data:`MAX_TIME_STEPS`
        time steps, naming the setting and what the presets use.
    """
    elements = _elements(catenary, settings)
    if elements > MAX_ELEMENTS:
        raise InputError(
            f"element length {settings.element_length_m:g} m gives about {elements:,} "
            f"elements on the {catenary.length_m:g} m line, more than {MAX_ELEMENTS:,}; "
            "the presets use 0.25 m (an element length in mm?)"
        )
    travel_m = catenary.length_m + (
        settings.trailing_distance_m if settings.n_pantographs > 1 else 0
    )
    steps = math.ceil(travel_m / settings.output_spacing_m) * settings.steps_per_output
    if steps > MAX_TIME_STEPS:
        raise InputError(
            f"output spacing {settings.output_spacing_m:g} m with {settings.steps_per_output} "
            f"step(s) per sample gives {steps:,} time steps over {travel_m:g} m, more than "
            f"{MAX_TIME_STEPS:,}; the seed samples every 0.05 m"
        )


def check_contact_resolved(pantograph: Pantograph, settings: RunSettings) -> None:
    """Refuse a penalty contact too stiff for the time step (see :data:`MAX_CONTACT_OMEGA_DT`).

    Raises
    ------
    InputError
        ω_c·Δt above the limit, naming the largest K_c for this step and the step this
        K_c needs.
    """
    head_kg = pantograph.masses_kg[0] / pantograph.n_strips
    stiffness = settings.contact_stiffness_n_per_m
    dt = settings.time_step_s
    omega_dt = math.sqrt(stiffness / head_kg) * dt
    if omega_dt > MAX_CONTACT_OMEGA_DT:
        largest = head_kg * (MAX_CONTACT_OMEGA_DT / dt) ** 2
        needed = MAX_CONTACT_OMEGA_DT / math.sqrt(stiffness / head_kg)
        raise InputError(
            f"contact stiffness {stiffness:g} N/m is too stiff for the time step "
            f"{dt * 1000:.3g} ms: with {head_kg:g} kg of head per strip the step does not "
            f"resolve the contact spring (ω·Δt = {omega_dt:.2g} > {MAX_CONTACT_OMEGA_DT:g}) "
            "and the force would carry the integrator's error; at this step keep "
            f"K_c below {largest:.3g} N/m (the seed's is 50 000 N/m) or take steps of at "
            f"most {needed * 1000:.3g} ms"
        )
