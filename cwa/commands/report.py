"""``cwa report SURVEY``: the yearly report, as self-contained HTML and as PDF."""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import sys
import time
from pathlib import Path

from cwa.commands._offsets import (
    add_campaign_offset_argument,
    add_max_shift_argument,
    check_campaign_offsets,
)
from cwa.commands._surveys import add_survey_files_argument, survey_stem
from cwa.commands._workers import add_workers_argument, checked_workers
from cwa.errors import InputError

HELP = "Write the yearly report (report.html and report.pdf) of a thickness survey."


def add_arguments(p) -> None:
    from cwa.commands._case import add_height_irregularity_arguments
    from cwa.report.limits import DEFAULT_MAX_FIGURE_SERIES

    add_survey_files_argument(p)
    p.add_argument(
        "--year",
        type=int,
        default=None,
        help="report year (default the latest); only campaigns up to it are used",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default reports/<survey stem>/report-<year>/)",
    )
    p.add_argument("--wire-type", default="AC-100", help="EN 50149 wire type (default AC-100)")
    p.add_argument("--threshold-mm", type=float, default=None, help="replacement threshold [mm]")
    p.add_argument(
        "--planning-horizon-years",
        type=float,
        default=3.0,
        help="irregularities reaching the threshold within this horizon are 'plan'",
    )
    p.add_argument("--span-m", type=float, default=None, help="span length [m] for peak labels")
    p.add_argument(
        "--dropper-spacing-m", type=float, default=None, help="dropper spacing [m] for peak labels"
    )
    p.add_argument("--max-ar-order", type=int, default=100, help="largest AR order searched")
    p.add_argument(
        "--reference-year", type=int, default=None, help="campaign the others are aligned to"
    )
    add_campaign_offset_argument(p)
    add_max_shift_argument(p)
    p.add_argument(
        "--figures",
        type=int,
        default=DEFAULT_MAX_FIGURE_SERIES,
        metavar="N",
        help=f"figures for the N series needing most action (default {DEFAULT_MAX_FIGURE_SERIES}); "
        "the small multiples of the most urgent irregularities are always drawn",
    )
    model = p.add_argument_group(
        "model comparison (all four of --preset, --speed-kmh, --passes-per-*, --current-a "
        "add the section of cwa compare)"
    )
    model.add_argument(
        "--preset",
        default=None,
        help="catenary preset name; its span and dropper spacing also label the spectral "
        "peaks unless --span-m / --dropper-spacing-m are given",
    )
    model.add_argument("--speed-kmh", type=float, default=None, help="train speed [km/h]")
    traffic = model.add_mutually_exclusive_group()
    traffic.add_argument("--passes-per-day", type=float, default=None, help="pantograph passes")
    traffic.add_argument("--passes-per-year", type=float, default=None, help="pantograph passes")
    model.add_argument(
        "--current-a", type=float, default=None, help="current collected by each pantograph [A]"
    )
    model.add_argument(
        "--speed-spread-kmh",
        type=float,
        default=None,
        help="half-range of the traffic's speeds [km/h]: three speeds v−Δ, v, v+Δ "
        "(default one speed)",
    )
    add_height_irregularity_arguments(model)
    model.add_argument(
        "--simulation-cache",
        type=Path,
        default=None,
        metavar="DIR",
        help="keep the comparison's simulations in DIR and take those run before from it "
        "(the folder of cwa compare --simulation-cache serves both)",
    )
    add_workers_argument(p, "analysing series and running the model comparison's simulations")
    p.add_argument("--quiet", action="store_true", help="no progress or summary on the terminal")


