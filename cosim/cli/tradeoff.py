"""``suspension tradeoff``: each controller family's comfort / road-holding / travel trade-off on an
ISO 8608 road, on Dask; with ``--vehicle full-car``, the whole car's corner controllers against central
ones on a two-track road."""

from __future__ import annotations

from pathlib import Path

from cosim.analysis.defaults import (FULL_CAR_FAMILIES, ROAD_CLASS, ROAD_PERIOD, ROAD_SEED, ROAD_SPEED, SEAT_POSITION,
                                     TRADEOFF_FAMILIES)
from cosim.cli.common import command, engine_options, ssp_option


def add_parser(commands) -> None:
    parser = command(commands, "tradeoff", "sweep each controller family's design parameters over an ISO 8608 "
                                           "road and plot the comfort / road-holding / travel trade-off")
    ssp_option(parser)
    parser.add_argument("--vehicle", choices=("quarter-car", "full-car"), default="quarter-car",
                        help="quarter-car: the quarter car's families (default); full-car: the whole car, four corner "
                             "controllers against one central VehicleController on a two-track road, comfort the "
                             "seat's ISO 2631-1 point vibration total value")
    parser.add_argument("--families", nargs="+", choices=sorted(set(TRADEOFF_FAMILIES) | set(FULL_CAR_FAMILIES)),
                        help=f"families to sweep (default: all of the vehicle's: {', '.join(TRADEOFF_FAMILIES)}; "
                             f"full-car: {', '.join(FULL_CAR_FAMILIES)}); the passive car, the thesis's and the "
                             "shipped designs are always marked")
    parser.add_argument("--road-class", default=ROAD_CLASS, metavar="A-H",
                        help="ISO 8608 road class (default: %(default)s)")
    parser.add_argument("--speed", type=float, default=ROAD_SPEED, help="vehicle speed in m/s "
                        "(default: %(default)s)")
    parser.add_argument("--seed", type=int, default=ROAD_SEED, help="seed of the road's phases (default: %(default)s)")
    parser.add_argument("--period", type=float, default=ROAD_PERIOD, metavar="METRES",
                        help="the road's repeat length L, run once after a 3 s warm-up: its spatial-frequency "
                             "spacing is 1/L (default: %(default)s; at least 100)")
    engine_options(parser)
    parser.add_argument("--seat", type=float, nargs=2, default=SEAT_POSITION, metavar=("X", "Y"),
                        help="full-car: the seat of the comfort metrics, in m from the centre of gravity, x forward "
                             "and y to the left (default: %(default)s)")
    parser.add_argument("--out-dir", default="out", help="folder for tradeoff.parquet, tradeoff.csv and "
                        "tradeoff.png (full-car: full_car_tradeoff.*) (default: %(default)s); its cache/ keeps a "
                        "study of the same SSP and road")
    parser.add_argument("--no-cache", action="store_true", help="run every case again")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    from cosim.analysis.parallel import Engine
    from cosim.analysis.random_road import RandomRoad
    from cosim.analysis.tables import write_table
    from cosim.analysis.tradeoff import run_tradeoff
    from cosim.report.beyond import analytic_check, comparison_table, front_summary, plot_tradeoff
    from cosim.report.plots import save_figure

    road = RandomRoad(arguments.road_class, arguments.speed, arguments.seed, arguments.period)
    out = Path(arguments.out_dir)
    if arguments.vehicle == "full-car":
        return run_full_car(arguments, road, out)
    with Engine(arguments.workers, arguments.scheduler, report=print) as engine:
        rows = run_tradeoff(Path(arguments.ssp), road, arguments.families or TRADEOFF_FAMILIES, engine,
                            None if arguments.no_cache else out / "cache")
    for path in write_table(rows, out, "tradeoff"):
        print(f"wrote {path}")
    print(f"wrote {save_figure(plot_tradeoff(rows, road.label()), out / 'tradeoff.png')}")
    failed = [r for r in rows if r["status"] != "ok"]
    print(f"{len(rows)} cases on {road.label()}: {len(rows) - len(failed)} ok, {len(failed)} failed")
    for row in failed:
        print(f"  {row['family']} {row['label']}: {row['error']}")
    print("\n".join(["", *front_summary(rows), "", *comparison_table(rows), "", *analytic_check(rows)[0]]))
    return 0


def run_full_car(arguments, road, out: Path) -> int:
    from cosim.analysis.full_car_tradeoff import run_full_car_tradeoff
    from cosim.analysis.parallel import Engine
    from cosim.analysis.tables import write_table
    from cosim.report.full_car_study import (FIGURE, analytic_sentence, comparison_sentences, front_sentences,
                                             not_run_sentence, plot_study)
    from cosim.report.plots import save_figure

    with Engine(arguments.workers, arguments.scheduler, report=print) as engine:
        rows = run_full_car_tradeoff(Path(arguments.ssp), road, arguments.families or FULL_CAR_FAMILIES, engine,
                                     None if arguments.no_cache else out / "cache", seat=tuple(arguments.seat))
    for path in write_table(rows, out, "full_car_tradeoff"):
        print(f"wrote {path}")
    print(f"wrote {save_figure(plot_study(rows, road.label()), out / FIGURE)}")
    print(f"{len(rows)} whole-car cases on {road.label()}")
    print("\n".join([*not_run_sentence(rows), "", *front_sentences(rows), "", *comparison_sentences(rows), "",
                     *analytic_sentence(rows)[0]]))
    return 0
