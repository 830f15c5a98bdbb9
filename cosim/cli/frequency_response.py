"""``suspension frequency-response``: sine dwells on the FMUs beside the analytic responses."""

from __future__ import annotations

from pathlib import Path

from cosim.analysis.defaults import DWELL_AMPLITUDE, DWELL_STEP, FREQUENCY_RANGE
from cosim.cli.common import assignments, command, configuration_option, engine_options, set_option, ssp_option


def add_parser(commands) -> None:
    parser = command(commands, "frequency-response",
                     "|X2/X0| and |X1/X0| by sine dwell on the FMUs, beside the analytic eq. 4.21 and eq. 4.43")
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
                             "(default: %(default)s)")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    from cosim.analysis.frequency_response import format_comparison, frequencies, measure
    from cosim.analysis.parallel import Engine
    from cosim.report.plots import plot_frequency_responses, save_figure

    omega = frequencies(arguments.min, arguments.max, arguments.points)
    out_dir, overrides = Path(arguments.out_dir), assignments(arguments.set)
    responses = []
    with Engine(arguments.workers, arguments.scheduler, report=print) as engine:
        for configuration in arguments.configuration:
            response = measure(Path(arguments.ssp), configuration, overrides, omega, arguments.step_size,
                               arguments.amplitude, engine=engine)
            responses.append(response)
            print(f"wrote {response.to_csv(out_dir / f'frequency_response_{configuration}.csv')}")
    title = f"sine dwell, {arguments.amplitude * 1000:g} mm road, step {arguments.step_size * 1000:g} ms"
    print(f"wrote {save_figure(plot_frequency_responses(responses, title), out_dir / 'frequency_response.png')}")
    print(format_comparison(responses))
    return 0
