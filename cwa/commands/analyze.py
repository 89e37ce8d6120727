"""``cwa analyze SURVEY``: yearly thickness analytics and replacement decisions."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from cwa.commands._offsets import (
    add_campaign_offset_argument,
    add_max_shift_argument,
    check_campaign_offsets,
    max_shift_from_args,
    parse_campaign_offsets,
)
from cwa.commands._surveys import add_survey_files_argument, survey_label, survey_stem
from cwa.commands._workers import add_workers_argument, checked_workers
from cwa.errors import InputError

HELP = "Analyse a thickness survey: statistics, wear rates, spectra, irregularities."

#: Figures are drawn for at most this many series unless --figures says otherwise.
DEFAULT_MAX_FIGURE_SERIES = 10


def add_arguments(p) -> None:
    add_survey_files_argument(p)
    p.add_argument(
        "--out", type=Path, default=None, help="output folder (default reports/<survey stem>/)"
    )
    p.add_argument(
        "--wire-type",
        default="AC-100",
        help="EN 50149 wire type for the replacement threshold (default AC-100)",
    )
    p.add_argument(
        "--threshold-mm",
        type=float,
        default=None,
        help="replacement threshold [mm] (overrides --wire-type)",
    )
    p.add_argument(
        "--planning-horizon-years",
        type=float,
        default=3.0,
        help="irregularities reaching the threshold within this horizon are 'plan'",
    )
    p.add_argument(
        "--preset",
        default=None,
        help="catenary preset whose span and dropper spacing label the peaks "
        "(e.g. dutch-1.5kv); --span-m/--dropper-spacing-m override it",
    )
    p.add_argument("--span-m", type=float, default=None, help="span length [m] for peak labels")
    p.add_argument(
        "--dropper-spacing-m", type=float, default=None, help="dropper spacing [m] for peak labels"
    )
    p.add_argument("--max-ar-order", type=int, default=100, help="largest AR order searched")
    p.add_argument(
        "--reference-year",
        type=int,
        default=None,
        help="campaign the others are aligned to (default: the first)",
    )
    p.add_argument(
        "--figures",
        type=int,
        default=DEFAULT_MAX_FIGURE_SERIES,
        metavar="N",
        help=f"draw figures for the first N series (default "
        f"{DEFAULT_MAX_FIGURE_SERIES}; 0 for none)",
    )
    add_workers_argument(p, "analysing series")
    add_campaign_offset_argument(p)
    add_max_shift_argument(p)
    p.add_argument("--quiet", action="store_true", help="no summary on the terminal")


def analysis_settings_from_args(args):
    """AnalysisSettings from the options of ``cwa analyze`` (shared by ``cwa report``)."""
    from cwa.analyze import AnalysisSettings
    from cwa.wire import wire_type

    try:
        wire = wire_type(args.wire_type)
    except KeyError as exc:
        raise InputError(f"--wire-type: {exc.args[0]}") from None
    for name in ("threshold_mm", "span_m", "dropper_spacing_m"):
        value = getattr(args, name)
        if value is not None and not (value > 0 and value < float("inf")):
            raise InputError(f"--{name.replace('_', '-')}: must be positive, got {value:g}")
    if args.threshold_mm is not None and not args.threshold_mm < wire.nominal_diameter_mm:
        raise InputError(
            f"--threshold-mm: {args.threshold_mm:g} mm is not below the nominal thickness "
            f"({wire.nominal_diameter_mm:g} mm of {wire.name}); every bin would need replacing"
        )
    span_m, dropper_m = args.span_m, args.dropper_spacing_m
    if args.preset is not None:
        import numpy as np

        from cwa.sim.presets import get_preset

        catenary = get_preset(args.preset).catenary
        spacing = np.diff(catenary.dropper_positions_m)
        span_m = span_m or float(catenary.span_m)
        dropper_m = dropper_m or (float(np.median(spacing)) if spacing.size else None)
    if span_m is not None and dropper_m is not None and not dropper_m < span_m:
        raise InputError(
            f"--dropper-spacing-m: {dropper_m:g} m is not shorter than the span ({span_m:g} m)"
        )
    if not args.planning_horizon_years >= 0:
        raise InputError("--planning-horizon-years: must be zero or positive")
    if not 1 <= args.max_ar_order <= 1000:
        raise InputError("--max-ar-order: expected 1 to 1000")
    return AnalysisSettings(
        wire_type=args.wire_type,
        threshold_mm=args.threshold_mm,
        planning_horizon_years=args.planning_horizon_years,
        max_ar_order=args.max_ar_order,
        span_m=span_m,
        dropper_spacing_m=dropper_m,
        reference_year=args.reference_year,
        campaign_offsets_m=parse_campaign_offsets(args.campaign_offset),
        max_shift_m=max_shift_from_args(args),
    )


def run(args) -> int:
    import pandas as pd

    from cwa.analysis.irregularities import irregularities_table
    from cwa.analyze import analyze_survey, findings_to_dict
    from cwa.outputs import CSV_FLOAT_FORMAT, check_writable, output_folder
    from cwa.survey import read_surveys

    t0 = time.perf_counter()
    workers = checked_workers(args.workers)
    if args.figures < 0:
        raise InputError(f"--figures: expected 0 or more, got {args.figures}")
    settings = analysis_settings_from_args(args)
    out_dir = args.out or Path("reports") / survey_stem(args.survey)
    check_writable(out_dir, args.survey)
    survey = read_surveys(args.survey)
    if args.reference_year is not None and args.reference_year not in set(survey["year"]):
        years = ", ".join(str(y) for y in sorted(set(survey["year"])))
        raise InputError(f"--reference-year {args.reference_year}: not in the survey ({years})")
    check_campaign_offsets(
        settings.campaign_offsets_m, set(int(y) for y in survey["year"]), args.reference_year
    )

    progress = _progress(survey, args.quiet)
    try:
        findings = analyze_survey(
            survey,
            settings,
            progress=progress.update if progress else None,
            workers=workers,
            keep_scalograms=args.figures,
        )
    except InputError as exc:
        raise InputError(f"{survey_label(args.survey)}: {exc}") from None
    if progress:
        progress.close()

    result = findings_to_dict(findings, settings)
    result["input"] = {
        "path": survey_label(args.survey),
        "paths": [str(p) for p in args.survey],
        "rows": int(len(survey)),
    }
    with output_folder(out_dir, "analyze", args.survey, {"argv": sys.argv[1:]}) as tmp:
        tables = []
        for f in findings:
            table = irregularities_table(f.irregularities)
            table.insert(0, "wire", f.wire)
            table.insert(0, "section", f.section)
            tables.append(table)
        pd.concat(tables, ignore_index=True).to_csv(
            tmp / "irregularities.csv", index=False, float_format=CSV_FLOAT_FORMAT
        )
        if args.figures > 0:
            from cwa.report.figures import analysis_figures, save_figures

            fig_dir = tmp / "figures"
            fig_dir.mkdir()
            for f in findings[: args.figures]:
                prefix = _slug(f.section) + ("" if f.wire == "1" else f"_wire{_slug(f.wire)}")
                save_figures(analysis_figures(f), fig_dir, prefix=prefix + "_")
        result["figures_for_series"] = min(args.figures, len(findings))
        (tmp / "findings.json").write_text(json.dumps(result, indent=1) + "\n")
    if not args.quiet:
        _summary(findings, out_dir, time.perf_counter() - t0)
    return 0


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-." else "_" for c in str(text))


def _progress(survey, quiet: bool):
    n = survey.groupby(["section", "wire"]).ngroups
    if quiet or n < 3 or not sys.stderr.isatty():
        return None
    return _Tqdm(n)


class _Tqdm:
    def __init__(self, n: int):
        from tqdm import tqdm

        self._bar = tqdm(total=n, unit="series", desc="analysing", file=sys.stderr)

    def update(self, _findings) -> None:
        self._bar.update(1)

    def close(self) -> None:
        self._bar.close()


def print_cautions(findings) -> None:
    """The warnings of every series that change what its losses mean (alignment,
    renewed wire, a campaign read thicker), on stderr, one line each."""
    from cwa.analyze import CAUTION_PREFIXES

    for f in findings:
        for w in f.warnings:
            if w.startswith(CAUTION_PREFIXES):
                print(f"  warning: {_where(f)}{w}", file=sys.stderr, flush=True)


def _where(f) -> str:
    """'section S wire W: ' as far as the survey names them ('' for a plain survey)."""
    parts = []
    if f.section != "all":
        parts.append(f"section {f.section}")
    if f.wire != "1":
        parts.append(f"wire {f.wire}")
    return " ".join(parts) + ": " if parts else ""


def _summary(findings, out_dir: Path, seconds: float) -> None:
    n_irr = sum(len(f.irregularities) for f in findings)
    urgent = [
        (f, i) for f in findings for i in f.irregularities if i.action in ("replace_now", "plan")
    ]
    years = sorted({int(y) for f in findings for y in f.aligned.years})
    print(
        f"cwa analyze: {len(findings)} series, campaigns {', '.join(map(str, years))}; "
        f"{n_irr} irregularit{'y' if n_irr == 1 else 'ies'}, {len(urgent)} need action"
    )
    # A misplaced campaign or renewed wire changes the losses and irregularities
    # below: say so first.
    print_cautions(findings)
    for f in findings[:5]:
        t = f.trends.get("avg") or next(iter(f.trends.values()))
        rate = t.mean_loss.rate_mm_per_year
        if rate == rate:
            on = ""
            if t.lowest_stretch_m is not None:
                # a campaign of part of the line: both rates are of what all measured
                lo_m, hi_m = t.lowest_stretch_m
                on = f", on {lo_m:.1f} to {hi_m:.1f} m, the stretch every campaign measured"
            print(
                f"  {_where(f)}mean loss {rate:.3f} mm/year; lowest value falls "
                f"{t.lowest_value_loss.rate_mm_per_year:.3f} mm/year ({t.kind}){on}"
            )
    for f, i in urgent[:15]:
        if i.action == "replace_now":
            when = f", at or below the {f.threshold_mm:.2f} mm limit"
        elif i.year_reaching_threshold_pessimistic is not None:
            when = f", limit by {i.year_reaching_threshold_pessimistic:.1f} (pessimistic)"
        else:
            when = ""
        latest = int(f.aligned.years[-1])
        # a spot the latest campaign left out is judged on an older reading: say which
        measured = ""
        if i.measured_year < latest:
            measured = f" in {i.measured_year}, not measured in {latest}"
        print(
            f"  {i.action:<11} {_where(f)}at {i.position_m:8.1f} m: "
            f"min {i.min_thickness_mm:.1f} mm{measured}{when}"
        )
    if len(urgent) > 15:
        print(f"  ... and {len(urgent) - 15} more in irregularities.csv")
    for f in findings:
        for w in f.warnings:
            if w.startswith("single campaign"):
                print(f"  warning: {_where(f)}{w}", file=sys.stderr)
    print(f"  written to {out_dir}/ in {seconds:.1f} s")
