"""The one generic FMI layer of the project, on top of pythonfmu's ``Fmi2Slave``.

A component's FMU wrapper subclasses :class:`DeclaredSlave`, names its parameters
dataclass and its connector declarations, and implements small hooks (``create_model``,
``advance``, ``evaluate_outputs``, and ``evaluate_all`` where the derivative outputs cost
more than the others). This class registers the FMI
variables from the declarations, rebuilds the core when parameters change, checks the
parameters when the FMU leaves initialization mode (an invalid one is logged as
fmi2Error naming ``instance.variable``, its value and its range, and the FMU then
refuses to step), and writes the complete model description that pythonfmu leaves
out: units, display units, bounds, descriptions and ModelStructure dependencies.

Bundled into every FMU: it imports only pythonfmu's slave modules (bundled too), the
standard library and the other modules of ``fmu_runtime``.
"""

from __future__ import annotations

import math
import sys
import threading
from operator import itemgetter
from typing import Any, Callable, Dict
from xml.etree.ElementTree import Element, SubElement

from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.fmi2slave import Fmi2Slave
from pythonfmu.variables import Boolean, Integer, Real, String

from fmu_runtime.declarations import (
    BASE_UNITS,
    DISPLAY_UNITS,
    INPUT,
    OUTPUT,
    PARAMETER,
    Variable,
    from_fmi_values,
    parameter_declarations,
    parse_derivative,
)
from fmu_runtime import __version__
from fmu_runtime.errors import ParameterError

PROJECT = "active-suspension"
LICENSE = "MIT"

_CAUSALITY = {INPUT: Fmi2Causality.input, OUTPUT: Fmi2Causality.output, PARAMETER: Fmi2Causality.parameter}
_VARIABILITY = {INPUT: Fmi2Variability.continuous, OUTPUT: Fmi2Variability.continuous, PARAMETER: Fmi2Variability.fixed}
_TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
# The slave made last in each thread, for the FMU's front library, which takes it (take_latest)
# right after pythonfmu's fmi2Instantiate or fmi2Reset in the same thread, to call the slave's
# Python directly.
_LATEST = threading.local()
_AFFINE_MAPS: Dict[tuple, Any] = {}  # DeclaredSlave._remembered's rows of every class, parameters and mode


def _forget_repeated_path(resources) -> None:
    """pythonfmu puts the FMU's resources folder first on sys.path at every fmi2Instantiate and
    fmi2Reset: one entry is enough, so that a process that instantiates an FMU again and again
    keeps one (and its imports do not slow down)."""
    if resources and sys.path.count(resources) > 1:
        first = sys.path.index(resources)
        sys.path[first + 1:] = [entry for entry in sys.path[first + 1:] if entry != resources]


def take_latest():
    """The slave made last in this thread, once (None after it was taken)."""
    slave, _LATEST.slave = getattr(_LATEST, "slave", None), None
    return slave


