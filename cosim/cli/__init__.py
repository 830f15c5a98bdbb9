"""suspension: build, validate, co-simulate and analyse the active-suspension FMU set.

One module per sub-command (or pair of them) adds its own parser and handler. Parsing
imports none of what the commands run (``suspension --help`` stays quick); a handler
imports its layer when it runs. Errors the project raises on purpose (bad names,
values, files) print one ``error:`` paragraph and exit with status 2; nothing is
written then.
"""

from __future__ import annotations

import argparse
import os
import sys

from cosim.cli import (build, chapter5, describe, design, frequency_response, optimise, report, simulate,
                       size_actuator, step_response, sweep, tradeoff, validate)
from cosim.errors import SuspensionError
from fmu_runtime import __version__

# The optional analysis stack (pyproject's extra "analysis"): a command that needs a missing part says so.
ANALYSIS_STACK = ("matplotlib", "control", "dask", "distributed", "pyarrow", "slycot")
# In the order --help lists them.
COMMANDS = (build, validate, simulate, step_response, describe, frequency_response, optimise, size_actuator, sweep,
            chapter5, design, tradeoff, report)


def make_parser() -> argparse.ArgumentParser:
    """The parser of every sub-command."""
    parser = argparse.ArgumentParser(prog="suspension", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"suspension {__version__}",
                        help="print the version (CHANGELOG.md's newest) and exit")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMANDS:
        module.add_parser(commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``suspension`` with ``argv`` (default: the command line); the exit status."""
    arguments = make_parser().parse_args(argv)
    try:
        return arguments.handler(arguments)
    except SuspensionError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as error:
        if (error.name or "").split(".")[0] not in ANALYSIS_STACK:
            raise
        print(f"error: 'suspension {arguments.command}' needs {error.name}, which is not installed: it is part of "
              "the analysis stack, pip install 'active-suspension[analysis]' (make run installs it)", file=sys.stderr)
        return 2
    except KeyboardInterrupt as interrupt:  # Ctrl-C: what had finished, if a study says so; nothing written
        print(f"interrupted{': ' + str(interrupt) if str(interrupt) else ''}", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the output went to a reader that stopped (| head): no traceback
        sys.stdout = open(os.devnull, "w")
        return 1


if __name__ == "__main__":
    sys.exit(main())
