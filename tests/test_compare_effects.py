"""The effect catalogue: built-in wear-term effects, user effect files and their errors."""

import textwrap

import numpy as np
import pytest

from cwa.compare.catalogue import (
    check_dynamic_runs,
    effect_catalogue,
    load_effect_file,
    select_effects,
)
from cwa.compare.dynamic import dynamic_effects, is_dynamic
from cwa.compare.effects import (
    IntervalConditions,
    SimulatedPass,
    area_to_thickness_loss_mm,
    builtin_effects,
    check_needs,
    signature_matrix,
)
from cwa.compare.line_effects import is_searched
from cwa.errors import InputError
from cwa.sim.model import RunSettings
from cwa.wear.per_pass import bin_edges_m, wear_per_pass
from cwa.wear.traffic import SpeedDistribution
from cwa.wire import segment_area_mm2, wire_type

SPEED_M_S = 200.0 / 3.6


def _interval(passes=30_000.0, initial_loss_mm=0.8):
    """One strip over 40 m: force high around 10 m, contact lost around 30 m."""
    x = np.arange(0.0, 40.0, 0.02)
    force = 90.0 + 60.0 * np.exp(-(((x - 10.0) / 1.0) ** 2))
    force[(x > 29.5) & (x < 30.5) & (np.arange(x.size) % 2 == 0)] = 0.0
    current = np.full(x.size, 400.0)
    edges = bin_edges_m(0.0, 40.0, 0.5)
    wear = wear_per_pass(x, force, current, SPEED_M_S, edges)
    centres = 0.5 * (edges[:-1] + edges[1:])
    interval = IntervalConditions(
        position_m=centres,
        passes=passes,
        initial_loss_mm=np.full(centres.size, initial_loss_mm),
        wire=wire_type("AC-100"),
        simulated=(SimulatedPass(wear, SPEED_M_S, 1.0),),
    )
    return interval, wear


def test_wear_term_effects_reproduce_the_per_pass_wear():
    interval, wear = _interval()
    by_term = wear.worn_area_by_term_mm2()
    for name, effect in builtin_effects().items():
        loss = effect.loss_mm(interval)
        expected = area_to_thickness_loss_mm(
            interval.passes * by_term[name], interval.initial_loss_mm, 12.0
        )
        np.testing.assert_allclose(loss, expected, rtol=1e-12, atol=1e-15)


def test_signatures_sit_where_their_physics_says():
    interval, _ = _interval()
    effects = builtin_effects()
    x = interval.position_m
    mechanical = effects["mechanical"].loss_mm(interval)
    arcing = effects["arcing"].loss_mm(interval)
    lubrication = effects["current_lubrication"].loss_mm(interval)
    joule = effects["joule"].loss_mm(interval)
    # friction peaks at the force peak, arcing only where contact is lost
    assert abs(x[np.argmax(mechanical)] - 10.0) <= 0.5
    assert np.all(arcing[np.abs(x - 30.0) > 1.0] == 0.0)
    assert np.all(arcing[np.abs(x - 30.0) < 0.4] > 0.0)
    # lubrication only lowers the wear; the contact resistance R_c(F) falls with force,
    # so Joule heating is lower at the force peak than on the 90 N stretch in contact
    assert np.all(lubrication <= 0.0)
    assert joule[np.abs(x - 10.0) < 0.4].max() < joule[np.abs(x - 20.0) < 0.4].min()


def test_area_to_thickness_is_the_circular_segment():
    # 12 mm wire worn 0.8 mm: adding the segment area difference to 1.0 mm gives 0.2 mm
    added = segment_area_mm2(1.0, 12.0) - segment_area_mm2(0.8, 12.0)
    assert area_to_thickness_loss_mm(added, 0.8, 12.0) == pytest.approx(0.2, rel=1e-9)
    assert area_to_thickness_loss_mm(-added, 0.8, 12.0) == pytest.approx(-0.2, rel=1e-9)


def test_select_effects_names_the_known_ones_when_one_is_unknown():
    catalogue = effect_catalogue()
    assert [e.name for e in select_effects(["mechanical", "arcing"], catalogue)] == [
        "mechanical",
        "arcing",
    ]
    with pytest.raises(InputError, match="unknown effect 'sparks'; known effects: arcing") as e:
        select_effects(["sparks"], catalogue)
    assert "did you mean" not in str(e.value)
    # a typing slip gets the name it was meant to be
    with pytest.raises(InputError, match="unknown effect 'arcng'.*did you mean 'arcing'\\?$"):
        select_effects(["mechanical", "arcng"], catalogue)
    with pytest.raises(InputError, match="did you mean 'current_lubrication'"):
        select_effects(["current-lubrication"], catalogue)
    with pytest.raises(InputError, match="twice"):
        select_effects(["joule", "joule"], catalogue)


