"""``cwa simulate``: pantograph–catenary simulation with EN 50318 statistics."""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
from pathlib import Path

from cwa.commands._case import (
    add_case_arguments,
    add_survey_arguments,
    campaign_note,
    load_case,
    read_height_irregularity,
    survey_thickness_loss,
)
from cwa.errors import InputError

HELP = "Simulate pantograph-catenary interaction (EN 50318 statistics, optional wear offsets)."

_FORMATS = (".csv", ".parquet")


def add_arguments(p) -> None:
    add_case_arguments(p)
    p.add_argument("--speed-kmh", type=float, default=None, help="train speed [km/h]")
    add_survey_arguments(p, "--wear", "thickness survey for the wear offset")
    p.add_argument(
        "--height-irregularity",
        type=Path,
        default=None,
        help="table (CSV, Parquet, .xlsx, .ods) with position_m and offset_mm: installation "
        "height irregularity (model positions; positive = wire underside higher)",
    )
    p.add_argument("--out", type=Path, default=None, help="forces file, .csv or .parquet")
    p.add_argument("--json", action="store_true", help="print the results as JSON on stdout")
    p.add_argument("--pantographs", type=int, default=1, choices=(1, 2), help="1 or 2")
    p.add_argument(
        "--trailing-distance-m", type=float, default=200.0, help="second pantograph behind [m]"
    )
    p.add_argument("--reverse", action="store_true", help="traffic toward decreasing position")
    p.add_argument(
        "--output-spacing-m", type=float, default=0.05, help="travel between samples [m]"
    )
    p.add_argument(
        "--time-step-s",
        type=float,
        default=None,
        help="largest time step [s] (default: one step per output sample)",
    )
    p.add_argument("--element-length-m", type=float, default=None, help="largest element [m]")
    p.add_argument(
        "--contact-stiffness-n-per-m", type=float, default=50_000.0, help="penalty K_c [N/m]"
    )


def _finite_positive(name: str, value: float | None) -> None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise InputError(f"--{name}: must be a positive number, got {value:g}")


def _settings(args, preset):
    from cwa.sim.model import RunSettings

    for name in ("speed_kmh", "output_spacing_m", "time_step_s", "element_length_m"):
        _finite_positive(name.replace("_", "-"), getattr(args, name))
    speed = args.speed_kmh if args.speed_kmh is not None else (preset.speed_kmh if preset else None)
    if speed is None:
        raise InputError("give --speed-kmh (no preset to take the speed from)")
    steps = 1
    if args.time_step_s is not None:
        needed = args.output_spacing_m / (speed / 3.6)
        if args.time_step_s > needed * (1 + 1e-9):
            raise InputError(
                f"--time-step-s {args.time_step_s:g} s cannot resolve the output: one sample "
                f"every {args.output_spacing_m:g} m at {speed:g} km/h needs dt ≤ {needed:.3g} s"
            )
        steps = math.ceil(needed / args.time_step_s - 1e-9)
    element = args.element_length_m
    per_interval = 0
    if element is None:
        element = preset.element_length_m if preset else 0.25
        per_interval = preset.elements_per_interval if preset else 0
    return RunSettings(
        speed_kmh=speed,
        output_spacing_m=args.output_spacing_m,
        steps_per_output=steps,
        element_length_m=element,
        elements_per_interval=per_interval,
        contact_stiffness_n_per_m=args.contact_stiffness_n_per_m,
        n_pantographs=args.pantographs,
        trailing_distance_m=args.trailing_distance_m,
        reverse=args.reverse,
    )


def _write_table(df, path: Path) -> None:
    """Write atomically: a failure leaves no partial file behind."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        if path.suffix.lower() == ".csv":
            df.to_csv(tmp, index=False)
        else:
            df.to_parquet(tmp, index=False)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run(args) -> int:
    if args.out is not None and args.out.suffix.lower() not in _FORMATS:
        raise InputError(f"--out {args.out}: the forces file must end in .csv or .parquet")
    if args.out is not None:
        from cwa.outputs import check_not_an_input

        check_not_an_input(args.out, (args.wear, args.config, args.height_irregularity))
    _finite_positive("trailing-distance-m", args.trailing_distance_m)
    _finite_positive("contact-stiffness-n-per-m", args.contact_stiffness_n_per_m)
    preset, catenary, pantograph = load_case(args.preset, args.config)
    settings = _settings(args, preset)
    wear, year = survey_thickness_loss(
        args.wear, args.year, catenary, args.survey_offset_m, args.section, args.wire
    )
    if wear is not None and args.year is None:
        print(campaign_note("simulate", "--wear", args.wear, year), file=sys.stderr)
    # with a survey's wear, the forces are also given in the survey's positions, so that
    # they can be laid over it (REFERENCE.md §5: its 0 m at the analysed section's start)
    origin_m = None
    if wear is not None:
        origin_m = (
            catenary.analysed_section_m[0] if args.survey_offset_m is None else args.survey_offset_m
        )
    irregularity = read_height_irregularity(args.height_irregularity, catenary)

    from cwa.sim.run import simulate

    result = simulate(
        catenary, pantograph, settings, wear_offset=wear, height_irregularity=irregularity
    )
    per_pan = [
        {
            "statistics": result.statistics(p).to_dict(),
            "statistics_raw": result.statistics(p, filtered=False).to_dict(),
        }
        for p in range(result.n_pantographs)
    ]
    summary = {
        "catenary": catenary.name,
        "pantograph": pantograph.name,
        "speed_kmh": settings.speed_kmh,
        "analysed_section_m": list(catenary.analysed_section_m),
        "wear": None
        if wear is None
        else {"survey": str(args.wear), "year": year, "survey_origin_m": origin_m},
        **per_pan[0],
        "timing": result.timing,
        "solver": result.solver,
    }
    if result.n_pantographs > 1:
        summary["pantographs"] = per_pan
    if args.out is not None:
        forces = result.forces()
        if origin_m is not None:
            forces.insert(1, "survey_position_m", forces["position_m"] - origin_m)
        _write_table(forces, args.out)
    if args.json:
        json.dump(summary, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        s = summary["statistics"]
        t = result.timing
        print(
            f"{catenary.name} at {settings.speed_kmh:g} km/h, 0-20 Hz force over "
            f"{catenary.analysed_section_m[0]:g}-{catenary.analysed_section_m[1]:g} m: "
            f"mean {s['mean_n']:.1f} N, SD {s['std_n']:.1f} N, max {s['max_n']:.1f} N, "
            f"min {s['min_n']:.1f} N, contact loss {s['contact_loss_percent']:.2f} %, "
            f"uplift at support {s['max_uplift_at_support_mm']:.1f} mm; "
            f"{t['simulated_s']:.1f} s simulated in {t['wall_s']:.1f} s "
            f"({t['realtime_factor']:.1f}x real time)"
        )
    return 0
