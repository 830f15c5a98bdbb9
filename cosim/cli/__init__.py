"""suspension: build, validate, co-simulate and analyse the active-suspension FMU set.

Each sub-command registers its own parser and handler. Errors the project raises on
purpose (bad names, values, files) print one ``error:`` paragraph and exit with
status 2; nothing is written then.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cosim.build.fmus import REPOSITORY, SSP_NAME
from cosim.errors import SimulationError, SuspensionError

DEFAULT_SSP = Path("fmus") / SSP_NAME


def _build(arguments) -> int:
    from cosim.build.fmus import build_all

    build_all(Path(arguments.destination), python=arguments.python)
    return 0


def _validate(arguments) -> int:
    from cosim.build.validate import validate

    problems = validate(Path(arguments.ssp), [Path(p) for p in arguments.fmu])
    for problem in problems:
        print(problem)
    print(f"{len(problems)} problem(s)")
    return min(len(problems), 255)


def _simulate(arguments) -> int:
    from cosim.report.plots import plot_overview, save_figure
    from cosim.runtime.progress import load_and_simulate

    try:
        result = load_and_simulate(Path(arguments.ssp), arguments.parameters, _assignments(arguments.set),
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
        print(f"wrote {save_figure(plot_overview(result), Path(arguments.plot))}")
    for name in ("plant.body.z", "plant.body.a", "plant.suspension.deflection", "actuator.force"):
        if name in result.columns:
            column = result[name]
            print(f"{name:30s} min {column.min(): .6g}  max {column.max(): .6g}")
    return 0


def incomplete_path(path: str | Path) -> Path:
    """Where a failed run keeps its results: ``result.csv`` -> ``result.incomplete.csv``."""
    path = Path(path)
    return path.with_name(f"{path.stem}.incomplete{path.suffix or '.csv'}")


def _step_response(arguments) -> int:
    from cosim.analysis.step_response import run_step_response

    run_step_response(Path(arguments.ssp), arguments.parameters, arguments.height, arguments.time,
                      arguments.stop_time, arguments.step_size, Path(arguments.out_dir))
    return 0


def _describe(arguments) -> int:
    from cosim.analysis.describe import describe_configuration

    print(describe_configuration(Path(arguments.ssp), arguments.parameters, arguments.json))
    return 0


def _optimise(arguments) -> int:
    from cosim.analysis.optimise import run_optimise

    run_optimise(Path(arguments.ssp), arguments.base, arguments.own_stage1, arguments.horizon,
                 None if arguments.no_verify else arguments.step_size,
                 Path(arguments.write) if arguments.write else None)
    return 0


def _frequency_response(arguments) -> int:
    from cosim.analysis.frequency_response import frequencies, run_frequency_response

    omega = frequencies(arguments.min, arguments.max, arguments.points)
    run_frequency_response(Path(arguments.ssp), arguments.parameters, _assignments(arguments.set), omega,
                           arguments.step_size, arguments.amplitude, arguments.workers, Path(arguments.out_dir))
    return 0


def _size_actuator(arguments) -> int:
    from actuator.hydraulic_sizing import Choices
    from cosim.analysis.actuator_sizing import run_size_actuator

    targets = {"time_constant": arguments.time_constant, "damping": arguments.damping, "gain": arguments.gain}
    choices = Choices(ram_area=arguments.ram_area, supply_pressure=arguments.supply_pressure,
                      return_pressure=arguments.return_pressure, solenoid_gain=arguments.solenoid_gain,
                      spool_travel=arguments.spool_travel, leakage=arguments.leakage,
                      bulk_modulus=arguments.bulk_modulus, density=arguments.density)
    run_size_actuator(targets, choices, Path(arguments.write) if arguments.write else None)
    return 0


def _sweep(arguments) -> int:
    from cosim.analysis.sweep import run_sweep_command

    roads = arguments.road or ["step:0.1016", "step:-0.1016"]
    run_sweep_command(Path(arguments.ssp), arguments.parameters, arguments.grid, arguments.random, arguments.samples,
                      arguments.seed, roads, arguments.stop_time, arguments.step_size, arguments.workers,
                      arguments.scheduler, Path(arguments.out_dir))
    return 0


def _step_study(arguments) -> int:
    from fmu_runtime.declarations import INCH
    from cosim.analysis.chapter5 import run_step_study

    run_step_study(Path(arguments.ssp), arguments.parameters, [h * INCH for h in arguments.heights],
                   arguments.step_size, arguments.stop_time, not arguments.linear_tire, Path(arguments.out_dir))
    return 0


def _optimise_ch5(arguments) -> int:
    from cosim.analysis.chapter5 import run_optimise_ch5

    run_optimise_ch5(Path(arguments.ssp), arguments.base, arguments.step_size,
                     Path(arguments.write) if arguments.write else None)
    return 0


def _report(arguments) -> int:
    from cosim.report.document import write_report

    write_report(Path(arguments.ssp), Path(arguments.out_dir), arguments.workers)
    return 0


def _assignments(items: list[str]) -> dict[str, str]:
    values = {}
    for item in items:
        name, separator, value = item.partition("=")
        if not separator or not name:
            raise SuspensionError(f"--set {item!r}: expected NAME=VALUE, e.g. --set road.height=0.1016")
        values[name.strip()] = value.strip()
    return values


def _ssp_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ssp", default=str(DEFAULT_SSP), help="SSP archive (default: %(default)s, as written "
                        "by 'suspension build' in the repository)")


def _run_options(parser: argparse.ArgumentParser, stop_time: float) -> None:
    parser.add_argument("--stop-time", type=float, default=stop_time, help="stop time in s (default: %(default)s)")
    parser.add_argument("--step-size", type=float, default=1e-3,
                        help="communication step in s (default: %(default)s)")


def _command(commands, name: str, summary: str) -> argparse.ArgumentParser:
    return commands.add_parser(name, help=summary, description=summary[0].upper() + summary[1:] + ".")


def make_parser() -> argparse.ArgumentParser:
    from cosim.runtime.schedule import COUPLINGS, DEFAULT_COUPLING

    parser = argparse.ArgumentParser(prog="suspension", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    build = _command(commands, "build", "build the FMUs and the SSP archive")
    build.add_argument("--destination", default=str(REPOSITORY / "fmus"), help="output folder (default: %(default)s)")
    build.add_argument("--python", metavar="EXE", default=None,
                       help="the Python interpreter that a host without Python (a C tool) loads to run the FMUs; it "
                            "needs a shared libpython and numpy and scipy (default: the one running this build; a "
                            "user can override it with SUSPENSION_FMU_PYTHON=EXE)")
    build.set_defaults(handler=_build)

    validate = _command(commands, "validate", "check FMUs and SSP; exit status = number of problems")
    _ssp_option(validate)
    validate.add_argument("fmu", nargs="*", help="FMU files to check as well (default: those in the SSP)")
    validate.set_defaults(handler=_validate)

    simulate = _command(commands, "simulate", "co-simulate one configuration of the SSP")
    _ssp_option(simulate)
    simulate.add_argument("--parameters", metavar="NAME",
                          help="configuration (parameter set) of the SSP; default: the SSD's own bindings")
    simulate.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                          help="override a parameter, as instance.variable=value in SI units (repeatable), "
                               "e.g. --set road.profile=step --set road.height=0.1016 --set road.time=0.1")
    simulate.add_argument("--start-time", type=float, default=0.0, help="start time in s (default: %(default)s)")
    _run_options(simulate, 3.0)
    simulate.add_argument("--coupling", choices=COUPLINGS, default=DEFAULT_COUPLING,
                          help="taylor2 (default) / taylor1: inputs taken over each step as Taylor polynomials of "
                               "order 2 / 1 from the output derivatives exchanged through FMI's derivative functions "
                               "(inputs of FMUs without them held), values propagated in "
                               "dependency order; gauss-seidel: the same with inputs held; jacobi: plain "
                               "fixed-step Jacobi, as libcosim runs it")
    simulate.add_argument("--output-interval", type=float, metavar="SECONDS",
                          help="record every SECONDS (a whole number of steps) instead of every step")
    simulate.add_argument("--out", metavar="FILE.csv",
                          help="write every output: time, then instance.variable; if a component fails, the "
                               "results up to the last complete step go to FILE.incomplete.csv instead and the "
                               "exit status is 2")
    simulate.add_argument("--plot", metavar="FILE.png", help="plot body, suspension and actuator response")
    simulate.set_defaults(handler=_simulate)

    step = _command(commands, "step-response", "road-step response of configurations, side by side")
    _ssp_option(step)
    step.add_argument("--parameters", nargs="+", default=["passive", "thesis-ch4-initial"], metavar="NAME",
                      help="configurations to compare (default: %(default)s)")
    step.add_argument("--height", type=float, default=0.1016, help="road step height in m (default: %(default)s)")
    step.add_argument("--time", type=float, default=0.1, help="road step time in s (default: %(default)s)")
    _run_options(step, 3.0)
    step.add_argument("--out-dir", default="out", help="folder for step_response.csv/.png (default: %(default)s)")
    step.set_defaults(handler=_step_response)

    describe = _command(commands, "describe", "the system description: polynomial, poles, zeros, modes, parameters")
    _ssp_option(describe)
    describe.add_argument("--parameters", metavar="NAME",
                          help="configuration to describe; without it, list the SSP's configurations")
    describe.add_argument("--json", action="store_true", help="print JSON instead of text")
    describe.set_defaults(handler=_describe)

    from cosim.analysis.frequency_response import DEFAULT_AMPLITUDE, DEFAULT_STEP

    response = _command(commands, "frequency-response",
                        "|X2/X0| and |X1/X0| by sine dwell on the FMUs, beside the analytic eq. 4.21 and eq. 4.43")
    _ssp_option(response)
    response.add_argument("--parameters", nargs="+", default=["passive"], metavar="NAME",
                          help="configurations (default: %(default)s)")
    response.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                          help="override a parameter (SI units) in every configuration, repeatable")
    response.add_argument("--min", type=float, default=0.5, help="lowest frequency in rad/s (default: %(default)s)")
    response.add_argument("--max", type=float, default=500.0, help="highest frequency in rad/s (default: %(default)s)")
    response.add_argument("--points", type=int, default=31, help="log-spaced frequencies (default: %(default)s)")
    response.add_argument("--step-size", type=float, default=DEFAULT_STEP,
                          help="communication step in s (default: %(default)s, within 0.25 dB of the analytic "
                               "response up to 100 rad/s for the shipped design stages)")
    response.add_argument("--amplitude", type=float, default=DEFAULT_AMPLITUDE,
                          help="road sine amplitude in m (default: %(default)s = 1 in)")
    response.add_argument("--workers", type=int, default=None, help="worker processes (default: one per core)")
    response.add_argument("--out-dir", default="out",
                          help="folder for frequency_response_<NAME>.csv and frequency_response.png "
                               "(default: %(default)s)")
    response.set_defaults(handler=_frequency_response)

    from cosim.analysis.optimise import HORIZON, VERIFY_STEP

    optimise = _command(commands, "optimise", "the thesis ch. IV parameter optimisation, stage by stage")
    _ssp_option(optimise)
    optimise.add_argument("--base", default="thesis-ch4-initial", metavar="NAME",
                          help="configuration giving the car and the actuator gain (default: %(default)s)")
    optimise.add_argument("--own-stage1", action="store_true",
                          help="build stages 2-4 on this search's own (tau, C1) instead of the thesis's "
                               "tau = 0.0012 s, C1 = 84 lb s/ft")
    optimise.add_argument("--horizon", type=float, default=HORIZON,
                          help="cost horizon in s after the road step (default: %(default)s)")
    optimise.add_argument("--step-size", type=float, default=VERIFY_STEP,
                          help="communication step of the co-simulated check in s (default: %(default)s)")
    optimise.add_argument("--no-verify", action="store_true", help="skip co-simulating the optimum")
    optimise.add_argument("--write", nargs="?", const=str(REPOSITORY / "ssp" / "parameters"), metavar="DIR",
                          help="write each stage as a configuration folder into DIR (default when given "
                               "without DIR: %(const)s); then run 'suspension build'")
    optimise.set_defaults(handler=_optimise)

    _size_actuator_parser(commands)
    _sweep_parser(commands)
    _chapter_five_parsers(commands)

    report = _command(commands, "report", "the thesis report: step and frequency responses, design stages")
    _ssp_option(report)
    report.add_argument("--out-dir", default="out", help="folder for report.md and its plots (default: %(default)s)")
    report.add_argument("--workers", type=int, default=None, help="worker processes (default: one per core)")
    report.set_defaults(handler=_report)
    return parser


def _sweep_parser(commands) -> None:
    sweep = _command(commands, "sweep", "a grid or random design over parameters times road inputs, on Dask")
    _ssp_option(sweep)
    sweep.add_argument("--parameters", metavar="NAME", default="thesis-ch4-optimised",
                       help="configuration every case starts from (default: %(default)s)")
    sweep.add_argument("--grid", action="append", default=[], metavar="NAME=VALUES",
                       help="grid axis: NAME=V1,V2,... or NAME=LOW:HIGH:COUNT (SI units), repeatable; "
                            "e.g. --grid controller.gain.deflection=-8000:0:5")
    sweep.add_argument("--random", action="append", default=[], metavar="NAME=LOW:HIGH",
                       help="uniform random axis, repeatable; --samples draws per grid point")
    sweep.add_argument("--samples", type=int, default=10, help="random samples (default: %(default)s)")
    sweep.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    sweep.add_argument("--road", action="append", default=None, metavar="ROAD",
                       help="road input: step:HEIGHT[:TIME] or sine:AMPLITUDE:FREQUENCY (m, s, rad/s), repeatable "
                            "(default: step:0.1016 and step:-0.1016)")
    _run_options(sweep, 3.0)
    sweep.add_argument("--workers", type=int, default=None,
                       help="worker processes of the local Dask cluster (default: one per core; 1: no Dask)")
    sweep.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="run on this existing dask.distributed cluster instead")
    sweep.add_argument("--out-dir", default="out", help="folder for sweep.parquet and sweep.csv (default: %(default)s)")
    sweep.set_defaults(handler=_sweep)


def _chapter_five_parsers(commands) -> None:
    from cosim.analysis.chapter5 import ASYMMETRIC, BASE, CANCELLATION, STEP

    study = _command(commands, "step-study", "thesis ch. V: +-3 in and +-4 in road steps with tire lift-off; "
                     "J(t) (Fig. 17), peaks and airborne time")
    _ssp_option(study)
    study.add_argument("--parameters", nargs="+", default=[BASE, ASYMMETRIC, "passive", CANCELLATION], metavar="NAME",
                       help="configurations; the first is the reference of the 'J change' column "
                            "(default: %(default)s)")
    study.add_argument("--heights", nargs="+", type=float, default=[3.0, -3.0, 4.0, -4.0], metavar="INCHES",
                       help="road step heights in inches (default: %(default)s)")
    study.add_argument("--stop-time", type=float, default=3.0, help="stop time in s; the step is at 0.1 s "
                       "(default: %(default)s)")
    study.add_argument("--step-size", type=float, default=STEP,
                       help="communication step in s (default: %(default)s, J within 1 %% of the monolithic "
                            "hybrid solution)")
    study.add_argument("--linear-tire", action="store_true",
                       help="keep each configuration's own tire setting instead of switching lift-off on")
    study.add_argument("--out-dir", default="out", help="folder for step_study.csv/.png (default: %(default)s)")
    study.set_defaults(handler=_step_study)

    optimise = _command(commands, "optimise-ch5", "thesis ch. V searches: the asymmetric actuator gains and the "
                        "force limits of spring-and-damper cancellation")
    _ssp_option(optimise)
    optimise.add_argument("--base", default=BASE, metavar="NAME",
                          help="the ch. IV design to start from (default: %(default)s)")
    optimise.add_argument("--step-size", type=float, default=STEP,
                          help="communication step in s (default: %(default)s)")
    optimise.add_argument("--write", nargs="?", const=str(REPOSITORY / "ssp" / "parameters"), metavar="DIR",
                          help="write thesis-ch5-asymmetric and the three thesis-ch5-cancellation configurations "
                               "into DIR (default when given without DIR: %(const)s); then run 'suspension build'")
    optimise.set_defaults(handler=_optimise_ch5)


def _size_actuator_parser(commands) -> None:
    from actuator.hydraulic_sizing import THESIS_CH4, Choices

    sizing = _command(commands, "size-actuator",
                      "size the hydraulic actuator (thesis ch. III) to a linear one (tau, C1, G), eqs. 4.5-4.7")
    chosen = Choices()
    for option, default, text in (
            ("--time-constant", THESIS_CH4["time_constant"], "tau in s"),
            ("--damping", THESIS_CH4["damping"], "C1 in N s/m (84 lb s/ft)"),
            ("--gain", THESIS_CH4["gain"], "G in N/A (360 lb/mA)"),
            ("--ram-area", chosen.ram_area, "ram area A in m2 (1 in2)"),
            ("--supply-pressure", chosen.supply_pressure, "absolute supply pressure in Pa"),
            ("--return-pressure", chosen.return_pressure, "absolute return pressure in Pa"),
            ("--solenoid-gain", chosen.solenoid_gain, "k0 in m/A, within 0.00508-0.0203 (0.0002-0.0008 in/mA)"),
            ("--spool-travel", chosen.spool_travel, "spool travel limit in m (0.015 in)"),
            ("--leakage", chosen.leakage, "leakage across the piston in m3/(s Pa)"),
            ("--bulk-modulus", chosen.bulk_modulus, "fluid bulk modulus in Pa"),
            ("--density", chosen.density, "fluid density in kg/m3")):
        sizing.add_argument(option, type=float, default=default, help=f"{text} (default: %(default).6g)")
    sizing.add_argument("--write", nargs="?", const=str(REPOSITORY / "ssp" / "parameters"), metavar="DIR",
                        help="write the configuration thesis-ch4-optimised-hydraulic into DIR (default when "
                             "given without DIR: %(const)s); then run 'suspension build'")
    sizing.set_defaults(handler=_size_actuator)


def main(argv: list[str] | None = None) -> int:
    arguments = make_parser().parse_args(argv)
    try:
        return arguments.handler(arguments)
    except SuspensionError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
