"""Setting up a simulation case from the command line (shared by simulate, evolve, compare).

Not a sub-command: helpers that turn ``--preset``/``--config``, a survey's thickness
loss and a height-irregularity file into the simulator's objects, with one-line
:class:`cwa.errors.InputError` messages.
"""

from __future__ import annotations

from pathlib import Path

from cwa.errors import InputError
from cwa.headers import METRES, MILLIMETRES, POSITION_ALIASES


def add_case_arguments(p, preset_help: str = "named case (see the error for the list)") -> None:
    """``--preset`` and ``--config``: the catenary and pantograph to simulate."""
    p.add_argument("--preset", default=None, help=preset_help)
    p.add_argument(
        "--config",
        type=Path,
        default=None,
        help="TOML file with [catenary] and/or [pantograph] tables (override the preset)",
    )


def add_survey_arguments(p, option: str, what: str) -> None:
    """The survey options: ``option`` (e.g. ``--wear``), ``--year``, ``--section``,
    ``--wire`` and ``--survey-offset-m``."""
    p.add_argument(option, type=Path, default=None, help=what)
    p.add_argument(
        "--year",
        type=int,
        default=None,
        help=f"survey campaign used with {option} (default: the latest)",
    )
    p.add_argument("--section", default=None, help="survey section (if it holds several)")
    p.add_argument("--wire", default=None, help="survey wire (if it holds several)")
    p.add_argument(
        "--survey-offset-m",
        type=float,
        default=None,
        help="model position of the survey's 0 m (default: start of the analysed section)",
    )


def mesh_settings(
    preset, speed_kmh: float, output_spacing_m: float, element_length_m: float | None
):
    """RunSettings for a speed with the preset's mesh unless ``element_length_m`` is given.

    Raises
    ------
    InputError
        A non-positive or non-finite output spacing or element length.
    """
    import math

    from cwa.sim.model import RunSettings

    for name, value in (
        ("output-spacing-m", output_spacing_m),
        ("element-length-m", element_length_m),
    ):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise InputError(f"--{name}: must be a positive number, got {value:g}")
    per_interval = 0
    if element_length_m is None:
        element_length_m = preset.element_length_m if preset else 0.25
        per_interval = preset.elements_per_interval if preset else 0
    return RunSettings(
        speed_kmh=speed_kmh,
        output_spacing_m=output_spacing_m,
        element_length_m=element_length_m,
        elements_per_interval=per_interval,
    )


def load_case(preset_name: str | None, config: Path | None):
    """(preset or None, catenary, pantograph) from a preset and/or a TOML case file."""
    from cwa.sim.presets import get_preset
    from cwa.sim.toml_io import read_case_toml

    if preset_name is None and config is None:
        raise InputError("give --preset NAME and/or --config FILE.toml")
    preset = get_preset(preset_name) if preset_name is not None else None
    catenary = preset.catenary if preset else None
    pantograph = preset.pantograph if preset else None
    if config is not None:
        cat_t, pan_t = read_case_toml(config)
        catenary = cat_t or catenary
        pantograph = pan_t or pantograph
    if catenary is None or pantograph is None:
        missing = "catenary" if catenary is None else "pantograph"
        raise InputError(f"{config}: no [{missing}] table and no --preset to take it from")
    return preset, catenary, pantograph


