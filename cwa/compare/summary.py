"""A comparison in plain words and as plain JSON-ready values (``diagnosis.json``).

The words are what ``cwa compare`` prints and the report quotes: the baseline against
the noise floor, what each added effect did and the mechanism it stands for (the error
ladder), the best candidate or that none helps, whether the residual repeats with the
span, its correlations with the simulated quantities, and the failures with what the
simulation shows there. :func:`diagnosis_dict` holds all of it, positions in survey
metres. Nothing here computes: every number comes from
:class:`cwa.compare.run.Comparison`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from cwa.analysis.spectrum import STRUCTURE_WORDS
from cwa.compare.calibration import LadderRung
from cwa.compare.periodicity import REPEAT_P_VALUE
from cwa.compare.residuals import CORRELATION_P_VALUE, white_noise_psd_mm2_m
from cwa.compare.run import Comparison


def _number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _checked_floor_mm(comparison: Comparison) -> float | None:
    """The held-out pair's floor with the alignment check, of the scores' quantity [mm]."""
    checked = comparison.noise_with_alignment_check
    if checked is None:
        return None
    return float(checked.block_pair_mm(comparison.score_block_bins)[-1])


def _model(rung: LadderRung) -> dict:
    result = rung.result
    return {
        "effects": list(rung.effects),
        "coefficients": dict(zip(rung.effects, map(float, result.coefficients), strict=True)),
        "rmse_mm": float(result.scores.rmse_mm),
        "rmse_se_mm": float(result.rmse_se_mm),
        "r2": _number(result.scores.r2),
        "bias_mm": float(result.scores.bias_mm),
        "in_sample": bool(result.in_sample),
        "spatial_cv_rmse_mm": _number(result.spatial_cv_rmse_mm),
        "bic": float(result.bic),
    }


def _searched_words(comparison: Comparison, name: str) -> str:
    """`` (searched: mass_kg 5.66)`` for a searched effect, "" otherwise."""
    found = comparison.searched.get(name)
    if not found:
        return ""
    return " (searched: " + ", ".join(f"{k} {round(v, 2):g}" for k, v in found.items()) + ")"


def explain_step(comparison: Comparison, rung: LadderRung, previous: LadderRung) -> str:
    """One plain sentence on what adding ``rung.added`` did and what it stands for."""
    before, after = previous.result.scores.rmse_mm, rung.result.scores.rmse_mm
    floor = comparison.floor_pair_mm[-1]
    effect = comparison.effects[rung.added]
    verdict = "significant" if rung.verdict.significant else "not significant"
    where = _searched_words(comparison, rung.added)
    if f"{before:.4f}" == f"{after:.4f}":
        # "lowers it from 0.1912 to 0.1912 mm" would read as a contradiction
        change = f"leaves the held-out RMSE at {after:.4f} mm"
    else:
        verb = "lowers" if after < before else "raises"
        change = f"{verb} the held-out RMSE from {before:.4f} to {after:.4f} mm"
    return (
        f"adding {rung.added}{where} {change} (noise floor {floor:.4f} mm; {verdict}): "
        f"{effect.physics}"
    )


def force_words(force_n: float) -> str:
    """A force [N] for the summary: whole newtons, two digits below 10 N.

    A minimum force of 0.008 N printed as "min 0 N" beside "no contact loss" reads as a
    contradiction; the wire nearly left the strip there but did not.
    """
    return f"{force_n:.0f} N" if abs(force_n) >= 10 else f"{force_n:.2g} N"


def _simulated_words(simulated: Mapping[str, Mapping[str, float]]) -> str:
    parts = []
    if "mean_force_n" in simulated:
        parts.append(f"mean force {force_words(simulated['mean_force_n']['mean'])}")
    if "min_force_n" in simulated:
        parts.append(f"min {force_words(simulated['min_force_n']['min'])}")
    if "contact_loss_fraction" in simulated:
        worst = simulated["contact_loss_fraction"]["max"]
        parts.append(f"contact loss up to {100 * worst:.1f} %" if worst > 0 else "no contact loss")
    if "current_a" in simulated and simulated["current_a"]["mean"] > 0:
        parts.append(f"mean current {simulated['current_a']['mean']:.0f} A per strip and wire")
    return "; simulated " + ", ".join(parts) if parts else ""


def effects_option(comparison: Comparison, *added: str) -> str:
    """The ``--effects`` value of the comparison's final model with ``added`` on top.

    The baseline's effects comma-separated, each ladder step and each of ``added`` as
    ``+name``, so that the printed hint reruns the same ladder one rung higher.
    """
    steps = [rung.added for rung in comparison.ladder[1:]] + list(added)
    return ",".join([*comparison.ladder[0].effects, *(f"+{name}" for name in steps)])


def _best_candidate_lines(comparison: Comparison, helpful) -> list[str]:
    """The best significant candidate: why it counts, what it stands for, how to add it."""
    best = helpful[0]
    effect = comparison.effects[best.effect]
    verdict = best.verdict
    floor = comparison.floor_pair_mm[-1]
    lines = [
        f"best candidate: adding {best.effect}{_searched_words(comparison, best.effect)} "
        f"lowers the held-out RMSE from {comparison.final.result.scores.rmse_mm:.4f} to "
        f"{best.rmse_mm:.4f} mm (noise floor {floor:.4f} mm; significant: down "
        f"{verdict.delta_rmse_mm:.4f} mm, more than two bootstrap SE of "
        f"{verdict.two_se_mm:.4f} mm, and {verdict.criterion.upper()} "
        f"{verdict.delta_criterion:+.0f})",
        f"  what it stands for: {effect.physics}",
        f"  its signature: {effect.signature}",
        f"  without it the model assumes: {effect.without}",
        f"  add it: rerun cwa compare with --effects {effects_option(comparison, best.effect)}",
    ]
    if comparison.final.result.scores.rmse_mm <= floor:
        # the rule (two bootstrap SE, BIC) does not look at the floor: a model already
        # within it can still be "improved" by a candidate that fits the measurement
        # error: on a heavily worn two-campaign synthetic survey speed_spread lowered the
        # RMSE against the measurement (0.179 → 0.159 mm, floor 0.222 mm) and raised it
        # against the noise-free truth (0.107 → 0.143 mm)
        lines.append(
            "  but the model is already within the noise floor: what is left may be "
            "measurement error the candidate happens to fit; confirm it on more campaigns "
            "or with known campaign offsets (--campaign-offset)"
        )
    if len(helpful) > 1:
        # a second effect can mimic part of the first's signature; the ladder decides
        others = ", ".join(f"{c.effect} ({c.rmse_mm:.4f} mm)" for c in helpful[1:])
        lines.append(
            f"  also significant alone: {others}; add the best first and rerun, "
            "the next rung says whether another still helps"
        )
    return lines


def _fold_words(fold, period: str) -> str:
    # scipy's F distribution underflows to 0 far out in the tail
    p_words = f"p = {fold.p_value:.1g}" if fold.p_value > 0 else "p < 1e-300"
    return (
        f"folded on {period} ({fold.period_m:g} m), its mean per position explains "
        f"{100 * fold.explained_share:.0f} % of its variance against "
        f"{100 * fold.chance_share:.0f} % for noise alone, {p_words}; its periodic part "
        f"{fold.periodic_rms_mm:.4f} mm RMS"
    )


def _periodicity_lines(comparison: Comparison) -> list[str]:
    """Whether the residual repeats span after span, and what that says of the miss."""
    folded = comparison.periodicity
    if folded is None:
        return []
    floor = comparison.noise.pair_mm[-1]
    span, two = folded.span, folded.two_spans
    moved = bool(comparison.misplaced_m)
    # a campaign misplaced along the wire errs by the worn profile's slopes, which
    # repeat with the span: a periodic residual is then no proof of a missing effect
    misplaced = (
        "; part of it may be the error of a campaign misplaced along the wire (see the "
        "alignment warning)"
        if moved
        else ""
    )
    alternates = (
        two is not None
        and two.repeats
        and folded.alternation_p_value < REPEAT_P_VALUE
        and two.periodic_rms_mm >= floor
    )
    if span.repeats and span.periodic_rms_mm < floor:
        return [
            f"the residual repeats span after span ({_fold_words(span, 'the span')}), "
            f"but within the noise floor of {floor:.4f} mm: the measurement error repeats "
            "with the span too where a campaign is misplaced"
        ]
    if span.repeats:
        lines = [
            f"the residual repeats span after span ({_fold_words(span, 'the span')}; "
            f"noise floor {floor:.4f} mm): what the model misses is alike in every span "
            "(a change of the dynamics, or of how the wear follows force, current or "
            f"speed), not a local cause such as a concentrated mass{misplaced}"
        ]
        if alternates:
            lines.append(
                "  and it alternates from span to span: folded on two spans it explains "
                f"{100 * two.explained_share:.0f} % (p = {folded.alternation_p_value:.1g} "
                "for the share beyond the span's)"
            )
        return lines
    if alternates:
        return [
            f"the residual repeats every two spans ({_fold_words(two, 'two spans')}; "
            f"noise floor {floor:.4f} mm) but not every span: a cause at every other "
            "support or span (registration arms pulling alternately, the line's height "
            f"irregularity){misplaced}"
        ]
    return [
        f"the residual does not repeat with the span ({_fold_words(span, 'the span')}): "
        "what the model misses is local or irregular rather than the same in every span"
    ]


_QUANTITY_WORDS = {
    "force_n": "force",
    "inverse_force_per_n": "1/force",
    "contact_loss_fraction": "contact loss",
    "distance_from_support_m": "distance from support",
    "position_m": "position along the line",
}


def _correlation_line(comparison: Comparison) -> list[str]:
    """The residual's correlations with the simulation, with p from the effective bins."""
    parts = []
    for name, c in comparison.correlations.items():
        words = _QUANTITY_WORDS.get(name, name)
        if math.isnan(c.r):
            parts.append(f"{words} — (constant)")
        else:
            parts.append(f"{words} {c.r:+.2f} (p = {c.p_value:.2g})")
    if not parts:
        return []
    return [
        "residual against the simulation: "
        + ", ".join(parts)
        + " [Pearson's r; p counts the bins' autocorrelation; below "
        f"{CORRELATION_P_VALUE:g} (0.05 shared by the five quantities) a link]"
    ]


