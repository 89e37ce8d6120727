"""Model versus measurement: scores, binarisation, residuals, effects, calibration.

The whole comparison of a survey with a simulated model is :func:`compare_survey`
(``cwa compare``); the pieces it is built from can be used alone. Typical use of the
pieces, once the survey intervals have been simulated::

    floor = yearly_loss_noise_floor(aligned_series)
    effects = select_effects(["mechanical", "arcing"], effect_catalogue())
    signatures = signature_matrix(effects, intervals)      # (intervals, bins, effects)
    result = held_out_evaluation(signatures, measured_loss_mm, [e.name for e in effects],
                                 noise_floor_mm=floor.pair_mm[-1])
    result.scores.rmse_mm, result.scores.r2
"""

from cwa.compare.binarisation import (
    BinarisedForce,
    OverlapScores,
    binarise_force,
    normalised_loss,
    overlap_scores,
)
from cwa.compare.calibration import (
    Candidate,
    HeldOutResult,
    Improvement,
    InSampleWarning,
    LadderRung,
    WearCalibration,
    block_bootstrap_rmse_se,
    error_ladder,
    held_out_evaluation,
    improvement,
    rank_candidates,
    spatial_cv_rmse,
)
from cwa.compare.catalogue import effect_catalogue, load_effect_file, select_effects
from cwa.compare.dynamic import DynamicEffect, dynamic_effects
from cwa.compare.effects import (
    Effect,
    EffectParameter,
    IntervalConditions,
    SimulatedPass,
    WearTermEffect,
    builtin_effects,
    check_needs,
    signature_matrix,
)
from cwa.compare.locations import (
    StructurePositions,
    distance_to_nearest_m,
    model_position_m,
    structure_positions,
    survey_location_classes,
)
from cwa.compare.noise_floor import NoiseFloor, PairNoise, yearly_loss_noise_floor
from cwa.compare.periodicity import (
    Periodicity,
    SpanPeriodicity,
    residual_periodicity,
    span_periodicity,
)
from cwa.compare.residuals import (
    ClassStatistics,
    Correlation,
    ResidualSegment,
    ResidualSpectrum,
    residual_by_class,
    residual_correlations,
    residual_segments,
    residual_spectrum,
    standard_quantities,
    white_noise_psd_mm2_m,
)
from cwa.compare.run import Comparison, compare_survey
from cwa.compare.scores import LossScores, loss_scores, yearly_loss_mm
from cwa.compare.simulations import CompareCase
from cwa.compare.summary import diagnosis_dict, summary_lines

__all__ = [
    "CompareCase",
    "Comparison",
    "DynamicEffect",
    "compare_survey",
    "diagnosis_dict",
    "summary_lines",
    "dynamic_effects",
    "BinarisedForce",
    "Candidate",
    "ClassStatistics",
    "Correlation",
    "Effect",
    "EffectParameter",
    "HeldOutResult",
    "Improvement",
    "InSampleWarning",
    "IntervalConditions",
    "LadderRung",
    "LossScores",
    "NoiseFloor",
    "OverlapScores",
    "Periodicity",
    "PairNoise",
    "ResidualSegment",
    "SpanPeriodicity",
    "ResidualSpectrum",
    "SimulatedPass",
    "StructurePositions",
    "WearCalibration",
    "WearTermEffect",
    "binarise_force",
    "block_bootstrap_rmse_se",
    "builtin_effects",
    "check_needs",
    "distance_to_nearest_m",
    "effect_catalogue",
    "error_ladder",
    "held_out_evaluation",
    "improvement",
    "load_effect_file",
    "loss_scores",
    "model_position_m",
    "normalised_loss",
    "overlap_scores",
    "rank_candidates",
    "residual_by_class",
    "residual_correlations",
    "residual_periodicity",
    "residual_segments",
    "residual_spectrum",
    "select_effects",
    "signature_matrix",
    "spatial_cv_rmse",
    "span_periodicity",
    "white_noise_psd_mm2_m",
    "standard_quantities",
    "structure_positions",
    "survey_location_classes",
    "yearly_loss_mm",
    "yearly_loss_noise_floor",
]
