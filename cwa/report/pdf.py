"""The yearly report as a PDF for the archive, drawn by matplotlib (no browser needed).

Each section starts on a new A4 page with its text and tables (drawn as text by
matplotlib, headers repeated when a table continues on the next page) and a numbered list
of its figures, followed by one page per figure (vector, at the figure's own A4-text-width
size). Text is embedded as TrueType (``pdf.fonttype`` 42) so that it can be searched and
extracted.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path

import matplotlib
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from cwa.report.document import FigureBlock, Paragraph, Report, Table

A4_IN = (8.27, 11.69)
MARGIN_IN = 0.6
LINE_SPACING = 1.35
#: Average advance of a DejaVu Sans character, in ems (for wrapping and column widths).
CHAR_EM = 0.56
BOLD_CHAR_EM = 0.64
TABLE_FONT_PT = 7.0
MIN_TABLE_FONT_PT = 4.5
TEXT_FONT_PT = 9.0
#: Narrowest a text column is wrapped to [characters] before a table shrinks.
WRAP_MIN_CHARS = 40


class _TextPages:
    """Writes lines, paragraphs and tables top-down onto A4 pages of a PdfPages."""

    def __init__(self, pdf: PdfPages, footer: str):
        self.pdf, self.footer = pdf, footer
        self.fig = None
        self.y = 0.0
        self.page = 0
        self.width = A4_IN[0] - 2 * MARGIN_IN

    def new_page(self) -> None:
        self.finish_page()
        # not held by pyplot: the page is done with once saved
        self.fig = Figure(figsize=A4_IN)
        self.page += 1
        self.y = A4_IN[1] - MARGIN_IN

    def finish_page(self) -> None:
        if self.fig is None:
            return
        self.fig.text(
            MARGIN_IN / A4_IN[0],
            0.4 / A4_IN[1],
            f"{self.footer} — page {self.page}",
            fontsize=7,
            color="0.4",
        )
        self.pdf.savefig(self.fig)
        self.fig = None

    def _room(self, height_in: float) -> None:
        if self.fig is None or self.y - height_in < MARGIN_IN + 0.3:
            self.new_page()

    def _put(self, x_in: float, text: str, size: float, **kw) -> None:
        self.fig.text(
            x_in / A4_IN[0], self.y / A4_IN[1], text, fontsize=size, va="top", ha="left", **kw
        )

    def line(self, text: str, size: float = TEXT_FONT_PT, **kw) -> None:
        h = size * LINE_SPACING / 72
        self._room(h)
        self._put(MARGIN_IN, text, size, **kw)
        self.y -= h

    def _wrapped(self, text: str, size: float, bold: bool) -> list[str]:
        """The lines :meth:`paragraph` sets ``text`` in."""
        chars = int(self.width * 72 / (size * (BOLD_CHAR_EM if bold else CHAR_EM)))
        return textwrap.wrap(text, chars, break_on_hyphens=False) or [""]

    def paragraph(self, text: str, size: float = TEXT_FONT_PT, **kw) -> None:
        for line in self._wrapped(text, size, kw.get("weight") == "bold"):
            self.line(line, size, **kw)
        self.y -= 0.4 * size / 72

    def gap(self, inches: float) -> None:
        self.y -= inches

    def _paragraph_height(self, text: str, size: float, bold: bool) -> float:
        """Height [in] :meth:`paragraph` takes for ``text``."""
        n_lines = len(self._wrapped(text, size, bold))
        return n_lines * size * LINE_SPACING / 72 + 0.4 * size / 72

    def table(self, t: Table) -> None:
        rows = t.rows or [["none"] + [""] * (len(t.columns) - 1)]
        layout = table_layout(t.columns, rows, self.width)
        size = layout.size_pt
        char_in = size * CHAR_EM / 72
        xs = [MARGIN_IN]
        for w in layout.widths_chars[:-1]:
            xs.append(xs[-1] + w * char_in)
        n_head = max(len(h) for h in layout.header_lines)
        line_h = size * LINE_SPACING / 72

        def draw_header():
            self._room(line_h * (n_head + 1))
            for x, lines in zip(xs, layout.header_lines, strict=True):
                self._put(x, "\n".join(lines), size, weight="bold", linespacing=1.1)
            self.y -= line_h * n_head + 0.02
            right_in = MARGIN_IN + sum(layout.widths_chars) * char_in
            self.fig.add_artist(
                Line2D(
                    [MARGIN_IN / A4_IN[0], right_in / A4_IN[0]],
                    [self.y / A4_IN[1]] * 2,
                    lw=0.5,
                    color="0.3",
                )
            )
            self.y -= 0.03

        # keep the caption with the header and the first rows: a caption alone at the foot
        # of a page reads as belonging to nothing
        first = sum(max(len(c) for c in r) for r in layout.cell_lines[:3])
        self._room(
            self._paragraph_height(t.caption, TEXT_FONT_PT, bold=True)
            + line_h * (n_head + 1 + first)
        )
        self.paragraph(t.caption, TEXT_FONT_PT, weight="bold")
        draw_header()
        for cells in layout.cell_lines:
            row_h = line_h * max(len(c) for c in cells)
            if self.y - row_h < MARGIN_IN + 0.3:
                self.new_page()
                self.paragraph(f"{t.caption} (continued)", TEXT_FONT_PT, weight="bold")
                draw_header()
            for x, lines in zip(xs, cells, strict=True):
                self._put(x, "\n".join(lines), size, linespacing=LINE_SPACING)
            self.y -= row_h
        self.y -= 0.15


@dataclass(frozen=True)
class TableLayout:
    """How a table is set: font size [pt], column widths [characters of CHAR_EM], and
    the lines of each header and cell."""

    size_pt: float
    widths_chars: list[float]
    header_lines: list[list[str]]
    cell_lines: list[list[list[str]]]


def table_layout(columns: list[str], rows: list[list[str]], width_in: float) -> TableLayout:
    """Column widths, font size and line breaks of a table ``width_in`` [in] wide.

    Each column is as wide as its longest cell and its header's longest word (headers
    are bold and wrap at word boundaries, to at least 8 characters per line). A table
    too wide for the page at TABLE_FONT_PT first wraps its text columns (those wider
    than WRAP_MIN_CHARS) at word boundaries, the widest first, down to WRAP_MIN_CHARS
    each: a column of sentences (the analysis notes) then reads at the table's size
    instead of shrinking the whole table past legibility and off the page. What still
    does not fit shrinks, to MIN_TABLE_FONT_PT at the least, as a table of many numeric
    columns does.
    """
    bold = BOLD_CHAR_EM / CHAR_EM
    natural = [
        max(
            [len(r[j]) for r in rows]
            + [bold * max(len(word) for word in c.split()), min(bold * len(c), 8)]
        )
        + 2
        for j, c in enumerate(columns)
    ]
    room_chars = width_in * 72 / (TABLE_FONT_PT * CHAR_EM)
    widths = list(natural)
    if sum(widths) > room_chars:
        # the widest columns give way first, all down to one cap (water-filling)
        cap = max(widths)
        while cap > WRAP_MIN_CHARS and sum(min(w, cap) for w in widths) > room_chars:
            cap -= 1
        widths = [min(w, cap) if w > WRAP_MIN_CHARS else w for w in widths]
    size = min(TABLE_FONT_PT, width_in * 72 / (sum(widths) * CHAR_EM))
    size = max(size, MIN_TABLE_FONT_PT)
    header = [
        textwrap.wrap(c, max(int((w - 2) / bold), 1), break_long_words=False) or [""]
        for c, w in zip(columns, widths, strict=True)
    ]
    cells = [
        [
            [cell]
            if len(cell) <= w - 2
            else textwrap.wrap(cell, int(w - 2), break_on_hyphens=False) or [""]
            for cell, w in zip(row, widths, strict=True)
        ]
        for row in rows
    ]
    return TableLayout(size, widths, header, cells)


def write_pdf(report: Report, path: str | Path) -> int:
    """Write the report as a PDF; returns the number of pages.

    Parameters
    ----------
    report : Report
        From :func:`cwa.report.content.build_report`.
    path : path
        Output file.
    """
    n_fig = 0
    with (
        matplotlib.rc_context({"pdf.fonttype": 42}),
        PdfPages(path, metadata={"Title": report.title, "Creator": "cwa report"}) as pdf,
    ):
        pages = _TextPages(pdf, report.title)
        for k, section in enumerate(report.sections):
            pages.new_page()
            if k == 0:
                pages.line(report.title, 16, weight="bold")
                pages.paragraph(report.subtitle, 10)
                pages.gap(0.1)
            pages.line(section.title, 13, weight="bold")
            pages.gap(0.05)
            figs = []
            for b in section.blocks:
                if isinstance(b, Paragraph):
                    pages.paragraph(b.text)
                elif isinstance(b, Table):
                    pages.table(b)
                elif isinstance(b, FigureBlock):
                    figs.append(b)
            if figs:
                pages.line("Figures on the following pages:", TEXT_FONT_PT, weight="bold")
                for j, b in enumerate(figs, start=n_fig + 1):
                    pages.paragraph(f"Figure {j}. {b.caption}")
            pages.finish_page()
            for b in figs:
                n_fig += 1
                stamp = b.figure.text(0.005, 0.995, f"Figure {n_fig}", fontsize=7, va="top")
                pdf.savefig(b.figure)
                stamp.remove()
                pages.page += 1
        return pages.page
