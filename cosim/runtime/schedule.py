"""The propagation schedule: which FMI calls a communication point makes, in which order.

The order is the one the declared ModelStructure dependencies require (an output with
direct feed-through is read only after its inputs are set), and with the values go the
output derivatives a coupling scheme exchanges (see cosim.runtime.master). An algebraic
loop is reported, not scheduled.
"""

from __future__ import annotations

from dataclasses import dataclass
from graphlib import CycleError, TopologicalSorter

import numpy as np

from cosim.errors import ConfigurationError
from cosim.runtime.couplings import COUPLINGS, DEFAULT_COUPLING, EXCHANGED_ORDER  # noqa: F401 (their home is here)
from cosim.runtime.system import System
from fmu_runtime.declarations import derivative_name, parse_derivative
GET, SET, GET_DERIVATIVES, SET_DERIVATIVES = "get", "set", "get-derivatives", "set-derivatives"


@dataclass(frozen=True, eq=False)
class Operation:
    """One FMI call of the propagation: get outputs into, or set inputs from, the row.

    ``kind`` is ``get`` (fmi2GetReal), ``set`` (fmi2SetReal), ``get-derivatives``
    (fmi2GetRealOutputDerivatives) or ``set-derivatives`` (fmi2SetRealInputDerivatives);
    the names of derivatives are ``der(x)``, ``der(der(x))`` of the variable x.
    """

    instance: str
    kind: str
    names: tuple[str, ...]
    slots: np.ndarray  # row indices (0 is time): get: where outputs go; set: where values come from

    @property
    def reads(self) -> bool:
        """True for the calls that read outputs."""
        return self.kind in (GET, GET_DERIVATIVES)


def derivative_order(name: str) -> int:
    """n of a derivative ``der(...(x))`` nested n times (``instance.`` prefix allowed), 0 for others."""
    for candidate in (name, name.partition(".")[2]):
        derivative = parse_derivative(candidate)
        if derivative:
            return derivative[1]
    return 0


def base_name(name: str) -> str:
    """The variable x of a derivative ``der(...(x))``; any other name as it is."""
    derivative = parse_derivative(name)
    return derivative[0] if derivative else name


def interpolation_order(component) -> tuple[bool, int]:
    """(canInterpolateInputs, maxOutputDerivativeOrder) of a component's model description."""
    co_simulation = getattr(component.model_description, "coSimulation", None)
    return (bool(getattr(co_simulation, "canInterpolateInputs", False)),
            int(getattr(co_simulation, "maxOutputDerivativeOrder", 0) or 0))


def exchanged_links(system: System, order: int) -> tuple[list[tuple[tuple[str, str], tuple[str, str]]], list[str]]:
    """The (source, target) pairs the propagation carries: every connection, and for each the
    derivatives up to ``order`` where the target interpolates its inputs and the source
    provides them (names ``der(x)``, ...); and why the others are held, one line per instance."""
    links, held = [], {}
    for connection in system.connections:
        links.append((connection.source, connection.target))
        if order < 1:
            continue
        (source, output), (target, name) = connection.source, connection.target
        interpolates = interpolation_order(system.components[target])[0]
        provided = min(order, interpolation_order(system.components[source])[1])
        for n in range(1, provided + 1 if interpolates else 1):
            links.append(((source, derivative_name(output, n)), (target, derivative_name(name, n))))
        if not interpolates:
            held[target] = f"{target} cannot interpolate its inputs (canInterpolateInputs is not true)"
        elif provided < order:
            held.setdefault(target, f"{target}.{name}: its source {source} provides output derivatives up to "
                                    f"order {provided} only (maxOutputDerivativeOrder)")
    return links, list(held.values())


