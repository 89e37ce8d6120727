"""Reading and validating thickness surveys.

A survey is a long table with one row per (campaign, bin): the residual thickness of
the contact wire measured by a recording coach, averaged and minimised over bins of
0.5 m (REFERENCE.md §1). :func:`read_survey` maps the accepted header variants to the
canonical names of REFERENCE.md §4 and returns a tidy :class:`pandas.DataFrame`

======================  =======  ==============================================
column                  unit     meaning
======================  =======  ==============================================
``section``             --       section name (``"all"`` when the file has none)
``wire``                --       wire of a double contact-wire line (``"1"`` if none)
``year``                --       campaign year (int)
``epoch_year``          year     decimal year of the campaign (= year without dates)
``position_m``          m        bin centre along the track, as reported
``avg_thickness_mm``    mm       average residual thickness in the bin (NaN = gap)
``min_thickness_mm``    mm       minimum residual thickness in the bin (NaN = gap)
======================  =======  ==============================================

sorted by section, wire, year and position. The file is read by :mod:`cwa.tables`
(CSV separated by commas, semicolons or tabs, decimal commas with the latter two;
Parquet; or an Excel or OpenDocument workbook, whose sheets with a position column are
read one after the other and, without a year or date column, give each row the year
they are named by). :func:`read_surveys` reads several files as one survey (one file
per campaign, named by its year, say). Every problem with the file raises
:class:`cwa.errors.InputError` with a one-line message naming the file, the column
or row, and what was expected; the input file is only read.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from cwa.errors import InputError
from cwa.headers import (
    METRES,
    MILLIMETRES,
    POSITION_ALIASES,
    canonical_header,
    map_columns,
    missing_column_message,
)
from cwa.tables import numeric_column, read_table, row_label, text_cells

#: Accepted header variants (matched case-insensitively, spaces/dashes as underscores).
COLUMN_ALIASES: dict[str, tuple[str, ...]] = {
    "year": ("year", "campaign", "survey_year", "campaign_year"),
    "date": ("date", "survey_date", "campaign_date", "measurement_date"),
    "position_m": POSITION_ALIASES,
    "avg_thickness_mm": (
        "avg_thickness_mm",
        "average_thickness_mm",
        "mean_thickness_mm",
        "avg_thickness",
        "average_thickness",
        "mean_thickness",
        "avg_mm",
        "thickness_avg_mm",
    ),
    "min_thickness_mm": (
        "min_thickness_mm",
        "minimum_thickness_mm",
        "min_thickness",
        "minimum_thickness",
        "min_mm",
        "thickness_min_mm",
    ),
    "section": ("section", "section_id", "line_section"),
    "wire": ("wire", "wire_id", "contact_wire"),
}

#: Thickness outside this range [mm] is refused: no wire in service is thinner
#: than 2 mm, and the largest EN 50149 wire (AC-150) is 14.8 mm thick.
PLAUSIBLE_THICKNESS_MM = (2.0, 20.0)

#: Bin lengths [m] a survey may have: 0.5 m is usual (REFERENCE.md §5), raw records come
#: at centimetres, coarse summaries at metres. Outside it, positions are in the wrong
#: unit (0.0005 "m" bins are 0.5 m bins in kilometres, 500 "m" ones in millimetres).
PLAUSIBLE_BIN_LENGTH_M = (0.005, 50.0)
#: Campaigns of one series whose bin lengths differ by more than this factor are
#: refused: resampling treats every campaign's bins as the reference's length.
MAX_BIN_LENGTH_RATIO = 1.05

#: Campaign years a survey may carry; anything else in a year column is a typo or
#: another column.
CALENDAR_YEARS = (1900, 2200)

KINDS = ("avg", "min")
THICKNESS_COLUMNS = {"avg": "avg_thickness_mm", "min": "min_thickness_mm"}


#: The unit a column is read in, where a header may state one in brackets
#: ("Position (m)", "Avg thickness [mm]"), with the spellings read as it.
COLUMN_UNITS: dict[str, tuple[str, ...]] = {
    "position_m": METRES,
    "avg_thickness_mm": MILLIMETRES,
    "min_thickness_mm": MILLIMETRES,
}


def _has_position_column(columns: list[str]) -> bool:
    """Whether a workbook sheet with these headers holds survey rows (not notes)."""
    return any(
        canonical_header(c, COLUMN_ALIASES, COLUMN_UNITS)[0] == "position_m" for c in columns
    )


def _calendar_year(year: int) -> bool:
    return CALENDAR_YEARS[0] <= year <= CALENDAR_YEARS[1]


def _sheets_are_years(raw: pd.DataFrame) -> bool:
    """Whether a workbook's rows come from sheets named by calendar years (2021, …)."""
    names = set(raw.attrs.get("sheet", ()))
    return bool(names) and all(
        re.fullmatch(r"\s*\d{4}\s*", str(n)) and _calendar_year(int(n)) for n in names
    )