def _model_request(args: argparse.Namespace) -> dict | None:
    """The model options given, keyed by option, checked before any work is done."""
    names = ("preset", "speed_kmh", "passes_per_day", "passes_per_year", "current_a")
    given = {n: getattr(args, n) for n in names if getattr(args, n) is not None}
    for name in names[1:]:
        if name in given and not given[name] > 0:
            raise InputError(f"--{name.replace('_', '-')}: must be positive, got {given[name]:g}")
    if args.speed_spread_kmh is not None:
        given["speed_spread_kmh"] = args.speed_spread_kmh
    if args.height_irregularity != "none":
        given["height_irregularity"] = args.height_irregularity
        given["irregularity_seed"] = args.irregularity_seed
    if given and "preset" not in given:
        raise InputError(
            "--speed-kmh, --passes-per-*, --current-a, --speed-spread-kmh, "
            "--height-irregularity: need --preset NAME"
        )
    if "preset" in given:
        from cwa.commands._case import height_irregularity, traffic_speeds
        from cwa.sim.presets import get_preset

        try:
            preset = get_preset(given["preset"])
        except InputError as exc:
            raise InputError(f"--preset: {exc}") from None
        if "speed_kmh" in given and "speed_spread_kmh" in given:
            traffic_speeds(given["speed_kmh"], given["speed_spread_kmh"], 3)
        elif "speed_spread_kmh" in given:
            raise InputError("--speed-spread-kmh: needs --speed-kmh")
        height_irregularity(args.height_irregularity, args.irregularity_seed, preset.catenary)
    return {f"--{k.replace('_', '-')}": v for k, v in given.items()} or None


def _restricted(survey, year: int | None):
    """The survey up to the report year (default the latest), with that year."""
    years = sorted(int(y) for y in set(survey["year"]))
    if year is None:
        year = years[-1]
    if year not in years:
        raise InputError(
            f"--year {year}: no campaign in the survey that year (campaigns: "
            f"{', '.join(map(str, years))})"
        )
    kept = survey[survey["year"] <= year].reset_index(drop=True)
    kept.attrs.update(survey.attrs)
    return kept, year, tuple(years)


def _comparison(findings, request: dict | None, store=None, quiet: bool = False, workers: int = 2):
    """``cwa compare`` on the first series when the request is complete, else (None, None).

    ``store`` (:class:`cwa.compare.simulation_store.SimulationStore`) keeps the
    simulations for the next run; a progress bar shows them unless ``quiet``; ``workers``
    processes run them.
    """
    # The request is keyed by option ("--speed-kmh"), as the appendix shows it.
    request = {k.lstrip("-").replace("-", "_"): v for k, v in (request or {}).items()}
    needed = ("preset", "speed_kmh", "current_a")
    if any(k not in request for k in needed):
        return None, None
    if "passes_per_day" not in request and "passes_per_year" not in request:
        return None, None
    series = findings[0].aligned
    if series.years.size < 2:
        return None, None
    from cwa.commands._case import height_irregularity
    from cwa.commands._progress import simulation_progress
    from cwa.compare.locations import structure_positions
    from cwa.compare.run import compare_survey
    from cwa.compare.simulations import CompareCase, simulations_kept_in
    from cwa.sim.presets import get_preset
    from cwa.wear.traffic import MONTHS_PER_YEAR, passes_per_month, speed_spread

    preset = get_preset(request["preset"])
    speed = float(request["speed_kmh"])
    irregularity, _ = height_irregularity(
        request.get("height_irregularity", "none"),
        int(request.get("irregularity_seed", 0)),
        preset.catenary,
    )
    per_year = MONTHS_PER_YEAR * passes_per_month(
        request.get("passes_per_day"), request.get("passes_per_year")
    )
    case = CompareCase(
        catenary=preset.catenary,
        pantograph=preset.pantograph,
        run_settings=preset.settings(speed),
        speeds=speed_spread(speed, float(request.get("speed_spread_kmh", 0.0))),
        passes_per_year=per_year,
        current_a=float(request["current_a"]),
        survey_offset_m=None,
        wires_per_contact=preset.catenary.contact_wires,
        height_irregularity=irregularity,
    )
    with simulations_kept_in(store), simulation_progress("report", quiet=quiet) as update:
        comparison = compare_survey(
            series, case, ["mechanical"], (), max_workers=workers, progress=update
        )
    return comparison, structure_positions(preset.catenary, None)


