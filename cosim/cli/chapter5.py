"""``suspension step-study`` and ``suspension optimise-ch5``: thesis ch. V."""

from __future__ import annotations

from pathlib import Path

from cosim.analysis.defaults import ASYMMETRIC, CANCELLATION, CH5_BASE, CH5_STEP
from cosim.cli.common import command, configuration_option, ssp_option, write_option, written_folder

STUDY_CONFIGURATIONS = [CH5_BASE, ASYMMETRIC, "passive", CANCELLATION]
STUDY_HEIGHTS = [3.0, -3.0, 4.0, -4.0]  # inches
STEP_HELP = "communication step in s (default: %(default)s, J within 1 %% of the monolithic hybrid solution)"


def add_parser(commands) -> None:
    study = command(commands, "step-study", "thesis ch. V: +-3 in and +-4 in road steps with tire lift-off; "
                    "J(t) (Fig. 17), peaks and airborne time")
    ssp_option(study)
    configuration_option(study, "configurations; the first is the reference of the 'J change' column "
                                "(default: %(default)s)", STUDY_CONFIGURATIONS, several=True)
    study.add_argument("--heights", nargs="+", type=float, default=STUDY_HEIGHTS, metavar="INCHES",
                       help="road step heights in inches (default: %(default)s)")
    study.add_argument("--stop-time", type=float, default=3.0, help="stop time in s; the step is at 0.1 s "
                       "(default: %(default)s)")
    study.add_argument("--step-size", type=float, default=CH5_STEP, help=STEP_HELP)
    study.add_argument("--linear-tire", action="store_true",
                       help="keep each configuration's own tire setting instead of switching lift-off on")
    study.add_argument("--out-dir", default="out", help="folder for step_study.csv/.png (default: %(default)s)")
    study.set_defaults(handler=run_step_study)

    optimise = command(commands, "optimise-ch5", "thesis ch. V searches: the asymmetric actuator gains and the "
                       "force limits of spring-and-damper cancellation")
    ssp_option(optimise)
    optimise.add_argument("--base", default=CH5_BASE, metavar="NAME",
                          help="the ch. IV design to start from (default: %(default)s)")
    optimise.add_argument("--step-size", type=float, default=CH5_STEP,
                          help="communication step in s (default: %(default)s)")
    write_option(optimise, "thesis-ch5-asymmetric and the three thesis-ch5-cancellation configurations")
    optimise.set_defaults(handler=run_optimise_ch5)


def run_step_study(arguments) -> int:
    from cosim.analysis.chapter5 import format_study, step_study, write_study_csv
    from cosim.report.plots import plot_integral_square, save_figure
    from cosim.runtime import load_system
    from fmu_runtime.declarations import INCH

    out_dir = Path(arguments.out_dir)
    with load_system(Path(arguments.ssp)) as system:
        runs = step_study(system, arguments.configuration, [h * INCH for h in arguments.heights],
                          arguments.step_size, arguments.stop_time, not arguments.linear_tire, progress=True)
    print(format_study(runs, arguments.configuration[0]))
    csv_path = write_study_csv(runs, out_dir / "step_study.csv")
    png_path = save_figure(plot_integral_square(runs, "integral-square body acceleration J(t) (thesis Fig. 17)"),
                           out_dir / "step_study.png")
    print(f"wrote {csv_path}\nwrote {png_path}")
    return 0


def run_optimise_ch5(arguments) -> int:
    from cosim.analysis.chapter5 import (format_asymmetric, format_cancellation, optimise_asymmetric,
                                         tune_cancellation, write_configurations)
    from cosim.runtime import load_system, parameter_values

    base, write_to = arguments.base, written_folder(arguments.write)
    with load_system(Path(arguments.ssp)) as system:
        print(f"asymmetric actuator: minimise J(+4 in) + J(-4 in) over (total gain, positive gain), from {base}")
        asymmetric = optimise_asymmetric(system, base, step_size=arguments.step_size)
        print("force cancellation: limits minimising the body-displacement ISE over 3 in steps")
        tunings = tune_cancellation(system, base, step_size=arguments.step_size)
        base_values = parameter_values(system, base)
    print(format_asymmetric(asymmetric))
    print(format_cancellation(tunings))
    if write_to is not None:
        for path in write_configurations(write_to, base, base_values, asymmetric, tunings):
            print(f"wrote {path}")
        print("run 'suspension build' to pack them into the SSP")
    return 0
