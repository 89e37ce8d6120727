"""``--campaign-offset YEAR:M``: campaigns placed where the user says, not where they correlate."""

from __future__ import annotations

import json

import pytest

from cwa.cli import main
from cwa.commands._offsets import check_campaign_offsets, parse_campaign_offsets
from cwa.errors import InputError
from cwa.example_data import make_example_survey

SHIFTS_M = (0.0, 0.6, -1.1, 1.45)


@pytest.fixture(scope="module")
def survey_csv(tmp_path_factory):
    survey, _ = make_example_survey(seed=5, shifts_m=SHIFTS_M)
    path = tmp_path_factory.mktemp("offsets") / "survey.csv"
    survey.to_csv(path, index=False)
    return path


def test_parse_reads_repeated_year_metre_pairs():
    assert parse_campaign_offsets(None) is None
    assert parse_campaign_offsets(["2022:0.4", "2023:-1.25"]) == {2022: 0.4, 2023: -1.25}


@pytest.mark.parametrize("text", ["2022=0.4", "2022", "x:1", "2022:", "2022:nan", "2022:inf"])
def test_parse_refuses_what_is_not_year_and_metres(text):
    with pytest.raises(InputError, match="expected YEAR:METRES"):
        parse_campaign_offsets([text])


def test_parse_refuses_a_campaign_given_twice():
    with pytest.raises(InputError, match="given twice"):
        parse_campaign_offsets(["2022:0.1", "2022:0.2"])


def test_check_refuses_unknown_campaigns_and_a_moved_reference():
    years = {2021, 2022, 2023}
    check_campaign_offsets({2022: 0.3, 2021: 0.0}, years, None)
    with pytest.raises(InputError, match="no campaign 2030"):
        check_campaign_offsets({2030: 0.3}, years, None)
    with pytest.raises(InputError, match="2021 is the reference"):
        check_campaign_offsets({2021: 0.3}, years, None)
    with pytest.raises(InputError, match="2022 is the reference"):
        check_campaign_offsets({2022: 0.3}, years, 2022)


def test_analyze_places_given_campaigns_at_their_offsets_and_estimates_the_rest(
    survey_csv, tmp_path
):
    out = tmp_path / "given"
    # a deliberately wrong offset for 2023 (a bin, 0.5 m, off the truth), so that using it
    # cannot be mistaken for estimating it
    given = SHIFTS_M[2] + 0.5
    code = main(
        ["analyze", str(survey_csv), "--out", str(out), "--quiet"]
        + ["--campaign-offset", f"2023:{given}", "--campaign-offset", "2021:0"]
    )
    assert code == 0
    findings = json.loads((out / "findings.json").read_text())
    alignment = findings["sections"][0]["alignment"]
    # the reference campaign's offset is 0 by definition, not a given one
    assert alignment["given_years"] == [2023]
    assert alignment["shift_m"]["2023"] == pytest.approx(given, abs=1e-4)
    # the others are still estimated, within the alignment's precision on this light
    # wear (≈ 0.02 m RMS, cwa.compare.noise_floor; 0.025 m is its assumed uncertainty)
    for year, truth in zip((2022, 2024), (SHIFTS_M[1], SHIFTS_M[3]), strict=True):
        assert alignment["shift_m"][str(year)] == pytest.approx(truth, abs=0.05)
    assert findings["settings"]["campaign_offsets_m"] == {
        "2021": 0.0,
        "2023": pytest.approx(given),
    }
    # the texture no longer lines up where the offset is wrong
    plain = tmp_path / "plain"
    assert main(["analyze", str(survey_csv), "--out", str(plain), "--quiet"]) == 0
    estimated = json.loads((plain / "findings.json").read_text())["sections"][0]["alignment"]
    assert estimated["given_years"] == []
    assert alignment["correlation"]["2023"] < estimated["correlation"]["2023"] - 0.1


@pytest.mark.parametrize(
    ("values", "message"),
    [
        (["2022=0.4"], "expected YEAR:METRES"),
        (["2030:0.4"], "no campaign 2030"),
        (["2021:0.4"], "2021 is the reference campaign"),
        # 700 mm typed as metres puts the 600 m campaign beside the wire, not on it
        (["2022:700"], "puts that campaign at 700.0 to 1299.5 m, off the reference campaign"),
    ],
)
@pytest.mark.parametrize("command", ["analyze", "report"])
def test_bad_offsets_exit_2_with_one_line_and_no_output(
    survey_csv, tmp_path, capsys, command, values, message
):
    out = tmp_path / "o"
    args = [command, str(survey_csv), "--out", str(out), "--quiet"]
    for v in values:
        args += ["--campaign-offset", v]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and err.count("\n") == 0
    assert not out.exists()


def test_compare_refuses_bad_offsets_before_any_simulation(survey_csv, tmp_path, capsys):
    out = tmp_path / "c"
    args = ["compare", str(survey_csv), "--preset", "dutch-1.5kv", "--speed-kmh", "120"]
    args += ["--passes-per-day", "100", "--out", str(out), "--campaign-offset", "2030:0.1"]
    assert main(args) == 2
    assert "no campaign 2030" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--campaign-offset-uncertainty-m", "0.02"], "give the offsets it describes"),
        (
            ["--campaign-offset", "2022:0.6", "--campaign-offset-uncertainty-m", "-0.1"],
            "expected an uncertainty >= 0 m",
        ),
    ],
)
def test_compare_refuses_an_offset_uncertainty_without_offsets_or_below_zero(
    survey_csv, tmp_path, capsys, extra, message
):
    out = tmp_path / "c"
    args = ["compare", str(survey_csv), "--preset", "dutch-1.5kv", "--speed-kmh", "120"]
    args += ["--passes-per-day", "100", "--out", str(out), *extra]
    assert main(args) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
