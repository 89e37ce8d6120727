"""Band power is compared from campaign to campaign on one stretch of the wire."""

from __future__ import annotations

import numpy as np
import pytest

from cwa.analyze import AnalysisSettings, analyze_survey
from cwa.example_data import make_example_survey
from cwa.report.growth import band_growth, compared_stretch_m, structural_bands
from cwa.survey import read_survey

SETTINGS = AnalysisSettings(span_m=60.0, dropper_spacing_m=5.5)


def _findings(df, path):
    df.to_csv(path, index=False)
    return analyze_survey(read_survey(path), SETTINGS)[0]


@pytest.mark.parametrize("seed", [3, 6])
def test_a_campaign_of_part_of_the_line_is_compared_where_every_campaign_measured(seed, tmp_path):
    # The 2024 campaign measured 300-600 m only. Its own spectrum is of that stretch;
    # band power is compared on it in every campaign, so the growth is that of the
    # survey cut to 300-600 m in every campaign. The dropper band comes from the Welch
    # spectrum, which a bin more or less at the ends hardly moves: within 3 % (measured
    # 0-2 % on seeds 3 and 6). The span-scale bands come from AR spectra of orders that
    # AIC picks anew on each stretch, which differ by more and are not compared here.
    df, _ = make_example_survey(seed=seed)
    part = _findings(df[(df["year"] < 2024) | (df["position_m"] >= 300.0)], tmp_path / "p.csv")
    cut = _findings(df[df["position_m"] >= 300.0], tmp_path / "c.csv")
    own_2024 = [s for s in part.spectra if s.year == 2024]
    assert all(s.start_m > 299.0 for s in own_2024)
    for kind in ("avg", "min"):
        lo, hi = compared_stretch_m(part, kind)
        assert 299.0 < lo < 303.0 and 596.0 < hi < 601.0
        assert [s.year for s in part.growth_spectra[kind]] == [2021, 2022, 2023, 2024]
        assert all((s.start_m, s.end_m) == (lo, hi) for s in part.growth_spectra[kind])
        bands = structural_bands(SETTINGS, part, kind)
        years, on_part, estimator = band_growth(part, kind, bands)
        _, on_cut, _ = band_growth(cut, kind, bands)
        assert estimator["dropper spacing"] == "Welch" and years == [2021, 2022, 2023, 2024]
        np.testing.assert_allclose(on_part["dropper spacing"], on_cut["dropper spacing"], rtol=0.03)
        # and the campaigns that measured all of it are not compared on all of it
        whole_2023 = [s for s in part.spectra if s.year == 2023 and s.kind == kind][0]
        assert whole_2023.end_m - whole_2023.start_m > 590.0


def test_campaigns_of_the_whole_line_at_their_offsets_are_compared_as_they_are(tmp_path):
    # The campaigns' offsets (up to 3 m apart) move the ends of their spectra; that is
    # no reason to cut them.
    df, _ = make_example_survey(seed=3, shifts_m=(0.0, 0.8, -1.3, 1.7))
    whole = _findings(df, tmp_path / "w.csv")
    assert whole.growth_spectra == {}
    assert compared_stretch_m(whole, "avg") is None