USER_EFFECT = """
from dataclasses import dataclass

import numpy as np

from cwa.compare.effects import EffectParameter, WearTermEffect


@dataclass(frozen=True)
class Polishing:
    rate_mm3_per_km: float = 2.0
    name: str = "polishing"

    def __call__(self, contact):
        return np.where(contact.contact_force_n > 100.0, self.rate_mm3_per_km, 0.0)


EFFECT = WearTermEffect(
    term=Polishing(),
    physics="polishing of the wire where the strip presses hard",
    signature="constant loss wherever the force exceeds 100 N",
    without="no loss at high force beyond friction",
    parameters=(EffectParameter("c_polishing", "-", True, "scale"),),
)
"""


def test_a_user_effect_file_is_loaded_and_used(tmp_path):
    path = tmp_path / "my_effect.py"
    path.write_text(USER_EFFECT)
    (effect,) = load_effect_file(path)
    assert effect.name == "polishing"
    catalogue = effect_catalogue([effect])
    assert select_effects(["polishing"], catalogue) == (effect,)
    interval, wear = _interval()
    loss = effect.loss_mm(interval)
    x = interval.position_m
    force = wear.mean_contact_force_n[:, 0]
    assert np.all(loss[force <= 100.0] == 0.0)
    assert np.all(loss[force > 100.0] > 0.0) and np.any(np.abs(x[force > 100.0] - 10.0) < 1.0)


USER_DYNAMIC_EFFECT = """
import dataclasses
from dataclasses import dataclass

from cwa.compare.effects import EffectParameter


@dataclass(frozen=True)
class SlowTraffic:
    speed_factor: float = 0.9
    name: str = "slow_traffic"
    physics: str = "trains run slower than the timetable speed"
    signature: str = "the force pattern of a lower speed"
    without: str = "all traffic at the timetable speed"
    parameters: tuple = (EffectParameter("s_slow_traffic", "-", True, "share"),)
    needs: tuple = ("passes",)

    def runs(self, settings, speeds):
        return tuple(
            (dataclasses.replace(settings, speed_kmh=self.speed_factor * v), w)
            for v, w in zip(speeds.speeds_kmh, speeds.weights, strict=True)
        )


EFFECT = SlowTraffic()
"""


def test_a_user_dynamic_effect_file_is_loaded_and_its_runs_pass_the_check(tmp_path):
    path = tmp_path / "slow_traffic.py"
    path.write_text(USER_DYNAMIC_EFFECT)
    (effect,) = load_effect_file(path)
    assert effect.name == "slow_traffic" and is_dynamic(effect)
    assert select_effects(["slow_traffic"], effect_catalogue([effect])) == (effect,)
    speeds = SpeedDistribution((150.0, 200.0), (0.25, 0.75))
    runs = check_dynamic_runs(effect.name, effect.runs(RunSettings(200.0), speeds))
    assert [s.speed_kmh for s, _ in runs] == pytest.approx([135.0, 180.0])
    assert [w for _, w in runs] == [0.25, 0.75]
    assert all(s.output_spacing_m == RunSettings(200.0).output_spacing_m for s, _ in runs)


def test_builtin_dynamic_effects_return_runs_that_pass_the_check():
    settings = RunSettings(120.0)
    speeds = SpeedDistribution((120.0,), (1.0,))
    for name, effect in dynamic_effects().items():
        if is_searched(effect):
            runs = effect.variant_runs(settings, 30.0, 5.0)
        else:
            runs = effect.runs(settings, speeds)
        assert check_dynamic_runs(name, runs) == tuple(runs)


@pytest.mark.parametrize(
    "runs, message",
    [
        ((), "non-empty tuple"),
        ([RunSettings(100.0), 1.0], "run 0 is not a .RunSettings, share. pair"),
        (((RunSettings(100.0), 0.5), (RunSettings(110.0), 0.4)), "sum to 0.9, not 1"),
        (((RunSettings(100.0), 0.5), (RunSettings(110.0), 0.5 + 2e-6)), "sum to 1.000002, not 1"),
        (
            ((RunSettings(100.0), 0.5), (RunSettings(100.0, n_pantographs=2), 0.5)),
            "mix 1 and 2 pantographs",
        ),
        ((({"speed_kmh": 100.0}, 1.0),), "run 0 has dict where cwa.sim.model.RunSettings"),
        (((100.0, 1.0),), "run 0 has float where"),
        (((RunSettings(100.0), "1"),), "share '1'"),
        (((RunSettings(100.0), True),), "share True"),
        (((RunSettings(100.0), 1.5), (RunSettings(110.0), -0.5)), "run 1 has share -0.5"),
        (((RunSettings(100.0), float("nan")),), "share nan"),
    ],
)
def test_check_dynamic_runs_rejects_what_the_comparison_cannot_simulate(runs, message):
    with pytest.raises(InputError, match=f"^effect 'mine': .*{message}") as caught:
        check_dynamic_runs("mine", runs)
    assert "\n" not in str(caught.value)


