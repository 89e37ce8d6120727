"""Speed of the c440-3kv wear evolution, and its magnitudes against the seed's findings.

Prints the wall time of one c440-3kv simulation (200 km/h, one core) and of the
36-month evolution at 200 ± 3 km/h in 2-month steps (18 intervals x 3 speeds = 54
simulations, the speeds of an interval on two processes; target < 5 minutes). Unless
``--timing-only``, it then runs the other 36-month cases of wear-model-bucca §5
(6-month steps; low and high installation irregularity, :mod:`cwa.wear.irregularity`)
and prints each effect next to the seed's, after a table of why the sections wear as
they do (one pass on a new wire: force, contact loss and each term's wear under
suspension, at midspan and over the section). About 4 minutes on two cores.
Run: ``python benchmarks/bench_evolve.py [--timing-only]``.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

from cwa.sim.presets import get_preset  # noqa: E402
from cwa.sim.run import ensure_compiled, prepare_catenary, simulate  # noqa: E402
from cwa.wear.evolution import EvolutionSettings, evolve_wear  # noqa: E402
from cwa.wear.irregularity import LEVEL_RMS_MM, installation_irregularity  # noqa: E402
from cwa.wear.locations import class_means, location_classes  # noqa: E402
from cwa.wear.per_pass import bin_edges_m, simulated_pass_wear  # noqa: E402
from cwa.wear.terms import ExtrapolationWarning  # noqa: E402
from cwa.wear.traffic import passes_per_month, speed_spread  # noqa: E402

PRESET = get_preset("c440-3kv")
HORIZON_MONTHS = 36.0


def _evolve(interval_months: float, level: str = "none"):
    cat = PRESET.catenary
    irregularity = None
    if level != "none":
        irregularity = installation_irregularity(cat.length_m, cat.span_m, LEVEL_RMS_MM[level])
    settings = EvolutionSettings(
        speeds=speed_spread(200.0, 3.0),
        total_current_a=2000.0,
        passes_per_month=passes_per_month(passes_per_day=100),
        interval_months=interval_months,
        horizon_months=HORIZON_MONTHS,
        wires_per_contact=2,
    )
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtrapolationWarning)
        result = evolve_wear(
            cat,
            PRESET.pantograph,
            PRESET.settings(200.0),
            settings,
            height_irregularity=irregularity,
            max_workers=2,
        )
    wall = time.perf_counter() - start
    means = result.location_means()
    return means["support"][-1], means["midspan"][-1], result, wall


def _print_terms_by_location() -> None:
    """Why the sections wear as they do: force and each term's wear, new wire, 200 km/h."""
    cat = PRESET.catenary
    result = simulate(cat, PRESET.pantograph, PRESET.settings(200.0), progress=False)
    edges = bin_edges_m(2 * cat.span_m, (cat.n_spans - 2) * cat.span_m)
    wear = simulated_pass_wear(result, 2000.0, edges, wires_per_contact=cat.contact_wires)
    classes = location_classes(wear.position_m, cat.span_m, cat.n_spans, cat.dropper_positions_m)
    by_term = wear.worn_area_by_term_mm2()
    mechanical = by_term["mechanical"] + by_term["current_lubrication"]
    rows = {
        "mean force per strip and wire [N]": np.nanmean(wear.mean_contact_force_n, axis=1),
        "contact loss [%]": 100.0 * np.nanmean(wear.contact_loss_fraction, axis=1),
        "mechanical with lubrication [1e-6 mm²]": 1e6 * mechanical,
        "Joule [1e-6 mm²]": 1e6 * by_term["joule"],
        "all terms [1e-6 mm²]": 1e6 * wear.worn_area_mm2,
    }
    print("\none pass on a new wire, 200 km/h, 2000 A (per wire; the whole section's mean last)")
    print(f"  {'':40s} {'support':>9s} {'midspan':>9s} {'all bins':>9s}")
    for name, values in rows.items():
        means = class_means(values, classes)
        print(
            f"  {name:40s} {means['support']:9.3f} {means['midspan']:9.3f} {np.mean(values):9.3f}"
        )


def _change(a: float, b: float) -> str:
    return f"{100.0 * (a / b - 1.0):+.1f} %"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timing-only", action="store_true", help="skip the seed cases")
    args = parser.parse_args()

    ensure_compiled()
    settings = PRESET.settings(200.0)
    t0 = time.perf_counter()
    prepare_catenary(PRESET.catenary, settings)
    prepare_s = time.perf_counter() - t0
    result = simulate(PRESET.catenary, PRESET.pantograph, settings, progress=False)
    print(
        f"one c440-3kv simulation at 200 km/h: {result.timing['wall_s']:.2f} s "
        f"(model preparation {prepare_s:.2f} s, once per speed and process), "
        f"{result.timing['simulated_s']:.1f} s simulated"
    )

    base = _evolve(2.0)
    n_sims = base[2].mean_contact_force_n.size
    print(
        f"36-month evolution, 200 ± 3 km/h, 2-month steps ({n_sims} simulations, "
        f"2 processes): {base[3]:.1f} s wall"
    )
    print(
        f"  worn area after 36 months: {base[0]:.3f} mm² under suspension, "
        f"{base[1]:.3f} mm² at midspan; thinnest {base[2].min_thickness_mm()[-1]:.2f} mm"
    )
    if args.timing_only:
        return
    _print_terms_by_location()

    six = _evolve(6.0)
    low = _evolve(2.0, "low")
    high = _evolve(2.0, "high")
    rows = [
        ("suspension vs midspan, no irregularity", _change(base[0], base[1]), "≈ +20–30 %"),
        ("suspension vs midspan, low irregularity", _change(low[0], low[1]), "≈ +20–30 %"),
        ("suspension vs midspan, high irregularity", _change(high[0], high[1]), "≈ +20–30 %"),
        ("6- vs 2-month steps, under suspension", _change(six[0], base[0]), "≈ +20 %"),
        ("6- vs 2-month steps, at midspan", _change(six[1], base[1]), "≈ +6 %"),
        ("low vs no irregularity, under suspension", _change(low[0], base[0]), "< 10 %"),
        ("low vs no irregularity, at midspan", _change(low[1], base[1]), "< 10 %"),
        ("high vs low irregularity, under suspension", _change(high[0], low[0]), "≈ +35–40 %"),
        ("high vs low irregularity, at midspan", _change(high[1], low[1]), "≈ +35–40 %"),
    ]
    print("\nworn area after 36 months (c440-3kv, 200 ± 3 km/h, 2000 A, 100 passes a day)")
    print(f"  {'effect':44s} {'cwa':>9s}   seed")
    for name, ours, seed in rows:
        print(f"  {name:44s} {ours:>9s}   {seed}")
    for label, case in (("none", base), ("low", low), ("high", high)):
        r = case[2]
        print(
            f"  {label:5s} irregularity: force SD {r.std_contact_force_n.mean():.1f} N, "
            f"contact loss {r.contact_loss_percent.mean():.2f} %, worn area "
            f"{case[0]:.3f} / {case[1]:.3f} mm² (suspension / midspan)"
        )


if __name__ == "__main__":
    main()
