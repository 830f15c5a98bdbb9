"""``suspension simulate``: co-simulate one configuration of the SSP."""

from __future__ import annotations

import math
from pathlib import Path

from cosim.analysis.defaults import SEAT_POSITION
from cosim.cli.common import assignments, command, configuration_option, run_options, set_option, ssp_option
from cosim.errors import SimulationError
from cosim.runtime.couplings import COUPLINGS, DEFAULT_COUPLING

SUMMARY_COLUMNS = ("plant.body.z", "plant.body.a", "plant.suspension.deflection", "actuator.force")


def add_parser(commands) -> None:
    parser = command(commands, "simulate", "co-simulate one configuration of the SSP")
    ssp_option(parser)
    configuration_option(parser, "configuration of the SSP; default: the SSD's own bindings")
    set_option(parser, "override a parameter, as instance.variable=value in SI units (repeatable), "
                       "e.g. --set road.profile=step --set road.height=0.1016 --set road.time=0.1")
    parser.add_argument("--start-time", type=float, default=0.0, help="start time in s (default: %(default)s)")
    run_options(parser, 3.0)
    parser.add_argument("--coupling", choices=COUPLINGS, default=DEFAULT_COUPLING,
                        help="taylor2 (default) / taylor1: inputs taken over each step as Taylor polynomials of "
                             "order 2 / 1 from the output derivatives exchanged through FMI's derivative functions "
                             "(inputs of FMUs without them held), values propagated in "
                             "dependency order; gauss-seidel: the same with inputs held; jacobi: plain "
                             "fixed-step Jacobi, as libcosim runs it")
    parser.add_argument("--output-interval", type=float, metavar="SECONDS",
                        help="record every SECONDS (a whole number of steps) instead of every step")
    parser.add_argument("--out", metavar="FILE.csv",
                        help="write every output: time, then instance.variable; if a component fails, the "
                             "results up to the last complete step go to FILE.incomplete.csv instead and the "
                             "exit status is 2")
    parser.add_argument("--plot", metavar="FILE.png", help="plot body, suspension and actuator response")
    parser.add_argument("--metrics-from", type=float, default=0.0, metavar="SECONDS",
                        help="take the ride metrics (ISO 2631-1 a_w and VDV, tire load, travel, force, power) from "
                             "this time on, e.g. 3 to leave out a random road's warm-up (default: %(default)s)")
    parser.add_argument("--seat", type=float, nargs=2, default=SEAT_POSITION, metavar=("X", "Y"),
                        help="the whole car: the seat whose ISO 2631-1 whole-body comfort the metrics give, in m "
                             "from the centre of gravity, x forward and y to the left (default: %(default)s)")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    from cosim.runtime.progress import load_and_simulate

    try:
        result = load_and_simulate(Path(arguments.ssp), arguments.configuration, assignments(arguments.set),
                                   arguments.stop_time, arguments.step_size, arguments.start_time,
                                   arguments.coupling, arguments.output_interval)
    except SimulationError as error:
        if arguments.out and error.partial is not None:
            kept = error.partial.to_csv(incomplete_path(arguments.out))
            raise SimulationError(f"{error}; they are in {kept} (the run is incomplete, {arguments.out} "
                                  "was not written)") from None
        raise
    if arguments.out:
        print(f"wrote {result.to_csv(arguments.out)}")
    if arguments.plot:
        from cosim.report.plots import plot_overview, save_figure

        print(f"wrote {save_figure(plot_overview(result), Path(arguments.plot))}")
    for name in SUMMARY_COLUMNS:
        if name in result.columns:
            column = result[name]
            print(f"{name:30s} min {column.min(): .6g}  max {column.max(): .6g}")
    from cosim.analysis.metrics import metric_unit, ride_metrics

    metrics = ride_metrics(result, arguments.metrics_from, tuple(arguments.seat)).as_dict()
    print(f"ride metrics from t = {arguments.metrics_from:g} s:")
    for name, value in metrics.items():
        if not math.isnan(value):  # the hydraulic power is NaN for another actuator
            print(f"  {name:36s} {value: .6g} {metric_unit(name)}")
    return 0


def incomplete_path(path: str | Path) -> Path:
    """Where a failed run keeps its results: ``result.csv`` -> ``result.incomplete.csv``."""
    path = Path(path)
    return path.with_name(f"{path.stem}.incomplete{path.suffix or '.csv'}")
