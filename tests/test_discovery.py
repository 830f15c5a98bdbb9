"""The default FMUs on another machine: they find a Python where one is (issue 25).

Another machine is simulated by a private mount namespace (``unshare -m``, as root, which CI is)
in which the build's interpreter, the project's venv and pyenv's versions are hidden. The C host
of tests/hosts runs each default FMU from a bare environment (``env -i HOME=$HOME
PATH=/usr/bin:/bin``, nothing set): with only Debian's ``python3`` there, and with a venv of another
minor version first on PATH (and Debian's hidden as well), each FMU finds it and matches its
cross-check reference; with no usable Python at all, fmi2Instantiate is fmi2Fatal with every
candidate tried, and the host lives.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from conftest import (BARE, FMUS, MODELS, REPOSITORY, TOLERANCE, apt_install, assert_within_peak, cross_check_plan,
                      every_python, hiding, needs_namespaces, pip_install, run_host, the_build)
from cosim import __version__
from cosim.export.cross_check import folder

DEBIAN = Path("/usr/bin/python3")
OTHER_MINOR = "3.12"  # pyenv has 3.10, 3.12 and 3.13 here; the build is 3.11
THE_BUILDS = the_build()  # the build's venv and its base interpreter (unless that is Debian's own)


@pytest.fixture(scope="session")
def debian_python() -> Path:
    """Debian's own python3 with numpy from Debian's packages (an older numpy than the build's):
    what another machine with a system Python has. Installed with apt-get when missing, because
    the test is about an interpreter of the distribution, not one made for the project."""
    needs_namespaces()
    if not DEBIAN.is_file():
        pytest.fail(f"no {DEBIAN}: the machine's distribution Python is what this test runs the FMUs with")
    if subprocess.run([str(DEBIAN), "-c", "import numpy"], capture_output=True).returncode:
        apt_install("python3-numpy", f"libpython{sys.version_info.major}.{sys.version_info.minor}")
    return DEBIAN


@pytest.fixture(scope="session")
def other_minor_venv(tmp_path_factory) -> Path:
    """A venv of another minor version than the build's, with numpy (from PyPI), made once."""
    needs_namespaces()
    base = next((str(p) for p in sorted((Path.home() / ".pyenv" / "versions").glob(f"{OTHER_MINOR}.*/bin/python3"))),
                None)
    if base is None:
        pytest.fail(f"no Python {OTHER_MINOR} (pyenv's) on this machine")
    root = tmp_path_factory.mktemp("other-minor") / "venv"
    subprocess.run([base, "-m", "venv", str(root)], check=True, capture_output=True, timeout=300)
    pip_install(root / "bin" / "pip", "numpy")
    return root


def _only(wanted: Path | None):
    """The namespace prefix hiding the builds' interpreters and pyenv's versions, and Debian's Python
    unless it is ``wanted``; a venv named ``wanted`` stays, with its base interpreter."""
    folders, files = every_python()
    keep = set()
    if wanted is not None and wanted != DEBIAN:
        keep = {wanted, Path((wanted / "pyvenv.cfg").read_text().split("home = ")[1].split()[0]).parent}
    versions = sorted((Path.home() / ".pyenv" / "versions").iterdir())
    hidden = [*THE_BUILDS, *(v for v in versions if v not in keep)]
    if wanted == DEBIAN:
        return hiding(hidden)
    return hiding([*hidden, *(f for f in folders if f.is_relative_to("/usr"))], files)


@pytest.mark.parametrize("model", MODELS)
def test_with_only_debians_python_each_default_fmu_finds_it(c_host, debian_python, tmp_path, model):
    plan, expected, columns = cross_check_plan(model, folder(FMUS / "cross-check", model, __version__) / f"{model}.fmu")
    done, result = run_host(c_host, plan, tmp_path, BARE, _only(debian_python))
    assert done.returncode == 0, done.stderr
    assert_within_peak(result, expected, TOLERANCE, model, columns)


@pytest.mark.parametrize("model", ["QuarterCar", "RoadProfile", "HydraulicActuator", "StateFeedbackController"])
def test_a_venv_of_another_minor_version_first_on_path_runs_each_default_fmu(c_host, other_minor_venv, tmp_path,
                                                                           model):
    """Debian's Python hidden too: the FMU can only have run under the venv's Python 3.12."""
    plan, expected, columns = cross_check_plan(model, folder(FMUS / "cross-check", model, __version__) / f"{model}.fmu")
    environment = {**BARE, "PATH": f"{other_minor_venv / 'bin'}:/usr/bin:/bin"}
    done, result = run_host(c_host, plan, tmp_path, environment, _only(other_minor_venv))
    assert done.returncode == 0, done.stderr
    assert_within_peak(result, expected, TOLERANCE, f"{model} under {OTHER_MINOR}", columns)


def test_with_no_usable_python_anywhere_fmi2fatal_lists_each_candidate_and_the_host_lives(c_host, tmp_path):
    needs_namespaces()
    folders, files = every_python()
    plan = [f"fmu plant {FMUS / 'QuarterCar.fmu'}", "step 0.001", "stop 0.01"]
    done, _ = run_host(c_host, plan, tmp_path, BARE, hiding(folders, files))
    assert done.returncode == 1, done.stderr  # the failed call reported, the host's own exit
    message = done.stderr
    assert "(status 4)" in message and "no usable Python found; tried:" in message, message
    for candidate in ("SUSPENSION_FMU_PYTHON (not set)", f"recorded at build time ({REPOSITORY / '.venv'}",
                      "/usr/bin/python3 (/usr/bin/python3): not there", "Ways out", "fmus/standalone"):
        assert candidate in message, (candidate, message)
