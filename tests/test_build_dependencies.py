"""The build says what it depends on, and make uses it: editing any file an FMU carries or the
build reads makes the next ``make`` rebuild (a list written by hand in the Makefile missed
cosim/runtime/configurations.py and left fmus/ stale)."""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

from conftest import FMUS, REPOSITORY
from cosim.export.components import COMPONENTS
from cosim.export.dependencies import ssp_inputs
from cosim.export.fmus import FIXED_INPUTS, bundled_sources

STAMP = FMUS / ".built"
RULE = FMUS / ".built.d"


@pytest.fixture(scope="module")
def listed(built) -> set:
    """The files the build's rule names, resolved."""
    if not RULE.is_file():
        pytest.fail(f"no {RULE}: 'make' writes it with 'suspension build --dependencies fmus/.built'")
    target, _, rest = RULE.read_text().partition(":")
    assert target == "fmus/.built"
    first = rest.split("\n\n")[0].replace("\\\n", " ")
    return {(REPOSITORY / name).resolve() for name in first.split()}


def _up_to_date() -> bool:
    """``make -q fmus/.built``: 0 when nothing needs rebuilding, 1 when something does."""
    completed = subprocess.run([shutil.which("make") or "make", "-q", "fmus/.built"], cwd=REPOSITORY,
                               capture_output=True, text=True)
    assert completed.returncode in (0, 1), completed.stderr
    return completed.returncode == 0


def test_the_rule_lists_everything_the_fmus_carry_and_the_build_reads(listed):
    expected = {path.resolve() for component in COMPONENTS for path, _ in bundled_sources(component)}
    expected |= {path.resolve() for component in COMPONENTS for path, _ in component.data_files()}
    expected |= {path.resolve() for path in (*FIXED_INPUTS, *ssp_inputs(REPOSITORY / "ssp"))}
    expected.add((REPOSITORY / "cosim" / "runtime" / "configurations.py").resolve())  # imported by the build
    assert expected <= listed, sorted(str(p) for p in expected - listed)
    assert not any("cosim/cli/" in str(p) or "cosim/report/" in str(p) for p in listed), "only what the build runs"


def test_touching_any_bundled_or_read_source_makes_make_rebuild(listed):
    if not STAMP.is_file() or not _up_to_date():
        pytest.fail("fmus/ is older than its sources: run 'make test', which builds first")
    project = [path for path in sorted(listed) if REPOSITORY in path.parents and ".venv" not in path.parts]
    assert len(project) > 50, project
    stamp = STAMP.stat().st_mtime_ns
    for path in project:
        before = path.stat()
        try:  # newer than the stamp, as an edit makes it; put back at once
            os.utime(path, ns=(before.st_atime_ns, stamp + 10 ** 9))
            assert not _up_to_date(), f"{path.relative_to(REPOSITORY)} changed, yet make would not rebuild"
        finally:
            os.utime(path, ns=(before.st_atime_ns, before.st_mtime_ns))
    assert _up_to_date()
