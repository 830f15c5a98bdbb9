"""What an FMU's front library needs to load this interpreter into a host without Python.

Run by ``suspension build`` on the interpreter the FMUs are built for (the result is
``resources/interpreter.txt``), and by the front library on the interpreter named by
SUSPENSION_FMU_PYTHON. Prints ``key=value`` lines: executable, library (libpython), home
(PYTHONHOME), path (the site-packages, PYTHONPATH), version; and ``missing=`` with the
modules named on the command line (``@FILE``: those of a requirements file, a name a
line) that do not import. Standard library only.
"""

import importlib
import os
import site
import sys
import sysconfig


def library() -> str:
    """The shared libpython, or "" for an interpreter built without one."""
    folder = sysconfig.get_config_var("LIBDIR") or ""
    for name in (sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LDLIBRARY")):
        if name and ".so" in name:
            candidate = os.path.join(folder, name)
            if os.path.isfile(candidate):
                return os.path.realpath(candidate)
    return ""


def main() -> None:
    modules = []
    for argument in sys.argv[1:]:
        if argument.startswith("@"):
            with open(argument[1:], encoding="utf-8") as requirements:
                modules += [line.split("#")[0].strip() for line in requirements if line.split("#")[0].strip()]
        else:
            modules.append(argument)
    missing = []
    for module in modules:
        try:
            importlib.import_module(module)
        except Exception:  # any failure to import makes the interpreter unusable for the FMU
            missing.append(module)
    print(f"executable={sys.executable}")
    print(f"library={library()}")
    print(f"home={sys.base_prefix}")
    print(f"path={os.pathsep.join(p for p in site.getsitepackages() if os.path.isdir(p))}")
    print(f"version={sys.version_info.major}.{sys.version_info.minor}")
    print(f"missing={' '.join(missing)}")


if __name__ == "__main__":
    main()
