"""``suspension report``: the thesis report (``make run``)."""

from __future__ import annotations

from pathlib import Path

from cosim.cli.common import command, engine_options, ssp_option


def add_parser(commands) -> None:
    parser = command(commands, "report", "the thesis report: step and frequency responses, design stages")
    ssp_option(parser)
    parser.add_argument("--out-dir", default="out", help="folder for report.md and its plots (default: %(default)s)")
    engine_options(parser)
    parser.set_defaults(handler=run)


def run(arguments) -> int:
    from cosim.report.document import write_report

    write_report(Path(arguments.ssp), Path(arguments.out_dir), arguments.workers, arguments.scheduler)
    return 0
