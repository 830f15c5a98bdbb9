"""The Python a standalone FMU carries: a relocatable CPython of the build's interpreter.

``suspension build --standalone`` puts under each FMU's ``resources/python/``:

``lib/libpython3.X.so.1.0``
    the build interpreter's shared libpython, stripped of its symbols;
``lib/python3.X/``
    its standard library without what a model cannot import (tests, tkinter, idlelib,
    ensurepip, lib2to3, the static library of ``config-*``, ``__pycache__``), and
    ``lib-dynload`` without the modules of terminals, GUIs and databases (stripped);
``lib/python3.X/site-packages/``
    the third-party packages the model imports (numpy and ``numpy.libs`` for the plant and the
    road, nothing for the actuators and controllers), without their tests and headers;
``lib/*.so*``
    the shared libraries those binaries need that glibc does not provide (libz, libffi, libssl,
    ...), and ``libraries.txt``, the order in which the front library loads them (dependencies
    first) before libpython, so that the dynamic loader finds them by their SONAME;
``runtime.txt``
    the library and version, as paths relative to ``resources/python``.

Nothing of the build machine's paths is written: the front library resolves everything from where
the FMU was unpacked, and the binaries' RUNPATH and compiled-in prefix are rewritten in place, each
to a path of the same length (:func:`_scrubbed`; a distribution's ``/usr`` is left as it is).
:func:`oldest_glibc` reads the newest GLIBC symbol version any of the binaries asks for, which the
FMU's description states. The C++ runtime (libstdc++, libgcc_s) that pythonfmu's
export library needs is not carried: every system with a C++ tool has it, and a second copy in a
process is a hazard.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sysconfig
from dataclasses import dataclass, field
from importlib import import_module
from pathlib import Path

from cosim.errors import ConfigurationError
from cosim.export.elf import ElfError, runpaths, set_runpath

# What the standard library keeps out (folders, anywhere below it) and the lib-dynload modules left out.
STDLIB_EXCLUDED = {"site-packages", "test", "tests", "idlelib", "tkinter", "turtledemo", "ensurepip", "lib2to3",
                   "__pycache__", "pydoc_data"}
DYNLOAD_EXCLUDED = ("_tkinter", "readline", "_curses", "_dbm", "_gdbm", "nis", "_sqlite3", "_test", "xxlimited",
                    "_crypt", "_xxtestfuzz", "_ctypes_test", "ossaudiodev", "spwd")
PACKAGE_EXCLUDED = {"tests", "testing", "__pycache__", "include", "f2py", "doc", "_pyinstaller"}
PACKAGE_SUFFIXES_EXCLUDED = (".pyi", ".h", ".c", ".a", ".pxd", ".txt.in")
# The libraries of glibc itself, which every Linux provides.
GLIBC = {"libc.so.6", "libm.so.6", "libpthread.so.0", "libdl.so.2", "librt.so.1", "libutil.so.1", "libresolv.so.2",
         "libanl.so.1", "ld-linux-x86-64.so.2", "libmvec.so.1", "libBrokenLocale.so.1"}
CPP_RUNTIME = {"libstdc++.so.6", "libgcc_s.so.1"}  # see the module's description
ROOT = "resources/python"


@dataclass
class Runtime:
    """The files of a bundled runtime: name in the FMU -> source file, with its version and glibc."""

    version: str  # "3.11"
    release: str  # "3.11.7"
    files: dict[str, Path] = field(default_factory=dict)
    texts: dict[str, str] = field(default_factory=dict)

    def with_packages(self, packages: dict[str, Path]) -> "Runtime":
        """This runtime with the package folders ``packages`` (name -> folder) in its site-packages."""
        files = dict(self.files)
        site = f"{ROOT}/lib/python{self.version}/site-packages"
        for name, folder in packages.items():
            files.update(_package_files(folder, f"{site}/{name}"))
        return Runtime(self.version, self.release, files, dict(self.texts))


def is_elf(path: Path) -> bool:
    with open(path, "rb") as handle:
        return handle.read(4) == b"\x7fELF"


def _needed(path: Path) -> list[str]:
    """The NEEDED libraries of an ELF file (readelf)."""
    output = subprocess.run(["readelf", "-d", "-W", str(path)], capture_output=True, text=True, check=True).stdout
    return re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", output)


def _resolved(path: Path) -> dict[str, Path]:
    """SONAME -> the file the dynamic loader finds for each library ``path`` needs (ldd)."""
    output = subprocess.run(["ldd", str(path)], capture_output=True, text=True).stdout
    return {name: Path(target) for name, target in re.findall(r"^\s*(\S+) => (/\S+)", output, re.MULTILINE)}


def _package_files(folder: Path, prefix: str) -> dict[str, Path]:
    files = {}
    for path in sorted(folder.rglob("*")):
        parts = path.relative_to(folder).parts
        if path.is_file() and not PACKAGE_EXCLUDED.intersection(parts[:-1]) and \
                not path.name.endswith(PACKAGE_SUFFIXES_EXCLUDED) and not path.name.endswith(".pyc"):
            files[f"{prefix}/{'/'.join(parts)}"] = path
    return files


def python_runtime(staging: Path) -> Runtime:
    """The runtime of the interpreter running this build, its binaries stripped into ``staging``.

    Raises:
        ConfigurationError: for an interpreter without a shared libpython, or without readelf,
            ldd and strip (binutils) on the build machine.
    """
    for tool in ("readelf", "strip", "ldd"):
        if shutil.which(tool) is None:
            raise ConfigurationError(f"the standalone build needs {tool} (binutils, libc-bin) on this machine")
    version = sysconfig.get_python_version()
    library = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
    if not library.is_file() or ".so" not in library.name:
        raise ConfigurationError(f"the standalone FMUs carry the build interpreter's shared libpython, and this one "
                                 f"has none ({library}): build with a Python configured with --enable-shared")
    stdlib = Path(sysconfig.get_paths()["stdlib"])
    runtime = Runtime(version, sysconfig.get_config_var("py_version") or version)
    runtime.files[f"{ROOT}/lib/{library.name}"] = _stripped(library, staging)
    for path in sorted(stdlib.rglob("*")):
        parts = path.relative_to(stdlib).parts
        if not path.is_file() or STDLIB_EXCLUDED.intersection(parts) or parts[0].startswith("config-"):
            continue
        if parts[0] == "lib-dynload":
            if path.name.startswith(DYNLOAD_EXCLUDED):
                continue
            path = _stripped(path, staging)
        elif path.suffix == ".pyc":
            continue
        elif path.name.startswith("_sysconfigdata"):  # the build's paths, data that nothing here reads
            path = _relocated_text(path, staging)
        runtime.files[f"{ROOT}/lib/python{version}/{'/'.join(parts)}"] = path
    return runtime


def _stripped(path: Path, staging: Path) -> Path:
    """A copy of the binary ``path`` without its symbols and without the build's prefix (see _scrubbed)."""
    target = staging / "stripped" / path.name
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(path, target)
    subprocess.run(["strip", "--strip-unneeded", str(target)], check=True, capture_output=True)
    return _scrubbed(target)


