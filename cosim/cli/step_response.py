"""``suspension step-response``: road-step responses of configurations, side by side."""

from __future__ import annotations

from pathlib import Path

from cosim.cli.common import LENGTH_HELP, accept_negative_lengths, command, configuration_option, length, run_options, ssp_option

DEFAULT_CONFIGURATIONS = ["passive", "thesis-ch4-initial"]


def add_parser(commands) -> None:
    parser = command(commands, "step-response", "road-step response of configurations, side by side")
    ssp_option(parser)
    accept_negative_lengths(parser)
    configuration_option(parser, "configurations to compare (default: %(default)s)", DEFAULT_CONFIGURATIONS,
                         several=True)
    parser.add_argument("--height", type=length, default=length("4in"),
                        help=f"road step height {LENGTH_HELP} (default: 4in = %(default)s m)")
    parser.add_argument("--time", type=float, default=0.1, help="road step time in s (default: %(default)s)")
    run_options(parser, 3.0)
    parser.add_argument("--out-dir", default="out", help="folder for step_response.csv/.png (default: %(default)s)")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    from cosim.analysis.step_response import format_table
    from cosim.report.step_response import write_step_responses

    results, written = write_step_responses(Path(arguments.ssp), arguments.configuration, arguments.height,
                                            arguments.time, arguments.stop_time, arguments.step_size,
                                            Path(arguments.out_dir))
    print(format_table(results))
    for path in written:
        print(f"wrote {path}")
    return 0
