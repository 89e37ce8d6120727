"""``cwa evolve``: contact-wire wear evolution over months of traffic (seed Fig. 10).

Writes into ``--out``: ``history.csv`` (one row per state: months, passes, worn area
and thickness under suspension and at midspan, thinnest bin), ``profiles.csv`` (the
analysed section bin by bin at every state: location class, worn area, thickness,
worn area per pass), Parquet instead with ``--format parquet``; the figures
``worn_area.png`` and ``thickness_profiles.png``; and ``summary.json`` (values at
the end, ``months_to_threshold``, the fitted-range warnings). Results are per contact
wire. See :mod:`cwa.wear.evolution` for the loop and its conventions.

Started from a survey (``--survey``), the wear bins are the survey's own bins (when they
have the bin length asked for) and the outputs give the survey's positions beside the
model's: ``survey_position_m`` in ``profiles``, ``min_thickness_survey_position_m`` and
``initial_state.survey_origin_m`` (the model position of the survey's 0 m) in
``summary.json``, and the profile figure drawn against them.
"""

from __future__ import annotations

import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from cwa.commands._case import (
    add_case_arguments,
    add_height_irregularity_arguments,
    add_survey_arguments,
    campaign_note,
    height_irregularity,
    load_case,
    mesh_settings,
    survey_thickness_loss,
    traffic_speeds,
)
from cwa.commands._progress import simulation_progress
from cwa.commands._workers import add_workers_argument, checked_workers
from cwa.errors import InputError
from cwa.outputs import CSV_FLOAT_FORMAT

HELP = "Evolve contact-wire wear over months of traffic (simulate, wear per pass, repeat)."

_FORMATS = ("csv", "parquet")


def add_arguments(p) -> None:
    add_case_arguments(p, "named case, e.g. c440-3kv")
    p.add_argument("--speed-kmh", type=float, default=None, help="nominal speed v [km/h]")
    p.add_argument(
        "--speed-spread-kmh",
        type=float,
        default=0.0,
        help="half-range D: passes at v-D, v, v+D, equally weighted (default 0: one speed)",
    )
    p.add_argument(
        "--speed-count",
        type=int,
        default=3,
        help="speeds evenly spread from v-D to v+D, odd (default 3, as the seed did)",
    )
    p.add_argument(
        "--current-a", type=float, required=True, help="current collected by each pantograph [A]"
    )
    traffic = p.add_mutually_exclusive_group(required=True)
    traffic.add_argument("--passes-per-day", type=float, help="pantograph passes a day")
    traffic.add_argument("--passes-per-year", type=float, help="pantograph passes a year")
    p.add_argument(
        "--interval-months", type=float, default=2.0, help="interval of constant wear rate"
    )
    p.add_argument("--months", type=float, required=True, help="horizon [months]")
    add_survey_arguments(p, "--survey", "thickness survey: initial state")
    add_height_irregularity_arguments(p)
    p.add_argument(
        "--contact-wires",
        type=int,
        default=None,
        help="contact wires modelled as one (default: 2 for c440-3kv, else 1)",
    )
    p.add_argument(
        "--threshold-mm",
        type=float,
        default=None,
        help="replacement threshold [mm] (default: that of the catenary's wire type)",
    )
    p.add_argument(
        "--continue-after-threshold",
        action="store_true",
        help="run to the horizon even when the threshold is reached",
    )
    p.add_argument("--bin-length-m", type=float, default=0.5, help="wear bins [m]")
    p.add_argument(
        "--output-spacing-m", type=float, default=0.05, help="travel between samples [m]"
    )
    p.add_argument("--element-length-m", type=float, default=None, help="largest element [m]")
    p.add_argument(
        "--format", choices=_FORMATS, default="csv", help="tables as CSV (default) or Parquet"
    )
    add_workers_argument(p, "running the speeds of an interval")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument(
        "--quiet", action="store_true", help="no progress, warnings or summary on the terminal"
    )


def _irregularity(args, catenary):
    return height_irregularity(args.height_irregularity, args.irregularity_seed, catenary)


