"""Run by tests/test_process_exit.py under valgrind: co-simulate briefly, then exit.

With the argument ``unpatched`` the pythonfmu exit workaround is switched off, to show
that the check sees the bug it guards against.
"""

import sys

import cosim.instance
from cosim import load_system, simulate

if sys.argv[2:] == ["unpatched"]:
    cosim.instance.release_library_state = lambda fmu: None

with load_system(sys.argv[1]) as system:
    simulate(system, "thesis-ch4-initial", stop_time=0.01)
