"""The ``--workers`` option shared by the commands that run in parallel."""

from __future__ import annotations

import os

from cwa.errors import InputError

#: Processes by default: both cores of the machine cwa is benchmarked on, and no more
#: than the cores there are (more processes than cores only add start-up and memory).
DEFAULT_WORKERS = min(2, os.cpu_count() or 1)


def add_workers_argument(p, what: str) -> None:
    """``--workers N``: processes doing ``what`` (e.g. "running the simulations") at once."""
    p.add_argument(
        "--workers",
        type=int,
        default=DEFAULT_WORKERS,
        help=f"processes {what} in parallel (default {DEFAULT_WORKERS}: the cores, at most 2)",
    )


def checked_workers(workers) -> int:
    """``workers`` if it is a positive integer; InputError naming ``--workers`` otherwise."""
    if not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers: must be a positive integer, got {workers}")
    return workers
