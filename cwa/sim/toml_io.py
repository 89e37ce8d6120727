"""Custom catenaries and pantographs from a TOML file.

The file has a ``[catenary]`` and/or a ``[pantograph]`` table whose keys are the
fields of :class:`cwa.sim.model.Catenary` / :class:`cwa.sim.model.Pantograph` (same
names and units). A table may name a preset to start from with ``base = "NAME"``;
its keys then override the preset's values. Without a base every field is required
(those with defaults in the dataclass excepted). Example::

    [catenary]
    base = "en50318-2002"
    cw_tension_n = 22000.0

    [pantograph]
    masses_kg = [7.2, 15.0]
    stiffness_n_per_m = [4200.0, 50.0]
    damping_ns_per_m = [10.0, 90.0]
    static_force_n = 120.0
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

from cwa.errors import InputError
from cwa.sim.model import Catenary, Pantograph, Sourced
from cwa.sim.presets import get_preset

_TUPLE_FIELDS = {
    "dropper_positions_m",
    "analysed_spans",
    "masses_kg",
    "stiffness_n_per_m",
    "damping_ns_per_m",
    "cw_point_masses",
}


def _build(cls, table: dict, path: Path, name: str, base_obj):
    fields = {f.name for f in dataclasses.fields(cls)} - {"sources", "name"}
    unknown = sorted(set(table) - fields)
    if unknown:
        raise InputError(
            f"{path}: unknown key(s) {', '.join(unknown)} in [{name}]; "
            f"expected some of: {', '.join(sorted(fields))}"
        )
    values = {
        k: (tuple(v) if k in _TUPLE_FIELDS and isinstance(v, list) else v) for k, v in table.items()
    }
    for key in ("n_spans", "n_strips"):
        if key in values and isinstance(values[key], float) and values[key].is_integer():
            values[key] = int(values[key])
    user = {k: Sourced(v, f"TOML file {path.name}", "user") for k, v in values.items()}
    try:
        if base_obj is not None:
            sources = {**base_obj.sources, **user}
            return dataclasses.replace(base_obj, sources=sources, name=path.stem, **values)
        required = {
            f.name
            for f in dataclasses.fields(cls)
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        } - {"sources", "name"}
        missing = sorted(required - set(values))
        if missing:
            raise InputError(
                f'{path}: [{name}] lacks {", ".join(missing)} (or give base = "PRESET")'
            )
        return cls(name=path.stem, sources=user, **values)
    except TypeError as exc:
        raise InputError(f"{path}: [{name}] has a value of the wrong type ({exc})") from None


def read_case_toml(path: str | Path) -> tuple[Catenary | None, Pantograph | None]:
    """Read a custom catenary and/or pantograph from a TOML file.

    Parameters
    ----------
    path : the TOML file.

    Returns
    -------
    (Catenary or None, Pantograph or None) : whichever tables the file has.

    Raises
    ------
    InputError
        Unreadable file, unknown keys, missing fields or invalid values.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: not valid TOML ({exc})") from None
    extra = sorted(set(data) - {"catenary", "pantograph"})
    if extra or not data:
        raise InputError(f"{path}: expected [catenary] and/or [pantograph] tables only")
    out = []
    for name, cls in (("catenary", Catenary), ("pantograph", Pantograph)):
        table = data.get(name)
        if table is None:
            out.append(None)
            continue
        if not isinstance(table, dict):
            raise InputError(f"{path}: [{name}] must be a table")
        table = dict(table)
        base = table.pop("base", None)
        base_obj = getattr(get_preset(base), name) if base is not None else None
        out.append(_build(cls, table, path, name, base_obj))
    return out[0], out[1]
