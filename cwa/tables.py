"""Reading the tables users give cwa (surveys, height profiles): CSV, Parquet or a workbook.

Everything is read as text first, so that a cell that is not a number can be reported
by its line (CSV), row (Parquet) or sheet and row (workbook) and its column, instead of
surfacing as a pandas error or a silent NaN.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from cwa.errors import InputError

#: Cells read as gaps: empty, or a marker for no value that spreadsheets and databases
#: write (a subset of pandas' defaults; "#N/A" is Excel's).
EMPTY_CELLS = ("", "nan", "NaN", "NA", "null", "NULL", "None", "<NA>", "N/A", "n/a", "#N/A")
#: Workbooks read, and the pandas engine that reads each: Excel (openpyxl) and
#: OpenDocument, as LibreOffice saves them (odfpy).
WORKBOOK_ENGINES = {".xlsx": "openpyxl", ".xlsm": "openpyxl", ".ods": "odf"}
#: The first bytes of a compound (OLE2) file, which an Excel 97-2003 workbook is.
OLE2_MAGIC = b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1"
#: What a table file may be, for the messages.
EXPECTED = "a CSV, Parquet or workbook (.xlsx, .ods) file"


def read_table(
    path: Path, rows: str, sheet_filter: Callable[[list[str]], bool] | None = None
) -> pd.DataFrame:
    """A CSV, Parquet or workbook file as a DataFrame of text cells (Parquet keeps its types).

    Parameters
    ----------
    path : the file.
    rows : what one row holds, for the message on an empty file ("one row per bin").
    sheet_filter : callable, optional
        For a workbook: whether a sheet with these headers holds the table (sheets of
        notes or legends are then passed over). The sheets kept must have the same
        columns; their rows are read one after the other. Without a filter, or when
        no sheet passes it, the first sheet that is not empty is read.

    Returns
    -------
    pandas.DataFrame
        ``attrs["is_csv"]`` says whether rows are lines of a text file (for messages),
        ``attrs["decimal_comma"]`` whether numbers may carry a decimal comma (a file
        separated by semicolons or tabs); a workbook's table has ``attrs["sheet"]``,
        the sheet of each row, and ``attrs["row_labels"]``, where each row is.

    Raises
    ------
    InputError
        A missing file, a folder, an empty, binary, non-UTF-8 or unparsable file, a
        workbook that cannot be read or whose sheets of the table differ in columns.
    """
    if not path.exists():
        raise InputError(f"{path}: file does not exist")
    if path.is_dir():
        # a folder of yearly exports: the survey commands read several files as one
        raise InputError(
            f"{path}: is a folder, expected {EXPECTED} (give the files in it, e.g. {path}/*.csv)"
        )
    with path.open("rb") as fh:
        head = fh.read(4096)
    if head[:4] == b"PAR1":
        try:
            table = pd.read_parquet(path)
        except Exception as exc:  # pyarrow raises several types for corrupt files
            raise InputError(f"{path}: unreadable Parquet file ({exc})") from None
        table.attrs.update(is_csv=False, decimal_comma=False)
        return table
    if path.suffix.lower() in (".parquet", ".pq"):
        raise InputError(f"{path}: not a Parquet file (no PAR1 magic bytes)")
    if not head.strip():
        raise InputError(f"{path}: file is empty, expected a header and {rows}")
    if head[:4] == b"PK\x03\x04" and path.suffix.lower() in WORKBOOK_ENGINES:
        return _read_workbook(path, rows, sheet_filter)
    if head[:8] == OLE2_MAGIC:
        # Excel 97-2003 (.xls) is a compound file, not a zip. Not read: xlrd would read
        # it, but no maintained library writes one, so the tests could not build one.
        raise InputError(
            f"{path}: an Excel 97-2003 workbook (.xls); save it as .xlsx or CSV and give that"
        )
    if b"\x00" in head:
        raise InputError(f"{path}: binary content, expected {EXPECTED}")
    try:
        text_head = head.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not UTF-8 text, expected {EXPECTED}") from None
    first_line = text_head.splitlines()[0]
    # The separator the header uses most: spreadsheets in locales with a decimal comma
    # export with semicolons (or tabs), and then the numbers carry decimal commas.
    sep = max((",", ";", "\t"), key=first_line.count)
    try:
        table = pd.read_csv(
            path,
            sep=sep,
            dtype=str,
            keep_default_na=False,
            skipinitialspace=True,
            encoding="utf-8-sig",
        )
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        detail = str(exc).strip().splitlines()[0].replace("Error tokenizing data. C error: ", "")
        raise InputError(
            f"{path}: not a readable CSV file ({detail}); expected {EXPECTED}"
        ) from None
    table.attrs.update(is_csv=True, decimal_comma=sep != ",")
    return table


def _read_workbook(path: Path, rows: str, sheet_filter) -> pd.DataFrame:
    """The table of a workbook (Excel or OpenDocument): see :func:`read_table`."""
    try:
        sheets = pd.read_excel(
            path,
            sheet_name=None,
            dtype=str,
            keep_default_na=False,
            engine=WORKBOOK_ENGINES[path.suffix.lower()],
        )
    except Exception as exc:  # openpyxl, odfpy and zipfile raise several types for bad files
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise InputError(f"{path}: unreadable workbook ({detail})") from None
    filled = {str(name): t for name, t in sheets.items() if len(t.columns)}
    if not filled:
        raise InputError(f"{path}: every sheet is empty, expected a header and {rows}")
    chosen = {
        name: t
        for name, t in filled.items()
        if sheet_filter is not None and sheet_filter([str(c) for c in t.columns])
    }
    if not chosen:
        name = next(iter(filled))
        chosen = {name: filled[name]}
    first, *others = chosen
    headers = [str(c).strip() for c in chosen[first].columns]
    for name in others:
        theirs = [str(c).strip() for c in chosen[name].columns]
        if sorted(theirs) != sorted(headers):
            raise InputError(
                f"{path}: sheets {first!r} and {name!r} have different columns "
                f"({', '.join(headers)} against {', '.join(theirs)}); give every sheet of "
                "the table the same columns"
            )
    parts = [t.rename(columns=lambda c: str(c).strip()) for t in chosen.values()]
    table = pd.concat(parts, ignore_index=True)
    # row 1 of a sheet is its header
    sheet = [name for name, t in chosen.items() for _ in range(len(t))]
    labels = [f"sheet {name!r}, row {i + 2}" for name, t in chosen.items() for i in range(len(t))]
    table.attrs.update(is_csv=False, decimal_comma=False, sheet=sheet, row_labels=labels)
    return table


def row_label(table: pd.DataFrame, index: int) -> str:
    """Where data row ``index`` (0 = the first) of ``table`` (:func:`read_table`) is.

    Its line in a CSV file, its sheet and row in a workbook, its row otherwise.
    """
    labels = table.attrs.get("row_labels")
    if labels is not None:
        return labels[index]
    # Line 1 of a CSV file is the header.
    return f"line {index + 2}" if table.attrs.get("is_csv") else f"row {index + 1}"


def text_cells(column: pd.Series) -> pd.Series:
    """The cells of a column as stripped text; a missing value (None, NaN) as ""."""
    # A workbook's error cell (#N/A) and a Parquet null arrive as missing values, which
    # astype(str) keeps as missing in pandas 3 and spells "nan" or "None" before.
    return column.astype(object).where(column.notna(), "").astype(str).str.strip()


def numeric_column(
    path: Path, df: pd.DataFrame, raw: str, canon: str, allow_empty: bool
) -> np.ndarray:
    """Column ``raw`` of a table from :func:`read_table` as float64.

    Empty cells become NaN where ``allow_empty``; a cell that is not a number, or an
    empty one where a value is required, is an InputError naming its line and column
    (``canon`` says what was expected, e.g. "position_m [m]").
    """
    col = df[raw]
    if pd.api.types.is_numeric_dtype(col):
        values = col.to_numpy(dtype=float)
        bad = np.zeros(values.size, dtype=bool)
    else:
        text = text_cells(col)
        if df.attrs.get("decimal_comma"):
            # "11,2" in a semicolon- or tab-separated file; a cell with both marks
            # ("1.234,5") stays as it is and is reported as not a number.
            text = text.where(~text.str.fullmatch(r"[+-]?\d*,\d+"), text.str.replace(",", "."))
        empty = text.isin(EMPTY_CELLS)
        values = pd.to_numeric(text.where(~empty, None), errors="coerce").to_numpy(dtype=float)
        bad = ~empty.to_numpy() & ~np.isfinite(values)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"{path}: {row_label(df, i)}, column {raw!r}: "
            f"{df[raw].iloc[i]!r} is not a number (expected {canon} as a number)"
        )
    if not allow_empty and not np.isfinite(values).all():
        i = int(np.flatnonzero(~np.isfinite(values))[0])
        raise InputError(
            f"{path}: {row_label(df, i)}, column {raw!r}: empty cell (every row needs {canon})"
        )
    return values
