"""``cwa compare SURVEY``: the model against a thickness survey, where it fails and why.

Writes into ``--out``: ``diagnosis.json`` (baseline, noise floor, ranked candidates,
failures in survey metres, binarisation overlap per year pair, the error ladder,
residual statistics by location class, residual PSD peaks and correlations, where
each campaign was placed: ``alignment``),
``residual.csv`` (the held-out interval bin by bin: measured, predicted, residual,
simulated force, contact loss and current, and every effect's signature),
``ladder.csv``, the figures ``residual_along_line.png``, ``error_ladder.png`` and
``candidate_evidence.png`` (the residual against what the best candidates add), and
prints the findings in plain words. ``--effects mechanical,+arcing`` takes
``mechanical`` as the baseline and adds ``arcing``: the error ladder. See
:mod:`cwa.compare.run` for the procedure. ``--simulation-cache DIR`` keeps every
simulation for the next run (:mod:`cwa.compare.simulation_store`).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from cwa.commands._case import (
    add_case_arguments,
    add_height_irregularity_arguments,
    height_irregularity,
    load_case,
    mesh_settings,
    traffic_speeds,
)
from cwa.commands._offsets import (
    add_campaign_offset_argument,
    add_max_shift_argument,
    add_offset_uncertainty_argument,
    check_campaign_offsets,
    max_shift_from_args,
    offset_uncertainty_from_args,
    parse_campaign_offsets,
)
from cwa.commands._progress import simulation_progress
from cwa.commands._surveys import add_survey_files_argument, survey_label
from cwa.commands._workers import add_workers_argument, checked_workers
from cwa.errors import InputError

HELP = "Compare the wear model with a survey: error, failures, missing effects, error ladder."


def add_arguments(p) -> None:
    add_survey_files_argument(p)
    add_case_arguments(p, "named case, e.g. dutch-1.5kv")
    p.add_argument("--speed-kmh", type=float, default=None, help="nominal speed v [km/h]")
    p.add_argument(
        "--speed-spread-kmh",
        type=float,
        default=0.0,
        help="half-range D: base traffic at v-D, v, v+D (default 0: one speed)",
    )
    p.add_argument(
        "--speed-count",
        type=int,
        default=3,
        help="speeds evenly spread from v-D to v+D, odd (default 3; contact loss and arcing "
        "are sensitive to speed, and 5-7 average them better)",
    )
    traffic = p.add_mutually_exclusive_group()
    traffic.add_argument("--passes-per-day", type=float, help="pantograph passes a day")
    traffic.add_argument("--passes-per-year", type=float, help="pantograph passes a year")
    p.add_argument(
        "--current-a", type=float, default=None, help="current collected by each pantograph [A]"
    )
    p.add_argument(
        "--effects",
        default="mechanical",
        help="baseline effects, comma-separated; +name adds an effect (error ladder), "
        "e.g. mechanical,+arcing",
    )
    p.add_argument(
        "--effect-file",
        type=Path,
        action="append",
        default=[],
        help="Python file defining EFFECT or EFFECTS (repeatable)",
    )
    p.add_argument(
        "--survey-offset-m",
        type=float,
        default=None,
        help="model position of the survey's 0 m (default: start of the analysed section)",
    )
    p.add_argument(
        "--score-block-m",
        type=float,
        default=None,
        metavar="M",
        help="calibrate and score the mean loss of blocks of M metres (a whole number of "
        "the survey's bins) against the noise floor of block means, for features "
        "narrower than the survey resolves such as arc pits (default: every bin)",
    )
    p.add_argument(
        "--wire-profile",
        choices=("pits", "average"),
        default="pits",
        help="simulated wire: each campaign's bins with pits put back from the bin minima "
        "(default), or the bin averages joined by straight lines",
    )
    add_height_irregularity_arguments(p)
    p.add_argument("--section", default=None, help="survey section (if it holds several)")
    p.add_argument("--wire", default=None, help="survey wire (if it holds several)")
    p.add_argument(
        "--output-spacing-m", type=float, default=0.05, help="travel between samples [m]"
    )
    p.add_argument("--element-length-m", type=float, default=None, help="largest element [m]")
    add_workers_argument(p, "running the simulations")
    add_campaign_offset_argument(p)
    p.add_argument(
        "--reference-year",
        type=int,
        default=None,
        help="campaign the others are aligned to (default: the first); a later one where "
        "the first is a new, flat wire",
    )
    add_max_shift_argument(p)
    add_offset_uncertainty_argument(p)
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument(
        "--simulation-cache",
        type=Path,
        default=None,
        metavar="DIR",
        help="keep every simulation in DIR and take those run before from it: a rerun "
        "on the same survey and line with other effects simulates nothing again",
    )
    p.add_argument(
        "--quiet", action="store_true", help="no progress, warnings or summary on the terminal"
    )


def parse_effects(text: str) -> tuple[list[str], list[str]]:
    """Baseline and added effects of ``--effects`` (``a,b,+c,+d``)."""
    baseline, additions = [], []
    for raw in text.split(","):
        name = raw.strip()
        if not name:
            raise InputError(f"--effects {text!r}: an empty effect name")
        if name.startswith("+"):
            additions.append(name[1:].strip())
        elif additions:
            raise InputError(f"--effects {text!r}: baseline effects come before the +additions")
        else:
            baseline.append(name)
    if not baseline:
        raise InputError(f"--effects {text!r}: name at least one baseline effect")
    return baseline, additions


def _series(args):
    from cwa.analysis.alignment import align_survey
    from cwa.analysis.renewal import realigned_on_new_wire
    from cwa.survey import read_surveys

    survey = read_surveys(args.survey)
    offsets = parse_campaign_offsets(args.campaign_offset)
    years = set(int(y) for y in survey["year"])
    if args.reference_year is not None and args.reference_year not in years:
        listed = ", ".join(str(y) for y in sorted(years))
        raise InputError(f"--reference-year {args.reference_year}: not in the survey ({listed})")
    check_campaign_offsets(offsets, years, args.reference_year)
    aligned = align_survey(
        survey,
        reference_year=args.reference_year,
        max_shift_m=max_shift_from_args(args),
        known_shift_m=offsets,
    )
    chosen = [
        s
        for s in aligned
        if (args.section is None or s.section == args.section)
        and (args.wire is None or s.wire == args.wire)
    ]
    if not chosen:
        raise InputError(
            f"{survey_label(args.survey)}: no series for --section {args.section} "
            f"--wire {args.wire}"
        )
    if len(chosen) > 1:
        names = ", ".join(f"{s.section}/{s.wire}" for s in chosen)
        raise InputError(
            f"{survey_label(args.survey)} holds several series ({names}); give --section and --wire"
        )
    series = chosen[0]
    part = survey[(survey["section"] == series.section) & (survey["wire"] == series.wire)]
    series = realigned_on_new_wire(part, series)
    if series.years.size < 2 and series.replaced_years:
        old = ", ".join(str(y) for y in series.replaced_years)
        raise InputError(
            f"{survey_label(args.survey)}: the wire was renewed over the whole section before "
            f"{int(series.years[0])} ({old} measured the wire replaced), which leaves one "
            "campaign; a comparison needs at least two on the same wire"
        )
    if series.years.size < 2:
        held = ", ".join(str(int(y)) for y in series.years)
        raise InputError(
            f"{survey_label(args.survey)}: one campaign ({held}); a comparison needs at least "
            "two (the loss between them); give the other campaigns too, in the file or as "
            "more files"
        )
    return series


def _residual_table(comparison):
    import pandas as pd

    last = len(comparison.year_pairs) - 1
    predicted = comparison.final.result.predicted_mm[last]
    table = {
        "position_m": comparison.position_m,
        "location_class": comparison.location_class,
        "measured_mm": comparison.measured_mm[last],
        "predicted_mm": predicted,
        "residual_mm": comparison.residual_mm,
        **comparison.simulated,
    }
    for name, signature in comparison.signatures.items():
        table[f"signature_{name}_mm"] = signature[last]
    return pd.DataFrame(table)


def _ladder_table(comparison):
    import pandas as pd

    return pd.DataFrame(
        [
            {
                "step": i,
                "added": rung.added or "",
                "effects": "+".join(rung.effects),
                "rmse_mm": rung.result.scores.rmse_mm,
                "rmse_se_mm": rung.result.rmse_se_mm,
                "r2": rung.result.scores.r2,
                "noise_floor_mm": rung.result.scores.noise_floor_mm,
                "significant": "" if rung.verdict is None else rung.verdict.significant,
            }
            for i, rung in enumerate(comparison.ladder)
        ]
    )


def run(args) -> int:
    from cwa.compare.catalogue import load_effect_file
    from cwa.compare.run import compare_survey
    from cwa.compare.simulations import CompareCase
    from cwa.compare.summary import diagnosis_dict, summary_lines
    from cwa.wear.traffic import MONTHS_PER_YEAR, passes_per_month

    baseline, additions = parse_effects(args.effects)
    offset_uncertainty_m = offset_uncertainty_from_args(args)
    if args.current_a is not None and not (math.isfinite(args.current_a) and args.current_a >= 0):
        raise InputError(f"--current-a: the current must be >= 0 A, got {args.current_a:g}")
    checked_workers(args.workers)
    for name in ("output_spacing_m", "element_length_m"):
        value = getattr(args, name)
        if value is not None and not (math.isfinite(value) and value > 0):
            raise InputError(
                f"--{name.replace('_', '-')}: must be a positive number, got {value:g}"
            )
    from cwa.outputs import check_writable

    inputs = [p for p in (*args.survey, args.config, *args.effect_file) if p is not None]
    # before minutes of simulation, not after them
    check_writable(args.out, inputs)
    store = None
    if args.simulation_cache is not None:
        from cwa.compare.simulation_store import open_store

        store = open_store(args.simulation_cache, args.out, inputs)
    per_year = None
    if args.passes_per_day is not None or args.passes_per_year is not None:
        per_year = MONTHS_PER_YEAR * passes_per_month(args.passes_per_day, args.passes_per_year)
    extra = [e for path in args.effect_file for e in load_effect_file(path)]
    preset, catenary, pantograph = load_case(args.preset, args.config)
    speed = args.speed_kmh if args.speed_kmh is not None else (preset.speed_kmh if preset else None)
    if speed is None:
        raise InputError("give --speed-kmh (no preset to take the speed from)")
    speeds = traffic_speeds(speed, args.speed_spread_kmh, args.speed_count)
    settings = mesh_settings(preset, speed, args.output_spacing_m, args.element_length_m)
    case = CompareCase(
        catenary=catenary,
        pantograph=pantograph,
        run_settings=settings,
        speeds=speeds,
        passes_per_year=per_year,
        current_a=args.current_a,
        survey_offset_m=args.survey_offset_m,
        wires_per_contact=catenary.contact_wires,
        wire_profile=args.wire_profile,
        height_irregularity=height_irregularity(
            args.height_irregularity, args.irregularity_seed, catenary
        )[0],
    )
    series = _series(args)
    from cwa.compare.locations import model_position_m

    try:
        model_position_m(series.position_m, catenary, args.survey_offset_m)
    except InputError as exc:
        raise InputError(f"{survey_label(args.survey)}: {exc}") from None

    from cwa.compare.simulations import simulations_kept_in

    with simulations_kept_in(store), simulation_progress("compare", quiet=args.quiet) as update:
        comparison = compare_survey(
            series,
            case,
            baseline,
            additions,
            extra_effects=extra,
            max_workers=args.workers,
            progress=update,
            given_offset_uncertainty_m=offset_uncertainty_m,
            score_block_m=args.score_block_m,
        )

    from cwa.compare.locations import structure_positions
    from cwa.outputs import CSV_FLOAT_FORMAT, output_folder
    from cwa.report.compare_figures import compare_figures
    from cwa.report.figures import save_figures

    parameters = {
        k: (str(v) if isinstance(v, Path) else [str(x) for x in v] if isinstance(v, list) else v)
        for k, v in vars(args).items()
        if not k.startswith("_") and k != "command"
    }
    with output_folder(args.out, "compare", inputs, parameters) as folder:
        diagnosis = diagnosis_dict(comparison)
        # where each campaign was placed, and whether the user gave that offset
        diagnosis["alignment"] = {
            "reference_year": int(series.reference_year),
            "shift_m": {str(y): float(s) for y, s in series.shift_m.items()},
            "given_years": [int(y) for y in series.given_years],
        }
        (folder / "diagnosis.json").write_text(json.dumps(diagnosis, indent=2) + "\n")
        _residual_table(comparison).to_csv(
            folder / "residual.csv", index=False, float_format=CSV_FLOAT_FORMAT
        )
        _ladder_table(comparison).to_csv(
            folder / "ladder.csv", index=False, float_format=CSV_FLOAT_FORMAT
        )
        structure = structure_positions(catenary, args.survey_offset_m)
        save_figures(compare_figures(comparison, structure), folder)

    if args.quiet:
        return 0  # the warnings and the summary are in diagnosis.json
    for message in comparison.warnings:
        print(f"cwa compare: warning: {message}", file=sys.stderr)
    print("\n".join(summary_lines(comparison)))
    print(f"results in {args.out}")
    return 0
