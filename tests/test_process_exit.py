"""A process that ran the master exits without touching freed memory.

pythonfmu 0.7 releases its library state twice when a process exits with an FMU library
still loaded (see cosim.instance.release_library_state); glibc then aborts now and then
("corrupted double-linked list"). valgrind sees the invalid access every time, so the
check is deterministic: once with the workaround off (the bug must show), once with it on.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import SSP

PROBE = Path(__file__).with_name("exit_probe.py")


def _invalid_accesses_in_pythonfmu_finalizer(*arguments) -> int:
    completed = subprocess.run(
        ["valgrind", "--tool=memcheck", "--num-callers=4", sys.executable, str(PROBE), str(SSP), *arguments],
        capture_output=True, text=True, timeout=600, env={**os.environ, "PYTHONMALLOC": "malloc"})
    assert "ERROR SUMMARY" in completed.stderr, completed.stderr[-2000:]
    return completed.stderr.count("finalizePythonInterpreter")


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="needs valgrind (apt-get install valgrind)")
def test_no_use_after_free_in_pythonfmu_at_exit(built):
    assert _invalid_accesses_in_pythonfmu_finalizer("unpatched") >= 1  # the bug exists without the workaround
    assert _invalid_accesses_in_pythonfmu_finalizer() == 0
