"""Memory in a C host: valgrind (Debian's package) over one instantiate / run / free cycle (issue 40).

One cycle of a component FMU (QuarterCar over the start of its cross-check inputs) and one of the
system FMU (its four inner FMUs loaded, run and unloaded) in the C host of tests/hosts, run by
valgrind's memcheck from a bare environment: no block that valgrind reports "definitely lost" was
allocated through the project's binaries (the front library, the system FMU) or libpython (the
models' Python), and no invalid read or write happens in them. The dynamic loader's own reports
(strncmp of ld.so, which valgrind flags on every dlopen) name none of them. The growth over 200
cycles in one process is benchmarks/system_fmu_memory.py's.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest
from fmpy import read_model_description

from conftest import BARE, FMUS, REPOSITORY, apt_install, compile_c, cross_check_plan

OUR_BINARIES = re.compile(r"/binaries/linux64/(?!pythonfmu-export)[^/]*\.so$")  # the front library, the system FMU
LIBPYTHON = re.compile(r"/libpython3[^/]*\.so")  # where the models' Python allocates
ERRORS = ("InvalidRead", "InvalidWrite", "InvalidFree", "MismatchedFree", "UninitCondition", "UninitValue")


@pytest.fixture(scope="module")
def valgrind() -> str:
    """valgrind, installed from Debian's packages where it is missing (the test's tool)."""
    if shutil.which("valgrind") is None:
        apt_install("valgrind")  # skips the test, with the reason, where it cannot be had
    return shutil.which("valgrind")


@pytest.fixture(scope="module")
def debug_host(tmp_path_factory):
    """The C host with debugging information, for valgrind's stacks."""
    return compile_c(REPOSITORY / "tests" / "hosts" / "fmi_host.c", tmp_path_factory.mktemp("host") / "fmi_host",
                     "-g", "-ldl", "-lz", "-lm")


def memcheck(valgrind: str, host, plan: list[str], folder) -> dict:
    """valgrind's records (its XML: each frame names its object file) of one run of the C host on
    ``plan``: the stacks of the definitely lost blocks and of the memory errors, as lists of
    (object file, function), and the bytes definitely lost."""
    from xml.etree import ElementTree

    (folder / "plan.txt").write_text("\n".join(plan) + "\n")
    report = folder / "memcheck.xml"
    done = subprocess.run([valgrind, "--leak-check=full", "--show-leak-kinds=definite", "--num-callers=60",
                           "--xml=yes", f"--xml-file={report}", str(host), str(folder / "plan.txt"),
                           str(folder / "result.csv")], capture_output=True, text=True, env=BARE, timeout=900,
                          cwd=folder)
    assert done.returncode == 0, done.stderr[-3000:]
    records = {"lost": [], "errors": [], "lost bytes": 0}
    for error in ElementTree.parse(report).getroot().iter("error"):
        kind = error.findtext("kind")
        stack = [(frame.findtext("obj") or "", frame.findtext("fn") or "?") for frame in error.find("stack")]
        if kind == "Leak_DefinitelyLost":
            records["lost"].append(stack)
            records["lost bytes"] += int(error.findtext("xwhat/leakedbytes") or 0)
        elif kind in ERRORS:
            records["errors"].append(stack)
    return records


def assert_none_of_ours(report: dict, label: str) -> None:
    """No lost block allocated through our binaries or libpython; no memory error in our binaries
    (the dynamic loader's strncmp, which valgrind flags on every dlopen, and CPython's own
    allocator, which reads what valgrind takes for uninitialised, are not ours)."""
    ours = [stack for stack in report["lost"] if any(OUR_BINARIES.search(o) or LIBPYTHON.search(o) for o, _ in stack)]
    assert not ours, f"{label}: definitely lost through our code: {ours[:3]}"
    bad = [stack for stack in report["errors"] if stack and OUR_BINARIES.search(stack[0][0])]
    assert not bad, f"{label}: memory errors in our code: {bad[:3]}"


def test_one_cycle_of_a_component_fmu_loses_nothing_through_our_code(valgrind, debug_host, tmp_path):
    plan, _, _ = cross_check_plan("QuarterCar", FMUS / "QuarterCar.fmu")
    plan = [line if not line.startswith("stop ") else "stop 0.05" for line in plan]
    report = memcheck(valgrind, debug_host, plan, tmp_path)
    print(f"QuarterCar: {report['lost bytes']} bytes definitely lost in {len(report['lost'])} records")
    assert_none_of_ours(report, "QuarterCar")


def test_one_cycle_of_the_system_fmu_loses_nothing_through_our_code(valgrind, debug_host, tmp_path):
    fmu = FMUS / "ActiveSuspensionSystem.fmu"
    vr = {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}
    plan = [f"fmu sys {fmu}", "step 0.001", "stop 0.05", f"output sys {vr['plant.body.a']}",
            f"output sys {vr['controller.current']}"]
    report = memcheck(valgrind, debug_host, plan, tmp_path)
    print(f"system FMU: {report['lost bytes']} bytes definitely lost in {len(report['lost'])} records")
    assert_none_of_ours(report, "system FMU")
