"""The yearly report: content (ranking, growth of structural wear) and ``cwa report`` end to end.

The browser and PDF checks are in ``test_report_browser.py``.
"""

from __future__ import annotations

import hashlib
import json
import re
from html import escape
from importlib import metadata

import numpy as np
import pandas as pd
import pytest

from cwa.analyze import AnalysisSettings, analyze_survey
from cwa.cli import main
from cwa.example_data import PlantedIrregularity, make_example_survey
from cwa.report.actions import ranked_actions
from cwa.report.growth import band_growth, growth_sentences, structural_bands
from cwa.report.model_section import FIGURE_CAPTIONS
from cwa.survey import read_survey

GEOMETRY = ["--span-m", "60", "--dropper-spacing-m", "5.5"]
# 300 m, four campaigns (2021–2024): one spot below the 9.2 mm limit, one at plan severity.
PLANTED = (
    PlantedIrregularity(30.0, 3.0, 2.0, 0.20),
    PlantedIrregularity(181.0, 2.0, 0.8, 0.30),
)


@pytest.fixture(scope="module")
def survey_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("survey") / "small.csv"
    survey, _ = make_example_survey(seed=5, length_m=300.0, irregularities=PLANTED)
    survey.to_csv(path, index=False)
    return path


def _report_text(folder) -> str:
    return (folder / "report.html").read_text(encoding="utf-8")


def test_band_growth_recovers_amplitude_growth(tmp_path):
    """A 5.5 m component whose amplitude grows 0.10 -> 0.13 mm carries (0.13/0.10)² = 1.69
    times the power: "grew by 69 %". Over six seeds the Welch band power gave 66–70 %
    (the noise in the band and the Hann segments' leakage move each year's power by a
    few per cent), so the tolerance is ±5 percentage points."""
    rng = np.random.default_rng(3)
    x = np.arange(4000) * 0.5
    texture = rng.normal(0.0, 0.03, x.size)  # shared by both years: aligns them at 0 m
    rows = []
    for year, amplitude in ((2021, 0.10), (2022, 0.13)):
        avg = 11.0 + amplitude * np.cos(2 * np.pi * x / 5.5) + texture
        avg = avg + rng.normal(0.0, 0.02, x.size)
        rows.append(
            pd.DataFrame(
                {
                    "year": year,
                    "position_m": x,
                    "avg_thickness_mm": avg,
                    "min_thickness_mm": avg - 0.1,
                }
            )
        )
    path = tmp_path / "growth.csv"
    pd.concat(rows).to_csv(path, index=False)
    settings = AnalysisSettings(span_m=60.0, dropper_spacing_m=5.5)
    (f,) = analyze_survey(read_survey(path), settings)
    years, powers, estimator = band_growth(f, "avg", structural_bands(settings, f, "avg"))
    assert years == [2021, 2022]
    # 128 m Welch segments resolve the dropper band (0.165–0.202 1/m) but not the span band.
    assert estimator["dropper spacing"] == "Welch" and estimator["span"] == "AR"
    growth_pct = 100.0 * (powers["dropper spacing"][1] / powers["dropper spacing"][0] - 1.0)
    assert growth_pct == pytest.approx(69.0, abs=5.0)
    # No energy was put at the span scale: its band holds less than 1 % of the dropper band.
    assert powers["span"][1] < 0.01 * powers["dropper spacing"][1]
    sentence = growth_sentences(years, powers, "avg", estimator)[0]
    assert f"dropper spacing grew by {growth_pct:.0f} % since last year" in sentence


