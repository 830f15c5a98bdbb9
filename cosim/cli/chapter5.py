"""``suspension step-study``, ``suspension optimise-ch5`` and ``suspension asymmetric-map``: thesis ch. V."""

from __future__ import annotations

from pathlib import Path

from cosim.analysis.defaults import ASYMMETRIC, CANCELLATION, CH5_BASE, CH5_STEP, MAP_C3, MAP_C6
from cosim.cli.common import (LENGTH_HELP, accept_negative_lengths, command, configuration_option, engine_options,
                              length, ssp_option, write_option, written_folder)

STUDY_CONFIGURATIONS = [CH5_BASE, ASYMMETRIC, "passive", CANCELLATION]
STUDY_HEIGHTS = ["3in", "-3in", "4in", "-4in"]  # the thesis's road steps
STEP_HELP = "communication step in s (default: %(default)s, J within 1 %% of the monolithic hybrid solution)"


def add_parser(commands) -> None:
    study = command(commands, "step-study", "thesis ch. V: +-3 in and +-4 in road steps with tire lift-off; "
                    "J(t) (Fig. 17), peaks and airborne time")
    ssp_option(study)
    accept_negative_lengths(study)
    configuration_option(study, "configurations; the first is the reference of the 'J change' column "
                                "(default: %(default)s)", STUDY_CONFIGURATIONS, several=True)
    study.add_argument("--heights", nargs="+", type=length, default=[length(h) for h in STUDY_HEIGHTS],
                       metavar="HEIGHT", help=f"road step heights {LENGTH_HELP} (default: {' '.join(STUDY_HEIGHTS)})")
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

    mapped = command(commands, "asymmetric-map", "thesis ch. V: what an asymmetric actuator reaches over a grid "
                     "of (C3, C6), the best (G_neg, G_pos) for J(+4 in) + J(-4 in) per cell")
    ssp_option(mapped)
    configuration_option(mapped, "the configuration giving the car, the actuator and the other gains "
                                 "(default: %(default)s)", CH5_BASE)
    mapped.add_argument("--c3", nargs="+", type=float, default=list(MAP_C3), metavar="LB_S_PER_FT",
                        help="wheel-velocity gains C3, evenly spaced (default: %(default)s)")
    mapped.add_argument("--c6", nargs="+", type=float, default=list(MAP_C6), metavar="LB_PER_FT",
                        help="deflection gains C6, evenly spaced (default: %(default)s)")
    mapped.add_argument("--limits", nargs="+", choices=("none", "analog"), default=["none", "analog"],
                        help="without limits, and/or with the thesis's analog limits |F| <= 2000 lb, "
                             "|F'| <= 41,500 lb/s (default: both)")
    engine_options(mapped)
    mapped.add_argument("--out-dir", default="out", help="folder for asymmetric_map.csv/.png (default: %(default)s)")
    mapped.set_defaults(handler=run_asymmetric_map)


def run_step_study(arguments) -> int:
    from cosim.analysis.chapter5 import format_study, step_study, write_study_csv
    from cosim.report.plots import plot_integral_square, save_figure
    from cosim.runtime import load_system

    out_dir = Path(arguments.out_dir)
    with load_system(Path(arguments.ssp)) as system:
        runs = step_study(system, arguments.configuration, arguments.heights,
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


def run_asymmetric_map(arguments) -> int:
    from cosim.analysis.asymmetric_map import ANALOG_LIMITS, compute_map
    from cosim.analysis.parallel import Engine
    from cosim.report.asymmetric_map import conclusions, map_table, plot_map, summary, write_map_csv
    from cosim.report.plots import save_figure

    out_dir = Path(arguments.out_dir)
    maps = {}
    with Engine(arguments.workers, arguments.scheduler, report=print) as engine:
        for name in arguments.limits:
            print(f"asymmetric-actuator map of {arguments.configuration}, limits: {name}")
            maps[name] = compute_map(Path(arguments.ssp), arguments.configuration, arguments.c3, arguments.c6,
                                     ANALOG_LIMITS if name == "analog" else None, engine, out_dir / "cache")
    for name, cells in maps.items():
        print(f"\nJ change for +4 in / -4 in (G_pos / G_neg), limits: {name}")
        print("\n".join(map_table(cells)))
    stable = {name: cells for name, cells in maps.items() if any(c.stable for c in cells)}
    if len(stable) == 2:
        print("\n" + "\n".join(conclusions({name: summary(cells) for name, cells in stable.items()})))
    written = [write_map_csv(maps, out_dir / "asymmetric_map.csv"),
               save_figure(plot_map(maps, {}), out_dir / "asymmetric_map.png")]
    print("\n".join(f"wrote {path}" for path in written))
    return 0