def _spectrum_line(comparison: Comparison) -> list[str]:
    """The residual spectrum's strongest peaks, against white noise at the floor."""
    found = comparison.spectrum
    if found is None or not found.peaks:
        return []
    white = white_noise_psd_mm2_m(comparison.noise.pair_mm[-1], found.spectrum.sampling_interval_m)
    parts = []
    for peak in found.peaks[:5]:
        words = STRUCTURE_WORDS.get(peak.structure or "", peak.structure)
        named = f"{words}, " if words else ""
        above = 10.0 * math.log10(peak.psd_mm2_m / white)
        parts.append(f"{peak.wavelength_m:.3g} m ({named}{above:+.0f} dB)")
    return [
        f"residual spectrum (AR({found.spectrum.order})), strongest peaks: "
        + ", ".join(parts)
        + " [dB against white noise as large as the noise floor]"
    ]


def _class_line(comparison: Comparison) -> list[str]:
    """Mean and SD of the residual per location class."""
    parts = [
        f"{name} {c.mean_mm:+.3f} ± {c.std_mm:.3f} ({c.n_bins})"
        for name, c in comparison.by_class.items()
        if c.n_bins
    ]
    if not parts:
        return []
    return ["residual by location class, mean ± SD [mm] (bins): " + ", ".join(parts)]