def test_ranked_actions_are_complete_and_by_urgency(survey_csv):
    findings = analyze_survey(read_survey(survey_csv), AnalysisSettings())
    ranked = ranked_actions(findings)
    expected = [i for f in findings for i in f.irregularities if i.action != "monitor"]
    assert len(ranked) == len(expected) >= len(PLANTED)
    actions = [i.action for _, i in ranked]
    assert actions == sorted(actions, key=lambda a: a != "replace_now")
    now = [i.min_thickness_mm for _, i in ranked if i.action == "replace_now"]
    assert now == sorted(now)
    plan = [i.year_reaching_threshold_pessimistic for _, i in ranked if i.action == "plan"]
    assert plan == sorted(plan)
    for p in PLANTED:
        assert any(abs(i.position_m - p.position_m) <= 2.0 for _, i in ranked)


def test_report_year_default_folder_and_model_hook(survey_csv, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = ["report", str(survey_csv), *GEOMETRY, "--year", "2023", "--figures", "1"]
    model = ["--preset", "dutch-1.5kv", "--speed-kmh", "120", "--passes-per-day", "100"]
    assert main([*argv, *model, "--quiet"]) == 0
    out = tmp_path / "reports" / survey_csv.stem / "report-2023"
    assert {p.name for p in out.iterdir()} == {"report.html", "report.pdf", "cwa-manifest.json"}
    manifest = json.loads((out / "cwa-manifest.json").read_text())
    assert manifest["command"] == "report" and manifest["parameters"]["year"] == 2023
    sha = hashlib.sha256(survey_csv.read_bytes()).hexdigest()
    assert manifest["inputs"][0]["sha256"] == sha

    html = _report_text(out)
    # Only campaigns up to the report year: no 2024 column, the 2023 one present.
    assert "min. 2023 [mm]" in html and "min. 2024 [mm]" not in html
    assert "this report for 2023 uses 2021, 2022, 2023" in html
    # Self-contained: no external resource, no script; every image a PNG data URI.
    assert not re.search(r"(src|href)=\"(https?:|//|file:)", html)
    assert "<link" not in html and "<script" not in html
    sources = re.findall(r'<img src="([^"]{0,30})', html)
    assert sources and all(s.startswith("data:image/png;base64,") for s in sources)
    # Sections in the order; no model section, the appendix says why.
    ids = re.findall(r'<section id="([^"]+)"', html)
    assert ids == ["actions", "condition", "why", "irregularities", "appendix"]
    # the order selection the notes point to is a figure of the report itself
    assert "Normalised AIC against the AR order per campaign" in html
    assert "Model comparison was requested (--preset dutch-1.5kv" in html
    assert sha in html and survey_csv.name in html
    for package in ("numpy", "scipy", "pandas", "statsmodels", "PyWavelets", "matplotlib", "numba"):
        assert f'<td>{package}</td><td class="num">{metadata.version(package)}</td>' in html
    # Parameters as an engineer reads them: the irregularities' rate noise floor is
    # 0.1/√12 mm, printed to four figures, not seventeen.
    assert "<td>irregularity rate_noise_floor_mm</td><td" in html
    assert "0.02887<" in html and "0.028867" not in html


def test_single_campaign_report(survey_csv, tmp_path):
    out = tmp_path / "one"
    argv = ["report", str(survey_csv), *GEOMETRY, "--year", "2021", "--figures", "1"]
    assert main([*argv, "--threshold-mm", "9.5", "--out", str(out), "--quiet"]) == 0
    html = _report_text(out)
    assert "one campaign with a spectrum, so no growth can be measured yet" in html
    assert "single campaign: trends and loss rates need two or more campaigns" in html
    # The spot planted 2 mm deep at 30 m is about 9.3 mm thin in the first campaign: below
    # a 9.5 mm limit; without a loss rate nothing can be 'plan'.
    assert re.search(r'data-action="replace_now"[^>]*data-position-m="(29|30|31)\.', html)
    assert 'data-action="plan"' not in html


def test_missing_year_lists_the_campaigns(survey_csv, tmp_path, capsys):
    out = tmp_path / "none"
    assert main(["report", str(survey_csv), "--year", "2019", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert "--year 2019" in err and "2021, 2022, 2023, 2024" in err
    assert not out.exists()


def test_model_options_need_a_preset(survey_csv, tmp_path, capsys):
    out = tmp_path / "none"
    assert main(["report", str(survey_csv), "--speed-kmh", "200", "--out", str(out)]) == 2
    assert "need --preset" in capsys.readouterr().err
    assert not out.exists()


def test_unknown_preset_lists_the_presets(survey_csv, tmp_path, capsys):
    out = tmp_path / "none"
    assert main(["report", str(survey_csv), "--preset", "nowhere", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--preset" in err and "dutch-1.5kv" in err
    assert not out.exists()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--height-irregularity", "bumpy"], "--height-irregularity bumpy: neither"),
        (["--height-irregularity", "-1"], "--height-irregularity: an RMS must be >= 0 mm"),
        (["--speed-spread-kmh", "130"], "--speed-spread-kmh: must lie in [0, 120)"),
    ],
)
def test_bad_line_and_traffic_options_exit_2_before_any_work(
    survey_csv, tmp_path, capsys, extra, message
):
    out = tmp_path / "none"
    model = ["--preset", "dutch-1.5kv", "--speed-kmh", "120", "--current-a", "400"]
    assert main(["report", str(survey_csv), *model, *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


def test_the_line_and_traffic_options_reach_the_comparison(survey_csv, monkeypatch):
    # --speed-spread-kmh and --height-irregularity give the comparison the seed's three
    # speeds and the documented profile of that RMS and seed, as in cwa compare.
    import cwa.compare.run as run
    from cwa.commands.report import _comparison
    from cwa.sim.presets import get_preset
    from cwa.wear.irregularity import installation_irregularity

    seen = {}
    monkeypatch.setattr(run, "compare_survey", lambda series, case, *a, **k: seen.update(case=case))
    findings = analyze_survey(read_survey(survey_csv), AnalysisSettings())
    request = {
        "--preset": "dutch-1.5kv",
        "--speed-kmh": 120.0,
        "--passes-per-day": 100.0,
        "--current-a": 400.0,
        "--speed-spread-kmh": 3.0,
        "--height-irregularity": "2.5",
        "--irregularity-seed": 4,
    }
    _comparison(findings, request)
    case = seen["case"]
    assert case.speeds.speeds_kmh == pytest.approx((117.0, 120.0, 123.0))
    line = get_preset("dutch-1.5kv").catenary
    expected = installation_irregularity(line.length_m, line.span_m, 2.5, seed=4)
    np.testing.assert_allclose(case.height_irregularity.offset_mm, expected.offset_mm)


@pytest.mark.slow
def test_report_with_the_model_comparison(survey_csv, tmp_path, monkeypatch):
    # All four model options: the report gains the section of cwa compare, before the
    # appendix, with the error ladder, the ranked candidates and the residual map.
    import cwa.compare.simulations as simulations

    out = tmp_path / "model"
    model = [
        "--preset",
        "dutch-1.5kv",
        "--speed-kmh",
        "120",
        "--passes-per-day",
        "100",
        "--current-a",
        "400",
    ]
    model += ["--simulation-cache", str(tmp_path / "sims")]
    argv = ["report", str(survey_csv), *GEOMETRY, "--figures", "1"]
    simulations.clear_simulation_cache()
    assert main([*argv, "--out", str(out), *model, "--quiet"]) == 0
    html = _report_text(out)
    ids = re.findall(r'<section id="([^"]+)"', html)
    assert ids == ["actions", "condition", "why", "irregularities", "model", "appendix"]
    assert "Error ladder: held-out RMSE" in html and "Effects not in the model" in html
    assert "diagnosis.json" not in html
    assert "Model comparison (--preset dutch-1.5kv" in html
    # every failure row holds a stretch whose peak is at least as far from zero as its
    # mean, and of its sign (the order is tested in test_compare_run.py, where it matters)
    table = html[html.index('<table id="failures"') :]
    table = table[: table.index("</table>")]
    rows = [
        [float(c) for c in re.findall(r'<td class="num">([^<]+)</td>', row)[:4]]
        for row in re.findall(r"<tr>(.*?)</tr>", table[table.index("<tbody>") :])
    ]
    assert rows and all(p * m > 0 and abs(p) >= abs(m) and b > a for a, b, m, p in rows)
    for caption in FIGURE_CAPTIONS.values():
        assert f"<figcaption>{escape(caption)}</figcaption>" in html

    # the next report (a new process: nothing in memory) takes every simulation from the
    # cache folder and gives the same comparison
    simulations.clear_simulation_cache()

    def no_run(job):
        raise AssertionError("simulated again")

    monkeypatch.setattr(simulations, "_run", no_run)
    again = tmp_path / "again"
    assert main([*argv, "--out", str(again), *model, "--quiet"]) == 0

    def section(text):
        return text[text.index('<section id="model"') : text.index('<section id="appendix"')]

    assert section(_report_text(again)) == section(html)


def test_a_simulation_cache_without_the_model_options_is_refused(survey_csv, tmp_path, capsys):
    out, cache = tmp_path / "out", tmp_path / "sims"
    argv = ["report", str(survey_csv), "--simulation-cache", str(cache), "--out", str(out)]
    assert main([*argv, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--simulation-cache" in err and "--preset" in err
    assert not out.exists() and not cache.exists()


def test_a_misplaced_campaign_is_cautioned_above_the_actions(survey_csv, tmp_path, capsys):
    # One campaign's positions read 15 m long, beyond the ±10 m the alignment searches:
    # the action table then holds ghosts, and the report says so before it.
    moved = pd.read_csv(survey_csv)
    moved.loc[moved["year"] == 2023, "position_m"] += 15.0
    path = tmp_path / "moved.csv"
    moved.to_csv(path, index=False)
    out = tmp_path / "r"
    assert (
        main(["report", str(path), *GEOMETRY, "--figures", "0", "--out", str(out), "--quiet"]) == 0
    )
    html = _report_text(out)
    actions = html[html.index('<section id="actions"') : html.index('<section id="condition"')]
    caution = actions.index("Caution: alignment of 2023")
    assert caution < actions.index("Irregularities needing action")
    assert "--campaign-offset 2023:" in actions
    # and on the terminal, as cwa analyze says it
    capsys.readouterr()
    loud = tmp_path / "loud"
    assert main(["report", str(path), *GEOMETRY, "--figures", "0", "--out", str(loud)]) == 0
    err = capsys.readouterr().err
    assert "warning: alignment of 2023" in err and "--campaign-offset 2023:" in err
    plain = tmp_path / "p"
    assert (
        main(
            ["report", str(survey_csv), *GEOMETRY, "--figures", "0", "--out", str(plain), "--quiet"]
        )
        == 0
    )
    assert "Caution" not in _report_text(plain)


def test_a_spot_the_latest_campaign_left_out_is_reported_with_its_year(survey_csv, tmp_path):
    # The 2024 campaign measured only from 100 m on: the spot below the limit at 30 m is
    # known from 2023, and the action table says so rather than calling it "now".
    survey = pd.read_csv(survey_csv)
    part = survey[(survey["year"] < 2024) | (survey["position_m"] >= 100.0)]
    path = tmp_path / "part.csv"
    part.to_csv(path, index=False)
    out = tmp_path / "r"
    argv = ["report", str(path), *GEOMETRY, "--figures", "1", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    html = _report_text(out)
    actions = html[html.index('<section id="actions"') : html.index('<section id="condition"')]
    assert " (in 2023)</td>" in actions
    assert "1 thickness has a year in brackets" in actions
    # and the condition section says whose "now" its thickness table gives
    assert "The 2024 campaign measured 10" in html
    # and its statistics per campaign count the bins measured, which the missing bins
    # (gaps inside a campaign) do not show
    table = html[html.index("statistics per campaign") :]
    table = table[: table.index("</table>")]
    header = re.findall(r"<th>(.*?)</th>", table[: table.index("</thead>")])
    rows = [re.findall(r"<td[^>]*>(.*?)</td>", r) for r in table.split("<tr>")[2:]]
    measured = {(r[0], r[1]): int(r[header.index("measured [bins]")]) for r in rows}
    for (year, kind), n in measured.items():
        column = {"avg": "avg_thickness_mm", "min": "min_thickness_mm"}[kind]
        assert n == part.loc[part["year"] == int(year), column].notna().sum()
    assert measured[("2024", "avg")] < 0.9 * measured[("2023", "avg")]
    # and its band powers are compared with the others' where all measured
    assert "The band powers below are compared on the stretch every campaign" in html
    plain = tmp_path / "p"
    argv = ["report", str(survey_csv), *GEOMETRY, "--figures", "1", "--out", str(plain), "--quiet"]
    assert main(argv) == 0
    text = _report_text(plain)
    assert "Why it wears there" in text and "power of the structural bands" in text
    assert "(in 2023)" not in text and "in brackets" not in text
    assert "campaign measured" not in text
    assert "band powers below are compared" not in text


def test_spectrum_peak_labels_of_neighbouring_structures_take_separate_rows():
    # On a 60 m span the span (0.017 /m) and half-span (0.034 /m) peaks are 3 % of the
    # 0-0.5 /m axis apart, so their labels must not share a row; the dropper's
    # (0.18 /m) is far enough from both to go back to the first row.
    from types import SimpleNamespace

    from cwa.report.figures import _LABEL_MIN_GAP, PSD_MAX_FREQUENCY_PER_M, _label_rows

    peaks = [
        SimpleNamespace(frequency_per_m=1 / w, structure=s)
        for w, s in ((5.5, "dropper"), (60.0, "span"), (30.0, "half_span"), (120.0, "two_spans"))
    ]
    rows = {p.structure: row for p, row in _label_rows(peaks, PSD_MAX_FREQUENCY_PER_M)}
    assert rows == {"two_spans": 0, "span": 1, "half_span": 2, "dropper": 0}
    # and within a row, no two labels closer than the gap
    placed = _label_rows(peaks, PSD_MAX_FREQUENCY_PER_M)
    for r in set(rows.values()):
        xs = sorted(p.frequency_per_m / PSD_MAX_FREQUENCY_PER_M for p, row in placed if row == r)
        assert all(b - a >= _LABEL_MIN_GAP for a, b in zip(xs, xs[1:], strict=False))


def test_a_pdf_table_of_sentences_wraps_them_inside_the_page_at_its_own_size():
    # The analysis notes are sentences of 200 characters: set on one line each they
    # shrank the table to its smallest font and still ran off the page.
    from cwa.report.pdf import (
        A4_IN,
        CHAR_EM,
        MARGIN_IN,
        TABLE_FONT_PT,
        WRAP_MIN_CHARS,
        table_layout,
    )

    width_in = A4_IN[0] - 2 * MARGIN_IN
    note = (
        "2021 avg: AIC is lowest at order 99, near the largest searched (100): a lower "
        "minimum may lie beyond it (--max-ar-order searches further, up to a third of the "
        "bins), and an order this high may over-fit a nearly periodic profile"
    )
    rows = [["all", note], ["all", note.replace("2021", "2022")], ["all", "short"]]
    layout = table_layout(["series", "note"], rows, width_in)
    assert layout.size_pt == TABLE_FONT_PT
    char_in = layout.size_pt * CHAR_EM / 72
    assert sum(layout.widths_chars) * char_in <= width_in + 1e-9
    for row, cells in zip(rows, layout.cell_lines, strict=True):
        for text, lines, w in zip(row, cells, layout.widths_chars, strict=True):
            assert " ".join(lines) == text  # every word kept, in order
            assert all(len(line) <= w - 2 for line in lines)
    assert len(layout.cell_lines[0][1]) >= 2 and layout.cell_lines[2][1] == ["short"]
    # A table of many short numeric columns still shrinks, unwrapped, as before
    numbers = [[f"{k}.{j:03d}" for j in range(40)] for k in range(3)]
    wide = table_layout([f"c{j}" for j in range(40)], numbers, width_in)
    assert wide.size_pt < TABLE_FONT_PT
    assert all(len(c) == 1 for cells in wide.cell_lines for c in cells)
    assert max(wide.widths_chars) < WRAP_MIN_CHARS


def test_a_scalogram_shows_where_a_campaign_did_not_measure(tmp_path):
    # The 2024 campaign measured 300-600 m only: its scalogram's 0-300 m is unknown, not
    # low power, and is painted flat light grey; campaigns with only short dropouts
    # (bridged before the transform) have no such patch but at the grid's ends their
    # offsets leave bare (under 2 m), and the title does not mention it then.
    from matplotlib.colors import to_rgba

    from cwa.report.figures import NOT_MEASURED_COLOUR, scalograms
    from cwa.survey import read_survey

    df, _ = make_example_survey(seed=3)
    part = df[(df["year"] < 2024) | (df["position_m"] >= 300.0)]
    for data, cut in ((part, True), (df, False)):
        path = tmp_path / f"s{cut}.csv"
        data.to_csv(path, index=False)
        f = analyze_survey(read_survey(path), AnalysisSettings())[0]
        fig = scalograms(f, "avg")
        assert ("not measured" in fig._suptitle.get_text()) is cut
        grey = to_rgba(NOT_MEASURED_COLOUR)
        for ax, year in zip(fig.axes, f.aligned.years, strict=False):
            patches = [im for im in ax.get_images() if im.cmap(0.5) == grey]
            assert len(patches) <= 1
            shown = np.zeros(1, dtype=bool)
            if patches:
                shown = np.isfinite(np.asarray(patches[0].get_array(), dtype=float)[0])
                x = np.linspace(*patches[0].get_extent()[:2], shown.size)
            if cut and year == 2024:
                # the unmeasured first half of the line, and nothing after it
                assert shown[x < 295.0].all() and not shown[(x > 305.0) & (x < 598.0)].any()
            elif patches:
                assert not shown[(x > 2.0) & (x < 598.0)].any()
        fig.clear()


def test_a_first_campaign_of_part_of_the_line_leaves_the_rest_in_the_report(tmp_path):
    # The first campaign, the reference, measured 0-300 m only: the irregularities the
    # later campaigns found on 300-600 m are in the action table (the grid had been cut
    # to the reference's stretch), and the loss rates say which stretch they are of.
    survey, _ = make_example_survey()  # 600 m, two irregularities to plan beyond 300 m
    whole_csv, path = tmp_path / "whole.csv", tmp_path / "first.csv"
    survey.to_csv(whole_csv, index=False)
    survey[(survey["year"] > 2021) | (survey["position_m"] < 300.0)].to_csv(path, index=False)
    out, whole = tmp_path / "r", tmp_path / "w"
    for csv, folder in ((path, out), (whole_csv, whole)):
        argv = ["report", str(csv), *GEOMETRY, "--figures", "0", "--out", str(folder), "--quiet"]
        assert main(argv) == 0

    def action_positions(folder):
        html = _report_text(folder)
        actions = html[html.index('<section id="actions"') : html.index('<section id="condition"')]
        row = r'data-action="(?:replace_now|plan)"[^>]*data-position-m="([\d.]+)"'
        found = re.findall(row, actions)
        return sorted(float(x) for x in found)

    beyond = [x for x in action_positions(out) if x > 300.0]
    assert beyond and beyond == [x for x in action_positions(whole) if x > 300.0]
    assert "The loss rates are taken on 1." in _report_text(out)
    assert "loss rates are taken on" not in _report_text(whole)
