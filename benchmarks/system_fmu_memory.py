"""The system FMU's memory over many instantiate / run / free cycles in one process, and the fuzzer.

Each cycle: the FMU's library loaded, fmi2Instantiate, initialisation, 100 communication steps of
1 ms, fmi2Terminate, fmi2FreeInstance (and the library unloaded, as fmpy's FMU2Slave does) of
fmus/ActiveSuspensionSystem.fmu, alternating the configuration. Prints the resident memory after
cycles 1, 10, 50, 100, 150 and 200 and the growth per cycle over the last 150 (target: flat), then
the growth of one component FMU's cycle through its front library and through pythonfmu's export
library alone (what is pythonfmu's own).
``--fuzz N`` then runs N call sequences of the state-machine fuzzer (tests/hosts/fmi_fuzz.c) on
every shipped FMU and the system FMU under the sanitizers, and prints each call's count of each
status. Linux (reads /proc/self/statm). Run:

    .venv/bin/python benchmarks/system_fmu_memory.py [--cycles 200] [--fuzz 1000]
"""

from __future__ import annotations

import argparse
import gc
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

REPOSITORY = Path(__file__).resolve().parent.parent
FMU = REPOSITORY / "fmus" / "ActiveSuspensionSystem.fmu"
sys.path.insert(0, str(REPOSITORY / "tests"))


def resident_mb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def cycles(count: int) -> None:
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    description = read_model_description(str(FMU))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    with tempfile.TemporaryDirectory() as folder:
        unpacked = extract(str(FMU), folder)
        marks = {1, 10, 50, 100, 150, count}
        memory = {}
        for cycle in range(1, count + 1):  # fmpy's freeInstance unloads the library too: loaded anew each cycle
            fmu = FMU2Slave(guid=description.guid, unzipDirectory=unpacked,
                            modelIdentifier=description.coSimulation.modelIdentifier, instanceName="system")
            fmu.instantiate()
            fmu.setString([vr["configuration"]], ["thesis-ch4-initial" if cycle % 2 else "thesis-ch4-optimised"])
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            for k in range(100):
                fmu.doStep(k * 1e-3, 1e-3)
            fmu.getReal([vr["plant.body.a"]])
            fmu.terminate()
            fmu.freeInstance()
            gc.collect()
            if cycle in marks:
                memory[cycle] = resident_mb()
                print(f"after cycle {cycle:4d}: {memory[cycle]:7.1f} MB resident", flush=True)
        first = min(c for c in memory if c >= min(50, count))
        growth = (memory[count] - memory[first]) / max(count - first, 1) * 1e3
        print(f"growth from cycle {first} to {count}: {growth:.1f} kB a cycle")


def component_growth(binary: str, count: int = 400) -> float:
    """kB a cycle of QuarterCar's instantiate / run / free, its library kept loaded, through
    ``binary``: its front library, or pythonfmu's export library alone (which the front wraps)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    path = REPOSITORY / "fmus" / "QuarterCar.fmu"
    description = read_model_description(str(path))
    with tempfile.TemporaryDirectory() as folder:
        fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(path), folder), modelIdentifier=binary,
                        instanceName="car")
        memory = []
        for cycle in range(count):
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            for k in range(100):
                fmu.doStep(k * 1e-3, 1e-3)
            fmu.terminate()
            fmu.fmi2FreeInstance(fmu.component)
            gc.collect()
            if cycle in (count // 4, count - 1):
                memory.append(resident_mb())
    return (memory[1] - memory[0]) / (count - 1 - count // 4) * 1e3


def fuzz(count: int) -> None:
    from test_state_machine import SANITIZERS, fuzz_plan, run_fuzzer, statuses, unpacked
    from conftest import FMUS, MODELS, REPOSITORY as ROOT, compile_c
    from cosim.export.front import compile_front
    from cosim.export.system_fmu import compile_system

    totals: dict[str, list[int]] = {}
    sequences = 0
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        fuzzer = compile_c(ROOT / "tests" / "hosts" / "fmi_fuzz.c", scratch / "fmi_fuzz", *SANITIZERS, "-ldl")
        binaries = {"front": compile_front(scratch, SANITIZERS), "system": compile_system(scratch, SANITIZERS)}
        for model in [*MODELS, "ActiveSuspensionSystem"]:
            folder = scratch / model
            folder.mkdir()
            fmu = FMUS / f"{model}.fmu"
            done = run_fuzzer(fuzzer, fuzz_plan(fmu, unpacked(fmu, folder / "fmu", binaries)), folder,
                              seed=sum(map(ord, model)) + 7, count=count)
            clean = done.returncode == 0 and "Sanitizer" not in done.stderr and "runtime error" not in done.stderr
            ran = int(re.search(r"sequences (\d+)", done.stdout)[1]) if "sequences" in done.stdout else 0
            sequences += ran
            print(f"{model}: {ran} sequences, {'clean' if clean else 'BROKEN: ' + done.stdout[-2000:]}", flush=True)
            for call, numbers in statuses(done.stdout).items():
                totals[call] = [a + b for a, b in zip(totals.get(call, [0] * 5), numbers)]
    print(f"{sequences} sequences; calls by status (fmi2OK fmi2Warning fmi2Discard fmi2Error fmi2Fatal):")
    for call, numbers in totals.items():
        print(f"  {call:15s} {' '.join(f'{n:7d}' for n in numbers)}")
    print("  all            ", " ".join(f"{sum(c[i] for c in totals.values()):7d}" for i in range(5)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=200)
    parser.add_argument("--fuzz", type=int, default=0, help="call sequences per FMU for the fuzzer (0: none)")
    parser.add_argument("--component", help=argparse.SUPPRESS)  # one measurement of component_growth
    arguments = parser.parse_args()
    if arguments.component:
        print(f"{component_growth(arguments.component):.2f}")
        return
    cycles(arguments.cycles)
    # where a cycle's growth comes from: the same cycle of one component FMU through its front
    # library and through pythonfmu's export library alone, each in a process of its own
    for binary in ("QuarterCar", "pythonfmu-export"):
        growth = subprocess.run([sys.executable, __file__, "--component", binary], capture_output=True, text=True)
        print(f"QuarterCar through {binary + '.so':22s}: {growth.stdout.strip()} kB a cycle")
    if arguments.fuzz:
        fuzz(arguments.fuzz)


if __name__ == "__main__":
    main()