#: Four digits not part of a longer number: a campaign year in a file name.
_YEAR_IN_NAME = re.compile(r"(?<!\d)(\d{4})(?!\d)")


def _year_in_name(path: Path) -> int | None:
    """The campaign year a file is named by ("thickness_2021.csv"), if it names one."""
    years = {int(m) for m in _YEAR_IN_NAME.findall(path.stem) if _calendar_year(int(m))}
    return years.pop() if len(years) == 1 else None


def _suggest(path: Path, columns: list[str], wanted: str) -> str:
    return missing_column_message(path, columns, wanted, COLUMN_ALIASES, COLUMN_UNITS)


def _years_from_dates(path: Path, df: pd.DataFrame, raw: str):
    text = text_cells(df[raw])
    dates = pd.to_datetime(text, format="ISO8601", errors="coerce")
    bad = dates.isna().to_numpy()
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"{path}: {row_label(df, i)}, column {raw!r}: {text.iloc[i]!r} is not "
            "an ISO date (expected YYYY-MM-DD)"
        )
    year = dates.dt.year.to_numpy()
    start = pd.to_datetime(pd.Series(year).astype(str) + "-01-01").to_numpy()
    days = (dates.to_numpy() - start) / np.timedelta64(1, "D")
    length = np.where(pd.Series(year).map(_is_leap).to_numpy(), 366.0, 365.0)
    return year.astype(int), year + days / length


def _is_leap(y: int) -> bool:
    return (y % 4 == 0 and y % 100 != 0) or y % 400 == 0


