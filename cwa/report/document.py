"""The report as a document: blocks and sections, built once and laid out by HTML and PDF.

A :class:`Report` is a list of :class:`Section` objects; each holds blocks:
:class:`Paragraph`, :class:`Table` (cells already formatted, units in the column names)
and :class:`FigureBlock` (a matplotlib figure). :mod:`cwa.report.content` fills them,
the renderers in :mod:`cwa.report.html` and :mod:`cwa.report.pdf` only lay them out.
The number formats and series names the sections share are here too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cwa.analyze import SeriesFindings

DASH = "–"


def fmt_fixed(x, digits: int = 2) -> str:
    """``x`` with ``digits`` decimals; a dash for a missing or non-finite value."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return DASH
    return f"{x:.{digits}f}"


def fmt_sig(x, digits: int = 2) -> str:
    """A positive quantity with ``digits`` significant figures."""
    if x is None or not math.isfinite(x):
        return DASH
    return f"{x:.{digits}g}"


def count_text(n: int, one: str, many: str) -> str:
    """``n`` and the singular or plural that follows it."""
    return f"{n} {one if n == 1 else many}"


def rate_text(rate, ci) -> str:
    """A loss rate [mm/year] to 3 decimals, with its 95 % interval where it has one."""
    text = fmt_fixed(rate, 3)
    if ci is not None and ci[0] is not None and ci[1] is not None and text != DASH:
        text += f" ({fmt_fixed(ci[0], 3)} to {fmt_fixed(ci[1], 3)})"
    return text


def series_name(f: SeriesFindings) -> str:
    """The name of a survey series in the report: its section, and its wire if not 1."""
    return f.section if f.wire == "1" else f"{f.section} / wire {f.wire}"


@dataclass
class Paragraph:
    """A paragraph of plain text."""

    text: str


@dataclass
class Table:
    """A table of formatted cells; ``row_data`` carries machine-readable values per row
    (rendered as ``data-*`` attributes in HTML, e.g. the position of an irregularity)."""

    key: str
    caption: str
    columns: list[str]
    rows: list[list[str]]
    row_data: list[dict[str, str]] = field(default_factory=list)


@dataclass
class FigureBlock:
    """A matplotlib figure with its caption; ``key`` names its file."""

    key: str
    figure: object
    caption: str


@dataclass
class Section:
    """A numbered part of the report."""

    key: str
    title: str
    blocks: list = field(default_factory=list)


@dataclass
class Report:
    """The whole report: a title, a subtitle and the sections in reading order."""

    title: str
    subtitle: str
    sections: list[Section]

    def figures(self) -> list[FigureBlock]:
        return [b for s in self.sections for b in s.blocks if isinstance(b, FigureBlock)]

    def close(self) -> None:
        """Release what the figures draw (they are not held by pyplot, see
        :func:`cwa.report.figures.subplots`, and go with the report)."""
        for block in self.figures():
            block.figure.clear()


@dataclass(frozen=True)
class ReportInput:
    """What the report says about where it comes from.

    Attributes
    ----------
    files : tuple of (str, str)
        Name and SHA-256 (hex) of each survey file.
    year : int
        Report year: only campaigns up to it were analysed.
    years_in_survey : tuple of int
        Every campaign year in the file.
    created_utc : str
        Date and time the report was made (ISO 8601, UTC).
    model_request : dict or None
        Model-comparison options given on the command line (preset, speed, traffic,
        current), or None.
    """

    files: tuple[tuple[str, str], ...]
    year: int
    years_in_survey: tuple[int, ...]
    created_utc: str
    model_request: dict | None = None


def series_slug(f: SeriesFindings) -> str:
    """A series' name fit for element ids and file names."""
    text = f.section if f.wire == "1" else f"{f.section}-wire{f.wire}"
    return "".join(c if c.isalnum() or c in "-." else "_" for c in text)


def figure_cap_note(findings, with_figures) -> list[Paragraph]:
    """Where figures are drawn for some series only: which, and where the others are."""
    if len(with_figures) == len(findings):
        return []
    shown = ", ".join(series_name(f) for f in with_figures)
    return [
        Paragraph(
            f"Figures and detailed tables are given for the {len(with_figures)} of "
            f"{len(findings)} sections with the most urgent work ({shown or 'none'}); the "
            "others appear in the overview tables (--figures N changes the number)."
        )
    ]