def survey_thickness_loss(
    survey: Path | None,
    year: int | None,
    catenary,
    survey_offset_m: float | None,
    section: str | None,
    wire: str | None,
    option: str = "--wear",
):
    """The survey's thickness loss (nominal − average) as a contact offset, and its campaign.

    Parameters
    ----------
    survey : the survey file, or None for no wear.
    year : the campaign; None takes the latest one with an average thickness (the wire
        as it is now).
    catenary : the line; its analysed section must be covered by the survey.
    survey_offset_m : model position of the survey's 0 m [m]; default the start of the
        analysed section (REFERENCE.md §5).
    section, wire : which series of the survey, when it holds several.
    option : the option naming the survey, for the messages.

    Returns
    -------
    (ContactOffset, int) or (None, None) without a survey.
    """
    if survey is None:
        if year is not None:
            raise InputError(f"--year needs {option} SURVEY")
        return None, None
    from cwa.sim.offsets import (
        check_coverage,
        latest_campaign,
        wear_offset,
        wear_offset_from_survey,
    )
    from cwa.survey import read_survey

    offset_m = catenary.analysed_section_m[0] if survey_offset_m is None else survey_offset_m
    table = read_survey(survey)
    try:
        if year is None:
            year = latest_campaign(table, section, wire)
        loss = wear_offset_from_survey(
            table,
            year,
            catenary.nominal_thickness_mm,
            offset_m,
            section=section,
            wire=wire,
        )
        try:
            check_coverage(
                loss, catenary.analysed_section_m, survey_offset_m=offset_m, catenary=catenary
            )
        except InputError as exc:
            # a campaign of part of the line: another may cover the section
            others = [
                y
                for y in sorted({int(v) for v in table["year"]}, reverse=True)
                if y != year and _covers(table, y, catenary, offset_m, section, wire)
            ]
            hint = f"; --year {others[0]} covers it" if others else ""
            raise InputError(f"campaign {year}: {exc}{hint}") from None
        # the survey's end values are held out to the line's ends (no step in the force
        # where the survey stops), as cwa compare and cwa evolve take the wire
        loss = wear_offset(loss.position_m, loss.offset_mm, catenary.length_m)
    except InputError as exc:
        # the checks know the table, not the file: name it, as every input error does
        raise InputError(f"{survey}: {exc}") from None
    return loss, year


def _covers(table, year: int, catenary, offset_m: float, section, wire) -> bool:
    """Whether a campaign's average thickness covers the catenary's analysed section."""
    from cwa.sim.offsets import check_coverage, wear_offset_from_survey

    try:
        loss = wear_offset_from_survey(
            table, year, catenary.nominal_thickness_mm, offset_m, section=section, wire=wire
        )
        check_coverage(
            loss, catenary.analysed_section_m, survey_offset_m=offset_m, catenary=catenary
        )
    except InputError:
        return False
    return True


def campaign_note(command: str, option: str, survey: Path, year: int) -> str:
    """The line saying which campaign a survey option took when ``--year`` was not given."""
    return f"cwa {command}: {option} {survey}: campaign {year}, the latest (--year chooses another)"


HEIGHT_IRREGULARITY_LIMIT_MM = 500.0
"""Largest installation height offset a profile may hold [mm]: contact-wire height is
built to tens of millimetres, so larger values are a unit or column mistake."""


#: Header spellings of a height profile's columns (matched as a survey's are,
#: :mod:`cwa.headers`: "Position (m)", "Height offset [mm]").
HEIGHT_PROFILE_ALIASES = {
    "position_m": POSITION_ALIASES,
    "offset_mm": (
        "offset_mm",
        "offset",
        "height_offset_mm",
        "height_offset",
        "height_irregularity_mm",
        "height_irregularity",
        "irregularity_mm",
        "irregularity",
        "z_mm",
    ),
}
HEIGHT_PROFILE_UNITS = {"position_m": METRES, "offset_mm": MILLIMETRES}