def read_survey(path: str | Path) -> pd.DataFrame:
    """Read and validate a thickness survey (CSV, Parquet or .xlsx/.ods workbook; long format).

    Parameters
    ----------
    path : str or Path
        File with one row per (year, position): ``year`` (or an ISO ``date``, or
        sheets named by year, or for one campaign a file named by it: thickness_2021.csv),
        ``position_m`` [m], and ``avg_thickness_mm`` and/or ``min_thickness_mm`` [mm];
        optional ``section`` and ``wire``. Header variants: :data:`COLUMN_ALIASES`.
        Empty thickness cells are gaps; unsorted rows are sorted.

    Returns
    -------
    pandas.DataFrame
        The tidy survey described in the module docstring. ``df.attrs`` holds
        ``source`` (the path), ``kinds`` (the thickness kinds present) and
        ``column_map`` (raw header -> canonical name).

    Raises
    ------
    InputError
        For a missing file, a file that is neither CSV nor Parquet, an empty or
        header-only file, missing or ambiguous columns, non-numeric cells, thickness
        that is negative, implausible or apparently in metres, a campaign whose
        thickness cells are all empty, a minimum above the average, duplicated
        (section, wire, year, position) rows (two dated campaigns in one year among
        them), bins spaced as if positions were in kilometres or millimetres, or
        campaigns of one series with bins of different lengths.
    """
    path = Path(path)
    raw = read_table(path, "one row per bin", sheet_filter=_has_position_column)
    columns = [str(c) for c in raw.columns]
    if raw.empty:
        if columns:
            raise InputError(f"{path}: header only, no data rows")
        raise InputError(f"{path}: file is empty, expected a header and one row per bin")
    mapping = map_columns(path, columns, COLUMN_ALIASES, COLUMN_UNITS)
    inverse = {canon: rawname for rawname, canon in mapping.items()}

    undated = "year" not in inverse and "date" not in inverse
    by_sheet = undated and _sheets_are_years(raw)
    # one campaign's file, named by its year (thickness_2021.csv)
    name_year = _year_in_name(path) if undated and not by_sheet else None
    if undated and not by_sheet and name_year is None:
        hint = " (or an ISO 'date' column"
        if "sheet" in raw.attrs:
            hint += ", or sheets named by their campaign year"
        hint += ", or one campaign a file named by its year, as thickness_2021.csv)"
        raise InputError(_suggest(path, columns, "year") + hint)
    if "position_m" not in inverse:
        raise InputError(_suggest(path, columns, "position_m"))
    kinds = [k for k in KINDS if THICKNESS_COLUMNS[k] in inverse]
    if not kinds:
        msg = _suggest(path, columns, "avg_thickness_mm")
        raise InputError(msg + " (expected 'avg_thickness_mm' and/or 'min_thickness_mm')")

    out = pd.DataFrame(index=raw.index)
    if by_sheet:
        year = np.array([int(str(name).strip()) for name in raw.attrs["sheet"]])
        out["year"] = year
        out["epoch_year"] = year.astype(float)
    elif name_year is not None:
        out["year"] = name_year
        out["epoch_year"] = float(name_year)
    elif "year" in inverse:
        year = numeric_column(path, raw, inverse["year"], "year", allow_empty=False)
        first, last = CALENDAR_YEARS
        wrong = (year != np.round(year)) | (year < first) | (year > last)
        if np.any(wrong):
            i = int(np.flatnonzero(wrong)[0])
            raise InputError(
                f"{path}: {row_label(raw, i)}, column {inverse['year']!r}: "
                f"{raw[inverse['year']].iloc[i]!r} is not a calendar year (expected e.g. 2021)"
            )
        out["year"] = year.astype(int)
        out["epoch_year"] = year.astype(float)
    else:
        out["year"], out["epoch_year"] = _years_from_dates(path, raw, inverse["date"])

    out["position_m"] = numeric_column(
        path, raw, inverse["position_m"], "position_m [m]", allow_empty=False
    )
    for kind in KINDS:
        canon = THICKNESS_COLUMNS[kind]
        if canon in inverse:
            out[canon] = numeric_column(path, raw, inverse[canon], f"{canon} [mm]", True)
        else:
            out[canon] = np.nan
    for name, default in (("section", "all"), ("wire", "1")):
        if name in inverse:
            text = text_cells(raw[inverse[name]])
            if (text == "").any():
                i = int(np.flatnonzero((text == "").to_numpy())[0])
                raise InputError(
                    f"{path}: {row_label(raw, i)}, column {inverse[name]!r}: "
                    f"empty cell (every row needs a {name} name when the column exists)"
                )
            out[name] = text.to_numpy()
        else:
            out[name] = default

    _check_thickness(path, raw, out, inverse, kinds)
    _check_duplicates(path, raw, out, inverse)
    _check_bin_length(path, out, inverse["position_m"])

    out["source_row"] = np.arange(len(out))
    out = out.sort_values(["section", "wire", "year", "position_m"], kind="stable")
    out = out.drop(columns="source_row").reset_index(drop=True)
    out = out[
        [
            "section",
            "wire",
            "year",
            "epoch_year",
            "position_m",
            "avg_thickness_mm",
            "min_thickness_mm",
        ]
    ]
    out.attrs.update(source=str(path), kinds=kinds, column_map=mapping)
    return out


