"""``suspension validate``: check FMUs and SSP; the exit status is the number of problems."""

from __future__ import annotations

from pathlib import Path

from cosim.cli.common import command, ssp_option


def add_parser(commands) -> None:
    parser = command(commands, "validate", "check FMUs and SSP; exit status = number of problems")
    ssp_option(parser)
    parser.add_argument("fmu", nargs="*", help="FMU files to check as well (default: those in the SSP)")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    from cosim.export.validate import validate

    problems = validate(Path(arguments.ssp), [Path(p) for p in arguments.fmu])
    for problem in problems:
        print(problem)
    print(f"{len(problems)} problem(s)")
    return min(len(problems), 255)