def test_check_dynamic_runs_renormalises_shares_within_the_tolerance():
    runs = [(RunSettings(100.0), 0.5), (RunSettings(110.0), 0.5 + 5e-7)]
    checked = check_dynamic_runs("mine", runs)
    assert isinstance(checked, tuple) and [s for s, _ in checked] == [s for s, _ in runs]
    assert sum(w for _, w in checked) == pytest.approx(1.0, abs=1e-12)
    assert checked[0][1] < checked[1][1]


@pytest.mark.parametrize(
    "source, message",
    [
        ("import numpy as np\nEFFECT = = 3\n", "failed to import: SyntaxError"),
        ("raise RuntimeError('boom')\n", "failed to import: RuntimeError: boom"),
        ("X = 1\n", "defines neither EFFECT nor EFFECTS"),
        (
            USER_EFFECT.replace(
                'physics="polishing of the wire where the strip presses hard",', ""
            ),
            "failed to import: TypeError",
        ),
        (
            USER_EFFECT.replace('name: str = "polishing"', 'name: str = "mechanical"'),
            "already in the catalogue",
        ),
        (
            USER_DYNAMIC_EFFECT.replace(
                "def runs(self, settings, speeds):", "def runs(self, settings):"
            ),
            "runs but it must take exactly two arguments",
        ),
        (
            "class E:\n    name = 'e'\n    physics = signature = without = 'x'\n"
            "    parameters = ()\n    needs = ()\n"
            "    def loss_mm(self, interval, extra):\n        return 0.0\nEFFECT = E()\n",
            "loss_mm but it must take exactly one argument",
        ),
        (
            USER_EFFECT.replace('EffectParameter("c_polishing", "-", True, "scale"),', '"c",'),
            "tuple of cwa.compare.effects.EffectParameter",
        ),
    ],
)
def test_bad_effect_files_raise_input_errors(tmp_path, source, message):
    path = tmp_path / "bad_effect.py"
    path.write_text(textwrap.dedent(source))
    with pytest.raises(InputError, match=message) as caught:
        effect_catalogue(load_effect_file(path))
    assert "\n" not in str(caught.value)


def test_an_effect_with_neither_method_names_the_file_and_both_interfaces(tmp_path):
    path = tmp_path / "no_method.py"
    path.write_text(
        "class E:\n    name = 'e'\n    physics = signature = without = 'x'\n"
        "    parameters = ()\n    needs = ()\nEFFECT = E()\n"
    )
    with pytest.raises(InputError) as caught:
        load_effect_file(path)
    message = str(caught.value)
    assert message.startswith(f"effect file {path}: effect 'e' needs a method")
    assert "loss_mm(interval)" in message and "runs(settings, speeds)" in message
    assert "\n" not in message


def test_a_missing_effect_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        load_effect_file(tmp_path / "absent.py")
    with pytest.raises(InputError, match="is a folder, expected a Python file"):
        load_effect_file(tmp_path)


def test_signature_matrix_stacks_intervals_and_effects():
    first, _ = _interval(passes=20_000.0, initial_loss_mm=0.8)
    second, _ = _interval(passes=30_000.0, initial_loss_mm=0.9)
    effects = select_effects(["mechanical", "joule"], effect_catalogue())
    matrix = signature_matrix(effects, [first, second])
    assert matrix.shape == (2, first.position_m.size, 2)
    np.testing.assert_array_equal(matrix[1, :, 1], effects[1].loss_mm(second))
    # 1.5 times the passes outweigh the 5 % wider worn face of the deeper-worn wire
    assert np.all(matrix[1, :, 0] > matrix[0, :, 0])


def test_effects_name_the_inputs_they_lack():
    effects = builtin_effects()
    check_needs([effects["mechanical"]], {"passes"})
    with pytest.raises(InputError, match="'joule' needs current; give --current-a"):
        check_needs([effects["mechanical"], effects["joule"]], {"passes"})
    with pytest.raises(InputError, match="needs passes; give --passes-per-day or"):
        check_needs([effects["mechanical"]], set())
