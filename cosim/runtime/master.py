"""The co-simulation master: fixed communication step over fmpy's ``FMU2Slave``.

Coupling schemes (``coupling``):

* ``taylor2`` (the default), ``taylor1``: every FMU steps from the same communication
  point; at each point values are propagated in the order the declared ModelStructure
  dependencies require, and with them, through FMI 2.0's standard derivative interface,
  the first two (one) time derivatives of every exchanged output
  (``fmi2GetRealOutputDerivatives``) to the inputs they feed
  (``fmi2SetRealInputDerivatives``): each FMU that declares ``canInterpolateInputs``
  takes its inputs over the step as their Taylor polynomial of order 2 (1). The
  derivatives are exact (the plant reports its jerk from the actuator's force rate, and
  so on), so the exchange error per step is third (second) order in the step, and a jump
  at a communication point (the road step) stays a jump: every value and derivative is the
  one just after it. An FMU that cannot interpolate its inputs, or whose source declares
  no ``maxOutputDerivativeOrder``, has those inputs held; the master says so once.
* ``gauss-seidel``: the same propagation of values only: inputs held over each step
  (first order).
* ``jacobi``: plain fixed-step Jacobi over every connection, as libcosim runs it.

A derivative of order n of an output depends, as far as a master can know from the
model description, on every input's derivatives below order n and on the order-n
derivatives of the inputs the output depends on directly.

In every scheme an output with direct feed-through is read only after its inputs have
been set (``jacobi`` excepted), so the plant's accelerations see the actuator force of
the same instant. The steps run on the compiled engine (cosim.runtime.engine), which makes the
prepared calls in the same order on the same rows: results equal to the Python loop's bit
for bit (tests/test_engine.py). An algebraic loop is reported, not run. Time is ``t0 + k h`` from an
integer counter. Result columns are the outputs, then the exchanged derivatives
``instance.der(output)``, ``instance.der(der(output))`` of the scheme.

Typical use::

    from cosim import load_system, simulate
    with load_system("fmus/ActiveSuspension.ssp") as system:
        result = simulate(system, "thesis-ch4-initial", {"road.height": 0.05}, stop_time=3.0)
    result["plant.body.a"]
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from cosim.errors import ConfigurationError, ParameterError, SimulationError
from cosim.runtime.engine import CHUNK, NOT_FINITE, Prepared, library, run_steps
from cosim.runtime.instance import FmuFailure, FmuInstance
from cosim.runtime.parameters import qualified, resolve_parameters
from cosim.runtime.pool import pool_of
from cosim.runtime.results import Result
from cosim.runtime.schedule import (COUPLINGS, DEFAULT_COUPLING, EXCHANGED_ORDER, GET, GET_DERIVATIVES, SET,
                                    Operation, base_name, derivative_order, exchanged_links, per_instance,
                                    propagation_schedule)
from cosim.runtime.system import System

_TIME_RESOLUTION = 1e-9  # relative: how exactly stop - start must be a multiple of the step


def communication_steps(start_time: float, stop_time: float, step_size: float) -> int:
    """The number of steps of ``step_size`` from start to stop.

    Raises:
        ConfigurationError: for a non-finite or non-positive step, a stop time not after
            the start, or an interval that is not a whole number of steps.
    """
    for name, value in (("start time", start_time), ("stop time", stop_time), ("step size", step_size)):
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigurationError(f"{name} = {value!r}: expected a finite number of seconds")
    if step_size <= 0:
        raise ConfigurationError(f"step size = {step_size!r} s: expected a positive number of seconds")
    if stop_time <= start_time:
        raise ConfigurationError(f"stop time = {stop_time!r} s: expected a time after the start time {start_time!r} s")
    if step_size > stop_time - start_time:
        raise ConfigurationError(f"step size = {step_size!r} s: expected at most the simulated interval "
                                 f"{stop_time - start_time!r} s")
    ratio = (stop_time - start_time) / step_size
    steps = round(ratio)
    if steps < 1 or abs(ratio - steps) > _TIME_RESOLUTION * max(1.0, ratio):
        raise ConfigurationError(f"step size = {step_size!r} s: expected a whole fraction of the simulated "
                                 f"interval {stop_time - start_time!r} s (here {ratio:.6g} steps)")
    return steps


def _output_stride(output_interval: float, step_size: float, steps: int) -> int:
    """Communication steps per recorded row.

    Raises:
        ConfigurationError: unless the interval is a positive whole number of steps that
            divides the simulated interval.
    """
    ratio = output_interval / step_size if isinstance(output_interval, (int, float)) else math.nan
    stride = round(ratio) if math.isfinite(ratio) else 0
    if not output_interval > 0 or stride < 1 or abs(ratio - stride) > _TIME_RESOLUTION * ratio:
        raise ConfigurationError(f"output interval = {output_interval!r} s: expected a positive whole number of "
                                 f"steps of {step_size!r} s")
    if steps % stride:
        raise ConfigurationError(f"output interval = {output_interval!r} s: expected a whole fraction of the "
                                 f"simulated interval ({steps} steps of {step_size!r} s)")
    return stride


def simulate(system: System, configuration: str | None = None, overrides: Mapping[str, Any] | None = None,
             stop_time: float = 3.0, step_size: float = 1e-3, start_time: float = 0.0,
             progress: Callable[[int, int], None] | None = None, coupling: str = DEFAULT_COUPLING,
             output_interval: float | None = None) -> Result:
    """Co-simulate ``system`` and return every output at every communication point (or at
    every ``output_interval``, a whole number of steps, so that long runs keep little).

    ``coupling`` is one of :data:`COUPLINGS` (see the module's description): ``taylor2``
    (the default), ``taylor1``, ``gauss-seidel`` (held inputs) or ``jacobi`` (plain
    fixed-step Jacobi, as libcosim runs it).

    Raises:
        ConfigurationError: bad names, options or system structure (before anything runs).
        ParameterError: a component rejected its parameters, naming ``instance.variable``.
        SimulationError: a component failed during the run, naming it and the time; its
            ``partial`` holds the results up to the last complete communication point, and
            every FMU of the run is freed. After a whole run the system keeps the FMUs for
            its next one (see cosim.runtime.pool).
    """
    if coupling not in COUPLINGS:
        raise ConfigurationError(f"coupling = {coupling!r}: expected one of {', '.join(COUPLINGS)}")
    system = system.for_configuration(configuration)
    parameters = resolve_parameters(system, configuration, overrides)
    steps = communication_steps(start_time, stop_time, step_size)
    stride = 1 if output_interval is None else _output_stride(output_interval, step_size, steps)
    order = EXCHANGED_ORDER[coupling]
    columns, operations = system.remembered(("schedule", order), lambda: propagation_schedule(system, order))
    columns, operations = list(columns), list(operations)
    _say_what_is_held(system, order)
    data = np.zeros((steps // stride + 1, len(columns) + 1))
    data[:, 0] = start_time + np.arange(steps // stride + 1) * stride * step_size
    run = Run(data, steps, stride, start_time, step_size, progress)
    pool = pool_of(system)
    instances: dict[str, FmuInstance] = {}
    whole_run = False  # only the instances of a whole run go back to the pool
    try:
        for name, component in system.components.items():
            instances[name] = pool.acquire(component)
        _check_parameters(instances, parameters, start_time)
        if coupling == "jacobi":
            _run_jacobi(instances, operations, run)
        else:
            _run_propagated(instances, operations, run)
        whole_run = True
    except NonFiniteOutput as failure:
        row = failure.row
        bad = [columns[i - 1] for o in operations if o.reads for i in o.slots if not math.isfinite(row[i])]
        later = f"; {len(bad) - 1} more outputs follow from it" if len(bad) > 1 else ""
        raise SimulationError(f"output {bad[0]} = {float(row[columns.index(bad[0]) + 1])!r} at t = {row[0]:.6g} s: "
                              f"expected a finite number (the first non-finite value in the order of propagation"
                              f"{later}); the run stops, and the results up to t = {run.time(failure.completed):.6g} s "
                              "are complete", run.partial(columns, failure.completed, configuration)) from None
    except FmuFailure as failure:
        last_whole = getattr(failure, "completed", None)  # the last whole communication point, if any
        if last_whole is None:
            raise SimulationError(str(failure)) from None
        raise SimulationError(f"{failure}; the results up to t = {run.time(last_whole):.6g} s are complete",
                              run.partial(columns, last_whole, configuration)) from None
    finally:  # a whole run hands its FMUs back for the next (fmi2Reset); a failed one frees them
        for instance in instances.values():
            pool.release(instance) if whole_run else instance.free()
    return Result(["time", *columns], data, configuration=configuration or "", step_size=step_size,
                  parameters=qualified(parameters))


class HeldInputsWarning(UserWarning):
    """An FMU's inputs are held over each step because it or its source lacks the derivative interface."""


def _say_what_is_held(system: System, order: int) -> None:
    """Warn, once per system and FMU, that a scheme exchanging derivatives holds some inputs."""
    if order < 1:
        return
    for reason in system.remembered(("held", order), lambda: exchanged_links(system, order)[1]):
        notices = pool_of(system).notices
        if reason not in notices:
            notices.add(reason)
            warnings.warn(f"{reason}: its inputs are held over each step (first-order coupling for it)",
                          HeldInputsWarning, stacklevel=3)


class NonFiniteOutput(Exception):
    """An output read at communication point ``completed + 1`` (``row``) is NaN or infinite."""

    def __init__(self, completed: int, row: np.ndarray):
        super().__init__(completed)
        self.completed, self.row = completed, row.copy()


@dataclass
class Run:
    """The recorded rows of a run (every ``stride``-th communication point) and its clock."""

    data: np.ndarray
    steps: int
    stride: int
    start_time: float
    step_size: float
    progress: Callable[[int, int], None] | None

    def time(self, k: int) -> float:
        """t_k = t0 + k h, from the integer counter."""
        return self.start_time + k * self.step_size

    def partial(self, columns: list[str], completed: int, configuration) -> Result:
        """The recorded results up to communication point ``completed``, the last complete one."""
        return Result(["time", *columns], self.data[:completed // self.stride + 1].copy(),
                      configuration=configuration or "", step_size=self.step_size)


def _check_parameters(instances: dict[str, FmuInstance], parameters: dict[str, dict[str, Any]],
                      start_time: float) -> None:
    """Set the parameters and enter initialization mode; every instance checks its parameters
    before any value is exchanged, so that all invalid parameters are reported together."""
    problems = []
    for name, instance in instances.items():
        try:
            instance.enter_initialization(parameters[name], start_time)
            instance.check_parameters()
        except FmuFailure as failure:
            problems.append(failure.reason)
    if problems:
        raise ParameterError(problems)


def _run_propagated(instances: dict[str, FmuInstance], operations: list[Operation], run: Run) -> None:
    """Initial values and every communication point propagated in dependency order (every
    scheme but Jacobi)."""
    data = run.data
    calls = [(operation.reads, fast_call(instances[operation.instance], operation), operation.slots)
             for operation in operations]
    values = [call for call, operation in zip(calls, operations) if operation.kind in (GET, SET)]
    try:
        # FMI 2.0 allows no output derivatives in initialization mode: the values there, then the
        # same point again with its derivatives once the FMUs have left it
        _propagate(values, data[0])
        for instance in instances.values():
            instance.exit_initialization()
        _propagate(calls, data[0])
    except FmuFailure as failure:
        raise ParameterError([failure.reason]) from None
    # the communication point being propagated; every stride-th is recorded
    step_loop(list(instances.values()), operations, run, False, data[0].copy(), None)


def _run_jacobi(instances: dict[str, FmuInstance], operations: list[Operation], run: Run) -> None:
    """Plain fixed-step Jacobi, as libcosim's fixed-step algorithm runs it.

    Initialization: as many iterations as there are FMUs of "set every input from the last
    outputs, then get every output". Each step: set every input from the outputs of the
    previous communication point, step every FMU, get every output.
    """
    data = run.data
    sets = [(fast_call(instances[o.instance], o), o.slots) for o in per_instance(operations, SET)]
    gets = [(fast_call(instances[o.instance], o), o.slots) for o in per_instance(operations, GET)]
    row = data[0]
    try:
        for _ in instances:
            outputs = row.copy()
            for call, slots in sets:
                call(row, slots)
            for call, slots in gets:
                outputs[slots] = call()
            row[:] = outputs
        for instance in instances.values():
            instance.exit_initialization()
        for call, slots in gets:
            row[slots] = call()
    except FmuFailure as failure:
        raise ParameterError([failure.reason]) from None
    # the last communication point and the one being read
    step_loop(list(instances.values()), per_instance(operations, SET) + per_instance(operations, GET), run, True,
              data[0].copy(), data[0].copy())


def step_loop(instances: list[FmuInstance], calls: list[Operation], run: Run, jacobi: bool, row: np.ndarray,
              previous: np.ndarray | None) -> None:
    """Every communication step of the run on the compiled engine (cosim.runtime.engine): the
    ``calls`` of each point in order on ``row`` (``jacobi``: its sets from ``previous``, the point
    before); in Python where there is no engine and no compiler. Raises FmuFailure (its
    ``completed`` the last whole point) or NonFiniteOutput."""
    if library() is None:
        return python_step_loop(instances, calls, run, jacobi, row, previous)
    prepared = Prepared(instances, calls, jacobi, len(row))
    outcome, k = run_steps(prepared, row, previous, run.data, run.steps, run.stride, run.start_time, run.step_size,
                           run.progress)
    if outcome == NOT_FINITE:
        raise NonFiniteOutput(k, row)


def python_step_loop(instances: list[FmuInstance], calls: list[Operation], run: Run, jacobi: bool,
                     row: np.ndarray, previous: np.ndarray | None) -> None:
    """The engine's loop in Python (the master's before the engine): the same prepared calls of the
    schedule through the FMUs' C functions, step by step; its results are the engine's bit for bit
    (tests/test_engine.py). For a machine without a compiler."""
    prepared = [(operation.reads, fast_call(next(i for i in instances if i.name == operation.instance), operation),
                 operation.slots) for operation in calls]
    steppers = [instance.stepper() for instance in instances]
    data, start_time, step_size, k = run.data, run.start_time, run.step_size, 0
    try:
        for k in range(run.steps):
            if jacobi:
                for reads, call, slots in prepared:
                    if not reads:
                        call(previous, slots)
            for do_step in steppers:
                do_step(start_time + k * step_size, step_size)
            row[0] = start_time + (k + 1) * step_size
            for reads, call, slots in prepared:
                if reads:
                    row.put(slots, call())
                elif not jacobi:
                    call(row, slots)
            if not math.isfinite(row.sum()):
                raise NonFiniteOutput(k, row)
            if (k + 1) % run.stride == 0:
                data[(k + 1) // run.stride, 1:] = row[1:]
            if jacobi:
                previous, row = row, previous
            if run.progress is not None and ((k + 1) % CHUNK == 0 or k + 1 == run.steps):
                run.progress(k + 1, run.steps)
    except FmuFailure as failure:
        failure.completed = k
        raise


def fast_call(instance: FmuInstance, operation: Operation):
    """The prepared ctypes call of ``operation``: a reader (returns the values) or a writer
    (``write(row, slots)``)."""
    if operation.kind == GET:
        return instance.real_reader(operation.names)
    if operation.kind == SET:
        return instance.real_writer(operation.names)
    variables = [(base_name(n), derivative_order(n)) for n in operation.names]
    if operation.kind == GET_DERIVATIVES:
        return instance.derivative_reader(variables)
    return instance.derivative_writer(variables)


def _propagate(calls: list, row: np.ndarray) -> None:
    """One communication point: the prepared (reads, call, slots) in dependency order; row[0] is time."""
    for reads, call, slots in calls:
        if reads:
            row[slots] = call()
        else:
            call(row, slots)
