"""Matching a table's headers to the columns cwa reads (surveys, height profiles).

Spreadsheets name a column in many ways: "Position (m)", "position_m", "Chainage [m]",
"Avg. thickness (mm)". A reader gives its accepted spellings (aliases, matched after
:func:`normalise_header`) and the units each column is read in; a unit stated in
brackets is checked against them, so that a column in kilometres or inches is refused
instead of read as metres or millimetres.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Mapping
from pathlib import Path

from cwa.errors import InputError

Aliases = Mapping[str, tuple[str, ...]]
Units = Mapping[str, tuple[str, ...]]

#: Spellings of the two units cwa reads, the first the one named in messages.
METRES = ("m", "metre", "metres", "meter", "meters")
MILLIMETRES = ("mm", "millimetre", "millimetres", "millimeter", "millimeters")

#: Spellings of a position along the line [m], in a survey or a height profile.
POSITION_ALIASES = ("position_m", "position", "pos_m", "pos", "chainage_m", "distance_m", "x_m")

_BRACKETED = re.compile(r"^(.*?)\s*[(\[]([^()\[\]]*)[)\]]\s*$")


def normalise_header(name: str) -> str:
    """Lower case, spaces, dashes and dots as one ``_``: "Min. thickness" is "min_thickness"."""
    return re.sub(r"[\s\-.]+", "_", str(name).strip().lower()).strip("_")


def canonical_header(raw: str, aliases: Aliases, units: Units) -> tuple[str | None, str | None]:
    """The canonical column a header names, and the unit it states in brackets.

    "Position (m)" is ``position_m`` like "position_m" and "Position"; "Chainage (km)"
    is ``position_m`` stated in km (refused by :func:`map_columns`). A bracket that is
    not one word ("Position (from mast 1)"), or after a column without a unit ("Year
    (campaign)"), is a remark and passed over.
    """
    lookup = {alias: canon for canon, spelt in aliases.items() for alias in spelt}
    match = _BRACKETED.match(str(raw).strip())
    if match is None:
        return lookup.get(normalise_header(raw)), None
    base = normalise_header(match.group(1))
    unit = match.group(2).strip().lower()
    # "chainage (m)" is the alias "chainage_m"; "position (m)" the alias "position"
    canon = lookup.get(f"{base}_{unit}") or lookup.get(base)
    if canon is None:
        # "chainage (km)": an alias less its unit, stated in another unit
        for name, read_in in units.items():
            stems = {a.removesuffix(f"_{read_in[0]}") for a in aliases[name]}
            if base in stems:
                canon = name
    if not re.fullmatch(r"[a-zµ]+", unit):
        # "Chainage (from mast 1)": a remark, not a unit
        return canon, None
    return canon, (unit if canon in units else None)


def map_columns(path: Path, columns: list[str], aliases: Aliases, units: Units) -> dict[str, str]:
    """Raw header -> canonical name for the headers that name a column; others are ignored.

    Raises
    ------
    InputError
        A column stated in a unit it is not read in, or two headers naming one column.
    """
    mapping: dict[str, str] = {}
    for raw in columns:
        canon, unit = canonical_header(raw, aliases, units)
        if canon is None:
            continue
        if unit is not None and unit not in units[canon]:
            raise InputError(
                f"{path}: column {raw!r} is in {unit!r}; {canon} is read in "
                f"{units[canon][0]} (convert the column, or correct its header)"
            )
        if canon in mapping.values():
            other = next(r for r, c in mapping.items() if c == canon)
            raise InputError(
                f"{path}: columns {other!r} and {raw!r} both give {canon!r}; keep one of them"
            )
        mapping[raw] = canon
    return mapping


def missing_column_message(
    path: Path, columns: list[str], wanted: str, aliases: Aliases, units: Units | None = None
) -> str:
    """'no column X' with the headers found, and a close spelling if one looks misspelt,
    or the header that seems to give it in another unit ("chainage_km")."""
    normalised = {normalise_header(c): c for c in columns}
    found = ", ".join(repr(c) for c in columns) or "none"
    read_in = (units or {}).get(wanted)
    if read_in:
        stems = {a.removesuffix(f"_{read_in[0]}") for a in aliases[wanted]}
        for name, raw in normalised.items():
            base, _, unit = name.rpartition("_")
            if base in stems and unit not in read_in and re.fullmatch(r"[a-zµ]+", unit):
                return (
                    f"{path}: no column {wanted!r}; {raw!r} seems to give it in {unit!r}, and "
                    f"{wanted} is read in {read_in[0]} (convert the column, or correct its "
                    f"header); found columns: {found}"
                )
    close = difflib.get_close_matches(wanted, list(normalised), n=1, cutoff=0.6)
    if not close:
        for alias in aliases[wanted]:
            close = difflib.get_close_matches(alias, list(normalised), n=1, cutoff=0.75)
            if close:
                break
    hint = f" (is {normalised[close[0]]!r} a misspelling?)" if close else ""
    return f"{path}: no column {wanted!r}{hint}; found columns: {found}"
