"""The master's step loop in C (``engine.c``): compiled on first use, prepared once per run.

The master keeps everything but the loop: it loads the FMUs, sets the parameters, initialises
them, then hands the communication steps to :func:`run_steps`, which calls the compiled engine
every CHUNK steps (so that progress bars move and Ctrl-C is seen between chunks) and turns the
engine's stop into the master's errors: an FmuFailure naming the instance, the FMI function,
its status and what the FMU logged; or a non-finite value at a communication point. The
engine runs the very calls of the propagation schedule in the same order on the same rows, so
its results equal the Python loop's bit for bit (tests/test_engine.py).

The same library carries the logger the master gives the FMUs (``host_logger.c``, see
cosim.runtime.instance). The library is compiled (cosim.runtime.compiler) into the user's cache
folder (``$XDG_CACHE_HOME`` or ``~/.cache``, ``active-suspension/``), under a name of the sources'
digest, the machine and the compiler, once: ``suspension build`` (``make``) compiles it with the
FMUs, so that a run needs no compiler. An engine of this source and machine built by another compiler is
taken as it is. Where there is none and no compiler either, :func:`library` is None and the master
steps in Python (its results the same, bit for bit; slower), and says so once.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import sys
import tempfile
from ctypes import POINTER, c_double, c_int, c_long, c_size_t, c_uint, c_void_p
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from cosim.errors import SuspensionError
from cosim.runtime.compiler import FLAGS, compile_library, compiler, have_compiler, machine_tag
from cosim.runtime.schedule import GET, GET_DERIVATIVES, SET, SET_DERIVATIVES, Operation, base_name, derivative_order

SOURCE = Path(__file__).with_name("engine.c")
HEADER = SOURCE.with_suffix(".h")
LOGGER_SOURCE = SOURCE.with_name("host_logger.c")  # the FMUs' logger, in the same library (see its file)
CHUNK = 1000  # steps per call into the engine: about 0.1 s, for progress and Ctrl-C
_KINDS = {GET: 0, SET: 1, GET_DERIVATIVES: 2, SET_DERIVATIVES: 3}
_FUNCTIONS = {GET: "fmi2GetReal", SET: "fmi2SetReal", GET_DERIVATIVES: "fmi2GetRealOutputDerivatives",
              SET_DERIVATIVES: "fmi2SetRealInputDerivatives"}
RAN, FAILED, NOT_FINITE = 0, 1, 2


class _Call(ctypes.Structure):
    _fields_ = [("kind", c_int), ("fmu", c_int), ("n", c_size_t), ("vr", POINTER(c_uint)), ("order", POINTER(c_int)),
                ("slots", POINTER(c_long)), ("buffer", POINTER(c_double))]


class _Schedule(ctypes.Structure):
    _fields_ = [("fmus", c_int), ("components", POINTER(c_void_p)), ("do_step", POINTER(c_void_p)),
                ("get_real", POINTER(c_void_p)), ("set_real", POINTER(c_void_p)),
                ("get_derivatives", POINTER(c_void_p)), ("set_derivatives", POINTER(c_void_p)),
                ("error_counts", POINTER(POINTER(c_long))), ("calls", c_int), ("call", POINTER(_Call)),
                ("jacobi", c_int), ("width", c_long)]


class _Stop(ctypes.Structure):
    _fields_ = [("step", c_long), ("fmu", c_int), ("call", c_int), ("status", c_int)]


def _cache_folder() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "active-suspension"


EXPORT = '-DENGINE_API=__attribute__((visibility("default")))'


def compiled(build: bool = True) -> Path | None:
    """The engine's library of this source and machine in the cache: the one this compiler built,
    else one another compiler built, else (``build``, with a compiler here) compiled now; None
    without one.

    Raises:
        ConfigurationError: if the source does not compile.
    """
    digest = hashlib.sha256(SOURCE.read_bytes() + HEADER.read_bytes() + LOGGER_SOURCE.read_bytes()
                            + " ".join(FLAGS).encode()).hexdigest()[:16]
    folder = _cache_folder()
    target = folder / f"engine-{digest}-{machine_tag()}-{Path(compiler()).name}.so"
    if target.is_file():
        return target
    built = sorted(folder.glob(f"engine-{digest}-{machine_tag()}-*.so"))
    if built:
        return built[0]
    if not build or not have_compiler():
        return None
    folder.mkdir(parents=True, exist_ok=True)
    handle, partial = tempfile.mkstemp(dir=folder, prefix=".engine-", suffix=".so")
    os.close(handle)
    try:
        compile_library([SOURCE, LOGGER_SOURCE], Path(partial), "the master's step engine", flags=[EXPORT],
                        libraries=["m"])
        os.replace(partial, target)
    finally:
        if os.path.exists(partial):
            os.unlink(partial)
    return target


@functools.cache
def library() -> ctypes.PyDLL | None:
    """The compiled engine (compiled here the first time on this machine), or None where it is not
    compiled and there is no compiler (said once: the master then steps in Python). It is called
    with the GIL held: the FMUs' Python takes it back at once in every call.

    Raises:
        ConfigurationError: if the source does not compile.
    """
    path = compiled()
    if path is None:
        print(f"note: no C compiler ({compiler()!r}) and no compiled step engine for this machine: the master "
              "steps in Python, with the same results, more slowly ('suspension build' compiles it)", file=sys.stderr)
        return None
    engine = ctypes.PyDLL(str(path))
    engine.run.argtypes = [POINTER(_Schedule), POINTER(c_double), POINTER(c_double), POINTER(c_double), c_long,
                           c_long, c_long, c_double, c_double, POINTER(_Stop)]
    engine.run.restype = c_int
    return engine


def logger_address(router) -> int | None:
    """The address of the library's ``log_message`` (host_logger.c), which formats an FMU's message
    and passes its text to ``router``, a ctypes logger that lives as long as the process (the
    library keeps no other); None where there is no library."""
    engine = library()
    if engine is None:
        return None
    engine.set_logger.argtypes, engine.set_logger.restype = [c_void_p], None
    engine.set_logger(ctypes.cast(router, c_void_p))
    return ctypes.cast(engine.log_message, c_void_p).value


def _array(kind, values):
    values = list(values)
    return (kind * max(1, len(values)))(*values)


class Prepared:
    """A run's schedule for the engine: the FMUs' function pointers and the calls, with every
    buffer they need (kept alive by this object)."""

    def __init__(self, instances: Sequence, calls: Sequence[Operation], jacobi: bool, width: int):
        self.instances = list(instances)
        index = {instance.name: i for i, instance in enumerate(self.instances)}
        self._keep = []
        records = []
        for operation in calls:
            instance = self.instances[index[operation.instance]]
            names = [base_name(n) for n in operation.names]
            vr = _array(c_uint, (instance.value_reference(n) for n in names))
            order = _array(c_int, (derivative_order(n) for n in operation.names))
            slots = _array(c_long, (int(s) for s in operation.slots))
            buffer = (c_double * max(1, len(names)))()
            self._keep += [vr, order, slots, buffer]
            records.append(_Call(_KINDS[operation.kind], index[operation.instance], len(names), vr, order, slots,
                                 buffer))
        self.calls = list(calls)
        functions = {name: _array(c_void_p, (i.function_address(name) for i in self.instances))
                     for name in ("fmi2DoStep", *_FUNCTIONS.values())}
        counts = _array(POINTER(c_long), (ctypes.pointer(i.errors) for i in self.instances))
        components = _array(c_void_p, (i.component_address() for i in self.instances))
        table = (_Call * max(1, len(records)))(*records)
        self._keep += [functions, counts, components, table]
        self.schedule = _Schedule(len(self.instances), components, functions["fmi2DoStep"], functions["fmi2GetReal"],
                                  functions["fmi2SetReal"], functions["fmi2GetRealOutputDerivatives"],
                                  functions["fmi2SetRealInputDerivatives"], counts, len(records), table, int(jacobi),
                                  width)

    def function_of(self, call: int) -> str:
        """The FMI function of the schedule's call ``call`` (-1: fmi2DoStep)."""
        return "fmi2DoStep" if call < 0 else _FUNCTIONS[self.calls[call].kind]