class DeclaredSlave(Fmi2Slave):
    """Base class of the project's FMU wrappers.

    Subclasses set ``model_name`` (the FMU's model identifier), ``parameters_class``
    (a frozen dataclass built with :func:`fmu_runtime.declarations.parameter`), ``inputs`` and
    ``outputs`` (tuples of :class:`Variable`) and ``description``, and implement the
    hooks below.
    """

    model_name: str
    parameters_class: type
    inputs: tuple[Variable, ...] = ()
    outputs: tuple[Variable, ...] = ()
    description = ""
    outputs_of_time = False  # True for a component whose outputs are functions of time alone (a road)
    _affine_outputs = False  # the class's outputs may be evaluated by the front (set per subclass)

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls._affine_outputs = cls.outputs_of_time or _declares_affine_outputs(cls)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.modelName = self.model_name
        self.author = PROJECT
        self.license = LICENSE
        self.version = __version__
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=3.0, step_size=1e-3)
        self.declarations: Dict[str, Variable] = {}
        self.parameter_values: Dict[str, Any] = {}
        self.input_values: Dict[str, float] = {}
        self.model = None
        self._rejection = ""
        self.time = 0.0
        self._parameters_changed = True
        self._initialized = False
        self._output_cache: Dict[str, float] | None = None
        self._affine_rows: Dict[tuple, tuple] = {}  # _remembered's, for a model of unhashable parameters
        self._real_getters: Dict[int, Any] = {}
        self._real_setters: Dict[int, Any] = {}
        self._output_names: Dict[int, str] = {}
        self._input_names: Dict[int, str] = {}
        self._output_declarations = {d.name for d in self.outputs}
        self._input_declarations = {d.name for d in self.inputs}
        for declaration in (*self.outputs, *self.inputs, *parameter_declarations(self.parameters_class)):
            self._register(declaration)
        _forget_repeated_path(kwargs.get("resources"))
        _LATEST.slave = self

    # -- hooks for subclasses -------------------------------------------------------------

    def create_model(self, parameters):
        """Return a new model core for the validated ``parameters``."""
        raise NotImplementedError

    def advance(self, time: float, step_size: float) -> None:
        """Advance ``self.model`` over one communication step, each input taken as the polynomial
        of its value and derivatives set at the step's start (held where none were set)."""
        raise NotImplementedError

    def evaluate_outputs(self) -> Dict[str, float]:
        """The outputs at ``self.time`` from the model's state and the current inputs; those
        other than the derivative outputs ``der(...)`` suffice."""
        raise NotImplementedError

    def evaluate_all(self) -> Dict[str, float]:
        """Every output, the derivative outputs included (by default evaluate_outputs, for a
        component whose evaluate_outputs gives them all). Called only when a derivative output
        is read, so that a master that exchanges none never pays for them."""
        return self.evaluate_outputs()

    # Optional: the outputs as an affine map, which the front library then evaluates in C (no
    # entry into Python for a get; see output_map). A component whose outputs are, in its current
    # mode, affine in its state and inputs says which mode (output_mode) and implements outputs_at.

    # A component whose outputs depend on no input (a road: a function of time; outputs_of_time) takes
    # its outputs at the current time as the state of their map, the identity: each step (in Python)
    # hands them to the front with the mode, and the gets of a step enter no Python.

    def output_mode(self) -> int | None:
        """The current mode (a small integer) in which every output is an affine function of
        output_state() and the inputs, or None where they are not (the default but for
        outputs_of_time)."""
        return 0 if self.outputs_of_time else None

    def output_state(self) -> tuple:
        """The state the outputs' affine map acts on, as floats (none for a static law; for
        outputs_of_time, every output at the current time in the order of ``outputs``)."""
        if not self.outputs_of_time:
            return ()
        cache = self._output_cache
        if cache is None or len(cache) < len(self.outputs):
            cache = self._output_cache = self.evaluate_all()
        return tuple(cache[d.name] for d in self.outputs)

    def set_output_state(self, state: tuple) -> None:
        """Set the model's state from ``state`` (as output_state gives it); a static law has none."""

    def step_at(self, state: tuple, inputs: Dict[str, float], step_size: float) -> tuple | None:
        """output_state after a step of ``step_size`` from ``state`` with ``inputs`` (as outputs_at), in
        the current mode, without changing the model; None where the step is not affine in state and
        inputs (the default for a model with a state; a static law's is its empty state)."""
        return None if self.output_state() else ()

    def step_guard(self, step_size: float) -> tuple[Callable, float] | None:
        """(terms, bound): the step of step_at holds while the sum of the absolute values of
        ``terms(state, inputs)``, each affine in them, is below ``bound``; None: it always holds."""
        return None

    def outputs_at(self, state: tuple, inputs: Dict[str, float]) -> Dict[str, float]:
        """Every output, as evaluate_all gives them, for ``state`` (as output_state) and ``inputs``
        in place of the model's own, in the current mode; by default evaluate_all on ``inputs``
        (a static law, whose state is empty), or the outputs that are the state (outputs_of_time)."""
        if self.outputs_of_time:
            return dict(zip((d.name for d in self.outputs), state))
        kept, self.input_values = self.input_values, inputs
        try:
            return self.evaluate_all()
        finally:
            self.input_values = kept

    # -- FMI life cycle -------------------------------------------------------------------
    #
    # Expected failures (invalid parameters) never raise: pythonfmu 0.7 turns any Python
    # exception into fmi2Fatal and releases the instance's Python object, after which the
    # fmi2FreeInstance that FMI requires crashed the host's garbage collector here.
    # Instead the FMU logs the reason with status fmi2Error, reports NaN outputs, and
    # refuses to step: doStep returns
    # fmi2Discard with fmi2Terminated, the graceful end of a run in FMI 2.0.

    def setup_experiment(self, start_time: float, stop_time=None, tolerance=None):
        self.time = start_time

    def exit_initialization_mode(self):
        self._reported(self._ensure_model)
        self._initialized = True

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            if self.model is None or self._parameters_changed:
                if not self._ensure_model():
                    self.log(f"{self.instance_name}: cannot step with invalid parameters: {self._rejection}",
                             Fmi2Status.error)
                    return False
            if not math.isfinite(sum(self.input_values.values())) and not self._inputs_finite(current_time):
                return False
            self.advance(current_time, step_size)
            self.time = current_time + step_size
            self._output_cache = None
            return True
        except Exception as error:  # every failure must reach the importer's log
            self._log_exception(error)
            raise

    # get_real and set_real are the calls of every step: straight to the variables' getters
    # and setters (pythonfmu's generic versions check every variable's type on every call).

    def get_real(self, vrs):
        try:
            getters = self._real_getters or self._index_reals()[0]
            names, cache = self._output_names, self._output_cache
            if cache is not None:
                try:  # outputs only, the usual case: evaluated once, no call per variable
                    return [cache[names[vr]] for vr in vrs]
                except KeyError:  # derivative outputs not evaluated yet, or an input or parameter
                    pass
            if vrs and vrs[0] in names and self._ensure_model():
                if self._derivative_references.isdisjoint(vrs):
                    cache = self._output_cache = cache or self.evaluate_outputs()
                else:
                    cache = self._output_cache = self.evaluate_all()
                try:
                    return [cache[names[vr]] for vr in vrs]
                except KeyError:  # an input or parameter among them
                    pass
            return [getters[vr]() for vr in vrs]
        except Exception as error:  # an unknown or non-Real reference, or a bug
            self._log_exception(error)
            raise

    def set_real(self, vrs, values):
        try:
            setters = self._real_setters or self._index_reals()[1]
            names, inputs = self._input_names, self.input_values
            self._output_cache = None
            try:  # inputs only, the usual case: no call per variable
                for vr, value in zip(vrs, values):
                    inputs[names[vr]] = value
            except KeyError:  # a parameter among them: through the setters, which check
                for vr, value in zip(vrs, values):
                    setters[vr](value)
        except Exception as error:  # idem
            self._log_exception(error)
            raise

    # The front library's direct calls: for each list of value references a call site uses, a
    # function made once that reads (or writes) them, without a lookup per variable and call.

    def step_for_front(self, current_time: float, step_size: float):
        """do_step for the front library: False where it refused; else (mode, *state) of
        output_mode and output_state when the outputs are affine after the step, True otherwise."""
        if not self.do_step(current_time, step_size):
            return False
        mode = self.output_mode() if self._affine_outputs else None
        return True if mode is None else (mode, *self.output_state())

    def output_map(self):
        """The outputs as the affine map of the current mode, for the front library to evaluate in C:
        (mode, state, input references, input values, output references, rows), each row the
        coefficients of one output on [state, inputs, 1], rows concatenated; None where the
        outputs are not affine now (output_mode) or the parameters are invalid."""
        try:
            if not self._affine_outputs or not self._ensure_model():
                return None
            mode = self.output_mode()
            if mode is None:
                return None
            if not self._real_getters:
                self._index_reals()
            rows = self._remembered(("outputs", mode), self._probed_rows)
            inputs = tuple(self._input_names)
            return (mode, tuple(self.output_state()), inputs,
                    tuple(self.input_values[self._input_names[vr]] for vr in inputs), *rows)
        except Exception as error:  # a bug: logged, then raised for pythonfmu to report
            self._log_exception(error)
            raise

    def step_map(self, step_size: float):
        """The step of the current mode as an affine map, for the front library to step in C:
        (rows, guard rows, bound), each row on [state, inputs, 1] (output_map's): the state after the
        step is rows z while the sum of |guard row . z| is below bound; None where the step is not
        affine (step_at)."""
        try:
            mode = self.output_mode() if self._affine_outputs and self.model is not None else None
            if mode is None:
                return None
            inputs = [self._input_names[vr] for vr in self._input_names]
            model_state = self.output_state()
            try:
                if self.step_at(model_state, self.input_values, step_size) is None:
                    return None

                def probed():
                    rows = self._probe(lambda x, v: self.step_at(x, v, step_size), inputs)
                    guard = self.step_guard(step_size)
                    guard_rows = () if guard is None else self._probe(guard[0], inputs)
                    return tuple(rows), tuple(guard_rows), math.inf if guard is None else float(guard[1])

                return self._remembered(("step", mode, step_size), probed)
            finally:
                self.set_output_state(model_state)
        except Exception as error:  # a bug: logged, then raised for pythonfmu to report
            self._log_exception(error)
            raise

    def resume_from_front(self, state: tuple | None, time: float | None, inputs: tuple | None) -> None:
        """The state and time the front library stepped to in C, and the inputs it was given (in
        output_map's order), the model's again (None: unchanged)."""
        try:
            if state is not None:
                self.set_output_state(state)
                self.time = time
            if inputs is not None:
                names, values = self._input_names, self.input_values
                for vr, value in zip(names, inputs):
                    values[names[vr]] = value
            self._output_cache = None
        except Exception as error:  # a bug: logged, then raised for the front to see
            self._log_exception(error)
            raise

    def _remembered(self, key: tuple, make: Callable):
        """``make()``, kept for the model's parameters (a frozen dataclass) and ``key`` across the
        slaves of this class (fmi2Reset makes a new one, whose run would probe the same rows again);
        for this model alone where its parameters are not hashable."""
        parameters = getattr(self.model, "parameters", None)
        shared = (type(self), parameters, *key)
        try:
            found = _AFFINE_MAPS.get(shared) if parameters is not None else self._affine_rows.get(key)
        except TypeError:  # parameters that cannot be hashed
            parameters, found = None, self._affine_rows.get(key)
        if found is None:
            found = make()
            if parameters is None:
                self._affine_rows[key] = found
            else:
                if len(_AFFINE_MAPS) >= 64:
                    _AFFINE_MAPS.clear()
                _AFFINE_MAPS[shared] = found
        return found

    def _probe(self, function: Callable, inputs: list[str]) -> list[float]:
        """The rows, concatenated, of ``function(state, inputs)``, a tuple of values affine in the
        state and inputs, on [state, inputs, 1]: its value at zero is the constant, and at each unit
        vector, less the constant, the column of that coordinate."""
        states = len(self.output_state())
        size = states + len(inputs)

        def at(z):
            return function(tuple(z[:states]), dict(zip(inputs, z[states:])))

        constant = at([0.0] * size)
        columns = [at([1.0 if i == j else 0.0 for i in range(size)]) for j in range(size)]
        rows = []
        for i, base in enumerate(constant):
            rows += [float(column[i]) - float(base) for column in columns] + [float(base)]
        return rows

    def _probed_rows(self) -> tuple[tuple[int, ...], tuple[float, ...]]:
        """(output references, rows) of the current mode's affine map of the outputs on [state,
        inputs, 1] (see _probe)."""
        inputs = [self._input_names[vr] for vr in self._input_names]
        names = self.outputs_at(self.output_state(), dict(self.input_values))
        outputs = tuple(vr for vr, name in self._output_names.items() if name in names)
        chosen = [self._output_names[vr] for vr in outputs]
        pick = itemgetter(*chosen) if len(chosen) > 1 else (lambda values, key=chosen[0]: (values[key],))
        rows = self._probe(lambda x, v: pick(self.outputs_at(x, v)), inputs)
        return outputs, tuple(rows)

    def prepared_reader(self, vrs) -> Callable[[], tuple] | None:
        """A function of no argument that returns the values of the outputs ``vrs`` as a
        tuple, as get_real(vrs) does; None when ``vrs`` are not all outputs (get_real serves
        them)."""
        keys = self._names_of(vrs, OUTPUT)
        if keys is None:
            return None
        pick = itemgetter(*keys) if len(keys) > 1 else (lambda cache, key=keys[0]: (cache[key],))
        derivatives = not self._derivative_references.isdisjoint(vrs)

        def read():
            try:
                cache = self._output_cache
                if cache is not None:
                    try:
                        return pick(cache)
                    except KeyError:  # derivative outputs not evaluated yet
                        pass
                if not self._ensure_model():
                    return (math.nan,) * len(keys)
                cache = self._output_cache = self.evaluate_all() if derivatives else self.evaluate_outputs()
                return pick(cache)
            except Exception as error:  # a bug: logged, then raised for pythonfmu to report
                self._log_exception(error)
                raise
        return read

    def prepared_writer(self, vrs) -> tuple[dict, tuple[str, ...]] | None:
        """(dictionary, keys) for the front library to set the inputs ``vrs`` with, as
        set_real(vrs, values) does: it stores the values into the dictionary (the slave's
        ``input_values``, which stays the same object) under the keys, then sets
        ``_output_cache`` to None; None when ``vrs`` are not all inputs (set_real serves them)."""
        keys = self._names_of(vrs, INPUT)
        return None if keys is None else (self.input_values, tuple(keys))

    def _names_of(self, vrs, causality: str) -> list[str] | None:
        """The names of ``vrs`` if every one is a Real of ``causality`` (OUTPUT or INPUT), else None."""
        if not self._real_getters:
            self._index_reals()
        names = self._output_names if causality == OUTPUT else self._input_names
        return [names[vr] for vr in vrs] if vrs and all(vr in names for vr in vrs) else None

    def _index_reals(self):
        reals = {vr: v for vr, v in self.vars.items() if isinstance(v, Real)}
        self._output_names = {vr: v.name for vr, v in reals.items() if v.name in self._output_declarations}
        self._derivative_references = frozenset(vr for vr, name in self._output_names.items()
                                                if parse_derivative(name))
        self._input_names = {vr: v.name for vr, v in reals.items() if v.name in self._input_declarations}
        self._real_getters = {vr: v.getter for vr, v in reals.items()}
        self._real_setters = {vr: v.setter for vr, v in reals.items() if v.setter is not None}
        return self._real_getters, self._real_setters

    def _inputs_finite(self, time: float) -> bool:
        """False, with the reason logged, if an input is NaN or infinite (a sum that overflowed
        from finite inputs is no reason to stop)."""
        bad = [f"{name} = {value!r}" for name, value in self.input_values.items() if not math.isfinite(value)]
        if bad:
            self.log(f"{self.instance_name}: input {', '.join(bad)} at t = {time:.6g} s: expected finite numbers; "
                     "the run stops here", Fmi2Status.error)
        return not bad

    def _log_exception(self, error: Exception) -> None:
        self.log(f"{self.instance_name}: {type(error).__name__}: {error}", Fmi2Status.error)

    def get_string(self, vrs):
        return self._reported(super().get_string, vrs)

    def get_boolean(self, vrs):
        return self._reported(super().get_boolean, vrs)

    def get_integer(self, vrs):
        return self._reported(super().get_integer, vrs)

    def set_integer(self, vrs, values):
        self._reported(super().set_integer, vrs, values)

    def set_string(self, vrs, values):
        self._reported(super().set_string, vrs, values)

    def set_boolean(self, vrs, values):
        self._reported(super().set_boolean, vrs, values)

    # -- FMU state (fmi2GetFMUstate, fmi2SetFMUstate, serialisation) -----------------------
    #
    # The state is the slave's complete state as plain JSON values: time, parameters,
    # inputs, the life-cycle flags and the model core's own state (get_state/set_state of
    # the core; a stateless core has none). Restoring rebuilds the core from the saved
    # parameters, then sets its state: caches are recomputed, bit for bit.

    def _get_fmu_state(self) -> Dict[str, Any]:
        model = self.model if self._ensure_model() else None
        getter = getattr(model, "get_state", None)
        return {"time": self.time, "parameters": dict(self.parameter_values), "inputs": dict(self.input_values),
                "initialized": self._initialized, "model": getter() if getter else None}

    def _set_fmu_state(self, state: Dict[str, Any]) -> None:
        self.time = state["time"]
        self.parameter_values = dict(state["parameters"])
        self.input_values.clear()  # the same dictionary: the front library's prepared writers hold it
        self.input_values.update(state["inputs"])
        self._initialized = state["initialized"]
        self._parameters_changed = True
        self._output_cache = None
        if self._ensure_model() and state["model"] is not None:
            self.model.set_state(state["model"])

    # -- internals -------------------------------------------------------------------------

    def _reported(self, function, *args):
        """Call ``function``; an unexpected exception (a bug) is logged with its reason
        before pythonfmu turns it into fmi2Fatal, since the log is the only channel for
        the message."""
        try:
            return function(*args)
        except Exception as error:  # every failure must reach the importer's log
            self._log_exception(error)
            raise

    def _ensure_model(self) -> bool:
        """Build the core from the current parameters if they changed; False if invalid.

        The reason for a rejection is logged once per parameter change.
        """
        if self._parameters_changed:
            self._parameters_changed = False
            self._output_cache = None
            self._affine_rows = {}
            self.model, self._rejection = None, ""
            try:
                parameters = from_fmi_values(self.parameters_class, self.parameter_values, self.instance_name)
                try:  # a core may reject what only it can check (a road's CSV file)
                    self.model = self.create_model(parameters)
                except ParameterError as error:
                    raise error.within(self.instance_name) from None
            except ParameterError as error:  # names instance.variable, value and range
                self._rejection = str(error)
                self.log(self._rejection, Fmi2Status.error)
                return False
        return self.model is not None

    def _output(self, name: str) -> float:
        cache = self._output_cache
        if cache is None or name not in cache:
            if not self._ensure_model():
                return math.nan
            cache = self._output_cache = self.evaluate_all() if parse_derivative(name) else self.evaluate_outputs()
        return cache[name]

    def _set_parameter(self, name: str, value: Any) -> None:
        if self._initialized:
            self.log(f"{self.instance_name}.{name} is a fixed parameter: set it before initialization "
                     f"(value {value!r} ignored)", Fmi2Status.error)
            return
        self.parameter_values[name] = value
        self._parameters_changed = True
        self._output_cache = None  # outputs read before now came from the old parameters

    def _register(self, declaration: Variable) -> None:
        name = declaration.name
        self.declarations[name] = declaration
        options: Dict[str, Any] = dict(
            causality=_CAUSALITY[declaration.causality],
            variability=_VARIABILITY[declaration.causality],
            description=declaration.description or None,
        )
        if declaration.causality == OUTPUT:
            def output() -> float:  # the cached evaluation, without a further call when it is fresh
                cache = self._output_cache
                return self._output(name) if cache is None or name not in cache else cache[name]

            options["getter"] = output
        elif declaration.causality == INPUT:
            self.input_values[name] = declaration.start

            def set_input(value: float) -> None:  # runs for every input at every step: kept to two lines
                self.input_values[name] = value
                self._output_cache = None

            options["getter"] = lambda: self.input_values[name]
            options["setter"] = set_input
        else:
            self.parameter_values[name] = declaration.start
            options["getter"] = lambda: self.parameter_values[name]
            options["setter"] = lambda value: self._set_parameter(name, value)
        self.register_variable(_TYPES[declaration.kind](name, **options), nested=False)

    # -- model description ---------------------------------------------------------------

    def to_xml(self, model_options: Dict[str, str] | None = None) -> Element:
        root = super().to_xml(model_options or {})
        # "flat": the internal derivative variables der(der(x)) are not names of the
        # structured convention (whose der(x,2) would put a comma into CSV headers).
        root.set("variableNamingConvention", "flat")
        variables = root.find("ModelVariables")
        for element in list(variables):  # internal: reached through FMI's derivative functions
            if self.declarations[element.get("name")].internal:
                variables.remove(element)
        used_units = self._annotate_variables(root)
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, _unit_definitions(used_units))
        root.remove(root.find("ModelStructure"))
        root.append(self._model_structure(variables))
        return root

    def _annotate_variables(self, root: Element) -> list[str]:
        used = []
        for element in root.find("ModelVariables"):
            declaration = self.declarations[element.get("name")]
            typed = element.find(declaration.kind)
            if declaration.kind == "Integer":  # FMI 2.0 gives an Integer bounds, no unit
                self._annotate_bounds(typed, declaration, int)
                continue
            if declaration.kind != "Real":
                continue
            typed.set("unit", declaration.unit)
            if declaration.unit not in used:
                used.append(declaration.unit)
            if declaration.display_unit:
                typed.set("displayUnit", declaration.display_unit)
            self._annotate_bounds(typed, declaration, float)
        return used

    @staticmethod
    def _annotate_bounds(typed: Element, declaration: Variable, kind: type) -> None:
        """A parameter's finite bounds as the min and max of its type element."""
        if declaration.causality == PARAMETER:
            if math.isfinite(declaration.minimum):
                typed.set("min", repr(kind(declaration.minimum)))
            if math.isfinite(declaration.maximum):
                typed.set("max", repr(kind(declaration.maximum)))

    def _model_structure(self, variables: Element) -> Element:
        index = {element.get("name"): position + 1 for position, element in enumerate(variables)}
        structure = Element("ModelStructure")
        outputs = SubElement(structure, "Outputs")
        initial = SubElement(structure, "InitialUnknowns")
        for declaration in self.outputs:
            if declaration.internal:
                continue
            depends_on = [name for name in declaration.depends_on if name in index]
            attributes = {"index": str(index[declaration.name]), "dependencies": " ".join(str(index[n]) for n in depends_on)}
            if depends_on:
                attributes["dependenciesKind"] = " ".join("dependent" for _ in depends_on)
            SubElement(outputs, "Unknown", attributes)
            SubElement(initial, "Unknown", {"index": str(index[declaration.name])})
        return structure


def _declares_affine_outputs(cls) -> bool:
    """Whether the output_mode that ``cls`` has is its own, or a base's whose evaluation and step it
    keeps: a subclass that evaluates its outputs or steps its own way (evaluate_outputs, evaluate_all,
    outputs_at, advance or do_step) without an output_mode of its own is evaluated and stepped in
    Python, as it wrote them (the front's maps would bypass its code)."""
    for klass in cls.__mro__:
        names = vars(klass)
        if "output_mode" in names:
            return klass is not DeclaredSlave
        if {"evaluate_outputs", "evaluate_all", "outputs_at", "advance", "do_step"} & names.keys():
            return False
    return False


def _unit_definitions(units: list[str]) -> Element:
    definitions = Element("UnitDefinitions")
    for unit in units:
        element = SubElement(definitions, "Unit", {"name": unit})
        SubElement(element, "BaseUnit", {k: str(v) for k, v in BASE_UNITS[unit].items()})
        for display_name, factor in DISPLAY_UNITS.get(unit, ()):
            SubElement(element, "DisplayUnit", {"name": display_name, "factor": repr(factor)})
    return definitions
