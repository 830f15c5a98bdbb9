"""One FMU instance under fmpy, with its log captured and its failures named.

Every FMI call that fails raises :class:`FmuFailure`, whose message carries the
instance, the FMI function, the status and what the FMU logged about it. An instance
that returned fmi2Error or fmi2Fatal is not called again, except to be freed.

Every instance logs through one logger of the master's own, which formats FMI's printf-style
messages in C (cosim/runtime/host_logger.c, in the engine's library), not through fmpy's
formatting proxy: that keeps one logger for the whole process, whichever fmpy instantiated last,
and calls it after it is gone. Without the engine's library, fmpy's proxy is pointed back at the
master whenever an instance is made or reset.
"""

from __future__ import annotations

import ctypes
import functools
import itertools
import shutil
import tempfile
import threading
from ctypes import byref
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Integer, fmi2Real, fmi2True,
                       fmi2ValueReference)
from fmpy.logging import addLoggerProxy

from cosim.errors import SuspensionError
from cosim.runtime.archive import safe_extract
from cosim.runtime.engine import logger_address

_STATUS = ["ok", "warning", "discard", "error", "fatal", "pending"]


class FmuFailure(SuspensionError, RuntimeError):
    """An FMI call returned an error status; the message says who, where and why.

    ``reason`` is what the FMU logged (or fmpy's description of the status).
    """

    def __init__(self, message: str, reason: str = ""):
        super().__init__(message)
        self.reason = reason or message


# Each instance has callbacks of its own, whose componentEnvironment is its number here: a message
# reaches the instance that logged it, and its error count, whatever its name (two runs in one
# process, in two threads of a Dask worker, each have a "plant"). An FMU that passes back another
# environment than its own is routed by the instance name it reports, among the live instances.
_ROUTES: dict[int, "FmuInstance"] = {}
_NUMBERS = itertools.count(1)
# pythonfmu 0.7's finalizePythonInterpreter resets its library's Python state without a lock, while
# its fmi2Instantiate makes that state anew under its own (read in its source): the two in two
# threads at once (two runs of one system, a Dask worker's threads) would race on one shared_ptr.
# Instantiating and freeing take this lock in turn; reentrant, since a pool collected
# mid-instantiation frees its instances in the same thread.
_LIFECYCLE = threading.RLock()


def _is_reason(status: int, text: str) -> bool:
    """Whether a logged message fails the call it came with: an error, other than pythonfmu's
    generic "Fatal py exception" line (the FMU logs the reason itself)."""
    return status >= 3 and "Fatal py exception" not in text


def _route_log_message(environment, instance, status, category, message):
    name = instance.decode("utf-8", "replace") if instance else ""
    text = message.decode("utf-8", "replace") if message else ""
    target = _ROUTES.get(environment or 0)
    if target is None:
        target = next((live for live in list(_ROUTES.values()) if live.name == name), None)
    if target is None:
        return
    target.messages.append((status, text))
    if _is_reason(status, text):
        target.errors.value += 1


_ROUTER = fmi2CallbackLoggerTYPE(_route_log_message)  # the one router of every instance's messages
_ALLOCATE = fmi2CallbackAllocateMemoryTYPE(calloc)
_FREE = fmi2CallbackFreeMemoryTYPE(free)


@functools.cache
def _formatting_logger() -> fmi2CallbackLoggerTYPE | None:
    """The logger the FMUs get: the engine library's (cosim/runtime/host_logger.c), which formats each
    message (FMI's logger is variadic) and hands the text to _ROUTER; None without that library."""
    address = logger_address(_ROUTER)
    return None if address is None else fmi2CallbackLoggerTYPE(address)


def _arm_fmpy_proxy(callbacks: fmi2CallbackFunctions) -> None:
    """Without the engine library, fmpy's formatting proxy as the logger of ``callbacks``, pointed at
    _ROUTER. That proxy keeps one logger for the whole process, that of whatever fmpy instantiated
    last, and calls it after it is gone: pointed back here whenever an instance is made or reset,
    before it can log."""
    callbacks.logger = _ROUTER
    addLoggerProxy(byref(callbacks))