def _pointer(array: np.ndarray):
    return array.ctypes.data_as(POINTER(c_double))


def run_steps(prepared: Prepared, row: np.ndarray, previous: np.ndarray | None, data: np.ndarray, steps: int,
              stride: int, start_time: float, step_size: float,
              progress: Callable[[int, int], None] | None) -> tuple[int, int]:
    """Steps 0 .. steps - 1 on the engine. (RAN, steps), or (FAILED or NOT_FINITE, the step it
    stopped at); a failed call has already raised FmuFailure (see :meth:`raise_failure`)."""
    engine, stop = library(), _Stop()
    previous = row if previous is None else previous
    for start in range(0, steps, CHUNK):
        count = min(CHUNK, steps - start)
        marks = [len(instance.messages) for instance in prepared.instances]
        outcome = engine.run(ctypes.byref(prepared.schedule), _pointer(row), _pointer(previous), _pointer(data),
                             start, count, stride, start_time, step_size, ctypes.byref(stop))
        if outcome == FAILED:
            raise_failure(prepared, stop, marks, start_time + stop.step * step_size)
        if outcome == NOT_FINITE:
            return NOT_FINITE, stop.step
        if progress is not None:
            progress(start + count, steps)
    return RAN, steps


def raise_failure(prepared: Prepared, stop: _Stop, marks: list[int], time: float) -> None:
    """Raise the FmuFailure of the call the engine stopped at, as the master's own calls do."""
    instance = prepared.instances[stop.fmu]
    function = prepared.function_of(stop.call)
    status = stop.status if stop.status > 1 else None
    try:
        instance.fail_after(function, status, marks[stop.fmu], f"{time:.6g} s" if stop.call < 0 else "")
    except SuspensionError as failure:  # its FmuFailure (cosim.runtime.instance imports this module)
        failure.completed = stop.step  # rows 0..step are whole: the step from t_step or the point after failed
        raise
