"""Run the exchanged FMUs as a user's own fmpy script would, in a Python that has never seen
this project (the tests run it in a clean environment). Standard library, NumPy and fmpy only.

    python fmpy_script.py PLAN.json RESULT.npz

PLAN has ``"simulate"``: a list of [name, fmu, input CSV or null, stop, step, and optionally
start values {name: value}] run one after the other with ``fmpy.simulate_fmu`` (recording
``"outputs"``, a list of names, if the plan gives it); optionally ``"together"``: {name: fmu} of FMUs
without inputs instantiated side by side with ``FMU2Slave`` and stepped in lockstep
(``"stop"``, ``"step"``), each result named after it; and optionally ``"system"``: FMUs,
parameters, connections and outputs of one configuration, co-simulated with ``FMU2Slave``
(all four alive together) by plain fixed-step Jacobi. RESULT holds each run's outputs and
``modules``, the top-level modules imported, and ``libpythons``, the Python runtime libraries
mapped into the process.
"""

import json
import os
import sys
import tempfile

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.util import read_csv


def simulate_each(runs, outputs=None):
    results = {}
    for name, fmu, inputs, stop, step, *start in runs:
        result = simulate_fmu(fmu, stop_time=stop, step_size=step, output_interval=step,
                              input=read_csv(inputs) if inputs else None, start_values=start[0] if start else {},
                              output=outputs)
        names = ["time", *outputs] if outputs else result.dtype.names  # in the order asked for
        results[name] = np.column_stack([result[n] for n in names])
    return results


def instantiate(instance, path):
    description = read_model_description(path)
    folder = tempfile.mkdtemp(prefix=f"{instance}_", dir=os.getcwd())  # in the caller's folder, removed with it
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(path, folder),
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName=instance)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    outputs = [v.valueReference for v in description.modelVariables if v.causality == "output"]
    return fmu, outputs


def lockstep(fmus, stop, step):
    """FMUs without inputs, alive together, stepped one after the other at each point."""
    alive = {}
    try:
        for name, path in fmus.items():
            alive[name] = instantiate(name, path)
            alive[name][0].exitInitializationMode()
        rows = {name: [[0.0, *fmu.getReal(outputs)]] for name, (fmu, outputs) in alive.items()}
        for k in range(round(stop / step)):
            for name, (fmu, outputs) in alive.items():
                fmu.doStep(k * step, step)
                rows[name].append([(k + 1) * step, *fmu.getReal(outputs)])
        return {name: np.array(table) for name, table in rows.items()}
    finally:
        for fmu, _ in alive.values():
            fmu.terminate()
            fmu.freeInstance()


def jacobi(system):
    """The master's plain Jacobi: initialization iterates "set every input from the last
    outputs, get every output" once per FMU; each step sets, steps and gets. With
    ``"read_after_exchange"`` in ``system``, ecos's order instead: the outputs recorded at each
    point are read once the point's new inputs are set (an output with direct feed-through sees
    them; the others are the same)."""
    after = system.get("read_after_exchange", False)
    fmus, setters = {}, {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean",
                                 "String": "setString"}
    try:
        for instance, path in system["fmus"].items():
            fmu, _ = instantiate(instance, path)
            for kind, reference, value in system["parameters"][instance]:
                getattr(fmu, setters[kind])([reference], [value])
            fmus[instance] = fmu
        connections = system["connections"]  # [source, vr, target, vr]
        outputs = system["outputs"]  # [instance, vr]
        values = np.zeros(len(connections))

        def exchange(source_values):
            for instance, fmu in fmus.items():
                pairs = [(c[3], source_values[i]) for i, c in enumerate(connections) if c[2] == instance]
                if pairs:
                    fmu.setReal([p[0] for p in pairs], [p[1] for p in pairs])

        def read():
            return (np.array([fmus[c[0]].getReal([c[1]])[0] for c in connections]),
                    [fmus[i].getReal([r])[0] for i, r in outputs])

        for _ in fmus:
            exchange(values.copy())
            values, _ = read()
        for fmu in fmus.values():
            fmu.exitInitializationMode()

        def point():
            values, row = read()
            if after:
                exchange(values)
                row = read()[1]
            return values, row
        values, row = point()
        step, steps = system["step"], round(system["stop"] / system["step"])
        rows = [[0.0, *row]]
        for k in range(steps):
            exchange(values)
            for fmu in fmus.values():
                fmu.doStep(k * step, step)
            values, row = point()
            rows.append([(k + 1) * step, *row])
        return np.array(rows)
    finally:
        for fmu in fmus.values():
            fmu.terminate()
            fmu.freeInstance()


def main():
    plan = json.load(open(sys.argv[1]))
    results = simulate_each(plan.get("simulate", []), plan.get("outputs"))
    if "together" in plan:
        results.update(lockstep(plan["together"], plan["stop"], plan["step"]))
    if "system" in plan:
        results["system"] = jacobi(plan["system"])
    results["modules"] = np.array(sorted({m.split(".")[0] for m in sys.modules}))
    with open("/proc/self/maps") as maps:  # every Python runtime library mapped into this process
        results["libpythons"] = np.array(sorted({line.split()[-1] for line in maps if "libpython" in line}))
    np.savez(sys.argv[2], **results)


if __name__ == "__main__":
    main()
