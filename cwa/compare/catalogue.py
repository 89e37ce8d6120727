"""The catalogue a comparison draws on: the built-in effects and a user's, checked.

A user's effect comes from a Python file of their own (:func:`load_effect_file`, ``cwa
compare --effect-file``) or through the API (:func:`effect_catalogue`). Either way it is
checked against the interface before any simulation runs (:func:`check_effect`), so that
a missing method, a wrong signature or an unknown input need fails in one line naming
the file and the effect; what a dynamic effect's ``runs`` returns is checked where the
comparison calls it (:func:`check_dynamic_runs`). A comparison's chosen effects are
checked against the catalogue and its inputs (:func:`checked_effects`), and the effects
it will try are gathered with the reasons for those it leaves out
(:func:`effects_to_try`). The interface itself, and the built-in wear-term effects, are
in :mod:`cwa.compare.effects`.
"""

from __future__ import annotations

import difflib
import importlib.util
import inspect
import math
import numbers
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from cwa.compare.dynamic import dynamic_effects, is_dynamic
from cwa.compare.effects import (
    KNOWN_NEEDS,
    Effect,
    EffectParameter,
    builtin_effects,
    check_needs,
)
from cwa.compare.line_effects import is_searched
from cwa.compare.simulations import CompareCase
from cwa.errors import InputError
from cwa.sim.model import RunSettings

_TEXT_FIELDS = ("name", "physics", "signature", "without")


def _n_parameters(method: object) -> int | None:
    """Number of parameters of a callable, None if it is not one or has no signature."""
    if not callable(method):
        return None
    try:
        return len(inspect.signature(method).parameters)
    except (TypeError, ValueError):  # some C callables have no inspectable signature
        return None


def check_effect(effect: object, origin: str = "effect") -> Effect:
    """Check that an object follows the :class:`Effect` or the dynamic-effect interface.

    A wear-term effect has a method ``loss_mm(interval)``; a dynamic effect
    (:class:`cwa.compare.dynamic.DynamicEffect`) has ``runs(settings, speeds)`` instead.
    An object with both is a wear-term effect, as :func:`cwa.compare.dynamic.is_dynamic`
    decides. Only the number of arguments of ``runs`` is checked here: calling it needs
    the case, so its result is checked where it is called (:func:`check_dynamic_runs`).

    Parameters
    ----------
    effect : object
    origin : str
        Where the effect comes from, first in every message (e.g. the effect file).

    Returns
    -------
    Effect or DynamicEffect
        ``effect`` itself.

    Raises
    ------
    InputError
        A missing or empty text field, a name that is not an identifier, parameters
        that are not :class:`EffectParameter`, unknown needs, or neither a one-argument
        ``loss_mm`` nor a two-argument ``runs`` method.
    """
    for field_name in _TEXT_FIELDS:
        value = getattr(effect, field_name, None)
        if not isinstance(value, str) or not value.strip():
            raise InputError(
                f"{origin}: the effect needs a non-empty text attribute {field_name!r}"
            )
    if not effect.name.isidentifier():
        raise InputError(f"{origin}: effect name {effect.name!r} must be a Python identifier")
    parameters = getattr(effect, "parameters", None)
    if not isinstance(parameters, tuple) or not all(
        isinstance(p, EffectParameter) for p in parameters
    ):
        raise InputError(
            f"{origin}: effect {effect.name!r} must list its parameters as a tuple of "
            "cwa.compare.effects.EffectParameter"
        )
    needs = getattr(effect, "needs", None)
    if not isinstance(needs, tuple) or any(n not in KNOWN_NEEDS for n in needs):
        raise InputError(
            f"{origin}: effect {effect.name!r} must give needs as a tuple of {KNOWN_NEEDS}"
        )
    # loss_mm first, as cwa.compare.dynamic.is_dynamic decides
    if callable(getattr(effect, "loss_mm", None)):
        if _n_parameters(effect.loss_mm) != 1:
            raise InputError(
                f"{origin}: effect {effect.name!r} has loss_mm but it must take exactly one "
                "argument: loss_mm(interval)"
            )
    elif callable(getattr(effect, "runs", None)):
        if _n_parameters(effect.runs) != 2:
            raise InputError(
                f"{origin}: effect {effect.name!r} has runs but it must take exactly two "
                "arguments: runs(settings, speeds)"
            )
    else:
        raise InputError(
            f"{origin}: effect {effect.name!r} needs a method loss_mm(interval) returning "
            "the thickness loss per bin [mm] (a wear-term effect) or runs(settings, speeds) "
            "returning (RunSettings, share) pairs (a dynamic effect)"
        )
    return effect