def read_surveys(paths) -> pd.DataFrame:
    """Several survey files read as one survey (one file per campaign, say).

    Parameters
    ----------
    paths : sequence of str or Path
        Files :func:`read_survey` reads, each with its campaigns' years in a column, in
        its sheets' names or in its own name (``thickness_2021.csv``). One file is
        read as :func:`read_survey` reads it.

    Returns
    -------
    pandas.DataFrame
        The tidy survey of :func:`read_survey`, the files' rows together;
        ``attrs["source"]`` names the files (``"; "`` between them), ``attrs["sources"]``
        lists them.

    Raises
    ------
    InputError
        What :func:`read_survey` raises for one file; a file given twice; a campaign
        (section, wire, year) in two files; campaigns of one series in different files
        with bins of different lengths.
    """
    paths = [Path(p) for p in paths]
    if not paths:
        raise InputError("no survey file given")
    if len(paths) == 1:
        out = read_survey(paths[0])
        out.attrs["sources"] = [str(paths[0])]
        return out
    seen: dict[Path, Path] = {}
    for p in paths:
        key = p.resolve()
        if key in seen:
            also = "" if str(seen[key]) == str(p) else f" (also as {seen[key]})"
            raise InputError(f"{p}: given twice{also}; give each survey file once")
        seen[key] = p
    parts = []
    origin: dict[tuple, Path] = {}
    for p in paths:
        part = read_survey(p)
        for section, wire, year in part.groupby(["section", "wire", "year"], sort=False).groups:
            if (section, wire, year) in origin:
                raise InputError(
                    f"{p}: the {year} campaign{_series_phrase(section, wire)} is also in "
                    f"{origin[section, wire, year]}; give each campaign in one file only"
                )
            origin[section, wire, year] = p
        parts.append(part)
    out = pd.concat(parts, ignore_index=True)
    out = out.sort_values(["section", "wire", "year", "position_m"], kind="stable")
    out = out.reset_index(drop=True)
    _check_bin_length_across_files(out, origin)
    kinds = [k for k in KINDS if any(k in part.attrs["kinds"] for part in parts)]
    column_map = {raw: canon for part in parts for raw, canon in part.attrs["column_map"].items()}
    out.attrs.update(
        source="; ".join(map(str, paths)),
        sources=[str(p) for p in paths],
        kinds=kinds,
        column_map=column_map,
    )
    return out


def _series_phrase(section, wire) -> str:
    """How messages name a series: nothing for a file of one, else its section and wire."""
    return "" if (section, wire) == ("all", "1") else f" (section {section!r}, wire {wire!r})"


def _bin_lengths(series: pd.DataFrame) -> dict[int, float]:
    """Each campaign's bin length [m]: the median step between its positions."""
    lengths = {}
    for year, g in series.groupby("year", sort=True):
        steps = np.diff(np.sort(g["position_m"].to_numpy()))
        steps = steps[steps > 0]
        if steps.size:
            lengths[year] = float(np.median(steps))
    return lengths


def _check_bin_length_across_files(out: pd.DataFrame, origin: dict[tuple, Path]) -> None:
    """Campaigns of one series in different files must have bins of one length."""
    for (section, wire), series in out.groupby(["section", "wire"], sort=False):
        lengths = _bin_lengths(series)
        if not lengths:
            continue
        first = next(iter(lengths))
        for year, step in lengths.items():
            if max(step, lengths[first]) > MAX_BIN_LENGTH_RATIO * min(step, lengths[first]):
                where = _series_phrase(section, wire)
                raise InputError(
                    f"{origin[section, wire, year]}: the {year} campaign's bins{where} are "
                    f"{step:g} m long, those of {first} in {origin[section, wire, first]} "
                    f"{lengths[first]:g} m; a bin's minimum depends on its length, so give "
                    "every campaign the same bins"
                )


