"""Speed of ``cwa compare`` with its full diagnosis on the bundled example survey.

Runs the command on ``data/example/thickness.csv`` (600 m, 4 campaigns) with
``--preset dutch-1.5kv --speed-kmh 120``, 100 passes a day and 400 A, so that every
effect of the catalogue is tried (3 intervals × (1 base speed + 2 spread speeds + 1
two-pantograph run + 1 reversed run) = 15 simulations on two processes, plus the
searches: ``steady_arm_mass`` (3 intervals × (5 masses + 2 per round) + 3 runs of the
mass kept), ``presag`` (3 intervals × (5 pre-sags + up to 4 per round) + 3 runs of the
pre-sag kept) and ``concentrated_mass`` where the residual has a local feature (3
intervals × up to 9 + 6 per round + 1 runs), and prints the wall time against the
target of 3 minutes, the baseline, every candidate and what the searches kept.
Measured 2026-12-15: 36.6 s on 2 workers (20–29 s before ``presag`` joined the
catalogue, 13.1 s before ``steady_arm_mass``); the example has no local feature, so the
mass search is not run, and ``presag`` keeps 0 m (the line's design is 0.055 m), not
significant (ΔRMSE 0.0005 mm, ΔBIC −2).
It then reruns the comparison with ``+arcing`` in the same process and prints that time:
every simulation comes from the cache of :mod:`cwa.compare.simulations` (measured
2026-12-22: 41.4 s, then 2.7 s for the rerun).
Run: ``python benchmarks/bench_compare.py [--workers N]``.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from cwa.cli import main

EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "example" / "thickness.csv"
TARGET_S = 180.0


def _words(point: dict) -> str:
    return ", ".join(f"{k} {round(v, 2):g}" for k, v in point.items())


def _compare(effects: str, workers: int, out: Path) -> float:
    start = time.perf_counter()
    code = main(
        [
            "compare",
            str(EXAMPLE),
            "--preset",
            "dutch-1.5kv",
            "--speed-kmh",
            "120",
            "--passes-per-day",
            "100",
            "--current-a",
            "400",
            "--effects",
            effects,
            "--workers",
            str(workers),
            "--out",
            str(out),
        ]
    )
    if code != 0:
        raise SystemExit(f"cwa compare failed with status {code}")
    return time.perf_counter() - start


def bench(workers: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "compare"
        wall = _compare("mechanical", workers, out)
        diagnosis = json.loads((out / "diagnosis.json").read_text())
        # the same comparison with an effect added, in the same process: every
        # simulation is taken from cwa.compare.simulations' cache
        rerun = _compare("mechanical,+arcing", workers, Path(tmp) / "rerun")
    print()
    print(f"cwa compare, example survey, full diagnosis, {workers} worker(s): {wall:.1f} s")
    print(f"target < {TARGET_S:.0f} s: {'met' if wall < TARGET_S else 'NOT met'}")
    print(f"rerun with +arcing in the same process (simulations reused): {rerun:.1f} s")
    base = diagnosis["baseline"]
    print(
        f"baseline RMSE {base['rmse_mm']:.4f} mm, noise floor {diagnosis['noise_floor_mm']:.4f} mm"
    )
    for c in diagnosis["candidates"]:
        print(
            f"  {c['effect']:<20} RMSE {c['rmse_mm']:.4f} mm  ΔRMSE {c['delta_rmse_mm']:+.4f} mm"
            f"  ΔBIC {c['score']:+.1f}  significant {c['significant']}"
            + (f"  searched {_words(c['searched'])}" if "searched" in c else "")
        )
    for name, reason in diagnosis["not_tried"].items():
        print(f"  {name:<20} not tried: {reason}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="simulation processes")
    bench(parser.parse_args().workers)
