"""``suspension frequency-response``: sine dwells on the FMUs beside the analytic responses."""

from __future__ import annotations

from pathlib import Path

from cosim.analysis.defaults import DWELL_AMPLITUDE, DWELL_STEP, FREQUENCY_RANGE
from cosim.cli.common import assignments, command, configuration_option, engine_options, set_option, ssp_option


def add_parser(commands) -> None:
    parser = command(commands, "frequency-response",
                     "|X2/X0| and |X1/X0| by sine dwell on the FMUs, beside the analytic eq. 4.21 and eq. 4.43; "
                     "of a full-car configuration heave, pitch and roll on sine tracks in phase and in anti-phase, "
                     "beside the whole car's linear loop")
    ssp_option(parser)
    configuration_option(parser, "configurations (default: %(default)s)", ["passive"], several=True)
    set_option(parser, "override a parameter (SI units) in every configuration, repeatable")
    low, high, points = FREQUENCY_RANGE
    parser.add_argument("--min", type=float, default=low, help="lowest frequency in rad/s (default: %(default)s)")
    parser.add_argument("--max", type=float, default=high, help="highest frequency in rad/s (default: %(default)s)")
    parser.add_argument("--points", type=int, default=points, help="log-spaced frequencies (default: %(default)s)")
    parser.add_argument("--step-size", type=float, default=DWELL_STEP,
                        help="communication step in s (default: %(default)s, within 0.25 dB of the analytic "
                             "response up to 100 rad/s for the shipped design stages)")
    parser.add_argument("--amplitude", type=float, default=DWELL_AMPLITUDE,
                        help="road sine amplitude in m (default: %(default)s = 1 in)")
    engine_options(parser)
    parser.add_argument("--out-dir", default="out",
                        help="folder for frequency_response_<NAME>.csv and frequency_response.png "
                             "(frequency_response_full_car.png for the whole car) (default: %(default)s)")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    from cosim.analysis.frequency_response import format_comparison, frequencies, measure, measure_full_car
    from cosim.analysis.parallel import Engine
    from cosim.report.plots import plot_frequency_responses, plot_full_car_responses, save_figure
    from cosim.runtime.system import load_system
    from cosim.runtime.full_car_instances import is_full_car

    omega = frequencies(arguments.min, arguments.max, arguments.points)
    out_dir, overrides, ssp = Path(arguments.out_dir), assignments(arguments.set), Path(arguments.ssp)
    with load_system(ssp) as system:
        whole_car = {c for c in arguments.configuration
                     if c in system.configurations and is_full_car(system.for_configuration(c).models())}
    responses, cars = [], []
    with Engine(arguments.workers, arguments.scheduler, report=print) as engine:
        for configuration in arguments.configuration:
            if configuration in whole_car:
                car = measure_full_car(ssp, configuration, overrides, omega, arguments.step_size, arguments.amplitude,
                                       engine=engine)
                cars.append(car)
                print(f"wrote {car.to_csv(out_dir / f'frequency_response_{configuration}.csv')}")
                continue
            response = measure(ssp, configuration, overrides, omega, arguments.step_size,
                               arguments.amplitude, engine=engine)
            responses.append(response)
            print(f"wrote {response.to_csv(out_dir / f'frequency_response_{configuration}.csv')}")
    title = f"sine dwell, {arguments.amplitude * 1000:g} mm road, step {arguments.step_size * 1000:g} ms"
    if responses:
        print(f"wrote {save_figure(plot_frequency_responses(responses, title), out_dir / 'frequency_response.png')}")
        print(format_comparison(responses))
    if cars:
        figure = plot_full_car_responses(cars, title)
        print(f"wrote {save_figure(figure, out_dir / 'frequency_response_full_car.png')}")
        for car in cars:
            print(f"{car.configuration}: heave, pitch (tracks in phase) and roll (in anti-phase) within "
                  f"{car.max_difference_db():.3g} dB of the whole car's linear loop up to 100 rad/s")
    return 0
