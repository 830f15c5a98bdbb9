"""Run by tests/test_process_exit.py under valgrind: co-simulate briefly, then exit.

``python exit_probe.py SSP [unpatched]``: with ``unpatched`` the master's own workaround of
the pythonfmu exit bug is switched off, so that only the FMUs' front library stands between
the process and the bug.
"""

import sys

import cosim.runtime.instance
from cosim import load_system, simulate

if sys.argv[2:] == ["unpatched"]:
    cosim.runtime.instance.release_library_state = lambda fmu: None

with load_system(sys.argv[1]) as system:
    simulate(system, "thesis-ch4-initial", stop_time=0.01, coupling="gauss-seidel")