def _percent_list(values) -> str:
    return ", ".join("—" if math.isnan(v) else f"{100.0 * v:.0f} %" for v in values)


def _binarisation_line(comparison: Comparison) -> list[str]:
    """The seed's comparison (eqs. 15–16, Fig. 16) of high force with next year's loss."""
    scores = comparison.overlap
    if not scores:
        return []
    first = scores[0]
    rates = ", ".join(f"{100.0 * o.occurrence_rate:.2g} %" for o in scores)
    return [
        "the seed's binarisation (force F ≥ mean + 3σ on year k's wire against the "
        "normalised loss of year k+1 from the minimum thickness, seed eqs. 15–16): high "
        f"force in {rates} of the samples (the seed's line: 1.4 %, 1.7 %, 2.1 %); of "
        f"them {_percent_list(o.high_near_severe for o in scores)} lie within "
        f"±{first.window_m:g} m of severe loss (the top {100.0 * first.severe_fraction:g} "
        f"%); {_percent_list(o.severe_near_high for o in scores)} of the severe bins have "
        "high force that close, the rest is severe loss the force alone does not explain"
    ] + _no_high_force_line(comparison)


def _no_high_force_line(comparison: Comparison) -> list[str]:
    """Why eq. 15 marks nothing on a pair's wire, when it does not."""
    none = [
        f"{a} wire: largest {o.max_force_n:.0f} N, threshold {o.threshold_n:.0f} N"
        for (a, _), o in zip(comparison.year_pairs, comparison.overlap, strict=True)
        if o.n_high == 0
    ]
    if not none:
        return []
    return [
        "  no sample reaches mean + 3σ on the "
        + "; ".join(none)
        + ": the force's upper tail ends before 3σ, so the seed's rule marks nothing there"
    ]


