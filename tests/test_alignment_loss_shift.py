"""The alignment error a loss alone causes (cwa.analysis.alignment.loss_induced_shift_m).

Under heavy wear the worn pattern moves along the wire from year to year and the
correlation alignment follows it (cwa.compare.noise_floor, "Where it falls short"). These
tests plant a pattern that moves by known distances and check that the function gives
the offsets the alignment itself gives the measured campaigns.
"""

from __future__ import annotations

import numpy as np
import pytest

from cwa.analysis.alignment import align_series, loss_induced_shift_m
from cwa.errors import InputError

DX = 0.5
X = np.arange(1200) * DX + DX / 2  # 600 m of 0.5 m bins
YEARS = (2021, 2022, 2023, 2024)
MOVED_M = (0.0, 0.08, 0.15, 0.22)  # the pattern's distance downstream since 2021


def _worn_pattern(seed: int):
    """Loss profile [mm] of 80 worn spots 0.6–1.5 m wide, 0.2–1.0 mm deep, as x → mm."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(5.0, 595.0, 80)
    widths = rng.uniform(0.6, 1.5, 80)
    depths = rng.uniform(0.2, 1.0, 80)

    def loss_mm(x):
        return np.sum(depths * np.exp(-0.5 * ((x[:, None] - centres) / widths) ** 2), axis=1)

    return loss_mm


def _moving_survey(seed: int, noise_mm: float):
    """Campaigns on the wire whose worn pattern has moved by MOVED_M, and their true loss.

    A texture of 0.03 mm RMS stays on the wire; each campaign has its own white noise.
    """
    rng = np.random.default_rng(seed + 1000)
    pattern = _worn_pattern(seed)
    texture = rng.normal(0.0, 0.03, X.size)
    thickness = {
        y: 12.0 - texture - pattern(X - m) + rng.normal(0.0, noise_mm, X.size)
        for y, m in zip(YEARS, MOVED_M, strict=True)
    }
    series = align_series(
        {y: X for y in YEARS}, thickness, thickness, max_shift_m=2.0, sampling_interval_m=DX
    )
    # the true loss on the aligned grid, which the campaigns' offsets widen past X
    grid = series.position_m
    on_wire = np.interp(grid, X, np.arange(X.size), left=-1, right=-1)
    inside = on_wire >= 0
    noise_free = np.full((len(YEARS), grid.size), np.nan)
    for k, m in enumerate(MOVED_M):
        noise_free[k, inside] = (
            12.0 - texture[np.round(on_wire[inside]).astype(int)] - pattern(grid[inside] - m)
        )
    return series, noise_free[:-1] - noise_free[1:]


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize(
    "noise_mm, tolerance_m",
    [
        # noise-free campaigns differ by the loss alone: the same alignment, the same
        # offsets (to the float noise of the parabola through the peak)
        (0.0, 0.002),
        # the reference's own noise is in every built campaign, where each measured
        # campaign has its own: it holds the peak nearer zero, by up to 0.014 m on these
        # sparse spots (within 0.01 m on the trial surveys, worn all along)
        (0.03, 0.02),
    ],
)
def test_the_true_loss_gives_the_offsets_the_alignment_gives_the_campaigns(
    seed, noise_mm, tolerance_m
):
    # No campaign is off the wire, yet the alignment moves them with the pattern. Told
    # the noise-free loss, the function must give the offsets the alignment gave.
    series, loss = _moving_survey(seed, noise_mm)
    found = loss_induced_shift_m(series, loss)
    for year, moved in zip(YEARS, MOVED_M, strict=True):
        if moved:
            # the planted movement really drags the alignment (most of the way)
            assert series.shift_m[year] < -0.5 * moved
        assert found[year] == pytest.approx(series.shift_m[year], abs=tolerance_m), year


def test_a_pattern_that_moves_as_a_whole_gives_its_movement():
    # Without texture or noise the campaign is the reference moved by m: other(x) =
    # reference(x − m), which the alignment's convention reports as a shift of −m.
    pattern = _worn_pattern(4)
    thickness = {y: 12.0 - pattern(X - m) for y, m in zip(YEARS, MOVED_M, strict=True)}
    series = align_series(
        {y: X for y in YEARS},
        thickness,
        thickness,
        max_shift_m=0.0,  # placed as measured: the positions are right
        sampling_interval_m=DX,
    )
    loss = -np.diff(np.array([thickness[y] for y in YEARS]), axis=0)
    found = loss_induced_shift_m(series, loss)
    # a parabola through the correlation peak interpolates between bins: 0.005 m
    assert [found[y] for y in YEARS] == pytest.approx([-m for m in MOVED_M], abs=0.005)


def test_a_uniform_loss_moves_nothing():
    series, _ = _moving_survey(5, noise_mm=0.03)
    uniform = np.full((len(YEARS) - 1, series.position_m.size), 0.3)
    assert all(v == 0.0 for v in loss_induced_shift_m(series, uniform).values())


def test_a_loss_of_the_wrong_shape_is_refused():
    series, loss = _moving_survey(6, noise_mm=0.03)
    with pytest.raises(InputError, match="expected"):
        loss_induced_shift_m(series, loss[:, :-1])
