"""The progress bar of the sub-commands that run many simulations (compare, evolve, synth).

Not a sub-command. The long runs report progress through a callback
``progress(done, planned)``; on a terminal that callback drives a tqdm bar of
simulations, elsewhere (a pipe, a log file, ``--quiet``) there is none, so logs carry no
bar characters.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager


@contextmanager
def simulation_progress(desc: str, quiet: bool = False) -> Iterator[Callable | None]:
    """The ``progress`` callback of a long run, or None where no bar is shown.

    The bar is closed when the block ends, also on an error, so that an error message
    starts on a clean line.
    """
    if quiet or not sys.stderr.isatty():
        yield None
        return
    from tqdm import tqdm

    bar = tqdm(unit="sim", desc=desc, file=sys.stderr, leave=False)

    def update(done: int, planned: int) -> None:
        # the planned count can grow (compare adds the runs of searched effects)
        bar.total = planned
        bar.n = done
        bar.refresh()

    try:
        yield update
    finally:
        bar.close()