def read_height_irregularity(path: Path | None, catenary=None):
    """Installation height irregularity from a CSV, Parquet or workbook table.

    Columns ``position_m`` (model positions [m], any order) and ``offset_mm`` (height
    of the wire underside [mm], positive = higher), under any header of
    :data:`HEIGHT_PROFILE_ALIASES`, a unit in brackets checked ("Offset (mm)"). The
    profile is zero outside its positions (:class:`cwa.sim.model.ContactOffset`);
    given ``catenary``, a profile that does not reach the modelled line at all is an
    error, since it would change nothing.
    """
    if path is None:
        return None
    import numpy as np

    from cwa.headers import map_columns, missing_column_message
    from cwa.sim.model import ContactOffset
    from cwa.tables import numeric_column, read_table, row_label

    path = Path(path)
    table = read_table(path, "one row per position")
    columns = [str(c) for c in table.columns]
    mapping = map_columns(path, columns, HEIGHT_PROFILE_ALIASES, HEIGHT_PROFILE_UNITS)
    headers = {canon: raw for raw, canon in mapping.items()}
    for wanted in ("position_m", "offset_mm"):
        if wanted not in headers:
            raise InputError(
                missing_column_message(
                    path, columns, wanted, HEIGHT_PROFILE_ALIASES, HEIGHT_PROFILE_UNITS
                )
                + " (expected position_m [m] and offset_mm [mm])"
            )
    if len(table) < 2:
        raise InputError(f"{path}: {len(table)} row(s); a height profile needs at least 2")
    x = numeric_column(path, table, headers["position_m"], "position_m [m]", False)
    z = numeric_column(path, table, headers["offset_mm"], "offset_mm [mm]", False)
    order = np.argsort(x, kind="stable")
    same = np.flatnonzero(np.diff(x[order]) == 0)
    if same.size:
        i, j = sorted(order[same[0] : same[0] + 2])
        raise InputError(
            f"{path}: {row_label(table, i)} and {row_label(table, j)}: "
            f"position {x[i]:g} m twice (expected one offset per position)"
        )
    big = np.abs(z) > HEIGHT_IRREGULARITY_LIMIT_MM
    if big.any():
        i = int(np.flatnonzero(big)[0])
        raise InputError(
            f"{path}: {row_label(table, i)}, column {headers['offset_mm']!r}: "
            f"{z[i]:g} mm is not a plausible height irregularity (expected millimetres, "
            f"within ±{HEIGHT_IRREGULARITY_LIMIT_MM:g} mm)"
        )
    if 0 < np.max(np.abs(z)) < 0.1:
        raise InputError(
            f"{path}: column {headers['offset_mm']!r}: values of at most "
            f"{np.max(np.abs(z)):.4f} look like metres; expected millimetres"
        )
    if catenary is not None and (x.max() <= 0 or x.min() >= catenary.length_m):
        raise InputError(
            f"{path}: positions {x.min():g} to {x.max():g} m miss the modelled line "
            f"(0 to {catenary.length_m:g} m); position_m is a model position"
        )
    return ContactOffset(x[order], z[order])


def add_height_irregularity_arguments(p) -> None:
    """``--height-irregularity`` and ``--irregularity-seed``."""
    p.add_argument(
        "--height-irregularity",
        default="none",
        help="installation height irregularity of the line: none, low, high, an RMS in mm "
        "(the profile of cwa.wear.irregularity) or a table (CSV, Parquet, .xlsx, .ods) with "
        "position_m (model positions) and offset_mm",
    )
    p.add_argument(
        "--irregularity-seed", type=int, default=0, help="seed of the low/high/RMS profile"
    )


def height_irregularity(choice: str, seed: int, catenary):
    """The ``--height-irregularity`` profile [mm] (or None) and a record of it."""
    import math

    from cwa.wear.irregularity import LEVEL_RMS_MM, installation_irregularity

    if seed < 0:  # numpy's generators take only non-negative seeds
        raise InputError(f"--irregularity-seed: must be a whole number >= 0, got {seed}")
    if choice == "none":
        return None, {"kind": "none"}
    kind, rms = choice, LEVEL_RMS_MM.get(choice)
    if rms is None:
        try:
            kind, rms = "rms", float(choice)
        except ValueError:
            pass  # not a number: a file
        else:
            if not (math.isfinite(rms) and rms >= 0):
                raise InputError(f"--height-irregularity: an RMS must be >= 0 mm, got {choice}")
    if rms is not None:
        profile = installation_irregularity(catenary.length_m, catenary.span_m, rms, seed=seed)
        return profile, {"kind": kind, "rms_mm": rms, "seed": seed}
    path = Path(choice)
    if not path.is_file():
        raise InputError(
            f"--height-irregularity {choice}: neither none, low, high, an RMS in mm nor an "
            "existing file"
        )
    return read_height_irregularity(path, catenary), {"kind": "file", "path": str(path)}


def traffic_speeds(speed_kmh: float, spread_kmh: float, speed_count: int):
    """``--speed-kmh``, ``--speed-spread-kmh`` and ``--speed-count`` as a SpeedDistribution."""
    import math

    from cwa.wear.traffic import speed_spread

    if not (math.isfinite(speed_kmh) and speed_kmh > 0):
        raise InputError(f"--speed-kmh: must be a positive number of km/h, got {speed_kmh:g}")
    if not (math.isfinite(spread_kmh) and 0 <= spread_kmh < speed_kmh):
        raise InputError(
            f"--speed-spread-kmh: must lie in [0, {speed_kmh:g}) km/h (below --speed-kmh), "
            f"got {spread_kmh:g}"
        )
    if speed_count < 3 or speed_count % 2 == 0:
        raise InputError(f"--speed-count: must be an odd number >= 3, got {speed_count}")
    return speed_spread(speed_kmh, spread_kmh, speed_count)