def _relocated_text(path: Path, staging: Path) -> Path:
    """A copy of the text file ``path`` with the build interpreter's prefix written as the FMU's
    folder of its Python, ``resources/python``."""
    target = staging / "relocated" / path.name
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(path.read_text().replace(sysconfig.get_config_var("prefix"), ROOT))
    return target


SYSTEM_PREFIXES = ("/usr", "/usr/local", "/")  # a distribution's: every machine has them, nothing to hide


def neutral_prefix(prefix: str) -> str:
    """What the build's ``prefix`` is written as in the binaries: a path of the same length that
    names nothing (``/____________________/3.11.7``). Its last component stays, because the
    linker shares the tails of equal strings: PY_VERSION ("3.11.7") is the tail of pyenv's
    prefix in libpython, and overwriting it would leave ``sys.version`` without its number."""
    head, _, last = prefix.rstrip("/").rpartition("/")
    return f"/{'_' * (len(head) - 1)}/{last}" if len(head) > 1 else prefix


def _scrubbed(path: Path) -> Path:
    """``path`` without the build interpreter's prefix, edited in place and never in length: its
    RUNPATH (which pyenv points at its prefix, and which the front library does not need: it loads
    the libraries a runtime needs itself, libraries.txt) becomes "$ORIGIN", and every other
    occurrence of the prefix (libpython's compiled-in default, which the front library never
    lets it use: it always sets PYTHONHOME) the same-length :func:`neutral_prefix`. A
    distribution's prefix (``/usr``) is every machine's: nothing of it is rewritten.

    Raises:
        ConfigurationError: for a binary whose RUNPATH names the prefix but is too short for
            "$ORIGIN" (an interpreter this build cannot relocate).
    """
    prefix = sysconfig.get_config_var("prefix").rstrip("/") or "/"
    if prefix in SYSTEM_PREFIXES:
        return path
    data = bytearray(path.read_bytes())
    size = len(data)
    try:
        if any(entry.startswith(prefix) for entry in runpaths(bytes(data))):
            set_runpath(data, "$ORIGIN")
    except ElfError as error:
        raise ConfigurationError(f"cannot relocate {path.name} of the Python at {prefix}: {error}; build the "
                                 "standalone FMUs with a Python installed under a longer prefix (pyenv's)") from None
    data = data.replace(prefix.encode(), neutral_prefix(prefix).encode())
    if len(data) != size:  # an in-place edit that moved anything would corrupt the binary
        raise ConfigurationError(f"relocating {path.name} changed its length ({size} -> {len(data)} bytes)")
    path.write_bytes(bytes(data))
    return path