def _make_callbacks(environment: int) -> fmi2CallbackFunctions:
    callbacks = fmi2CallbackFunctions()
    logger = _formatting_logger()
    if logger is None:
        _arm_fmpy_proxy(callbacks)
    else:
        callbacks.logger = logger
    callbacks.allocateMemory = _ALLOCATE
    callbacks.freeMemory = _FREE
    callbacks.componentEnvironment = environment
    return callbacks


def release_library_state(fmu: FMU2Slave) -> None:
    """Work around a pythonfmu 0.7 crash at process exit; call before ``freeInstance``.

    pythonfmu's FMU library keeps its embedded-Python state in a static shared_ptr until
    the library is finalized. At process exit the C++ static destructors run before the
    libraries' finalizers, so the finalizer ``finalizePythonInterpreter`` releases state
    that is already freed (valgrind: invalid read in finalizePythonInterpreter of a block
    freed in __run_exit_handlers; glibc aborts with "corrupted double-linked list" in about
    one exit in twenty here). The first library loaded in a process is never unloaded (its
    unique C++ symbols are bound by the others), so it always meets that exit. Calling
    ``finalizePythonInterpreter`` while the process is healthy releases the state once,
    in order, and leaves nothing for the exit to release twice. Python-hosted only: the
    state does not own the interpreter here.
    """
    finalize = getattr(getattr(fmu, "dll", None), "finalizePythonInterpreter", None)
    if finalize is not None:
        finalize.restype = None
        finalize()


