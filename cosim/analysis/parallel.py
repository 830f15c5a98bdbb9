"""The one engine for many independent co-simulations of one SSP: in this process, or on Dask.

Every study of many runs goes through here: sweeps, sine dwells, the asymmetric-actuator map
and the trade-off study. A task is ``function(system, item)``: ``system`` is the SSP loaded
once per process (a worker keeps it for all its tasks), and ``function`` returns the item's
outcome without raising for a failure of the item itself (one of CASE_FAILURES: a sweep
records it in its row, a dwell reports it with its frequency). With one worker and no
scheduler everything runs in this process; otherwise on a local dask.distributed
cluster of worker processes (spawned, not forked: a forked child would inherit loaded
FMU libraries and their Python state), or on an existing cluster given by its
scheduler address. Results come back in the order of the items, whoever ran them.

On a cluster the study sends the system itself, not its path (cosim.analysis.shipment): the
SSP's bytes once per study and worker, and any file the items name by a client path
(``files``); every worker's version of the package is checked before the cases.

Typical use::

    with Engine(workers=2) as engine:
        rows = engine.map(run_case, ssp, cases, unit="case", description="sweep")
"""

from __future__ import annotations

import atexit
import math
import os
import threading
from pathlib import Path
from typing import Any, Callable, Sequence

from tqdm import tqdm

from cosim.analysis.shipment import Parcel, check_workers, dashboard, parcel, received, shipped_system
from cosim.errors import ConfigurationError, SimulationError, SuspensionError
from cosim.runtime.system import System, load_system

TASKS_PER_WORKER = 8  # few enough to keep the scheduler's share small, enough to balance and show progress
# What one case of a study may fail with, recorded with the case while the study goes on: the project's
# own errors (a value a component refuses, an FMU that fails). Anything else is a bug and stops the study.
CASE_FAILURES = (SuspensionError,)

_SYSTEMS: dict[tuple, System] = {}
_LOCK = threading.Lock()


def loaded_system(ssp: str | Path) -> System:
    """The SSP at ``ssp`` loaded once per process, and again when the file changes (under a lock:
    a worker's threads may ask at once)."""
    path = Path(ssp).resolve()
    stat = path.stat()
    key = (str(path), stat.st_mtime_ns, stat.st_size)
    with _LOCK:
        if key not in _SYSTEMS:
            for old in [k for k in _SYSTEMS if k[0] == key[0]]:
                _SYSTEMS.pop(old).close()
            _SYSTEMS[key] = load_system(path)
            atexit.register(_SYSTEMS[key].close)
        return _SYSTEMS[key]


def run_chunk(function: Callable, archive: tuple, files: Sequence[tuple], items: Sequence) -> list:
    """The outcomes of several items: one Dask task, so that scheduling costs little per item.
    ``archive`` and ``files`` are (name, digest, bytes) of the SSP and the files the items name."""
    system = shipped_system(Parcel(*archive))
    with received(Parcel(*file) for file in files):
        return [function(system, item) for item in items]


def _interrupted(finished: int, count: int, unit: str, rest: str) -> KeyboardInterrupt:
    """The KeyboardInterrupt a study ends with: how many of its items had finished."""
    return KeyboardInterrupt(f"{finished} of {count} {unit}s had finished{rest}")


class Engine:
    """Where tasks run: ``workers`` local processes (default: one per core; 1: this process),
    or the dask.distributed cluster at ``scheduler``. The cluster starts on the first
    :meth:`map` that needs it and stops when the engine is closed."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None,
                 report: Callable[[str], None] | None = None):
        if workers is not None and workers < 1:
            raise ConfigurationError(f"workers = {workers!r}: expected a whole number of at least 1")
        self.workers = workers or os.cpu_count() or 1
        self.scheduler = scheduler
        self.report = report or (lambda message: None)
        self.sent_bytes = 0  # what the studies on a cluster have sent to its workers, in all
        self._cluster = None
        self._client = None

    @property
    def local(self) -> bool:
        """True if tasks run in this process."""
        return self.scheduler is None and self.workers == 1

    def map(self, function: Callable[[System, Any], Any], ssp: str | Path, items: Sequence, unit: str = "task",
            description: str = "", progress: bool = True, files: Sequence[str] = ()) -> list:
        """``[function(system, item) for item in items]`` with ``system`` the SSP at ``ssp``; ``files``:
        the client paths of files the items name, which ``function`` finds through
        ``shipment.local_file`` wherever it runs."""
        items = list(items)
        with tqdm(total=len(items), unit=unit, desc=description, disable=not progress, leave=False) as bar:
            if self.local or len(items) <= 1:
                system, outcomes = loaded_system(ssp), []
                try:
                    for item in items:
                        outcomes.append(function(system, item))
                        bar.update()
                except KeyboardInterrupt:
                    raise _interrupted(len(outcomes), len(items), unit, "") from None
                return outcomes
            return self._map_on_dask(function, Path(ssp), items, bar, files, unit)

    def _map_on_dask(self, function, ssp: Path, items: list, bar, files: Sequence[str], unit: str) -> list:
        from distributed import as_completed

        client = self._connect()
        check_workers(client)
        parcels = [parcel(ssp, ssp.name), *(parcel(name) for name in dict.fromkeys(files))]
        # scattered with Dask's content hash as their keys: a rerun of the same files reuses them
        data = client.scatter([p.data for p in parcels])
        archive, *sent = [(p.name, p.digest, future) for p, future in zip(parcels, data)]
        size = max(1, math.ceil(len(items) / (TASKS_PER_WORKER * max(1, len(client.scheduler_info()["workers"])))))
        starts = range(0, len(items), size)
        futures = {client.submit(run_chunk, function, archive, sent, items[start:start + size], pure=False): start
                   for start in starts}
        outcomes: list = [None] * len(items)
        finished = 0
        try:
            for future in as_completed(futures):
                chunk = future.result()
                start = futures[future]
                outcomes[start:start + len(chunk)] = chunk
                finished += len(chunk)
                bar.update(len(chunk))
        except KeyboardInterrupt:  # Ctrl-C: the cluster stops working for this study at once
            client.cancel(list(futures), force=True)
            raise _interrupted(finished, len(items), unit, "; the others were cancelled on the cluster") from None
        except Exception as error:  # a worker died (KilledWorker) or the cluster went away
            raise SimulationError(f"a worker of the Dask cluster failed: {type(error).__name__}: {error}") from None
        self._count_sent(client, parcels, data)
        return outcomes

    def _count_sent(self, client, parcels, data) -> None:
        """Add to ``sent_bytes`` the study's files times the workers that hold them, and say so."""
        holders = client.who_has(data)
        sent = sum(len(p.data) * len(holders.get(future.key, ())) for p, future in zip(parcels, data))
        self.sent_bytes += sent
        self.report(f"sent {sent / 1e6:.3g} MB to the cluster: {', '.join(p.name for p in parcels)} "
                    f"({sum(len(p.data) for p in parcels) / 1e6:.3g} MB) to each worker that ran a case")

    def _connect(self):
        if self._client is None:
            from distributed import Client, LocalCluster

            if self.scheduler is None:
                self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                             dashboard_address=None)
            self._client = Client(self._cluster or self.scheduler)
            link = dashboard(self._client) if self.scheduler else None
            if link:
                self.report(f"Dask dashboard: {link}")
        return self._client

    def close(self) -> None:
        """Stop the local cluster, if one was started."""
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def __enter__(self) -> "Engine":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
