"""The FMU instances a loaded system keeps between runs.

A finished run hands its instances back; the next run of the same system takes them,
reset to their instantiated state (fmi2Reset), instead of instantiating anew. That spares
pythonfmu's fmi2Instantiate, which runs the FMU's Python module each time and keeps the
old classes alive. The pool is freed when its system is closed, or at the latest when
the system is collected (while the interpreter is still healthy, see
:func:`cosim.runtime.instance.release_library_state`).
"""

from __future__ import annotations

import threading
import weakref

from cosim.runtime.instance import FmuFailure, FmuInstance
from cosim.runtime.system import Component, System

_POOLS: "weakref.WeakKeyDictionary[System, InstancePool]" = weakref.WeakKeyDictionary()


class InstancePool:
    """Kept instances per instance name, and what the master has said of the system once."""

    def __init__(self):
        self._kept: dict[str, list[FmuInstance]] = {}
        self._lock = threading.Lock()  # runs in several threads take and give back at once
        self.notices: set[str] = set()

    def acquire(self, component: Component) -> FmuInstance:
        """An instance of ``component``: a kept one, reset, or a new one."""
        while True:
            with self._lock:
                kept = self._kept.get(component.name)
                instance = kept.pop() if kept else None
            if instance is None:
                return FmuInstance(component)
            try:
                instance.reset()
                return instance
            except FmuFailure:
                instance.free()

    def release(self, instance: FmuInstance) -> None:
        """Keep ``instance`` for the next run."""
        with self._lock:
            self._kept.setdefault(instance.name, []).append(instance)

    def close(self) -> None:
        """Free every kept instance."""
        with self._lock:
            instances = [instance for kept in self._kept.values() for instance in kept]
            self._kept.clear()
        for instance in instances:
            instance.free()


def pool_of(system: System) -> InstancePool:
    """The pool of ``system`` (a variant has its own), made on first use."""
    pool = _POOLS.get(system)
    if pool is None:
        pool = _POOLS[system] = InstancePool()
        system.on_close(pool.close)
        weakref.finalize(system, pool.close)
    return pool
