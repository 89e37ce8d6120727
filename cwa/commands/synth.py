"""``cwa synth``: a synthetic thickness survey from a truth model with hidden effects.

Writes the survey ``--out`` (CSV, or Parquet when the name ends in ``.parquet``; long
format ``year, position_m, avg_thickness_mm, min_thickness_mm``, survey 0 m at the start
of the analysed section) and beside it the truth sidecar ``<stem>.truth.json``: the
noise-free average and minimum thickness loss of every campaign on the true bins, the
effects and their parameters, the speeds, directions, uplift, current, traffic, seed
and campaign offsets. See :mod:`cwa.truth` for the truth model and :mod:`cwa.synth`
for the artefacts.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

from cwa.commands._case import add_case_arguments, load_case, mesh_settings
from cwa.commands._progress import simulation_progress
from cwa.commands._workers import add_workers_argument, checked_workers
from cwa.errors import InputError
from cwa.outputs import check_folder_path

HELP = "Generate a synthetic thickness survey (with its truth) from a truth model."

_SUFFIXES = (".csv", ".parquet")


def add_arguments(p) -> None:
    p.add_argument(
        "--truth-effects",
        required=True,
        help="wear terms of the truth, comma-separated catalogue names (e.g. mechanical,arcing)",
    )
    add_case_arguments(p, "named case, e.g. dutch-1.5kv")
    p.add_argument("--speed-kmh", type=float, required=True, help="nominal speed v [km/h]")
    p.add_argument(
        "--speed-spread-kmh",
        type=float,
        default=0.0,
        help="half-range D [km/h]: the truth draws its speeds inside v-D … v+D (default 0)",
    )
    p.add_argument("--years", type=int, required=True, help="campaigns, one after every year")
    traffic = p.add_mutually_exclusive_group()
    traffic.add_argument("--passes-per-day", type=float, help="pantograph passes a day")
    traffic.add_argument("--passes-per-year", type=float, help="pantograph passes a year")
    p.add_argument(
        "--current-a",
        type=float,
        default=None,
        help="nominal current collected by each pantograph [A]",
    )
    p.add_argument(
        "--truth-second-pantograph",
        action="store_true",
        help="trains raise a second pantograph 200 m behind the first",
    )
    p.add_argument(
        "--truth-reverse-share",
        type=float,
        default=0.0,
        help="share of the passes running toward decreasing position (default 0)",
    )
    p.add_argument(
        "--truth-arc-k3-factor",
        type=float,
        default=None,
        help="factor on k3 of the arc term in the truth (default 1e6, see cwa.truth)",
    )
    p.add_argument(
        "--truth-point-mass",
        action="append",
        default=[],
        metavar="POSITION_M:MASS_KG",
        help="a concentrated mass on the contact wire in the truth, at a survey position "
        "[m] (repeatable), e.g. 312.5:8",
    )
    p.add_argument(
        "--truth-steady-arm-mass-kg",
        type=float,
        default=0.0,
        help="mass added at every steady arm in the truth [kg] (default 0)",
    )
    p.add_argument(
        "--truth-presag-m",
        type=float,
        default=None,
        help="pre-sag of the contact wire at midspan as built in the truth [m] (default: "
        "the catenary's design)",
    )
    p.add_argument(
        "--truth-height-irregularity-mm",
        type=float,
        default=0.0,
        help="RMS of the line's installation height irregularity [mm] (the documented "
        "profile; give cwa compare the same with --height-irregularity RMS)",
    )
    p.add_argument("--first-year", type=int, default=2021, help="year of the first campaign")
    p.add_argument("--seed", type=int, required=True, help="seed of every random draw")
    p.add_argument(
        "--output-spacing-m", type=float, default=0.05, help="travel between samples [m]"
    )
    p.add_argument("--element-length-m", type=float, default=None, help="largest element [m]")
    add_workers_argument(p, "running the speeds of a year")
    p.add_argument("--quiet", action="store_true", help="no summary on the terminal")
    p.add_argument("--out", type=Path, required=True, help="survey file (.csv or .parquet)")


def _point_mass(text: str) -> tuple[float, float]:
    position, sep, mass = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return float(position), float(mass)
    except ValueError:
        raise InputError(
            f"--truth-point-mass {text!r}: expected POSITION_M:MASS_KG, e.g. 312.5:8"
        ) from None


def truth_path(survey_path: Path) -> Path:
    """The truth sidecar beside a survey file: ``survey.csv`` → ``survey.truth.json``."""
    return survey_path.with_name(survey_path.stem + ".truth.json")


def run(args) -> int:
    from cwa.synth import synthesize_survey
    from cwa.truth import ARC_K3_FACTOR, TruthSettings, truth_terms
    from cwa.wear.traffic import passes_per_month

    out = args.out
    if out.suffix.lower() not in _SUFFIXES:
        raise InputError(f"--out {out}: the survey file must end in .csv or .parquet")
    check_folder_path(out)
    checked_workers(args.workers)
    if args.years < 1:
        raise InputError(f"--years: must be at least 1, got {args.years}")
    if args.current_a is not None and not (math.isfinite(args.current_a) and args.current_a >= 0):
        raise InputError(f"--current-a: the current must be >= 0 A, got {args.current_a:g}")
    monthly = passes_per_month(args.passes_per_day, args.passes_per_year)
    names = tuple(n.strip() for n in args.truth_effects.split(",") if n.strip())
    arc_factor = ARC_K3_FACTOR if args.truth_arc_k3_factor is None else args.truth_arc_k3_factor
    truth_terms(names)
    masses = tuple(_point_mass(text) for text in args.truth_point_mass)
    truth = TruthSettings(
        effects=names,
        speed_kmh=args.speed_kmh,
        years=args.years,
        passes_per_month=monthly,
        speed_spread_kmh=args.speed_spread_kmh,
        current_a=args.current_a,
        second_pantograph=args.truth_second_pantograph,
        reverse_share=args.truth_reverse_share,
        arc_k3_factor=arc_factor,
        point_masses=masses,
        steady_arm_mass_kg=args.truth_steady_arm_mass_kg,
        presag_m=args.truth_presag_m,
        height_irregularity_rms_mm=args.truth_height_irregularity_mm,
        first_year=args.first_year,
    )
    preset, catenary, pantograph = load_case(args.preset, args.config)
    run_settings = mesh_settings(
        preset, args.speed_kmh, args.output_spacing_m, args.element_length_m
    )

    start = time.perf_counter()
    with simulation_progress("synth", quiet=args.quiet) as update:
        result = synthesize_survey(
            catenary,
            pantograph,
            run_settings,
            truth,
            seed=args.seed,
            max_workers=args.workers,
            progress=update,
        )
    record = result.truth.to_dict()
    record["preset"] = args.preset
    record["config"] = None if args.config is None else str(args.config)
    record["survey_file"] = out.name

    sidecar = truth_path(out)
    # the folder is made only now, so that a truth refused above leaves nothing behind;
    # the files are written under temporary names first, so a failure leaves no partial
    # survey
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp_survey = out.with_name(out.name + ".tmp")
    tmp_truth = sidecar.with_name(sidecar.name + ".tmp")
    try:
        if out.suffix.lower() == ".csv":
            result.survey.to_csv(tmp_survey, index=False)
        else:
            result.survey.to_parquet(tmp_survey, index=False)
        tmp_truth.write_text(json.dumps(record, indent=1) + "\n")
        tmp_survey.replace(out)
        tmp_truth.replace(sidecar)
    finally:
        for tmp in (tmp_survey, tmp_truth):
            tmp.unlink(missing_ok=True)
    if not args.quiet:
        for message in record["warnings"]:
            print(f"cwa synth: warning: {message}", file=sys.stderr)
        loss = result.truth.avg_loss_mm.mean(axis=1)
        print(
            f"cwa synth: {len(result.survey)} rows, campaigns "
            f"{', '.join(str(y) for y in result.truth.years)}; truth effects {', '.join(names)}; "
            f"mean loss {loss[-1]:.3f} mm after {args.years} "
            f"{'year' if args.years == 1 else 'years'}"
        )
        print(f"  written {out} and {sidecar} in {time.perf_counter() - start:.1f} s")
    return 0
