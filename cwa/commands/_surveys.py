"""The survey files of ``analyze``, ``report`` and ``compare``: one, or several read as one."""

from __future__ import annotations

import os
import re
from pathlib import Path


def add_survey_files_argument(p) -> None:
    """The positional ``survey`` argument: one file or several (one per campaign, say)."""
    p.add_argument(
        "survey",
        type=Path,
        nargs="+",
        help="survey file (CSV, Parquet or a workbook .xlsx or .ods; long format); several "
        "files are read as one survey, e.g. one a campaign named by its year "
        "(thickness_2021.csv)",
    )


def survey_label(paths: list[Path]) -> str:
    """The survey files as messages name them."""
    return "; ".join(str(p) for p in paths)


def survey_stem(paths: list[Path]) -> str:
    """The default output folder's name: the file's stem, or the start the stems share.

    ``thickness_2021.csv`` and ``thickness_2022.csv`` give ``thickness``.
    """
    if len(paths) == 1:
        return paths[0].stem
    shared = os.path.commonprefix([p.stem for p in paths])
    # the shared start of the years (thickness_202) is not part of the name
    shared = re.sub(r"[\s_\-.]*\d*$", "", shared)
    return shared or "survey"
