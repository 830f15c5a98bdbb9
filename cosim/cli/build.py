"""``suspension build``: the FMUs, the SSP archive and the cross-check files."""

from __future__ import annotations

from pathlib import Path

from cosim.cli.common import command
from cosim.paths import PROJECT_RULE


def add_parser(commands) -> None:
    parser = command(commands, "build", "build the FMUs and the SSP archive")
    parser.add_argument("--destination", default=None,
                        help=f"output folder (default: fmus/ of the project folder: {PROJECT_RULE})")
    parser.add_argument("--python", metavar="EXE", default=None,
                        help="the Python interpreter that a host without Python (a C tool) loads to run the FMUs; it "
                             "needs a shared libpython and numpy and scipy (default: the one running this build; a "
                             "user can override it with SUSPENSION_FMU_PYTHON=EXE)")
    parser.add_argument("--standalone", action="store_true",
                        help="build the standalone FMUs into DESTINATION/standalone instead: each carries this "
                             "interpreter's Python and the packages its model imports, and runs on a machine without "
                             "Python (linux64)")
    parser.add_argument("--dependencies", metavar="TARGET", default=None,
                        help="also write TARGET.d, a make rule of TARGET over every file the build read (the "
                             "Makefile's fmus/.built), so that make rebuilds when any of them changes")
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    from cosim.export.fmus import build_all

    build_all(Path(arguments.destination) if arguments.destination else None, python=arguments.python,
              dependencies=arguments.dependencies, standalone=arguments.standalone)
    return 0
