"""The build says what it depends on, and make uses it: editing any file an FMU carries or the
build reads makes the next ``make`` rebuild (a list written by hand in the Makefile missed
cosim/runtime/configurations.py and left fmus/ stale)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import FMUS, REPOSITORY

STAMP = FMUS / ".built"
SYSTEM_MODELS = {"ActiveSuspensionSystem", "ActiveSuspensionFullCar"}  # their binary: the system FMUs' sources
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


def _sources_of_what_was_built() -> set:
    """The source files behind the built FMUs and SSP, read off their contents (not from the
    functions that write the rule): each file an FMU carries under its private package, its road
    files, its interpreter query, the C sources of its binary and of the system FMU's, pythonfmu's
    export library, and the SSP's own files that the project's ssp/ folder holds."""
    import zipfile

    import pythonfmu

    carried_packages = {"plant", "actuator", "controller", "fmu_runtime"}
    pythonfmu_folder = Path(pythonfmu.__file__).parent
    front = [*REPOSITORY.glob("fmu_runtime/front/*.c"), *REPOSITORY.glob("fmu_runtime/front/*.h")]
    found = set()
    for fmu in FMUS.glob("*.fmu"):
        with zipfile.ZipFile(fmu) as archive:
            names = archive.namelist()
        for name in names:
            parts = Path(name).parts
            if parts[0] == "resources" and len(parts) > 3 and parts[1].startswith("_") and parts[2] in carried_packages:
                found.add(REPOSITORY.joinpath(*parts[2:]))
            elif parts[0] == "resources" and len(parts) > 3 and parts[1].startswith("_") and parts[2] == "pythonfmu" \
                    and parts[3] != "__init__.py":  # the build writes the package's __init__ of its own
                found.add(pythonfmu_folder.joinpath(*parts[3:]))
            elif parts[:2] == ("resources", "roads"):
                found.add(REPOSITORY / "plant" / "roads" / parts[2])
            elif name == "resources/interpreter_query.py":
                found.add(REPOSITORY / "fmu_runtime" / "front" / "interpreter_query.py")
            elif name == "binaries/linux64/pythonfmu-export.so":
                found.add(pythonfmu_folder / "resources" / "binaries" / "linux64" / "libpythonfmu-export.so")
            elif name == f"binaries/linux64/{fmu.stem}.so":
                found.update(front if fmu.stem not in SYSTEM_MODELS else
                             [*REPOSITORY.glob("cosim/export/system_*.[ch]"), REPOSITORY / "cosim/runtime/engine.c",
                              REPOSITORY / "cosim/runtime/engine.h",
                              *(REPOSITORY / "fmu_runtime/front" / n for n in ("fmi2_states.h", "runtime.h",
                                                                                "interpreter.c", "text.c"))])
    with zipfile.ZipFile(FMUS / "ActiveSuspension.ssp") as ssp:
        for name in ssp.namelist():
            source = REPOSITORY / "ssp" / Path(name).relative_to("resources") if name.startswith("resources/") \
                else REPOSITORY / "ssp" / name
            if source.suffix in (".ssd", ".ssv") and source.is_file():
                found.add(source)
    return {path.resolve() for path in found if path.is_file()}


def test_the_rule_lists_everything_the_fmus_carry_and_the_build_reads(listed):
    expected = _sources_of_what_was_built()
    assert len(expected) > 60 and (REPOSITORY / "ssp" / "SystemStructure.ssd").resolve() in expected, len(expected)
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
