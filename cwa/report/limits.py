"""How much the report shows: figure and table limits.

Apart from :mod:`cwa.report.content` so that the command line can give its defaults
without importing the analysis and plotting stack.
"""

#: Series (section, wire) that get figures; the others appear in the tables only.
DEFAULT_MAX_FIGURE_SERIES = 6
#: Irregularities drawn as small multiples per report (those needing action first).
MAX_MULTIPLES = 48
#: Rows of the full irregularity table; the action summary is never cut.
MAX_IRREGULARITY_ROWS = 400
#: Emerging wavelet components described in words per series and kind.
MAX_EMERGING_SENTENCES = 3
#: Stretches where the model fails listed in the report; diagnosis.json holds them all.
MAX_FAILURE_ROWS = 15