def check_dynamic_runs(name: str, runs: object) -> tuple[tuple[RunSettings, float], ...]:
    """Check what a dynamic effect's ``runs(settings, speeds)`` returned.

    Parameters
    ----------
    name : str
        The effect's name, first in every message.
    runs : object
        The returned value: a non-empty tuple or list of (RunSettings, share) pairs,
        shares [decimal] finite, >= 0 and summing to 1 within 1e-6.

    Returns
    -------
    tuple of (RunSettings, float)
        The pairs, shares divided by their sum: a user's shares summing to 1 within
        1e-6 then meet :class:`IntervalConditions`' tighter 1e-9.

    Raises
    ------
    InputError
        Naming the effect and the first thing wrong.
    """
    if not isinstance(runs, tuple | list) or not runs:
        raise InputError(
            f"effect {name!r}: runs(settings, speeds) must return a non-empty tuple of "
            f"(RunSettings, share) pairs, got {type(runs).__name__}"
        )
    pairs = []
    for i, pair in enumerate(runs):
        if not isinstance(pair, tuple | list) or len(pair) != 2:
            raise InputError(f"effect {name!r}: run {i} is not a (RunSettings, share) pair")
        settings, share = pair
        if not isinstance(settings, RunSettings):
            raise InputError(
                f"effect {name!r}: run {i} has {type(settings).__name__} where "
                "cwa.sim.model.RunSettings is needed"
            )
        # bool is an int to Python but a share of True is a bug in the user's code
        if (
            not isinstance(share, numbers.Real)
            or isinstance(share, bool)
            or not math.isfinite(share)
            or share < 0
        ):
            raise InputError(
                f"effect {name!r}: run {i} has share {share!r}; it must be a number >= 0"
            )
        pairs.append((settings, float(share)))
    total = math.fsum(share for _, share in pairs)
    if abs(total - 1.0) > 1e-6:
        raise InputError(f"effect {name!r}: the shares of its runs sum to {total:.9g}, not 1")
    # an interval's passes are counted per pantograph of the variant's runs
    # (:func:`cwa.compare.simulations.interval_conditions`), so they must agree
    counts = sorted({settings.n_pantographs for settings, _ in pairs})
    if len(counts) > 1:
        raise InputError(
            f"effect {name!r}: its runs mix {' and '.join(map(str, counts))} pantographs; "
            "split them into one effect per pantograph count"
        )
    return tuple((settings, share / total) for settings, share in pairs)


def load_effect_file(path: str | Path) -> tuple[Effect, ...]:
    """Load the effects defined in a user's Python file.

    The file defines ``EFFECT`` (one effect) or ``EFFECTS`` (a sequence of effects),
    each following :class:`Effect` or :class:`cwa.compare.dynamic.DynamicEffect`
    (:func:`check_effect`). The easiest wear-term effect is a
    :class:`cwa.compare.effects.WearTermEffect` around a wear term of one's own (a frozen
    dataclass with a ``name`` and ``__call__(contact: ContactConditions) -> NWR
    [mm³/km]``); a dynamic effect is a
    frozen dataclass with the text attributes, ``parameters``, ``needs`` and
    ``runs(settings: RunSettings, speeds: SpeedDistribution)`` returning the variant's
    (RunSettings, share) pairs, checked when the comparison calls it
    (:func:`check_dynamic_runs`).

    Raises
    ------
    InputError
        The file does not exist, fails to import, defines neither name, or an effect
        does not follow the interface.
    """
    file = Path(path)
    if file.is_dir():
        raise InputError(f"effect file {file} is a folder, expected a Python file (.py)")
    if not file.is_file():
        raise InputError(f"effect file {file} does not exist")
    module_name = f"cwa_user_effect_{abs(hash(file.resolve()))}"
    spec = importlib.util.spec_from_file_location(module_name, file)
    if spec is None or spec.loader is None:
        raise InputError(f"effect file {file} is not a Python file")
    module = importlib.util.module_from_spec(spec)
    try:
        sys.modules[module_name] = module
        spec.loader.exec_module(module)
    except Exception as exc:  # any error in the user's code is an input error
        sys.modules.pop(module_name, None)
        raise InputError(
            f"effect file {file} failed to import: {type(exc).__name__}: {exc}"
        ) from exc
    if hasattr(module, "EFFECTS"):
        found = module.EFFECTS
        if not isinstance(found, Iterable) or isinstance(found, str):
            raise InputError(f"effect file {file}: EFFECTS must be a sequence of effects")
        effects = tuple(found)
    elif hasattr(module, "EFFECT"):
        effects = (module.EFFECT,)
    else:
        raise InputError(f"effect file {file} defines neither EFFECT nor EFFECTS")
    if not effects:
        raise InputError(f"effect file {file}: EFFECTS is empty")
    checked = tuple(check_effect(e, f"effect file {file}") for e in effects)
    names = [e.name for e in checked]
    if len(set(names)) != len(names):
        raise InputError(f"effect file {file} defines the effect names {names} more than once")
    return checked


