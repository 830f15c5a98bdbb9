"""The documentation site's own figures, drawn by its build from runs (an mkdocs hook, mkdocs.yml).

``mkdocs build`` (``make docs``, and the suite's tests/test_docs.py) calls :func:`on_files`, which
co-simulates the built FMUs (``fmus/ActiveSuspension.ssp``; the master's default coupling at 1 ms)
and adds the figures to the site as ``figures/<name>.png``, so that no figure of the site is
pasted by hand: the road-step responses of the passive car and the thesis's two designs (the
home page and the thesis's page).
"""

from __future__ import annotations

import io

from cosim.paths import DEFAULT_SSP, project_root
from cosim.report.plots import plot_step_responses
from cosim.runtime.master import simulate
from cosim.runtime.system import load_system

STEP_RESPONSE = "figures/step-response.png"
SHOWN = ("passive", "thesis-ch4-initial", "thesis-ch4-optimised")


def _png(figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=100)
    return buffer.getvalue()


def figures() -> dict[str, bytes]:
    """Each figure of the site, by its path in the site, as PNG."""
    ssp = project_root() / DEFAULT_SSP
    if not ssp.is_file():
        raise FileNotFoundError(f"{ssp}: not built; the site's figures are drawn from the FMUs (make build)")
    with load_system(ssp) as system:
        runs = {name: simulate(system, name, stop_time=2.0, step_size=1e-3) for name in SHOWN}
    return {STEP_RESPONSE: _png(plot_step_responses(runs, "Road step of 4 in at 0.1 s, co-simulated on the FMUs"))}


def on_files(files, config):
    """mkdocs' hook: the figures added to the site's files."""
    from mkdocs.structure.files import File

    for name, content in figures().items():
        files.append(File.generated(config, name, content=content))
    return files
