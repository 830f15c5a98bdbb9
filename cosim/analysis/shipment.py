"""What a study sends to the workers of a Dask cluster: the system itself, not a path to it.

A worker on another machine shares nothing of the client's file system, so the engine
(cosim.analysis.parallel) sends the SSP archive's bytes once per study, scattered to the
cluster under a key of their content (Dask's ``Client.scatter``, which hashes the data: a
second study of the same archive reuses what the workers hold), and every task names the
archive by its SHA-256. Each worker process unpacks an archive once, into a temporary folder of
its own, and keeps the loaded system by that digest, as :func:`parallel.loaded_system` keeps a
file by its path. A file a case refers to by a path of the client (a CSV road) travels the same
way, and :func:`local_file` gives the case the worker's copy.

Before the cases, :func:`check_workers` asks every worker which version of the project's
package it runs; one without it, or with another version than the client's, stops the study
with one message naming it.
"""

from __future__ import annotations

import atexit
import contextlib
import contextvars
import hashlib
import importlib.metadata
import os
import shutil
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

from cosim.errors import ConfigurationError
from cosim.runtime.system import System, load_system
from fmu_runtime import __version__

DISTRIBUTION = "active-suspension"  # the project's distribution, as pip installs it on a worker
INSTALL = "pip install 'active-suspension[analysis]' (from the wheel of the client's version)"


@dataclass(frozen=True)
class Parcel:
    """One file of a study as it travels: its name on the client, its digest and its bytes (on the
    client) or their future (in a task's arguments, resolved by Dask to the bytes on the worker)."""

    name: str
    digest: str
    data: Any


def parcel(path: str | Path, name: str | None = None) -> Parcel:
    """The file at ``path`` as a parcel named ``name`` (default: the path as given)."""
    data = Path(path).read_bytes()
    return Parcel(str(path) if name is None else name, hashlib.sha256(data).hexdigest(), data)


# -- on a worker ---------------------------------------------------------------------------------

# A worker may run several tasks at once, one a thread (``dask worker ADDRESS`` starts a thread per
# core): what a process keeps is taken under a lock, every file is written by its writer to a name
# of its own and moved into place whole, and the client names a task's files resolve to are the
# task's own (a context variable: each thread has its own).
_SYSTEMS: dict[str, System] = {}  # SSP digest -> the system loaded from it in this process
_FILES: dict[str, str] = {}  # file digest -> its copy in this process's folder
_LOCAL_NAMES: contextvars.ContextVar[dict[str, str]] = contextvars.ContextVar("local_names", default={})
_FOLDER: list[Path] = []
_LOCK = threading.RLock()


def _own_folder() -> Path:
    """This process's folder for what studies send it (removed when the process ends)."""
    with _LOCK:
        if not _FOLDER:
            _FOLDER.append(Path(tempfile.mkdtemp(prefix=f"suspension-worker-{os.getpid()}-")))
            atexit.register(shutil.rmtree, _FOLDER[0], True)
        return _FOLDER[0]


def _stored(digest: str, data: bytes, suffix: str) -> Path:
    """``data`` written once into this process's folder under its digest (checked): each writer
    writes a file of its own and moves it into place, so a reader never sees a part of it."""
    if hashlib.sha256(data).hexdigest() != digest:
        raise ConfigurationError(f"a file sent to this worker does not match its digest {digest[:12]}: damaged "
                                 "on the way")
    path = _own_folder() / f"{digest}{suffix}"
    if not path.is_file():
        handle, partial = tempfile.mkstemp(dir=path.parent, prefix=f".{digest[:16]}.", suffix=".partial")
        try:
            with os.fdopen(handle, "wb") as file:
                file.write(data)
            os.replace(partial, path)
        finally:
            if os.path.exists(partial):
                os.unlink(partial)
    return path


def shipped_system(archive: Parcel) -> System:
    """The system of the SSP ``archive`` (its bytes resolved), loaded once per process and digest."""
    with _LOCK:
        system = _SYSTEMS.get(archive.digest)
        if system is None:
            system = _SYSTEMS[archive.digest] = load_system(_stored(archive.digest, archive.data, ".ssp"))
            atexit.register(system.close)
        return system


@contextlib.contextmanager
def received(files: Iterable[Parcel]):
    """Within it, :func:`local_file` maps each parcel's client name to this process's copy, for
    this task (this thread) only."""
    names = dict(_LOCAL_NAMES.get())
    for item in files:
        with _LOCK:
            if item.digest not in _FILES:
                _FILES[item.digest] = str(_stored(item.digest, item.data, Path(item.name).suffix))
        names[item.name] = _FILES[item.digest]
    token = _LOCAL_NAMES.set(names)
    try:
        yield
    finally:
        _LOCAL_NAMES.reset(token)


def local_file(name: str) -> str:
    """The copy of the client's file ``name`` sent with the running study, or ``name`` itself (in
    the client's own process, or for a file the study did not send)."""
    return _LOCAL_NAMES.get().get(name, name)


# -- on the client -------------------------------------------------------------------------------

def client_version() -> str:
    """The version of the project's package this process runs."""
    try:
        return importlib.metadata.version(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:  # run from a checkout that is not installed
        return __version__


def check_workers(client) -> None:
    """Ask every worker of ``client``'s cluster for its version of the project's package (a
    standard-library call, so that a worker without the package can answer too).

    Raises:
        ConfigurationError: naming every worker that lacks the package or runs another version.
    """
    answers: Mapping[str, Any] = client.run(importlib.metadata.version, DISTRIBUTION, on_error="return")
    ours, problems = client_version(), []
    for worker, answer in sorted(answers.items()):
        if isinstance(answer, BaseException):
            problems.append(f"worker {worker} lacks the package {DISTRIBUTION} ({type(answer).__name__}: {answer})")
        elif answer != ours:
            problems.append(f"worker {worker} runs {DISTRIBUTION} {answer}, the client {ours}")
    if problems:
        raise ConfigurationError(f"{'; '.join(problems)}: install the client's version on every worker, "
                                 f"{INSTALL}; the study has not started", tuple(problems))


def dashboard(client) -> str | None:
    """The link to the cluster's dashboard, None when its scheduler has none."""
    try:
        return client.dashboard_link
    except (KeyError, AttributeError, TypeError):  # the scheduler runs without the dashboard service
        return None
