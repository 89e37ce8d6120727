"""Seed eqs. 15-16: binarised force, normalised loss and their overlap scores."""

import numpy as np
import pytest

from cwa.compare.binarisation import binarise_force, normalised_loss, overlap_scores
from cwa.errors import InputError


def _force_with_spikes(spike_at_m, seed=5):
    x = np.arange(0.0, 600.0, 0.05)
    rng = np.random.default_rng(seed)
    force = 150.0 + 10.0 * np.sin(2 * np.pi * x / 5.5) + rng.normal(0.0, 3.0, x.size)
    for centre in spike_at_m:
        force[np.abs(x - centre) < 0.2] += 150.0
    return x, force


def test_binarisation_finds_the_planted_high_force_points():
    spikes = (61.0, 181.0, 298.0, 421.0)
    x, force = _force_with_spikes(spikes)
    result = binarise_force(force)
    assert result.threshold_n == pytest.approx(force.mean() + 3 * force.std())
    high_x = x[result.high]
    # every high sample belongs to a planted spike and every spike is found: the base
    # force never exceeds 150 + 10 + 5 sigma of noise = 175 N, the spikes reach 290 N
    assert np.all(np.min(np.abs(high_x[:, None] - np.array(spikes)[None, :]), axis=1) < 0.2)
    assert {int(np.argmin(np.abs(np.array(spikes) - h))) for h in high_x} == {0, 1, 2, 3}
    assert result.occurrence_rate == pytest.approx(result.high.sum() / x.size)


def test_normalised_loss_spans_zero_to_one_and_keeps_gaps():
    loss = np.array([0.2, 0.5, np.nan, 1.1, 0.8])
    scaled = normalised_loss(loss)
    assert np.nanmin(scaled) == 0.0 and np.nanmax(scaled) == 1.0
    assert scaled[1] == pytest.approx(0.3 / 0.9)
    assert np.isnan(scaled[2])
    with pytest.raises(InputError, match="constant"):
        normalised_loss(np.full(5, 0.3))


def test_overlap_scores_on_a_constructed_case():
    # 1200 loss bins of 0.5 m; 60 (5 %) are severe: 12 blocks of 5 bins. Force spikes
    # sit on 3 of those blocks and 1.5 m beyond a fourth (inside ±2 m), one spike sits
    # over 20 m from any severe bin: 4 of 5 spikes are near severe loss, and 4 of the
    # 12 severe blocks have a spike within 2 m.
    loss_x = np.arange(1200) * 0.5
    loss = np.full(loss_x.size, 0.1) + 0.001 * np.sin(loss_x)
    blocks = 20.0 + 48.0 * np.arange(12)
    for b in blocks:
        loss[(loss_x >= b) & (loss_x < b + 2.5)] = 1.0
    spikes = (blocks[0] + 1.0, blocks[3] + 1.0, blocks[7] + 1.0, blocks[9] + 3.5, 44.0)
    x, force = _force_with_spikes(spikes)
    scores = overlap_scores(x, force, loss_x, loss)
    assert scores.n_severe == 60
    assert scores.high_near_severe == pytest.approx(4 / 5, abs=0.05)
    # severe bins of the four matched blocks that lie within 2 m of their spike: all
    # five bins of blocks 0, 3, 7 (spike in the middle) and two of block 9 (bins at
    # 1.5 and 2.0 m into the block lie within 2 m of the spike at 3.5 +/- 0.2 m): 17
    assert scores.severe_near_high == pytest.approx(17 / 60)
    high_x = x[binarise_force(force).high]
    assert scores.occurrence_rate == pytest.approx(high_x.size / x.size)
    # what the figure of seed Fig. 16 draws is what was scored: the high-force
    # positions, and the severe bins of L_N at and above the cut
    np.testing.assert_array_equal(scores.high_position_m, high_x)
    assert int(np.sum(scores.normalised_loss >= scores.severe_cut)) == scores.n_severe
    np.testing.assert_allclose(scores.normalised_loss, normalised_loss(loss))


def test_overlap_scores_reject_bad_windows():
    x, force = _force_with_spikes((100.0,))
    with pytest.raises(InputError, match="severe_fraction"):
        overlap_scores(x, force, x, force, severe_fraction=1.5)
    with pytest.raises(InputError, match="matching lengths"):
        overlap_scores(x, force[:-1], x, force)


def test_a_force_whose_tail_ends_before_three_sigma_marks_nothing_and_says_so():
    # a sinusoid peaks at mean + sqrt(2)·σ: eq. 15 can mark no sample of it, as on the
    # C440 line, whose largest force (224 N) stays below mean + 3σ (240 N)
    from types import SimpleNamespace

    from cwa.compare.summary import _no_high_force_line

    x = np.arange(0.0, 600.0, 0.05)
    force = 150.0 + 30.0 * np.sin(2 * np.pi * x / 5.5)
    result = binarise_force(force)
    assert not result.high.any() and result.occurrence_rate == 0.0
    # the samples, 0.05 m apart on a 5.5 m wave, miss the crest by at most
    # 30·(1 − cos(π·0.05/5.5)) = 0.012 N
    assert result.max_force_n == pytest.approx(180.0, abs=0.015)
    assert result.threshold_n == pytest.approx(150.0 + 3 * 30.0 / np.sqrt(2), rel=1e-3)

    loss_x = np.arange(0.25, 600.0, 0.5)
    loss = np.where(np.abs(loss_x - 300.0) < 2.0, 1.0, 0.1)
    empty = overlap_scores(x, force, loss_x, loss)
    x_spiky, spiky = _force_with_spikes((61.0,))
    marked = overlap_scores(x_spiky, spiky, loss_x, loss)
    assert empty.n_high == 0 and marked.n_high > 0
    comparison = SimpleNamespace(year_pairs=[(2021, 2022), (2022, 2023)], overlap=[empty, marked])
    (line,) = _no_high_force_line(comparison)
    assert "2021 wire: largest 180 N, threshold 214 N" in line and "2022" not in line
    assert _no_high_force_line(SimpleNamespace(year_pairs=[(2022, 2023)], overlap=[marked])) == []