def propagation_schedule(system: System, order: int = 2) -> tuple[list[str], list[Operation]]:
    """Result columns and the ordered get/set calls of one communication point, with the
    output derivatives up to ``order`` exchanged where the FMUs support it (0: values
    only, inputs held).

    Raises:
        ConfigurationError: for an algebraic loop, naming the variables in it.
    """
    links, _ = exchanged_links(system, order)
    source_of = {target: source for source, target in links}
    derivatives = list(dict.fromkeys(f"{i}.{n}" for (i, n), _ in links if derivative_order(n)))
    columns = system.output_names() + derivatives
    slot = {name: i + 1 for i, name in enumerate(columns)}  # row index: column 0 is time
    graph: dict[tuple[str, str, str], set] = {}
    for component in system.components.values():
        fed = [n for (instance, n) in source_of if instance == component.name]
        for name in fed:
            source = source_of[(component.name, name)]
            graph[(_kind(SET, name), component.name, name)] = {(_kind(GET, source[1]), *source)}
        direct = {output.variable.name: None if output.dependencies is None else {d.name for d in output.dependencies}
                  for output in component.model_description.outputs}
        for column in columns:
            instance, _, name = column.partition(".")
            if instance != component.name or base_name(name) not in direct:
                continue
            n, depends_on = derivative_order(name), direct[base_name(name)]
            feeds = [f for f in fed if derivative_order(f) < n or derivative_order(f) == n and
                     (depends_on is None or base_name(f) in depends_on)]
            graph[(_kind(GET, name), component.name, name)] = {(_kind(SET, f), component.name, f) for f in feeds}
    sorter = TopologicalSorter(graph)
    try:
        sorter.prepare()
    except CycleError as error:
        loop = " -> ".join(f"{i}.{n}" for _, i, n in error.args[1])
        raise ConfigurationError(f"algebraic loop through direct feed-through: {loop}") from None
    operations = []
    for kind, instance, names in _grouped_calls(sorter, graph):
        if kind in (GET, GET_DERIVATIVES):
            slots = [slot[f"{instance}.{n}"] for n in names]
        else:
            slots = [slot["{}.{}".format(*source_of[(instance, n)])] for n in names]
        operations.append(Operation(instance, kind, names, np.array(slots, dtype=np.intp)))
    return columns, operations


def _kind(kind: str, name: str) -> str:
    """The FMI call that gets (sets) ``name``: a value, or a derivative ``der(x)``."""
    if not derivative_order(name):
        return kind
    return GET_DERIVATIVES if kind == GET else SET_DERIVATIVES


def fmi_calls_per_step(system: System, coupling: str = DEFAULT_COUPLING) -> int:
    """FMI calls of one communication step of ``coupling``: the get and set calls of the
    propagation (Jacobi: one of each per FMU) and one doStep per FMU."""
    _, operations = propagation_schedule(system, EXCHANGED_ORDER[coupling])
    if coupling == "jacobi":
        operations = per_instance(operations, SET) + per_instance(operations, GET)
    return len(operations) + len(system.components)


def _grouped_calls(sorter: TopologicalSorter, graph: dict) -> list[tuple[str, str, tuple[str, ...]]]:
    """Dependency order in few FMI calls: one call takes all the ready gets (or sets) of one
    instance, and a call is put off while another get (set) of the same instance that does
    not depend on it is still to become ready, so that the two can share a call (the plant's
    state outputs wait for its accelerations; its road input waits for the actuator force)."""
    ancestors: dict = {}

    def prerequisites(node) -> set:
        if node not in ancestors:
            found = set()
            for parent in graph.get(node, ()):
                found |= {parent} | prerequisites(parent)
            ancestors[node] = found
        return ancestors[node]

    pending = set(graph) | {parent for parents in graph.values() for parent in parents}
    ready: set = set()
    calls = []
    while sorter.is_active():
        ready |= set(sorter.get_ready())
        groups: dict[tuple[str, str], list[str]] = {}
        for kind, instance, name in sorted(ready):
            groups.setdefault((kind, instance), []).append(name)

        def premature(group) -> bool:
            nodes = {(*group, n) for n in groups[group]}
            return any(node[:2] == group and node not in ready and not nodes & prerequisites(node)
                       for node in pending)

        timely = [g for g in sorted(groups) if not premature(g)]
        kind, instance = max(timely or sorted(groups), key=lambda g: len(groups[g]))
        names = tuple(groups[(kind, instance)])
        calls.append((kind, instance, names))
        nodes = [(kind, instance, n) for n in names]
        ready.difference_update(nodes)
        pending.difference_update(nodes)
        sorter.done(*nodes)
    return calls


def per_instance(operations: list[Operation], kind: str) -> list[Operation]:
    """The ``kind`` calls of ``operations`` merged into one per instance (Jacobi needs no order)."""
    merged: dict[str, list[Operation]] = {}
    for operation in operations:
        if operation.kind == kind:
            merged.setdefault(operation.instance, []).append(operation)
    return [Operation(instance, kind, tuple(n for o in group for n in o.names),
                      np.concatenate([o.slots for o in group]))
            for instance, group in merged.items()]
