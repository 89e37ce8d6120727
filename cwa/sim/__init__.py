"""Pantograph–catenary finite-element simulation (2-D vertical plane).

Public API::

    from cwa.sim import get_preset, simulate
    p = get_preset("dutch-1.5kv")
    result = simulate(p.catenary, p.pantograph, p.settings(120.0))
    result.statistics().to_dict()      # EN 50318 statistics, 0–20 Hz force
    result.forces()                    # position_m, time_s, contact_force_n, ...

Model: :mod:`cwa.sim.model`; presets: :mod:`cwa.sim.presets`; TOML cases:
:mod:`cwa.sim.toml_io`; survey wear offsets: :mod:`cwa.sim.offsets`.
"""

from cwa.sim.model import Catenary, ContactOffset, Pantograph, RunSettings, Sourced
from cwa.sim.offsets import check_coverage, wear_offset, wear_offset_from_survey
from cwa.sim.presets import PRESET_NAMES, Preset, get_preset
from cwa.sim.results import SimulationResult
from cwa.sim.run import CatenaryModel, integrate_free, prepare_catenary, simulate
from cwa.sim.statistics import ContactStatistics, contact_statistics, lowpass_force
from cwa.sim.toml_io import read_case_toml

__all__ = [
    "PRESET_NAMES",
    "Catenary",
    "CatenaryModel",
    "ContactOffset",
    "ContactStatistics",
    "Pantograph",
    "Preset",
    "RunSettings",
    "SimulationResult",
    "Sourced",
    "check_coverage",
    "contact_statistics",
    "get_preset",
    "integrate_free",
    "lowpass_force",
    "prepare_catenary",
    "read_case_toml",
    "simulate",
    "wear_offset",
    "wear_offset_from_survey",
]
