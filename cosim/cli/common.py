"""What the sub-commands share: options, and reading NAME=VALUE assignments.

Light to import: the sub-commands register their parsers from here without importing
what they run.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from cosim.errors import SuspensionError
from cosim.paths import DEFAULT_SSP, PROJECT_RULE, configurations_folder
from fmu_runtime.declarations import INCH

LENGTH_HELP = "in m, or in inches with an 'in' suffix (4in)"


def command(commands, name: str, summary: str) -> argparse.ArgumentParser:
    """Add the sub-command ``name`` with a one-line ``summary``."""
    return commands.add_parser(name, help=summary, description=summary[0].upper() + summary[1:] + ".")


def ssp_option(parser: argparse.ArgumentParser) -> None:
    """``--ssp``: the SSP archive to run."""
    parser.add_argument("--ssp", default=str(DEFAULT_SSP), help="SSP archive (default: %(default)s, as written "
                        "by 'suspension build' in the project folder)")


def configuration_option(parser: argparse.ArgumentParser, help: str, default=None, several: bool = False) -> None:
    """``--configuration``: one (or with ``several``, one or more) of the SSP's configurations.
    ``--parameters``, its former name, is accepted too."""
    parser.add_argument("--configuration", metavar="NAME", default=default, nargs="+" if several else None, help=help)
    parser.add_argument("--parameters", dest="configuration", metavar="NAME", default=default,
                        nargs="+" if several else None, help=argparse.SUPPRESS)


def run_options(parser: argparse.ArgumentParser, stop_time: float) -> None:
    """``--stop-time`` and ``--step-size`` (1 ms by default)."""
    parser.add_argument("--stop-time", type=float, default=stop_time, help="stop time in s (default: %(default)s)")
    parser.add_argument("--step-size", type=float, default=1e-3, help="communication step in s (default: %(default)s)")


def engine_options(parser: argparse.ArgumentParser) -> None:
    """``--workers`` and ``--scheduler``: where the runs go (cosim.analysis.parallel.Engine)."""
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes of the local Dask cluster (default: one per core; 1: no Dask)")
    parser.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                        help="run on the existing dask.distributed cluster at this address instead")


def set_option(parser: argparse.ArgumentParser, help: str) -> None:
    """``--set NAME=VALUE``, repeatable."""
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help=help)


def write_option(parser: argparse.ArgumentParser, what: str) -> None:
    """``--write [DIR]``: write configurations into DIR, by default the project's ``ssp/parameters``."""
    parser.add_argument("--write", nargs="?", const="", metavar="DIR",
                        help=f"write {what} into DIR (default when given without DIR: ssp/parameters of the project "
                             f"folder: {PROJECT_RULE}); then run 'suspension build'")


def written_folder(value: str | None) -> Path | None:
    """The folder of ``--write``: None if not given, the project's configurations if given empty."""
    if value is None:
        return None
    if value == "":
        return configurations_folder()
    return Path(value)


# argparse takes "-4in" for an option, as it takes any argument that starts with "-" and does not read
# as a negative number; a parser with a length option reads "-4in" (and "-1e-3") as a value.
_NEGATIVE_LENGTH = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(in)?$")


def accept_negative_lengths(parser: argparse.ArgumentParser) -> None:
    """Let ``parser`` read negative lengths (``-4in``) as values (argparse's own matcher, which this
    replaces, reads only plain negative numbers; the parser has no option that looks like one)."""
    parser._negative_number_matcher = _NEGATIVE_LENGTH


def length(text: str) -> float:
    """A length option's value in metres: ``0.1016`` [m], or ``4in`` (the thesis's inches)."""
    value = text.strip()
    scale = INCH if value.endswith("in") else 1.0
    try:
        return float(value[:-2] if scale != 1.0 else value) * scale
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a length {LENGTH_HELP}") from None


def assignments(items: list[str]) -> dict[str, str]:
    """``NAME=VALUE`` items as a mapping."""
    values = {}
    for item in items:
        name, separator, value = item.partition("=")
        if not separator or not name:
            raise SuspensionError(f"--set {item!r}: expected NAME=VALUE, e.g. --set road.height=0.1016")
        values[name.strip()] = value.strip()
    return values