def summary_lines(comparison: Comparison) -> list[str]:
    """The comparison in plain words, one finding a line."""
    base = comparison.ladder[0]
    floor = comparison.floor_pair_mm[-1]
    lines = []
    if comparison.doubtful_years:
        years = ", ".join(map(str, comparison.doubtful_years))
        one = len(comparison.doubtful_years) == 1
        lines.append(
            f"caution: the alignment of campaign{'' if one else 's'} {years} is doubtful "
            f"(see the alignment warning): the losses {'it enters' if one else 'they enter'}"
            " are wrong, and so may be every score, failure and candidate below; place "
            f"{'it' if one else 'them'} first (--max-shift-m, --campaign-offset)"
        )
    if comparison.score_block_bins > 1:
        lines.append(
            f"calibrated and scored on the mean loss of {comparison.score_block_m:g} m blocks "
            "of bins, against the noise floor of block means; residuals and failures bin by "
            "bin"
        )
    lines.append(
        f"baseline {' + '.join(base.effects)}: held-out RMSE {base.result.scores.rmse_mm:.4f} mm"
        f", R² {base.result.scores.r2:.3f} (noise floor {floor:.4f} mm)"
    )
    for previous, rung in zip(comparison.ladder[:-1], comparison.ladder[1:], strict=True):
        lines.append(explain_step(comparison, rung, previous))

    helpful = [c for c in comparison.candidates if c.verdict.significant]
    if helpful:
        lines += _best_candidate_lines(comparison, helpful)
    else:
        # after a ladder, "no candidate" would read as if the added effects had not helped
        which = "no further candidate" if len(comparison.ladder) > 1 else "no candidate"
        if comparison.failures:
            rest = (
                "the failures below stay unexplained (a new effect is yours to write: "
                "--effect-file)"
            )
        else:
            rest = "and no stretch of the residual stands out from the noise floor"
        lines.append(f"{which} effect lowers the held-out error significantly; {rest}")
        closest = comparison.candidates[0] if comparison.candidates else None
        if closest is not None and closest.verdict.delta_rmse_mm > 0:
            # worth a look even so: a local effect moves the RMSE of the whole line little
            where = _searched_words(comparison, closest.effect)
            lines.append(
                f"  closest: {closest.effect}{where} lowers it from "
                f"{comparison.final.result.scores.rmse_mm:.4f} to {closest.rmse_mm:.4f} mm, "
                f"less than two bootstrap SE ({closest.verdict.two_se_mm:.4f} mm)"
            )
    lines += _periodicity_lines(comparison)
    lines += _correlation_line(comparison)
    lines += _class_line(comparison)
    lines += _spectrum_line(comparison)
    lines += _binarisation_line(comparison)
    n = len(comparison.failures)
    lines.append(f"{n} {'stretch' if n == 1 else 'stretches'} where the residual is significant")
    for seg in comparison.failures[:5]:
        lines.append(
            f"  {seg.start_m:.1f}–{seg.end_m:.1f} m ({seg.location_class}): residual "
            f"{seg.residual_mm:+.3f} mm{_simulated_words(seg.simulated)}"
        )
    if len(comparison.failures) > 5:
        lines.append(f"  … and {len(comparison.failures) - 5} more in diagnosis.json")
    return lines