def _write_table(df, path: Path, fmt: str) -> None:
    if fmt == "csv":
        df.to_csv(path, index=False, float_format=CSV_FLOAT_FORMAT)
    else:
        df.to_parquet(path, index=False)


def _survey_bins_start(initial, line_length_m: float, bin_length_m: float) -> float:
    """Where the wear bins start [m] so that they are the survey's own bins.

    ``initial`` is the survey's loss as a contact offset, its end values held out to the
    line's ends (:func:`cwa.sim.offsets.wear_offset`). Bins of another length than the
    survey's start at 0 m.
    """
    from cwa.wear.evolution import bins_centred_on

    x = initial.position_m
    x = x[(x > 0.0) & (x < line_length_m)]
    if x.size < 2 or abs(float(np.median(np.diff(x))) - bin_length_m) > 1e-6:
        return 0.0
    return bins_centred_on(x, bin_length_m)


def _none_if_nan(value: float) -> float | None:
    return None if not math.isfinite(value) else float(value)


def _mm2(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3f} mm²"


def run(args) -> int:
    from cwa.wear.evolution import EvolutionSettings, evolve_wear, interval_ends_months
    from cwa.wear.terms import ExtrapolationWarning
    from cwa.wear.traffic import passes_per_month

    if not (math.isfinite(args.current_a) and args.current_a >= 0):
        raise InputError(f"--current-a: the current must be >= 0 A, got {args.current_a:g}")
    checked_workers(args.workers)
    monthly = passes_per_month(args.passes_per_day, args.passes_per_year)
    # checked here, before any output: an interval longer than the horizon is an error
    interval_ends_months(args.interval_months, args.months)
    preset, catenary, pantograph = load_case(args.preset, args.config)
    speed = args.speed_kmh if args.speed_kmh is not None else (preset.speed_kmh if preset else None)
    if speed is None:
        raise InputError("give --speed-kmh (no preset to take the speed from)")
    speeds = traffic_speeds(speed, args.speed_spread_kmh, args.speed_count)
    if args.bin_length_m is not None and not (
        math.isfinite(args.bin_length_m) and args.bin_length_m > 0
    ):
        raise InputError(f"--bin-length-m: must be a positive number, got {args.bin_length_m:g}")
    run_settings = mesh_settings(preset, speed, args.output_spacing_m, args.element_length_m)
    wires = args.contact_wires
    if wires is None:
        wires = catenary.contact_wires
    elif wires < 1:
        raise InputError(f"--contact-wires: must be a whole number >= 1, got {wires}")
    initial, year = survey_thickness_loss(
        args.survey,
        args.year,
        catenary,
        args.survey_offset_m,
        args.section,
        args.wire,
        option="--survey",
    )
    if initial is not None and args.year is None and not args.quiet:
        print(campaign_note("evolve", "--survey", args.survey, year), file=sys.stderr)
    # a wire started from a survey is reported in the survey's positions as well, so that
    # its thin spots are found where the survey has them (REFERENCE.md §5)
    survey_origin_m, bin_start_m = None, 0.0
    if initial is not None:
        survey_origin_m = (
            catenary.analysed_section_m[0] if args.survey_offset_m is None else args.survey_offset_m
        )
        bin_start_m = _survey_bins_start(initial, catenary.length_m, args.bin_length_m)
    evolution = EvolutionSettings(
        speeds=speeds,
        total_current_a=args.current_a,
        passes_per_month=monthly,
        interval_months=args.interval_months,
        horizon_months=args.months,
        wires_per_contact=wires,
        bin_length_m=args.bin_length_m,
        bin_start_m=bin_start_m,
        threshold_mm=args.threshold_mm,
        stop_at_threshold=not args.continue_after_threshold,
    )
    irregularity, irregularity_info = _irregularity(args, catenary)

    from cwa.outputs import output_folder

    inputs = [p for p in (args.survey, args.config) if p is not None]
    if irregularity_info["kind"] == "file":
        inputs.append(Path(irregularity_info["path"]))
    parameters = {
        k: (str(v) if isinstance(v, Path) else v)
        for k, v in vars(args).items()
        if not k.startswith("_") and k != "command"
    }
    start = time.perf_counter()
    with output_folder(args.out, "evolve", inputs, parameters) as folder:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ExtrapolationWarning)
            with simulation_progress("evolve", quiet=args.quiet) as update:
                result = evolve_wear(
                    catenary,
                    pantograph,
                    run_settings,
                    evolution,
                    initial_thickness_loss=initial,
                    height_irregularity=irregularity,
                    max_workers=args.workers,
                    progress=update,
                )
        messages = list(dict.fromkeys(str(w.message) for w in caught))
        for message in [] if args.quiet else messages:
            print(f"cwa evolve: warning: {message}", file=sys.stderr)
        wall_s = time.perf_counter() - start

        history = result.history()
        profiles = result.profiles()
        if survey_origin_m is not None:
            profiles.insert(2, "survey_position_m", profiles["position_m"] - survey_origin_m)
        _write_table(profiles, folder / f"profiles.{args.format}", args.format)
        _write_table(history, folder / f"history.{args.format}", args.format)

        from cwa.report.evolution_figures import evolution_figures
        from cwa.report.figures import save_figures

        save_figures(evolution_figures(result, survey_origin_m), folder)

        last = history.iloc[-1]
        min_thickness = result.thickness_mm[-1].copy()
        min_thickness[~result.in_section] = math.inf
        thinnest_m = float(result.position_m[min_thickness.argmin()])
        summary = {
            "catenary": catenary.name,
            "pantograph": pantograph.name,
            "speeds_kmh": list(result.speeds_kmh),
            "speed_weights": list(result.speed_weights),
            "current_a": args.current_a,
            "contact_wires": wires,
            "passes_per_month": monthly,
            "interval_months": args.interval_months,
            "horizon_months": args.months,
            "end_months": float(last["months"]),
            "passes": float(last["passes"]),
            "initial_state": (
                {"survey": str(args.survey), "year": year, "survey_origin_m": survey_origin_m}
                if initial
                else "new wire"
            ),
            "height_irregularity": irregularity_info,
            "worn_area_mm2": {
                "suspension": _none_if_nan(last["worn_area_mm2_suspension"]),
                "midspan": _none_if_nan(last["worn_area_mm2_midspan"]),
            },
            "thickness_mm": {
                "suspension": _none_if_nan(last["thickness_mm_suspension"]),
                "midspan": _none_if_nan(last["thickness_mm_midspan"]),
            },
            "min_thickness_mm": float(last["min_thickness_mm"]),
            "min_thickness_position_m": thinnest_m,
            "min_thickness_survey_position_m": (
                # to the micrometre: the difference of two model positions carries float noise
                None if survey_origin_m is None else round(thinnest_m - survey_origin_m, 6)
            ),
            "threshold_mm": result.threshold_mm,
            "months_to_threshold": result.months_to_threshold,
            "warnings": messages,
            "wall_s": wall_s,
        }
        (folder / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")

    if args.quiet:
        return 0  # the warnings and the summary are in summary.json
    mtt = result.months_to_threshold
    n_speeds = len(result.speeds_kmh)
    if survey_origin_m is None:
        where = f"at {thinnest_m:.1f} m"
    else:
        where = f"at {thinnest_m - survey_origin_m:.1f} m of the survey"
    if mtt is None:
        reached = "not reached"
    elif mtt == 0:
        reached = "already reached by the wire as measured"
    else:
        reached = f"reached after {mtt:.1f} months"
    print(
        f"{catenary.name}, {n_speeds} speed{'' if n_speeds == 1 else 's'} around {speed:g} km/h, "
        f"{args.current_a:g} A, {monthly:g} passes a month, {result.months[-1]:g} months: "
        f"worn area {_mm2(summary['worn_area_mm2']['suspension'])} under suspension, "
        f"{_mm2(summary['worn_area_mm2']['midspan'])} at midspan; thinnest bin "
        f"{summary['min_thickness_mm']:.2f} mm (average thickness) {where}; threshold "
        f"{result.threshold_mm:g} mm {reached} ({wall_s:.0f} s); results in {args.out}"
    )
    return 0
