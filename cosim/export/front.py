"""What runs an FMU's Python: the front library each FMU has as its binary, and the interpreter
recorded for a host without Python (``resources/interpreter.txt``).

The front library (``fmu_runtime/front/``: ``front.c``, ``interpreter.c``, ``direct.c``, ``text.c``) is compiled
here with the system's C compiler against fmpy's FMI 2.0 headers; beside it goes pythonfmu's export
library. The interpreter's
record is what the interpreter itself answers to ``fmu_runtime/front/interpreter_query.py``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pythonfmu

from cosim.errors import ConfigurationError
from cosim.export.components import package_folder
from cosim.runtime.compiler import compile_library

FRONT_FOLDER = package_folder("fmu_runtime") / "front"
FRONT_SOURCES = tuple(FRONT_FOLDER / name for name in ("front.c", "interpreter.c", "direct.c", "text.c"))
# fmi2_states.h and runtime.h (with interpreter.c and text.c): the system FMUs' too
FRONT_HEADERS = (FRONT_FOLDER / "front.h", FRONT_FOLDER / "fmi2_states.h", FRONT_FOLDER / "runtime.h")
RUNTIME_SOURCES = tuple(FRONT_FOLDER / name for name in ("interpreter.c", "text.c"))
INTERPRETER_QUERY = FRONT_FOLDER / "interpreter_query.py"
EXPORT_LIBRARY = "pythonfmu-export.so"
EXPORT_SOURCE = Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64" / "libpythonfmu-export.so"


def interpreter_record(python: str | os.PathLike = sys.executable, requirements: tuple[str, ...] = (),
                       warn=None) -> str:
    """``resources/interpreter.txt`` for ``python``: what the front library loads in a host
    without Python (libpython, home, site-packages), asked of that interpreter itself.

    ``warn``: if given, an interpreter without a shared libpython is recorded as it is (the
    FMUs then run in Python hosts only, and a C host gets fmi2Fatal with the reason) and
    ``warn`` is called with the reason; otherwise that is an error.

    Raises:
        ConfigurationError: if ``python`` does not run, has no shared libpython (without
            ``warn``), or cannot import ``requirements``.
    """
    try:
        answer = subprocess.run([str(python), "-I", str(INTERPRETER_QUERY), *requirements], capture_output=True,
                                text=True, timeout=120)
    except OSError as error:
        raise ConfigurationError(f"--python {python}: cannot run it: {error}") from None
    fields = dict(line.split("=", 1) for line in answer.stdout.splitlines() if "=" in line)
    if answer.returncode or "version" not in fields:
        raise ConfigurationError(f"--python {python}: not a Python interpreter that answers "
                                 f"{INTERPRETER_QUERY.name}: {answer.stderr.strip() or answer.stdout.strip()}")
    if not fields.get("library"):
        reason = (f"--python {python}: Python {fields['version']} without a shared libpython (built without "
                  "--enable-shared): a host without Python could not load it")
        if warn is None:
            raise ConfigurationError(reason)
        warn(f"warning: {reason}; the FMUs run in Python hosts only (build with --python for another interpreter)")
    if fields.get("missing"):
        raise ConfigurationError(f"--python {python}: cannot import {fields['missing']}, which the FMUs need "
                                 f"(install them: {python} -m pip install {fields['missing']})")
    return "".join(f"{key}={fields[key]}\n" for key in ("executable", "library", "home", "path", "version"))


def compile_front(destination: Path, flags: tuple[str, ...] = ()) -> Path:
    """The front library, compiled against fmpy's FMI 2.0 headers (``flags``: more of the
    compiler's, such as the tests' sanitizers)."""
    return compile_library(FRONT_SOURCES, destination / "front.so", "the FMUs' front library", flags=flags,
                           libraries=["dl", "pthread"])
