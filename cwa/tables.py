"""Reading the tables users give cwa (surveys, height profiles): CSV or Parquet.

Everything is read as text first, so that a cell that is not a number can be reported
by its line and column instead of surfacing as a pandas error or a silent NaN.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from cwa.errors import InputError

EMPTY_CELLS = ("", "nan", "NaN", "NA", "null", "None")


def read_table(path: Path, rows: str) -> pd.DataFrame:
    """A CSV or Parquet file as a DataFrame of text cells (Parquet keeps its types).

    Parameters
    ----------
    path : the file.
    rows : what one row holds, for the message on an empty file ("one row per bin").

    Returns
    -------
    pandas.DataFrame
        ``attrs["is_csv"]`` says whether rows are lines of a text file (for messages),
        ``attrs["decimal_comma"]`` whether numbers may carry a decimal comma (a file
        separated by semicolons or tabs).

    Raises
    ------
    InputError
        A missing file, a folder, an empty, binary, non-UTF-8 or unparsable file.
    """
    if not path.exists():
        raise InputError(f"{path}: file does not exist")
    if path.is_dir():
        raise InputError(f"{path}: is a folder, expected a CSV or Parquet file")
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
    if head[:4] == b"PK\x03\x04" and path.suffix.lower() in (".xlsx", ".xlsm", ".ods"):
        raise InputError(
            f"{path}: a spreadsheet workbook; save the sheet as CSV (or Parquet) and give that"
        )
    if b"\x00" in head:
        raise InputError(f"{path}: binary content, expected a CSV or Parquet file")
    try:
        text_head = head.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not UTF-8 text, expected a CSV or Parquet file") from None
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
            f"{path}: not a readable CSV file ({detail}); expected a CSV or Parquet file"
        ) from None
    table.attrs.update(is_csv=True, decimal_comma=sep != ",")
    return table


def row_label(path: Path, index: int, is_csv: bool) -> str:
    """Where data row ``index`` (0 = the first) is: its line in a CSV, its row otherwise."""
    # Line 1 of a CSV file is the header.
    return f"line {index + 2}" if is_csv else f"row {index + 1}"


def numeric_column(
    path: Path, df: pd.DataFrame, raw: str, canon: str, is_csv: bool, allow_empty: bool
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
        text = col.astype(str).str.strip()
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
            f"{path}: {row_label(path, i, is_csv)}, column {raw!r}: "
            f"{df[raw].iloc[i]!r} is not a number (expected {canon} as a number)"
        )
    if not allow_empty and not np.isfinite(values).all():
        i = int(np.flatnonzero(~np.isfinite(values))[0])
        raise InputError(
            f"{path}: {row_label(path, i, is_csv)}, column {raw!r}: empty cell "
            f"(every row needs {canon})"
        )
    return values