def with_system_libraries(runtime: Runtime) -> Runtime:
    """The runtime with the libraries its binaries need beyond glibc, the C++ runtime and what it
    carries itself, and ``libraries.txt``, their loading order (dependencies first)."""
    files, carried = dict(runtime.files), {Path(name).name for name in runtime.files}
    wanted: dict[str, Path] = {}
    queue = [path for path in files.values() if is_elf(path)]
    while queue:
        for soname, target in _resolved(queue.pop()).items():
            if soname in GLIBC or soname in CPP_RUNTIME or soname in carried or soname in wanted:
                continue
            wanted[soname] = target
            queue.append(target)
    order, placed = [], set()

    def place(soname: str) -> None:
        if soname in placed:
            return
        placed.add(soname)
        for dependency in _needed(wanted[soname]):
            if dependency in wanted:
                place(dependency)
        order.append(soname)
    for soname in sorted(wanted):
        place(soname)
    for soname in order:
        files[f"{ROOT}/lib/{soname}"] = wanted[soname]
    texts = {**runtime.texts, f"{ROOT}/libraries.txt": "".join(f"lib/{soname}\n" for soname in order)}
    return Runtime(runtime.version, runtime.release, files, texts)


def runtime_text(runtime: Runtime) -> str:
    """``resources/python/runtime.txt``: what the front library loads, relative to its folder."""
    library = next(name for name in runtime.files if re.fullmatch(rf"{ROOT}/lib/libpython[^/]*\.so[.\d]*", name))
    return (f"library={library[len(ROOT) + 1:]}\nhome=.\npath=lib/python{runtime.version}/site-packages\n"
            f"version={runtime.version}\nrelease={runtime.release}\n")


def oldest_glibc(binaries: list[Path]) -> str:
    """The newest GLIBC_2.N symbol version any of ``binaries`` needs: the oldest glibc that runs them."""
    newest = (2, 0)
    for path in binaries:
        output = subprocess.run(["readelf", "-V", "-W", str(path)], capture_output=True, text=True).stdout
        for major, minor in re.findall(r"Name: GLIBC_(\d+)\.(\d+)", output):
            newest = max(newest, (int(major), int(minor)))
    return f"{newest[0]}.{newest[1]}"


def carried_runtime(requirements: tuple[str, ...], runtime: Runtime,
                    binaries: list[Path]) -> tuple[dict[str, Path], dict[str, str], str]:
    """(files, texts, the model description's note) of the Python a standalone FMU carries under
    ROOT: ``runtime`` with the packages ``requirements`` names and the libraries all of it needs;
    ``binaries``, the FMU's own (front library, export library, system FMU), count for its glibc."""
    packages = {}
    for name in requirements:
        folder = Path(import_module(name).__file__).parent
        packages[name] = folder
        if (folder.parent / f"{name}.libs").is_dir():  # the wheel's own shared libraries (auditwheel)
            packages[f"{name}.libs"] = folder.parent / f"{name}.libs"
    packed = with_system_libraries(runtime.with_packages(packages))
    texts = {**packed.texts, f"{ROOT}/runtime.txt": runtime_text(packed)}
    elf = [path for path in packed.files.values() if path.suffix != ".py" and is_elf(path)]
    glibc = oldest_glibc([*binaries, *elf])
    carries = " and ".join([f"CPython {runtime.release}", *requirements])
    note = (f"Standalone: carries {carries} in resources/python, needs no Python on the target; "
            f"linux64, glibc {glibc} or newer")
    return packed.files, texts, note