def _check_thickness(path, raw, out, inverse, kinds) -> None:
    low, high = PLAUSIBLE_THICKNESS_MM
    for kind in kinds:
        canon = THICKNESS_COLUMNS[kind]
        values = out[canon].to_numpy()
        finite = np.isfinite(values)
        if not finite.any():
            raise InputError(f"{path}: column {inverse[canon]!r} has no values")
        if np.nanmedian(values) < 0.05 and np.nanmedian(values) > 0:
            raise InputError(
                f"{path}: column {inverse[canon]!r}: values around "
                f"{np.nanmedian(values):.4f} look like metres; expected millimetres "
                f"(between {low:g} and {high:g} mm)"
            )
        bad = finite & ((values < low) | (values > high))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InputError(
                f"{path}: {row_label(raw, i)}, column {inverse[canon]!r}: "
                f"{values[i]:g} mm is not a plausible wire thickness "
                f"(expected {low:g} to {high:g} mm)"
            )
    # A campaign of empty rows (a sheet prepared for next year's run, say) would be
    # listed as surveyed and taken for a flat wire by the alignment.
    measured = out[[THICKNESS_COLUMNS[k] for k in kinds]].notna().any(axis=1)
    for (section, wire, year), has in measured.groupby(
        [out["section"], out["wire"], out["year"]], sort=False
    ):
        if not has.any():
            where = _series_phrase(section, wire)
            rows = np.flatnonzero(
                (out["section"] == section) & (out["wire"] == wire) & (out["year"] == year)
            )
            raise InputError(
                f"{path}: the {year} campaign{where} has no thickness values (every cell "
                f"empty, from {row_label(raw, int(rows[0]))}); remove its rows or "
                "fill them"
            )
    if len(kinds) == 2:
        avg = out["avg_thickness_mm"].to_numpy()
        mn = out["min_thickness_mm"].to_numpy()
        # A bin minimum cannot exceed the bin average; allow float noise only.
        bad = np.isfinite(avg) & np.isfinite(mn) & (mn > avg + 1e-9)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InputError(
                f"{path}: {row_label(raw, i)}: min_thickness_mm {mn[i]:g} is above "
                f"avg_thickness_mm {avg[i]:g} (the minimum of a bin cannot exceed its average)"
            )


def _check_bin_length(path, out, column: str) -> None:
    low, high = PLAUSIBLE_BIN_LENGTH_M
    for (section, wire), series in out.groupby(["section", "wire"], sort=False):
        where = _series_phrase(section, wire)
        lengths = _bin_lengths(series)
        for year, step in lengths.items():
            if not low <= step <= high:
                unit = "kilometres" if step < low else "millimetres or centimetres"
                raise InputError(
                    f"{path}: column {column!r}: the {year} campaign's bins{where} are "
                    f"{step:g} apart: positions look like {unit}; expected metres (bins "
                    f"{low:g} to {high:g} m long)"
                )
        if lengths and max(lengths.values()) > MAX_BIN_LENGTH_RATIO * min(lengths.values()):
            listed = ", ".join(f"{y}: {v:g} m" for y, v in lengths.items())
            raise InputError(
                f"{path}: column {column!r}: the campaigns{where} have bins of different "
                f"lengths ({listed}); a bin's minimum depends on its length, so give every "
                "campaign the same bins"
            )


def _check_duplicates(path, raw, out, inverse) -> None:
    keys = ["section", "wire", "year", "position_m"]
    dup = out.duplicated(subset=keys, keep=False).to_numpy()
    if dup.any():
        rows = np.flatnonzero(dup)
        first = out.iloc[rows[0]]
        same = rows[(out.iloc[rows][keys] == first[keys]).all(axis=1).to_numpy()]
        where = " and ".join(row_label(raw, int(i)) for i in same[:2])
        epochs = out.iloc[same[:2]]["epoch_year"].to_numpy()
        if "date" in inverse and epochs[0] != epochs[1]:
            dates = text_cells(raw[inverse["date"]].iloc[same[:2]]).tolist()
            raise InputError(
                f"{path}: {where}: two campaigns in {first['year']} ({dates[0]} and "
                f"{dates[1]}); cwa takes one campaign a year, so keep one of them"
            )
        raise InputError(
            f"{path}: {where} duplicate year {first['year']} at position "
            f"{first['position_m']:g} m (section {first['section']!r}, wire {first['wire']!r}); "
            "expected one row per (year, position)"
        )


def survey_series(df: pd.DataFrame) -> list[tuple[str, str]]:
    """The (section, wire) pairs of a survey, in file order of first appearance."""
    pairs = df[["section", "wire"]].drop_duplicates()
    return [(str(s), str(w)) for s, w in pairs.itertuples(index=False)]