def diagnosis_dict(comparison: Comparison) -> dict:
    """Everything of a comparison as plain JSON-ready values (positions in survey metres)."""
    floor = float(comparison.floor_pair_mm[-1])
    ladder = []
    for i, rung in enumerate(comparison.ladder):
        entry = {"added": rung.added, **_model(rung)}
        if rung.verdict is not None:
            entry["significant"] = bool(rung.verdict.significant)
            entry["explanation"] = explain_step(comparison, rung, comparison.ladder[i - 1])
            entry["mechanism"] = comparison.effects[rung.added].physics
        ladder.append(entry)
    spectrum = comparison.spectrum
    return {
        "baseline": _model(comparison.ladder[0]),
        "final_model": _model(comparison.final),
        "noise_floor_mm": floor,
        "score_block_m": comparison.score_block_m,
        "noise_floor_per_pair_mm": {
            f"{a}-{b}": float(v)
            for (a, b), v in zip(comparison.year_pairs, comparison.floor_pair_mm, strict=True)
        },
        "ladder": ladder,
        "candidates": [
            {
                "effect": c.effect,
                "rmse_mm": float(c.rmse_mm),
                "delta_rmse_mm": float(c.verdict.delta_rmse_mm),
                "two_se_mm": float(c.verdict.two_se_mm),
                "score": float(c.verdict.delta_criterion),
                "criterion": c.verdict.criterion,
                "significant": bool(c.verdict.significant),
                "signature": comparison.effects[c.effect].signature,
                **(
                    {"searched": dict(comparison.searched[c.effect])}
                    if c.effect in comparison.searched
                    else {}
                ),
            }
            for c in comparison.candidates
        ],
        "not_tried": dict(comparison.not_tried),
        "alignment_check_m": {str(y): float(v) for y, v in comparison.alignment_check_m.items()},
        "noise_floor_with_alignment_check_mm": _checked_floor_mm(comparison),
        "unexplained": not any(c.verdict.significant for c in comparison.candidates),
        "failures": [
            {
                "start_m": float(s.start_m),
                "end_m": float(s.end_m),
                "peak_m": float(s.peak_m),
                "residual_mm": float(s.residual_mm),
                "location_class": s.location_class,
                "simulated": {
                    q: {k: _number(v) for k, v in stats.items()} for q, stats in s.simulated.items()
                },
            }
            for s in comparison.failures
        ],
        "binarisation": [
            {
                "years": [int(a), int(b)],
                "threshold_n": float(o.threshold_n),
                "occurrence_rate": float(o.occurrence_rate),
                "max_force_n": float(o.max_force_n),
                "high_near_severe": _number(o.high_near_severe),
                "severe_near_high": _number(o.severe_near_high),
                "n_high": int(o.n_high),
                "n_severe": int(o.n_severe),
            }
            for (a, b), o in zip(comparison.year_pairs, comparison.overlap, strict=True)
        ],
        "residual_by_class": {
            name: {
                "n_bins": s.n_bins,
                "mean_mm": _number(s.mean_mm),
                "rms_mm": _number(s.rms_mm),
                "std_mm": _number(s.std_mm),
            }
            for name, s in comparison.by_class.items()
        },
        "residual_psd_peaks": (
            []
            if spectrum is None
            else [
                {
                    "frequency_per_m": float(p.frequency_per_m),
                    "wavelength_m": float(1.0 / p.frequency_per_m),
                    "structure": p.structure,
                    "psd_mm2_m": float(p.psd_mm2_m),
                }
                for p in spectrum.peaks
            ]
        ),
        "residual_correlations": {
            name: {
                "r": _number(c.r),
                "p_value": _number(c.p_value),
                "n_bins": c.n_bins,
                "n_effective": _number(c.n_effective),
            }
            for name, c in comparison.correlations.items()
        },
        "residual_periodicity": _periodicity_dict(comparison),
        "warnings": list(comparison.warnings),
        "doubtful_campaigns": [int(y) for y in comparison.doubtful_years],
    }


def _fold_dict(fold) -> dict | None:
    if fold is None:
        return None
    return {
        "period_m": float(fold.period_m),
        "explained_share": _number(fold.explained_share),
        "chance_share": float(fold.chance_share),
        "omega2": _number(fold.omega2),
        "p_value": _number(fold.p_value),
        "periodic_rms_mm": _number(fold.periodic_rms_mm),
        "repeats": fold.repeats,
        "n_periods": float(fold.n_periods),
        "profile_mm": [_number(v) for v in fold.profile_mm],
    }


def _periodicity_dict(comparison: Comparison) -> dict | None:
    """The residual folded on the span and two spans (phase 0 at a support)."""
    folded = comparison.periodicity
    if folded is None:
        return None
    return {
        "span": _fold_dict(folded.span),
        "two_spans": _fold_dict(folded.two_spans),
        "alternation_p_value": _number(folded.alternation_p_value),
    }