def effect_catalogue(extra: Sequence[Effect] = ()) -> dict[str, Effect]:
    """The built-in effects plus ``extra`` ones (e.g. from :func:`load_effect_file`).

    Raises
    ------
    InputError
        An extra effect reuses the name of another.
    """
    catalogue = builtin_effects()
    for effect in extra:
        check_effect(effect)
        if effect.name in catalogue:
            raise InputError(f"effect name {effect.name!r} is already in the catalogue")
        catalogue[effect.name] = effect
    return catalogue


def unknown_effect(name: str, catalogue: Mapping[str, object]) -> InputError:
    """The error for an effect name the catalogue lacks: the known names, and the
    nearest one where the name looks like a typing slip."""
    known = sorted(catalogue)
    close = difflib.get_close_matches(name, known, n=1, cutoff=0.75)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return InputError(f"unknown effect {name!r}; known effects: {', '.join(known)}{hint}")


def select_effects(names: Iterable[str], catalogue: Mapping[str, Effect]) -> tuple[Effect, ...]:
    """The effects called ``names``, in that order.

    Raises
    ------
    InputError
        An unknown or repeated name (the message lists the known ones).
    """
    chosen = []
    for raw in names:
        name = raw.strip()
        if name not in catalogue:
            raise unknown_effect(name, catalogue)
        if any(e.name == name for e in chosen):
            raise InputError(f"effect {name!r} is listed twice")
        chosen.append(catalogue[name])
    return tuple(chosen)


def checked_effects(
    baseline: Sequence[str],
    additions: Sequence[str],
    extra_effects: Sequence[Effect],
    candidates: Sequence[str] | None,
    case: CompareCase,
) -> tuple[dict[str, object], list[str], list]:
    """The catalogue with the user's effects, the chosen effects (baseline then
    additions) and the baseline's wear terms; an unknown, repeated or unfed effect, or
    a baseline without a wear term, is refused."""
    catalogue: dict[str, object] = {**builtin_effects(), **dynamic_effects()}
    for effect in extra_effects:
        if effect.name in catalogue:
            raise InputError(f"effect name {effect.name!r} is already in the catalogue")
        catalogue[effect.name] = effect
    chosen = list(baseline) + list(additions)
    for name in chosen + list(candidates or ()):
        if name not in catalogue:
            raise unknown_effect(name, catalogue)
    if len(set(chosen)) != len(chosen):
        raise InputError(f"an effect is listed twice in {chosen}")
    check_needs([catalogue[n] for n in chosen], case.available)
    wear_terms = [
        catalogue[n]
        for n in baseline
        if not is_dynamic(catalogue[n]) and not is_searched(catalogue[n])
    ]
    if not wear_terms:
        raise InputError("the baseline needs at least one wear-term effect (e.g. mechanical)")
    return catalogue, chosen, wear_terms


def effects_to_try(
    catalogue: Mapping[str, object],
    chosen: Sequence[str],
    candidates: Sequence[str] | None,
    case: CompareCase,
) -> tuple[dict[str, tuple], dict[str, str]]:
    """The effects the comparison simulates or fits, and why the others are left out.

    ``tried`` maps a name to (effect, runs): runs None for a wear term, () for a
    searched effect (its runs come after the search), else the dynamic effect's
    checked (settings, weight) runs. ``not_tried`` maps a candidate to the reason. A
    chosen effect that cannot be tried raises instead.
    """
    not_tried: dict[str, str] = {}
    tried: dict[str, tuple] = {}
    for name, effect in catalogue.items():
        if candidates is not None and name not in chosen and name not in candidates:
            continue
        missing = [n for n in effect.needs if n not in case.available]
        if missing and name not in chosen:
            not_tried[name] = f"needs {' and '.join(missing)}"
            continue
        if is_searched(effect):
            tried[name] = (effect, ())  # its runs come after the search
        elif is_dynamic(effect):
            try:
                returned = effect.runs(case.run_settings, case.speeds)
            except InputError as exc:
                if name in chosen:
                    raise
                not_tried[name] = str(exc)
                continue
            except Exception as exc:  # a bug in a user's runs() is an input error
                raise InputError(
                    f"effect {name!r}: runs(settings, speeds) failed: {type(exc).__name__}: {exc}"
                ) from exc
            # outside the try: a broken result of a user's candidate is an error, not
            # an effect quietly left untried
            runs = check_dynamic_runs(name, returned)
            if any(s.reverse for s, _ in runs) and not case.catenary.is_mirror_symmetric:
                reason = "reverse running needs droppers placed symmetrically in the span"
                if name in chosen:
                    raise InputError(f"effect {name!r}: {reason}")
                not_tried[name] = reason
                continue
            tried[name] = (effect, runs)
        else:
            tried[name] = (effect, None)
    return tried, not_tried
