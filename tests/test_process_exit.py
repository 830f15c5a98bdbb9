"""A process that ran the master exits without touching freed memory.

pythonfmu 0.7 releases its library state twice when a process exits with an FMU library
still loaded; glibc then aborts now and then ("corrupted double-linked list"). valgrind sees
the invalid access every time, so the check is deterministic: with pythonfmu's export
library as the FMUs' binary and the master's workaround (cosim.runtime.instance.release_library_state)
off, the bug must show; with the FMUs' own front library, which releases that state when
the last instance is freed, it must not, even with the master's workaround off.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import SSP

PROBE = Path(__file__).with_name("exit_probe.py")


def _invalid_accesses_in_pythonfmu_finalizer(ssp: Path, *arguments) -> int:
    completed = subprocess.run(
        ["valgrind", "--tool=memcheck", "--num-callers=4", sys.executable, str(PROBE), str(ssp), *arguments],
        capture_output=True, text=True, timeout=600, env={**os.environ, "PYTHONMALLOC": "malloc"})
    assert "ERROR SUMMARY" in completed.stderr, completed.stderr[-2000:]
    return completed.stderr.count("finalizePythonInterpreter")


def _with_pythonfmu_binaries(target: Path) -> Path:
    """The SSP with each FMU's binary replaced by pythonfmu's export library itself."""
    with zipfile.ZipFile(SSP) as original, zipfile.ZipFile(target, "w") as copy:
        for entry in original.infolist():
            data = original.read(entry)
            if entry.filename.endswith(".fmu"):
                model = Path(entry.filename).stem
                with zipfile.ZipFile(original.open(entry)) as fmu:
                    rebuilt = target.with_name(f"{model}.fmu")
                    with zipfile.ZipFile(rebuilt, "w") as raw:
                        for item in fmu.infolist():
                            name = item.filename
                            content = fmu.read("binaries/linux64/pythonfmu-export.so") \
                                if name == f"binaries/linux64/{model}.so" else fmu.read(item)
                            raw.writestr(name, content)
                data = rebuilt.read_bytes()
            copy.writestr(entry, data)
    return target


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="needs valgrind (apt-get install valgrind)")
def test_no_use_after_free_in_pythonfmu_at_exit(built, tmp_path):
    raw = _with_pythonfmu_binaries(tmp_path / "raw.ssp")
    assert _invalid_accesses_in_pythonfmu_finalizer(raw, "unpatched") >= 1  # the bug exists without the front
    assert _invalid_accesses_in_pythonfmu_finalizer(SSP, "unpatched") == 0