class FmuInstance:
    """An instantiated FMU of the system, addressed by variable name."""

    def __init__(self, component):
        self.name = component.name
        self.component = component
        self.messages: list[tuple[int, str]] = []
        self.errors = ctypes.c_long(0)  # errors logged, for the compiled step engine
        self._references = {n: v.valueReference for n, v in component.variables.items()}
        self._environment = next(_NUMBERS)
        self._callbacks = _make_callbacks(self._environment)  # the FMU keeps a pointer to it while it lives
        _ROUTES[self._environment] = self
        self._alive = False
        self._usable = True
        self._fatal = False
        self._library = None  # the FMU's library as ctypes.PyDLL, for the per-step calls
        try:
            unzipped = self._unzipped()
            with _LIFECYCLE:
                self._fmu = self._call("loading the FMU", FMU2Slave, guid=component.model_description.guid,
                                       unzipDirectory=str(unzipped),
                                       modelIdentifier=component.model_description.coSimulation.modelIdentifier,
                                       instanceName=component.name)
                self._call("fmi2Instantiate", self._fmu.instantiate, callbacks=self._callbacks, loggingOn=True)
        except BaseException:
            _ROUTES.pop(self._environment, None)
            raise
        self._alive = True

    def reset(self) -> None:
        """Return to the instantiated state (fmi2Reset): default parameters, as new."""
        self.messages.clear()
        if _formatting_logger() is None:
            _arm_fmpy_proxy(fmi2CallbackFunctions())
        self._call("fmi2Reset", self._fmu.reset)

    def _unzipped(self):
        """The FMU unpacked beside it (once per archive), by the same guarded unpacking as the SSP."""
        folder = self.component.fmu_path.with_suffix("")
        if not folder.is_dir():
            staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
            try:
                safe_extract(self.component.fmu_path, staging)
                try:
                    staging.rename(folder)
                except OSError:  # another thread of this process unpacked it first: that one is kept
                    if not folder.is_dir():
                        raise
            finally:
                shutil.rmtree(staging, ignore_errors=True)
        return folder

    def _call(self, function: str, method, *args, when: str = "", **kwargs):
        """Call an FMI function; raise FmuFailure if it failed or logged an error.

        Our FMUs report expected failures as fmi2Error log messages rather than as a
        status (see fmu_runtime.fmi_slave), so a message of status error or fatal logged
        during the call fails it as well.
        """
        if not self._usable:
            raise FmuFailure(f"{self.name}: not usable after an earlier failure")
        start = len(self.messages)
        status = None
        try:
            value = method(*args, **kwargs)
        except Exception as error:  # fmpy raises FMICallException or plain Exception
            status = getattr(error, "status", -1)
            fallback = str(error)
        reasons = [m for s, m in self.messages[start:] if _is_reason(s, m)]
        if status is None and not reasons:
            return value
        self._fail(function, status, reasons, fallback if status is not None else "", when)

    def _fail(self, function: str, status: int | None, reasons: list[str], fallback: str, when: str = "") -> None:
        """Mark the instance unusable and raise FmuFailure for a failed call."""
        self._usable = False
        self._fatal = status == 4
        label = _STATUS[status] if status in range(6) else ("error (logged)" if status is None else "failed")
        reason = "; ".join(dict.fromkeys(reasons)) or fallback
        where = f" at t = {when}" if when else ""
        raise FmuFailure(f"{reason} ({self.name}: {function} {label}{where})", reason)

    def enter_initialization(self, parameters: dict[str, Any], start_time: float) -> None:
        """Set up the experiment, enter initialization mode and set the parameters."""
        self._call("fmi2SetupExperiment", self._fmu.setupExperiment, startTime=start_time)
        self._call("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)
        by_type: dict[str, list] = {"Real": [], "Integer": [], "Boolean": [], "String": []}
        for name, value in parameters.items():
            by_type[self.component.variables[name].type].append((self._references[name], value))
        setters = {"Real": self._fmu.setReal, "Integer": self._fmu.setInteger,
                   "Boolean": self._fmu.setBoolean, "String": self._fmu.setString}
        for kind, pairs in by_type.items():
            if pairs:
                references, values = zip(*pairs)
                self._call(f"fmi2Set{kind}", setters[kind], list(references), list(values))

    def check_parameters(self) -> None:
        """Make the FMU build its model now, so that it reports invalid parameters."""
        outputs = [n for n in self.component.names("output") if self.component.variables[n].type == "Real"]
        if outputs:
            self.get_real(outputs)

    def exit_initialization(self) -> None:
        self._call("fmi2ExitInitializationMode", self._fmu.exitInitializationMode)

    def do_step(self, time: float, step_size: float) -> None:
        self._call("fmi2DoStep", self._fmu.doStep, time, step_size, when=f"{time:.6g} s")

    # The per-step calls: ctypes functions on prepared buffers, without fmpy's wrappers
    # and list conversions. A status above warning, or an error logged during the call,
    # fails the call exactly as _call does.

    def _checked(self, function: str, status: int, start: int, when: str = "") -> None:
        reasons = [m for s, m in self.messages[start:] if _is_reason(s, m)]
        if status > 1 or reasons:
            self._fail(function, status if status > 1 else None, reasons, f"status {status}", when)

    def fail_after(self, function: str, status: int | None, start: int, when: str = "") -> None:
        """Raise the FmuFailure of a call made elsewhere (the compiled step engine) that returned
        ``status`` (None: fmi2OK, with an error logged since message ``start``)."""
        reasons = [m for s, m in self.messages[start:] if _is_reason(s, m)]
        self._fail(function, status, reasons, f"status {status}", when)

    # What the compiled step engine calls directly (cosim.runtime.engine).

    def value_reference(self, name: str) -> int:
        return self._references[name]

    def function_address(self, name: str) -> int:
        """The address of the FMU library's FMI function ``name``."""
        return ctypes.cast(getattr(self._fmu.dll, name), ctypes.c_void_p).value

    def component_address(self) -> int:
        """The fmi2Component of this instance."""
        return ctypes.c_void_p(self._fmu.component).value

    def stepper(self) -> Callable[[float, float], None]:
        """A fast ``do_step(time, step_size)``."""
        function, component, messages = self._direct("fmi2DoStep"), self._fmu.component, self.messages

        def do_step(time: float, step_size: float) -> None:
            start = len(messages)
            status = function(component, time, step_size, fmi2True)
            if status or len(messages) != start:
                self._checked("fmi2DoStep", status, start, f"{time:.6g} s")
        return do_step

    def _direct(self, name: str, typed: bool = True):
        """The FMI function ``name`` called with the GIL held (ctypes.PyDLL).

        fmpy calls through ctypes.CDLL, which releases the GIL for the call, and pythonfmu's
        library takes it back at once for the model's Python: holding it spares both. Typed,
        it converts its arguments as fmpy's declaration says; untyped, it takes ready ctypes
        objects, which spares the conversion (about 0.4 us of a call of 0.9).
        """
        if self._library is None:
            self._library = ctypes.PyDLL(self._fmu.dll._name, handle=self._fmu.dll._handle)
        function, declared = getattr(self._library, name), getattr(self._fmu.dll, name)
        function.argtypes, function.restype = (declared.argtypes if typed else None), declared.restype
        return function

    def _arguments(self, names: Sequence[str], orders: Sequence[int] | None = None):
        """(ctypes arguments of a call on ``names``, NumPy view of its value buffer): component,
        value references, count, the orders of a derivative call if given, value buffer."""
        count = len(names)
        references = (fmi2ValueReference * count)(*[self._references[n] for n in names])
        buffer = (fmi2Real * count)()
        derivative = () if orders is None else ((fmi2Integer * count)(*orders),)
        arguments = (ctypes.c_void_p(self._fmu.component), references, ctypes.c_size_t(count), *derivative, buffer)
        return arguments, np.frombuffer(buffer, dtype=np.float64)

    def _reader(self, function_name: str, arguments: tuple, view: np.ndarray) -> Callable[[], np.ndarray]:
        function, messages = self._direct(function_name, typed=False), self.messages

        def read() -> np.ndarray:
            start = len(messages)
            status = function(*arguments)
            if status or len(messages) != start:
                self._checked(function_name, status, start)
            return view
        return read

    def _writer(self, function_name: str, arguments: tuple,
                view: np.ndarray) -> Callable[[np.ndarray, np.ndarray], None]:
        function, messages = self._direct(function_name, typed=False), self.messages

        def write(row: np.ndarray, slots: np.ndarray) -> None:
            row.take(slots, out=view)  # the ndarray method: numpy.take adds a Python layer
            start = len(messages)
            status = function(*arguments)
            if status or len(messages) != start:
                self._checked(function_name, status, start)
        return write

    def real_reader(self, names: Sequence[str]) -> Callable[[], np.ndarray]:
        """A fast getter of the Real variables ``names``; it returns a view of one reused buffer."""
        return self._reader("fmi2GetReal", *self._arguments(names))

    def real_writer(self, names: Sequence[str]) -> Callable[[np.ndarray, np.ndarray], None]:
        """A fast setter of the Real variables ``names``: ``write(row, slots)`` sets them to
        ``row[slots]``, gathered straight into the call's buffer (no array per call)."""
        return self._writer("fmi2SetReal", *self._arguments(names))

    def derivative_reader(self, variables: Sequence[tuple[str, int]]) -> Callable[[], np.ndarray]:
        """A fast fmi2GetRealOutputDerivatives of the (output, order) pairs ``variables``, any
        mix of orders in one call; it returns a view of one reused buffer."""
        names, orders = zip(*variables)
        return self._reader("fmi2GetRealOutputDerivatives", *self._arguments(names, orders))

    def derivative_writer(self, variables: Sequence[tuple[str, int]]) -> Callable[[np.ndarray, np.ndarray], None]:
        """A fast fmi2SetRealInputDerivatives of the (input, order) pairs ``variables``:
        ``write(row, slots)`` sets them to ``row[slots]``."""
        names, orders = zip(*variables)
        return self._writer("fmi2SetRealInputDerivatives", *self._arguments(names, orders))

    def get_real(self, names: Sequence[str]) -> list[float]:
        return self._call("fmi2GetReal", self._fmu.getReal, [self._references[n] for n in names])

    def set_real(self, names: Sequence[str], values: Sequence[float]) -> None:
        self._call("fmi2SetReal", self._fmu.setReal, [self._references[n] for n in names], list(values))

    def free(self) -> None:
        """Terminate (when still usable) and free the instance; never raises.

        The library's Python state is released first (see release_library_state). After
        fmi2Fatal, pythonfmu has already released the instance's Python object; calling
        fmi2FreeInstance as well was seen to crash the interpreter later, so a fatal
        instance is not freed (its few bytes are not reclaimed).
        """
        if not self._alive:
            return
        self._alive = False
        with _LIFECYCLE:  # not beside another thread's fmi2Instantiate (see _LIFECYCLE)
            try:
                release_library_state(self._fmu)
            except Exception:  # freeing is best effort once the run has failed
                pass
            if self._fatal:
                _ROUTES.pop(self._environment, None)
                return
            try:
                if self._usable:
                    self._fmu.terminate()
            except Exception:  # terminating a broken FMU must not mask the original error
                pass
            try:
                self._fmu.freeInstance()
            except Exception:  # idem
                pass
        _ROUTES.pop(self._environment, None)
