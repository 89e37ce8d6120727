"""``cwa compare`` end to end: outputs, user effect files and bad input (exit 2, no folder)."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_compare_run import TINY, tiny_survey

from cwa.cli import main
from cwa.compare.scores import loss_scores

EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "example" / "thickness.csv"

FAST = [
    "--speed-kmh",
    "170",
    "--element-length-m",
    "1.0",
    "--output-spacing-m",
    "0.25",
    "--workers",
    "1",
]

USER_EFFECT = '''
from dataclasses import dataclass

import numpy as np

from cwa.compare.effects import EffectParameter, WearTermEffect


@dataclass(frozen=True)
class LowForceWear:
    """Loss that grows where the force is low, as a stand-in for a user's physics."""

    name: str = "low_force"

    def __call__(self, contact):
        force = np.maximum(contact.contact_force_n, 1.0)
        return 5.0e3 / force


EFFECT = WearTermEffect(
    term=LowForceWear(),
    physics="a made-up wear that grows as the contact force falls",
    signature="loss at low force",
    without="no loss at low force",
    parameters=(EffectParameter("c_low_force", "-", True, "fitted factor"),),
)
'''


@pytest.fixture(scope="module")
def case_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("compare_cli")
    (folder / "tiny.toml").write_text(TINY)
    tiny_survey().drop(columns=["epoch_year", "section", "wire"]).to_csv(
        folder / "survey.csv", index=False
    )
    tiny_survey(n_years=2).drop(columns=["epoch_year", "section", "wire"]).to_csv(
        folder / "two.csv", index=False
    )
    (folder / "user_effect.py").write_text(USER_EFFECT)
    return folder


def _run(capsys, argv):
    try:
        code = main(["compare", *argv])
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _args(folder, survey="survey.csv", *extra):
    return [str(folder / survey), "--config", str(folder / "tiny.toml"), *FAST, *extra]


@pytest.fixture(scope="module")
def full_run(case_files):
    out = case_files / "out"
    code = main(
        [
            "compare",
            *_args(case_files),
            "--passes-per-day",
            "100",
            "--current-a",
            "600",
            "--effects",
            "mechanical,+arcing",
            "--effect-file",
            str(case_files / "user_effect.py"),
            "--out",
            str(out),
        ]
    )
    return code, out


def test_outputs_and_diagnosis(full_run):
    code, out = full_run
    assert code == 0
    for name in (
        "diagnosis.json",
        "residual.csv",
        "ladder.csv",
        "residual_along_line.png",
        "error_ladder.png",
        "candidate_evidence.png",
        "residual_spectrum.png",
        "binarisation.png",
    ):
        assert (out / name).is_file(), name
    d = json.loads((out / "diagnosis.json").read_text())
    assert d["baseline"]["effects"] == ["mechanical"]
    assert np.isfinite(d["baseline"]["rmse_mm"]) and d["noise_floor_mm"] > 0
    assert [r["added"] for r in d["ladder"]] == [None, "arcing"]
    assert "low_force" in {c["effect"] for c in d["candidates"]}
    for key in ("binarisation", "residual_by_class", "residual_psd_peaks", "failures"):
        assert key in d
    # each correlation carries its p-value on the effective bins, never more than the bins
    for name, c in d["residual_correlations"].items():
        if c["r"] is not None:
            assert 0.0 <= c["p_value"] <= 1.0, name
            assert 3.0 <= c["n_effective"] <= c["n_bins"], name


def test_residual_table_reproduces_the_final_rmse(full_run):
    _, out = full_run
    table = pd.read_csv(out / "residual.csv")
    d = json.loads((out / "diagnosis.json").read_text())
    rmse = loss_scores(table["measured_mm"], table["predicted_mm"]).rmse_mm
    assert rmse == pytest.approx(d["ladder"][-1]["rmse_mm"], rel=1e-9)
    np.testing.assert_allclose(
        table["residual_mm"], table["measured_mm"] - table["predicted_mm"], atol=1e-12
    )


def test_user_effect_joins_the_ladder(case_files, tmp_path, capsys):
    out = tmp_path / "user"
    code, stdout, _ = _run(
        capsys,
        [
            *_args(case_files),
            "--passes-per-year",
            "36000",
            "--effects",
            "mechanical,+low_force",
            "--effect-file",
            str(case_files / "user_effect.py"),
            "--out",
            str(out),
        ],
    )
    assert code == 0
    assert "adding low_force" in stdout
    ladder = pd.read_csv(out / "ladder.csv")
    assert list(ladder["added"].fillna("")) == ["", "low_force"]


def test_two_campaigns_are_fitted_in_sample_with_a_warning(case_files, tmp_path, capsys):
    out = tmp_path / "two"
    code, _, err = _run(
        capsys, [*_args(case_files, "two.csv"), "--passes-per-day", "100", "--out", str(out)]
    )
    assert code == 0
    assert "in-sample" in err
    d = json.loads((out / "diagnosis.json").read_text())
    assert d["baseline"]["in_sample"] is True
    assert d["baseline"]["spatial_cv_rmse_mm"] is not None
    # --quiet: the same results, the warning only in diagnosis.json, nothing on the terminal
    quiet = tmp_path / "quiet"
    argv = [*_args(case_files, "two.csv"), "--passes-per-day", "100", "--out", str(quiet)]
    code, stdout, err = _run(capsys, [*argv, "--quiet"])
    assert code == 0 and stdout == "" and err == ""
    again = json.loads((quiet / "diagnosis.json").read_text())
    assert again["baseline"] == d["baseline"]
    assert any("in-sample" in w for w in again["warnings"])


def test_a_later_reference_year_places_the_campaigns_a_flat_new_wire_cannot(
    case_files, tmp_path, capsys
):
    # The tiny survey's first campaign is a new wire, one value everywhere: aligned on
    # it, no offset is estimated and the later campaigns are doubtful. Aligned on 2021,
    # 2022 is estimated and nothing is doubtful (the flat 2020 is only named).
    argv = [*_args(case_files), "--passes-per-day", "100"]
    first = tmp_path / "first"
    code, stdout, _ = _run(capsys, [*argv, "--out", str(first)])
    assert code == 0 and stdout.startswith("caution: the alignment of campaigns 2021, 2022")
    assert json.loads((first / "diagnosis.json").read_text())["doubtful_campaigns"] == [
        2021,
        2022,
    ]
    later = tmp_path / "later"
    code, stdout, err = _run(capsys, [*argv, "--reference-year", "2021", "--out", str(later)])
    assert code == 0 and not stdout.startswith("caution")
    assert "alignment of 2020: not estimated: the campaign is flat" in err
    d = json.loads((later / "diagnosis.json").read_text())
    assert d["alignment"]["reference_year"] == 2021 and d["doubtful_campaigns"] == []
    assert d["alignment"]["shift_m"]["2021"] == 0.0


BAD_EFFECT_FILES = {
    "broken.py": ("import nonexistent_module_xyz\n", "failed to import"),
    "no_method.py": (
        textwrap.dedent(
            """
            class NoLoss:
                name = "no_loss"
                physics = signature = without = "text"
                parameters = ()
                needs = ()

            EFFECT = NoLoss()
            """
        ),
        "loss_mm",
    ),
}


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--passes-per-day", "100", "--effects", "mechanical,+frication"], "unknown effect"),
        (["--effects", "mechanical"], "needs passes"),
        (["--passes-per-day", "100", "--effects", "mechanical,+arcing"], "needs current"),
        (["--passes-per-day", "100", "--survey-offset-m", "45"], "survey.csv: the survey covers"),
        (["--passes-per-day", "100", "--effects", "+arcing"], "baseline"),
        (["--passes-per-day", "100", "--speed-count", "4"], "--speed-count"),
        (["--passes-per-day", "100", "--speed-kmh", "nan"], "--speed-kmh: must be a positive"),
        (["--passes-per-day", "100", "--speed-spread-kmh", "170"], "--speed-spread-kmh"),
        (["--passes-per-day", "100", "--height-irregularity", "-1"], "an RMS must be >= 0"),
        (["--passes-per-day", "100", "--height-irregularity", "bumps.csv"], "nor an existing"),
        (
            ["--passes-per-day", "100", "--height-irregularity", "low", "--irregularity-seed"]
            + ["-1"],
            "--irregularity-seed: must be a whole number >= 0, got -1",
        ),
        (["--passes-per-day", "100", "--wire-profile", "exact"], "invalid choice: 'exact'"),
        (["--passes-per-day", "100", "--score-block-m", "0.7"], "whole number of the survey's"),
        (["--passes-per-day", "100", "--score-block-m", "nan"], "whole number of the survey's"),
        (["--passes-per-day", "100", "--reference-year", "2019"], "--reference-year 2019: not in"),
        (
            ["--passes-per-day", "100", "--reference-year", "2021", "--campaign-offset"]
            + ["2021:0.5"],
            "2021 is the reference campaign",
        ),
    ],
)
def test_bad_input_exits_2_without_output(case_files, tmp_path, capsys, extra, message):
    out = tmp_path / "bad"
    code, _, err = _run(capsys, [*_args(case_files), *extra, "--out", str(out)])
    assert code == 2
    assert message in err and err.count("\n") == 1
    assert not out.exists()


def test_a_single_campaign_is_refused_naming_its_file(case_files, tmp_path, capsys):
    one = tmp_path / "thickness_2021.csv"
    survey = pd.read_csv(case_files / "survey.csv")
    survey[survey["year"] == 2021].drop(columns="year").to_csv(one, index=False)
    out = tmp_path / "bad"
    argv = [str(one), *_args(case_files)[1:], "--passes-per-day", "100", "--out", str(out)]
    code, _, err = _run(capsys, argv)
    assert code == 2 and err.count("\n") == 1
    assert f"{one}: one campaign (2021); a comparison needs at least two" in err
    assert not out.exists()


def test_a_foreign_out_folder_is_refused_before_any_simulation(
    case_files, tmp_path, capsys, monkeypatch
):
    import cwa.compare.run

    def simulate(*args, **kwargs):
        raise AssertionError("the comparison ran before --out was checked")

    monkeypatch.setattr(cwa.compare.run, "compare_survey", simulate)
    theirs = tmp_path / "theirs"
    theirs.mkdir()
    (theirs / "notes.txt").write_text("keep")
    argv = [*_args(case_files), "--passes-per-day", "100"]
    code, _, err = _run(capsys, [*argv, "--out", str(theirs)])
    assert code == 2 and "was not made by cwa" in err and err.count("\n") == 1
    assert [p.name for p in theirs.iterdir()] == ["notes.txt"]
    # several survey files are one survey; the output may not hold any of them (here a
    # folder of an earlier run that a survey file was saved into)
    own = tmp_path / "own"
    assert main(["analyze", str(case_files / "two.csv"), "--out", str(own), "--quiet"]) == 0
    saved = own / "later.csv"
    saved.write_text((case_files / "survey.csv").read_text())
    code, _, err = _run(capsys, [str(saved), *argv, "--out", str(own)])
    assert code == 2 and f"the output folder holds the input {saved}" in err
    assert saved.exists()


@pytest.mark.parametrize("name", sorted(BAD_EFFECT_FILES))
def test_bad_effect_file_exits_2_without_output(case_files, tmp_path, capsys, name):
    source, message = BAD_EFFECT_FILES[name]
    path = tmp_path / name
    path.write_text(source)
    out = tmp_path / "bad"
    code, _, err = _run(
        capsys,
        [
            *_args(case_files),
            "--passes-per-day",
            "100",
            "--effect-file",
            str(path),
            "--out",
            str(out),
        ],
    )
    assert code == 2
    assert message in err and err.count("\n") == 1
    assert not out.exists()


@pytest.mark.slow
def test_example_survey_end_to_end(tmp_path, capsys):
    out = tmp_path / "example"
    code, stdout, _ = _run(
        capsys,
        [
            str(EXAMPLE),
            "--preset",
            "dutch-1.5kv",
            "--speed-kmh",
            "120",
            "--passes-per-day",
            "100",
            "--current-a",
            "400",
            "--workers",
            "2",
            "--out",
            str(out),
        ],
    )
    assert code == 0
    d = json.loads((out / "diagnosis.json").read_text())
    assert set(d) >= {"baseline", "noise_floor_mm", "candidates", "failures", "ladder"}
    assert np.isfinite(d["baseline"]["rmse_mm"]) and d["noise_floor_mm"] > 0
    assert len(d["binarisation"]) == 3
    assert "held-out RMSE" in stdout


def test_a_simulation_cache_makes_a_rerun_with_another_effect_simulate_nothing(
    case_files, tmp_path, capsys, monkeypatch
):
    import cwa.compare.simulation_store as simulation_store
    import cwa.compare.simulations as simulations

    cache = tmp_path / "sims"
    argv = [*_args(case_files), "--passes-per-day", "100", "--current-a", "600"]
    argv += ["--simulation-cache", str(cache)]
    simulations.clear_simulation_cache()
    code, _, _ = _run(capsys, [*argv, "--out", str(tmp_path / "first")])
    assert code == 0
    stored = sorted(cache.glob("*.npz"))
    assert stored and (cache / "cwa-manifest.json").is_file()
    # a new process: nothing in memory, every run from the folder
    simulations.clear_simulation_cache()

    def no_run(job):
        raise AssertionError("simulated again")

    monkeypatch.setattr(simulations, "_run", no_run)
    code, _, err = _run(
        capsys, [*argv, "--effects", "mechanical,+arcing", "--out", str(tmp_path / "again")]
    )
    assert code == 0, err
    first = json.loads((tmp_path / "first" / "diagnosis.json").read_text())
    again = json.loads((tmp_path / "again" / "diagnosis.json").read_text())
    assert again["baseline"] == first["baseline"]
    assert again["noise_floor_mm"] == first["noise_floor_mm"]
    assert sorted(cache.glob("*.npz")) == stored
    # runs this process made before a cache was named go into it too
    fresh = tmp_path / "fresh"
    code, _, _ = _run(capsys, [*argv[:-1], str(fresh), "--out", str(tmp_path / "fresh_out")])
    assert code == 0 and sorted(p.name for p in fresh.glob("*.npz")) == [p.name for p in stored]
    # other code (another cwa) does not take them: the run is simulated
    simulations.clear_simulation_cache()
    monkeypatch.setattr(simulation_store, "code_fingerprint", lambda: "other code")
    with pytest.raises(AssertionError, match="simulated again"):
        _run(capsys, [*argv, "--out", str(tmp_path / "other")])


@pytest.mark.parametrize("where", ["foreign", "inside_out", "under_a_file", "the_input", "bad_run"])
def test_a_simulation_cache_is_refused_where_it_is_not_cwa_s(case_files, tmp_path, capsys, where):
    # and a run refused before its first simulation leaves no cache folder behind
    out = tmp_path / "out"
    places = {"foreign": tmp_path / "mine", "inside_out": out / "sims"}
    places["the_input"] = case_files / "survey.csv"
    places["under_a_file"] = tmp_path / "notes.txt" / "sims"
    cache = places.get(where, tmp_path / "new")
    if where == "foreign":
        cache.mkdir()
        (cache / "notes.txt").write_text("my own file")
    if where == "under_a_file":
        cache.parent.write_text("my own file")
    argv = [*_args(case_files), "--passes-per-day", "100", "--simulation-cache", str(cache)]
    if where == "bad_run":
        argv += ["--effects", "mechanical,+arcing"]  # arcing needs --current-a
    code, _, err = _run(capsys, [*argv, "--out", str(out)])
    assert code == 2
    assert err.count("\n") == 1 and "Traceback" not in err
    assert ("current" if where == "bad_run" else str(cache)) in err
    assert not out.exists()
    if where == "foreign":
        assert sorted(p.name for p in cache.iterdir()) == ["notes.txt"]
    elif where == "under_a_file":
        assert cache.parent.read_text() == "my own file"
    elif where == "the_input":
        assert "is the input" in err and cache.is_file()
    else:
        assert not cache.exists()