def run(args) -> int:
    from cwa.analyze import analyze_survey
    from cwa.commands.analyze import analysis_settings_from_args, print_cautions
    from cwa.outputs import check_writable, output_folder, sha256_of
    from cwa.report.content import build_report
    from cwa.report.document import ReportInput
    from cwa.report.html import render_html
    from cwa.report.pdf import write_pdf
    from cwa.survey import read_surveys

    t0 = time.perf_counter()
    workers = checked_workers(args.workers)
    model_request = _model_request(args)
    settings = analysis_settings_from_args(args)
    if args.figures < 0:
        raise InputError("--figures: expected 0 or more")
    survey = read_surveys(args.survey)
    survey, year, all_years = _restricted(survey, args.year)
    if args.reference_year is not None and args.reference_year not in set(survey["year"]):
        used = ", ".join(str(y) for y in sorted(set(survey["year"])))
        raise InputError(
            f"--reference-year {args.reference_year}: not among the campaigns up to {year} ({used})"
        )
    # offsets are checked against the whole file, so that one set of them serves the
    # reports of every year; those of later campaigns are not used
    check_campaign_offsets(settings.campaign_offsets_m, set(all_years), args.reference_year)
    if settings.campaign_offsets_m:
        used_offsets = {y: v for y, v in settings.campaign_offsets_m.items() if y <= year}
        settings = dataclasses.replace(settings, campaign_offsets_m=used_offsets or None)
    out_dir = args.out or Path("reports") / survey_stem(args.survey) / f"report-{year}"
    check_writable(out_dir, args.survey)
    store = None
    if args.simulation_cache is not None:
        if model_request is None:
            raise InputError(
                "--simulation-cache: keeps the model comparison's simulations; give "
                "--preset, --speed-kmh, --passes-per-day (or -year) and --current-a"
            )
        from cwa.compare.simulation_store import open_store

        store = open_store(args.simulation_cache, out_dir, args.survey)

    findings = analyze_survey(survey, settings, workers=workers)
    source = ReportInput(
        files=tuple((p.name, sha256_of(p)) for p in args.survey),
        year=year,
        years_in_survey=all_years,
        created_utc=dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        model_request=model_request,
    )
    comparison, structure = _comparison(findings, model_request, store, args.quiet, workers)
    report = build_report(
        findings,
        settings,
        source,
        max_figure_series=args.figures,
        comparison=comparison,
        structure=structure,
    )
    params = {"argv": sys.argv[1:], "year": year}
    try:
        with output_folder(out_dir, "report", args.survey, params) as tmp:
            (tmp / "report.html").write_text(render_html(report), encoding="utf-8")
            n_pages = write_pdf(report, tmp / "report.pdf")
    finally:
        report.close()
    if not args.quiet:
        html_mb = (out_dir / "report.html").stat().st_size / 1e6
        pdf_mb = (out_dir / "report.pdf").stat().st_size / 1e6
        n_act = sum(i.action != "monitor" for f in findings for i in f.irregularities)
        print(
            f"cwa report {year}: {len(findings)} series, {n_act} "
            f"{'irregularity needs' if n_act == 1 else 'irregularities need'} action"
            + (
                "; with the model comparison"
                if comparison is not None
                else ("; model comparison omitted (see the appendix)" if model_request else "")
            )
        )
        # as cwa analyze says them: a misplaced campaign makes the report's losses wrong
        print_cautions(findings)
        print(
            f"  {out_dir}/report.html ({html_mb:.1f} MB), report.pdf ({n_pages} pages, "
            f"{pdf_mb:.1f} MB) in {time.perf_counter() - t0:.1f} s"
        )
    return 0
