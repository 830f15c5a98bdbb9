"""The one way the project compiles C: the master's step engine, the FMUs' front library, the
system FMU.

Every library is built by the system's C compiler (``$CC``, else gcc) with one set of flags:
optimised, position-independent, warnings on, and every symbol hidden but those a source marks
``visibility("default")`` (the FMI functions, the engine's ``run``), so that a host that loads
several of our libraries with RTLD_GLOBAL binds none to another's. One error for a missing
compiler and one for a source that does not compile, each naming what was being built.
"""

from __future__ import annotations

import os
import platform
import shutil
import subprocess
from pathlib import Path
from typing import Sequence

import fmpy

from cosim.errors import ConfigurationError

FLAGS = ("-O2", "-Wall", "-Wno-format-truncation", "-shared", "-fPIC", "-fvisibility=hidden")
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"  # FMI 2.0's, as fmpy ships them


def compiler() -> str:
    """The C compiler to use: ``$CC``, else gcc."""
    return os.environ.get("CC") or "gcc"


def have_compiler() -> bool:
    """Whether the C compiler can be run here."""
    name = compiler()
    return os.access(name, os.X_OK) if os.sep in name else shutil.which(name) is not None


def machine_tag() -> str:
    """What a compiled library is for: the processor and the C library (``x86_64-glibc2.36``)."""
    libc, version = platform.libc_ver()
    return f"{platform.machine()}-{libc or 'libc'}{version}"


def compile_library(sources: Sequence[Path], target: Path, what: str, includes: Sequence[Path] = (),
                    flags: Sequence[str] = (), libraries: Sequence[str] = ()) -> Path:
    """Compile ``sources`` into the shared library ``target``; ``what`` names it in the errors
    ("the master's step engine"); ``flags``: more of the compiler's (the tests' sanitizers).

    Raises:
        ConfigurationError: without a C compiler, or if a source does not compile.
    """
    command = [compiler(), *FLAGS, *flags, f"-I{FMI_HEADERS}", *(f"-I{folder}" for folder in includes),
               *map(str, sources), "-o", str(target), *(f"-l{name}" for name in libraries)]
    try:
        subprocess.run(command, check=True, capture_output=True, text=True)
    except (FileNotFoundError, PermissionError):
        raise ConfigurationError(f"no C compiler {compiler()!r} to build {what}: install gcc, or name one with "
                                 "the environment variable CC") from None
    except subprocess.CalledProcessError as error:
        raise ConfigurationError(f"compiling {what} ({', '.join(Path(s).name for s in sources)}) failed:\n"
                                 f"{error.stderr}") from None
    return target
