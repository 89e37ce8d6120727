"""Setting up a simulation case from the command line (shared by simulate, evolve, compare).

Not a sub-command: helpers that turn ``--preset``/``--config``, a survey's thickness
loss and a height-irregularity file into the simulator's objects, with one-line
:class:`cwa.errors.InputError` messages.
"""

from __future__ import annotations

from pathlib import Path

from cwa.errors import InputError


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
    p.add_argument("--year", type=int, default=None, help=f"survey campaign used with {option}")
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
    """The survey's thickness loss (nominal − average) as a contact offset, or None.

    Parameters
    ----------
    survey, year : the survey file and campaign (both or neither).
    catenary : the line; its analysed section must be covered by the survey.
    survey_offset_m : model position of the survey's 0 m [m]; default the start of the
        analysed section (REFERENCE.md §5).
    section, wire : which series of the survey, when it holds several.
    option : the option naming the survey, for the messages.
    """
    if survey is None:
        if year is not None:
            raise InputError(f"--year needs {option} SURVEY")
        return None
    if year is None:
        raise InputError(f"{option} needs --year Y (the campaign to use)")
    from cwa.sim.offsets import check_coverage, wear_offset_from_survey
    from cwa.survey import read_survey

    offset_m = catenary.analysed_section_m[0] if survey_offset_m is None else survey_offset_m
    loss = wear_offset_from_survey(
        read_survey(survey),
        year,
        catenary.nominal_thickness_mm,
        offset_m,
        section=section,
        wire=wire,
    )
    check_coverage(loss, catenary.analysed_section_m)
    return loss


def read_height_irregularity(path: Path | None):
    """Installation height irregularity from a CSV of position_m [m] and offset_mm [mm]."""
    if path is None:
        return None
    import pandas as pd

    from cwa.sim.model import ContactOffset

    try:
        df = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read as CSV ({exc})") from None
    missing = [c for c in ("position_m", "offset_mm") if c not in df.columns]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}")
    try:
        x = pd.to_numeric(df["position_m"]).to_numpy(float)
        z = pd.to_numeric(df["offset_mm"]).to_numpy(float)
    except ValueError:
        raise InputError(f"{path}: position_m and offset_mm must be numbers") from None
    return ContactOffset(x, z)


def add_height_irregularity_arguments(p) -> None:
    """``--height-irregularity`` and ``--irregularity-seed``."""
    p.add_argument(
        "--height-irregularity",
        default="none",
        help="installation height irregularity of the line: none, low, high, an RMS in mm "
        "(the profile of cwa.wear.irregularity) or a CSV file with position_m (model "
        "positions) and offset_mm",
    )
    p.add_argument(
        "--irregularity-seed", type=int, default=0, help="seed of the low/high/RMS profile"
    )


def height_irregularity(choice: str, seed: int, catenary):
    """The ``--height-irregularity`` profile [mm] (or None) and a record of it."""
    import math

    from cwa.wear.irregularity import LEVEL_RMS_MM, installation_irregularity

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
    return read_height_irregularity(path), {"kind": "file", "path": str(path)}


def traffic_speeds(speed_kmh: float, spread_kmh: float, speed_count: int):
    """``--speed-kmh``, ``--speed-spread-kmh`` and ``--speed-count`` as a SpeedDistribution."""
    import math

    from cwa.wear.evolution import speed_spread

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
