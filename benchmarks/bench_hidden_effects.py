"""Where the diagnosis of a hidden effect stands (issue 5, item 6), as printed figures.

Runs the trials of :mod:`cwa.trials` (the scenarios of
:func:`cwa.trial_scenarios.standard_trials`, the removal trial and the null trials over
several seeds) and prints one line per trial: the hidden effect's share of the loss
against the noise floor, its rank and whether it is significant, the held-out RMSE
against the measurement before → after adding it (% cut) and the floor, the RMSE against
the noise-free truth before → after, and the three criteria of issue 5. Then, for the
whole survey, its measurement error against the floor, where the alignment left each
campaign against where the noise-free loss alone moves it
(:func:`cwa.analysis.alignment.loss_induced_shift_m`), the floor with those offsets and
the share against the measurement error; every candidate's ΔRMSE, two bootstrap SE and
ΔBIC; and the wall time.

Measured on 2026-12-15 with the floor of that day (part 2 from a band-limited estimate
of the resampling error, part 3 assuming 0.025 m; docs/noise-floor.md), ``--both-ways``,
2401 s in all on two cores, the first trials beside other work:

* ``arcing`` 2.1× the floor (below the premise: arc pits narrower than a bin leave a
  resampling error that grows with them), rank 1, significant: 0.293 → 0.144 mm
  (−51 %), floor 0.109 (1.33×); truth 0.258 → 0.098 (−62.0 %). Since scored on 1.5 m
  blocks (``--score-block-m 1.5``; ``--only arcing``, 76 s, measured the same day):
  4.0× the floor of block means, rank 1, significant: 0.245 → 0.078 mm (−68 %),
  floor 0.055 (1.43×); truth 0.228 → 0.055 (−76 %); whole survey error/floor 0.93.
  All criteria met. On seeds 520–524 (run one by one): shares 3.5–4.9×, first and
  significant on all five, every criterion met on 521, 522 and 524; 520 (after/floor
  2.03, truth cut 51 %) and 523 (truth cut 56 %) miss.
* ``joule`` 3.5×, rank 1, significant: 0.154 → 0.054 mm (−65 %), floor 0.054; truth
  0.148 → 0.023 (−85 %). All criteria met.
* ``running_direction`` 4.1×: 0.265 → 0.085 (−68 %), floor 0.062; truth 0.256 → 0.072
  (−72 %). All criteria met.
* ``steady_arm_mass`` 3.9×: 0.209 → 0.089 (−58 %), floor 0.056; truth 0.205 → 0.058
  (−72 %). All criteria met.
* ``presag`` 4.8×: 0.183 → 0.095 (−48 %), floor 0.044 (2.13×, the held-out pair's
  measurement error 0.080: the pattern moving); truth 0.167 → 0.035 (−79 %).
* ``concentrated_mass`` 2.9×: 0.187 → 0.077 (−59 %), floor 0.052; truth −66 %.
* ``second_pantograph`` 4.1×: −14 %; ``speed_spread`` 4.9×: −19 % (the alignment
  following the moving pattern, measurement errors 4.9× and 2.6× the floor).
* removal (13 kg): 5 failures, the nearest 2.4 m from the mass, the largest 2.4 m
  downstream of it; no candidate significant. mass: the search keeps 313.25 m and
  14.1 kg, ranked first, not significant.
* nulls: 0 significant of 30 fits.
* whole survey, measurement error over the floor: 1.03 (arcing), 0.98 (joule), 0.90
  (running_direction), 1.48 (steady_arm_mass), 1.69 (presag), 1.34
  (concentrated_mass), 3.61 (second_pantograph), 2.38 (speed_spread), 1.18 (removal),
  1.34–1.71 (nulls 601–605); with the offsets the truth's loss alone gives the
  campaigns, 0.90–1.18 on all of them.
* both ways: ``steady_arm_mass`` 3.9×: 0.238 → 0.086 (−64 %), floor 0.056, truth −75 %;
  ``presag`` 4.0×: 0.254 → 0.065 (−74 %), floor 0.069, truth −84 %; whole survey 0.97
  and 0.84; nulls 0.86–0.98, 0 significant of 25 fits.

Re-run in full on 2026-12-20 (1468 s on two cores, nothing else running): every figure
above as stated, but for the EN 50318 trials, whose figures above are that day's (they
had been steady_arm_mass 3.6×, floor 0.067, whole survey 1.35; presag 4.9×, 2.17×,
1.72; concentrated_mass 1.31; both ways steady_arm_mass 3.7×, floor 0.059, 0.92).
Those earlier figures were not the landed code's: ``--only steady_arm_mass`` gives
today's 3.9×, floor 0.0556, whole survey 1.48 at the floor change (fbf5987), at
a9c3bcb^, at 3ecb3ad and now alike, and 3.4×, floor 0.0698, 1.29 just before it
(3cf9573), so they were taken while that change was still being made.

With the floor before 2026-12-15 (part 2 from the curvature term, part 3 assuming
0.05 m):

Whole survey, measured on 2026-12-15 (752 s in all): measurement error over floor 0.97
(joule), 0.83 (running_direction), 1.29 (steady_arm_mass), 1.52 (presag), 1.55
(arcing), 1.22 (concentrated_mass), 3.20 (second_pantograph), 2.02 (speed_spread),
1.22 (removal), 1.25–1.74 (nulls 601–605); campaigns 0.07–0.50 m off the wire where the
traffic runs one way, and the truth's loss alone moves them there within 0.026 m; with
those offsets the floor gives 0.83–1.17 on all but arcing (1.55). Against the
measurement error instead of the floor the shares are 3.55× (joule), 4.51×
(running_direction), 2.64× (steady_arm_mass), 2.84× (presag), 2.04× (arcing), 2.19×
(concentrated_mass), 1.14× (second_pantograph), 2.05× (speed_spread): with a floor
that matched the error, only joule and running_direction would meet the issue's
premise of 3×.

Both ways (``--only both_ways``, 507 s, 2026-12-15; five model speeds):
``steady_arm_mass`` (6 kg at every arm, EN 50318 line, 1300 passes a month, half
reversed, the base model with ``running_direction``) 3.3× the floor, rank 1,
significant: 0.238 → 0.086 mm (−64 %), floor 0.077, truth 0.241 → 0.061 (−75 %), all
criteria met; whole survey error/floor 0.83 and share over the measurement error 4.03;
campaigns 0.001–0.033 m off the wire. Nulls both ways (seeds 601–605): error/floor
0.88–1.10, campaigns within 0.022 m of the wire, 0 significant of 25 fits (with three
model speeds steady_arm_mass was significant on 603, 604 and 605).

Measured on 2026-12-15 (2 workers, 715 s in all; 819 s in an earlier run beside other
work), with part 3 of the noise floor on one-sided steps (:mod:`cwa.compare.noise_floor`),
held-out RMSE before → after adding the hidden effect, noise floor of the held-out pair,
RMSE against the truth over the same bins (those the held-out pair measures; until
2026-12-15 over every bin where the truth is on the grid, which moved the figures below
by a few thousandths of a mm except where noted):

* ``presag`` (the contact wire hung level where the EN 50318 line says 0.055 m, 300 km/h,
  800 passes a month) 4.3×, rank 1, significant: 0.183 → 0.095 mm (−48 %), floor 0.053
  (1.79×), measurement error 0.080; truth 0.167 → 0.035 (−79 %); the search keeps 0 m.
  All criteria met. As a candidate elsewhere it is significant only on the
  second-pantograph survey, ranked third there. On seeds 531–534 every criterion is
  met too (shares 3.6–4.1×, cuts 54–56 %, truth cuts 81–83 % over the truth's bins);
  twice the design (0.11 m) is found (0.11 m kept, first, significant, cut 42 %) with a
  truth cut of 37 % and a share of 2.7×: its campaigns sit 0.15–0.24 m off the wire
  (training pairs' measurement error 0.133 mm); with the 13 end bins the held-out pair
  does not measure counted, the truth cut was 16 %.

* ``joule`` 3.4× floor, rank 1, significant: 0.154 → 0.054 mm (−65 %), floor 0.051;
  truth 0.148 → 0.023 mm (−85 %). All criteria met.
* ``running_direction`` 3.7×, rank 1, significant: 0.265 → 0.085 (−68 %), floor 0.075;
  truth 0.256 → 0.072 (−72 %). All criteria met.
* ``arcing`` (C440 with a 3 mm RMS height irregularity, k3 × 6e6, nine model speeds)
  3.2×, rank 1, significant: 0.293 → 0.144 (−51 %), floor 0.088 (1.64×), measurement
  error 0.102; truth 0.258 → 0.098 (−62.0 %). All criteria met. With five model speeds
  it was 0.148 (−49 %) and truth 0.258 → 0.103 (−59.99 %; −61.1 % over the truth's 720
  bins).
* ``second_pantograph`` 3.6×, rank 1, significant: 0.418 → 0.360 (−14 %), floor 0.105
  but a measurement error of 0.420 mm; truth 0.316 → 0.273 (−14 %).
* ``speed_spread`` 4.1×, rank 1, significant: 0.178 → 0.143 (−19 %), floor 0.068,
  measurement error 0.130; truth 0.193 → 0.148 (−23 %).
* ``steady_arm_mass`` (6 kg at every arm, EN 50318 line at 300 km/h, 800 passes a
  month) 3.4×, rank 1, significant: 0.209 → 0.089 (−58 %), floor 0.070; truth 0.205 →
  0.058 (−72 %); the search keeps 5.66 kg. All criteria met.
* ``concentrated_mass`` (15 kg at the support at 60 m, same line, 600 passes a month)
  2.7×, below the premise of 3×; rank 1, significant: 0.187 → 0.077 (−59 %), floor
  0.070; truth 0.182 → 0.061 (−66 %); the search keeps 60.0 m and 10 kg.
* removal (13 kg): 2 failures, the nearest 1.9 m from the mass, the largest 1.9 m
  downstream of it; no candidate significant. With ``concentrated_mass`` a candidate
  the search keeps 313.25 m and 14.1 kg (truth 313.6 m, 13 kg), ranked first, not
  significant (ΔRMSE 0.032 against 2 SE 0.043 mm, ΔBIC −1108).
* ``--only arcing --seeds 501,520,521,522,523,524`` (266 s, nine model speeds): ranked
  first and significant on all six; every criterion met on 501, 521 and 522, the three
  whose share is at least 3× the floor; the others (shares 2.6–2.97×) have cuts of
  33–55 % and truth cuts of 43–57 %. With five model speeds (209 s): significant on four,
  every criterion met on two (501, 521); cuts 31–57 %, truth cuts 42–61 %.
* Before the one-sided steps (floor on a central gradient; k3 × 5e6, steady arm at 600
  passes, a 10 kg removal mass): arcing 3.3×, −48 %, floor 0.066 (1.99×), truth −60.4 %;
  joule 3.5×; running_direction 4.0×; steady_arm_mass 3.4×, −62 %, truth −77 %;
  concentrated_mass 3.1×; removal 5 failures, the nearest 2.4 m. ``--only arcing
  --seeds 501,520,521,522,523,524`` (199 s): ranked first on all six, significant on
  five, every criterion met on two (501, 521); cuts 30–59 % (truth 40–60 %), shares
  2.6–3.4× the floor. On a straight wire (the scenario before, k3 × 1.2e7, three model
  speeds) seeds 520–524 were ranked first and significant on none, with cuts of
  8–44 %: the arc loss sat in pits narrower than a bin.
* null: 0 significant of 30 candidate fits over five seeds (25 before ``presag``;
  arcing is not fitted: no contact loss on that line); the measurement error of the
  held-out pair is 1.1–2.3× the floor there (1.3–2.9× before the one-sided steps; the
  heavy traffic's wear pattern migrates and the alignment follows it, see
  ``tests/test_hidden_effects.py``).

Older figures (before the arc term took the arc's own current and the noise floor its
white part from the second difference in time; the changes moved the passing trials by
a few points at most):

* ``--seeds 520,521,522,523,524``: joule and running_direction meet every criterion on
  5 of 5, steady_arm_mass on 4 of 5 (the miss, 522, has a share of 2.6× the floor);
  concentrated_mass on 1 of 4 tried (shares 2.2–2.8×; on 523 the search is not run).
* ``--truth-offsets`` (the campaigns placed with the synthesis's own offsets): joule,
  running_direction and arcing hardly change (−67 %, −66 %, −7 %); second_pantograph
  0.259 → 0.185 (−29 %), measurement error 0.064; speed_spread 0.147 → 0.099
  (−32 %), measurement error 0.044. So perfect alignment removes the measurement
  error but not the model's miss (172 s for the five trials run both ways).

Run: ``python benchmarks/bench_hidden_effects.py [--workers 2] [--null-seeds 5]
[--only arcing,joule,removal,mass,null,both_ways] [--truth-offsets] [--seeds 520,521]
[--both-ways]``. ``--both-ways`` (or ``both_ways`` in ``--only``) adds the trials on a
single-track line whose traffic runs both ways (:func:`cwa.trial_scenarios.both_ways_trials`)
and their null trials.
``--seeds`` reruns the chosen hidden-effect trials on other seeds (and skips the rest).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time

from cwa.errors import InputError
from cwa.trial_scenarios import (
    both_ways_null_trials,
    both_ways_trials,
    mass_trial,
    null_trials,
    removal_trial,
    standard_trials,
)
from cwa.trials import Trial, TrialResult, run_trial


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def print_candidates(result: TrialResult) -> None:
    print(
        "    candidates: "
        + ", ".join(
            f"{c.effect} ΔRMSE {c.verdict.delta_rmse_mm:+.4f} (2SE {c.verdict.two_se_mm:.4f})"
            f" ΔBIC {c.verdict.delta_criterion:+.0f}{' *' if c.verdict.significant else ''}"
            for c in result.comparison.candidates
        )
    )
    if result.comparison.searched:
        words = {
            n: ", ".join(f"{k} {round(v, 2):g}" for k, v in p.items())
            for n, p in result.comparison.searched.items()
        }
        print(f"    searched: {words}")


def print_floor(result: TrialResult) -> None:
    """The whole survey's floor against its actual measurement error, and why they differ.

    The campaigns' offset errors (estimated less the synthesis's own) beside the offsets
    the noise-free loss alone gives them (the worn pattern moving along the wire), and
    the floor with those offsets as further misalignments.
    """
    years = sorted(result.offset_error_m)[1:]
    off = " ".join(f"{result.offset_error_m[y]:+.3f}" for y in years)
    loss = " ".join(f"{result.loss_offset_m[y]:+.3f}" for y in years)
    error = result.measurement_error_total_mm
    print(
        f"    whole survey: measurement error {error:.4f} mm, floor {result.floor_total_mm:.4f}"
        f" (error/floor {error / result.floor_total_mm:.2f}); campaigns off the wire by {off} m,"
        f" the truth's loss alone moves them by {loss} m; floor with those"
        f" {result.floor_with_loss_offsets_mm:.4f} (error/floor"
        f" {error / result.floor_with_loss_offsets_mm:.2f})"
        + (
            ""
            if math.isnan(result.share_mm)  # a null trial
            else f"; share/measurement error {result.share_over_error:.2f}"
        )
    )


def print_hidden(result: TrialResult) -> None:
    trial = result.trial
    if result.rank is None:
        reason = result.comparison.not_tried.get(trial.hidden, "not among the candidates")
        print(f"{trial.hidden:<18} NOT TRIED ({reason})")
        return
    print(
        f"{trial.hidden:<18} share {result.share_mm:.4f} mm = {result.share_ratio:4.1f}× floor"
        f" | rank {result.rank}/{len(result.comparison.candidates)}"
        f" sig {'y' if trial.hidden in result.significant else 'n'}"
        f" | RMSE {result.rmse_before_mm:.4f} → {result.rmse_after_mm:.4f} mm"
        f" ({100 * result.rmse_cut:+5.1f} %), floor {result.floor_mm:.4f}"
        f" (after/floor {result.rmse_after_mm / result.floor_mm:.2f};"
        f" measurement error {result.measurement_error_mm:.4f})"
        f" | truth RMSE {result.truth_before_mm:.4f} → {result.truth_after_mm:.4f} mm"
        f" ({100 * result.truth_cut:+5.1f} %)"
        f" | first {_verdict(result.ranked_first)}, cut≥40%&≤2×floor "
        f"{_verdict(result.error_falls)}, truth cut≥60% {_verdict(result.truth_falls)}"
        f" | {result.seconds:.0f} s"
    )
    print_floor(result)
    print_candidates(result)
    sys.stdout.flush()


def print_removal(result: TrialResult, mass_m: float) -> None:
    failures = result.comparison.failures
    nearest = min(
        (max(f.start_m - mass_m, mass_m - f.end_m, 0.0) for f in failures), default=float("nan")
    )
    largest = max(failures, key=lambda f: abs(f.residual_mm) * (f.end_m - f.start_m + 0.5))
    print(
        f"removal ({result.trial.hidden} hidden, not a candidate): share "
        f"{result.share_mm:.4f} mm = {result.share_ratio:.2f}× floor; {len(failures)} failures,"
        f" the nearest {nearest:.1f} m from the mass at {mass_m:g} m, the largest at "
        f"{largest.start_m:.1f}–{largest.end_m:.1f} m; significant candidates: "
        f"{', '.join(result.significant) or 'none'} | {result.seconds:.0f} s"
    )
    print_floor(result)
    print_candidates(result)
    sys.stdout.flush()


def print_seed_sweep(trial: Trial, seeds: list[int], workers: int, model: dict) -> None:
    """The trial on other seeds: the criteria hold or fail with the survey's draws.

    A seed whose share falls below 3× the floor does not meet the issue's premise for
    the test (the effect is then too small to be found), so it is counted apart.
    """
    met = premise = met_premise = 0
    for seed in seeds:
        result = run_trial(dataclasses.replace(trial, seed=seed), workers, **model)
        print(f"seed {seed:>5} ", end="")
        print_hidden(result)
        ok = result.ranked_first and result.error_falls and result.truth_falls
        met += ok
        if result.share_ratio >= 3.0:
            premise += 1
            met_premise += ok
    print(
        f"{trial.hidden}: all criteria met on {met} of {len(seeds)} seeds; the share is at "
        f"least 3× the floor on {premise}, and {met_premise} of those meet them"
    )
    sys.stdout.flush()


def print_nulls(trials: list[Trial], workers: int, model: dict, label: str) -> None:
    """Null trials: their floors and every candidate reported significant."""
    total = tried = 0
    for trial in trials:
        result = run_trial(trial, workers, **model)
        total += len(result.significant)
        tried += len(result.comparison.candidates)
        print(
            f"{label} seed {trial.seed}: baseline RMSE {result.rmse_before_mm:.4f} mm, floor "
            f"{result.floor_mm:.4f} mm (measurement error {result.measurement_error_mm:.4f});"
            f" significant: {', '.join(result.significant) or 'none'}"
            f" (of {len(result.comparison.candidates)}) | {result.seconds:.0f} s"
        )
        print_floor(result)
        print_candidates(result)
        sys.stdout.flush()
    print(
        f"{label}, {len(trials)} seeds: {total} significant of {tried} candidate fits "
        f"(issue 5: at most one) {_verdict(total <= 1)}"
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="simulation processes")
    parser.add_argument("--null-seeds", type=int, default=5, help="seeds of the null trials")
    parser.add_argument("--only", default="", help="comma-separated trials to run")
    parser.add_argument(
        "--truth-offsets",
        action="store_true",
        help="also rerun every hidden-effect trial aligned with the synthesis's own campaign "
        "offsets (what perfect alignment would give)",
    )
    parser.add_argument(
        "--seeds",
        default="",
        help="comma-separated seeds: run every chosen hidden-effect trial on each of them "
        "instead of its own seed, and count the seeds that meet every criterion",
    )
    parser.add_argument(
        "--speed-count",
        type=int,
        default=None,
        help="speeds of the base model across its spread (default: each trial's own)",
    )
    parser.add_argument(
        "--both-ways",
        action="store_true",
        help="also run the trials on a single-track line whose traffic runs both ways "
        "(cwa.trial_scenarios.both_ways_trials) and their null trials",
    )
    parser.add_argument(
        "--wire-profile",
        choices=("pits", "average"),
        default="pits",
        help="how the base model turns each campaign into the simulated wire",
    )
    args = parser.parse_args(argv)
    model = dict(speed_count=args.speed_count, wire_profile=args.wire_profile)
    chosen = [n for n in args.only.split(",") if n]
    try:
        seeds = [int(s) for s in args.seeds.split(",") if s]
    except ValueError:
        parser.error(f"--seeds must be comma-separated integers, got {args.seeds!r}")
    start = time.perf_counter()
    for trial in standard_trials():
        if chosen and trial.hidden not in chosen:
            continue
        if seeds:
            print_seed_sweep(trial, seeds, args.workers, model)
            continue
        try:
            print_hidden(run_trial(trial, args.workers, **model))
            if args.truth_offsets:
                print("  with the truth's campaign offsets:", end=" ")
                print_hidden(run_trial(trial, args.workers, truth_offsets=True, **model))
        except InputError as exc:
            # one scenario the library refuses must not hide the figures of the others
            print(f"{trial.hidden:<18} FAILED: {exc}")
    if (not chosen and not seeds) or "removal" in chosen:
        trial = removal_trial()
        print_removal(run_trial(trial, args.workers, **model), trial.truth.point_masses[0][0])
    if (not chosen and not seeds) or "mass" in chosen:
        trial = mass_trial()
        result = run_trial(trial, args.workers, **model)
        found = result.comparison.searched.get("concentrated_mass", {})
        print(
            f"mass ({trial.truth.point_masses[0][1]:g} kg at {trial.truth.point_masses[0][0]:g}"
            f" m, concentrated_mass a candidate): rank {result.rank}, significant "
            f"{', '.join(result.significant) or 'none'}; searched {found}; RMSE "
            f"{result.rmse_before_mm:.4f} → {result.rmse_after_mm:.4f} mm, floor "
            f"{result.floor_mm:.4f} | {result.seconds:.0f} s"
        )
        print_candidates(result)
    null_seeds = [601 + k for k in range(args.null_seeds)]
    if null_seeds and ((not chosen and not seeds) or "null" in chosen):
        print_nulls(null_trials(null_seeds), args.workers, model, "null")
    if args.both_ways or "both_ways" in chosen:
        for trial in both_ways_trials():
            print("both ways: ", end="")
            print_hidden(run_trial(trial, args.workers, **model))
        if null_seeds:
            print_nulls(both_ways_null_trials(null_seeds), args.workers, model, "null both ways")
    print(f"total wall time {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
