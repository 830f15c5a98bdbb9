"""What the build reads, said by the build itself: a make rule of every file it depends on.

``suspension build --dependencies fmus/.built`` writes ``fmus/.built.d``, the rule
``fmus/.built: FILE ...`` over everything the build read: the Python code each FMU carries
(pythonfmu's slave modules and the project's packages), their data files, the front library's
source and pythonfmu's export library, the SSP sources (the SSDs, ``components.toml``, every
``.ssv`` and the folders that hold them, so that a new configuration counts too) and the build's
own modules. The Makefile includes it, so that editing any of them, and nothing else, makes the
next ``make`` rebuild (a list written by hand in the Makefile went stale). Each file also gets an
empty rule of its own, so that deleting one rebuilds instead of stopping make.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Iterable

from cosim.export.components import COMPONENTS, PROJECT_PACKAGES, package_folder
from cosim.files import atomic_output
from cosim.paths import CENTRAL_FOLDER

# The project's packages whose modules the build runs; the command line, the analyses and the
# report are loaded beside it but do not shape the FMUs.
_BUILD_PACKAGES = ("cosim", *PROJECT_PACKAGES)
_NOT_THE_BUILD = ("cosim.cli", "cosim.analysis", "cosim.report")


def ssp_inputs(source: Path) -> list[Path]:
    """The SSP sources the archive is packed from, and the folders that list them."""
    parameters, central = source / "parameters", source / CENTRAL_FOLDER
    folders = [source, parameters, *sorted(p for p in parameters.iterdir() if p.is_dir())]
    if central.is_dir():
        folders += [central, *sorted(p for p in central.iterdir() if p.is_dir())]
    files = [*sorted(source.glob("*.ssd")), *sorted(source.glob("*.toml")), *sorted(parameters.glob("*/*.ssv")),
             *sorted(central.glob("*/*.ssv"))]
    return folders + files


def build_modules() -> list[Path]:
    """The files of the project's modules loaded in this process that the build runs."""
    roots = [package_folder(name) for name in _BUILD_PACKAGES]
    files = []
    for name, module in list(sys.modules.items()):
        path = getattr(module, "__file__", None)
        if not path or name.startswith(_NOT_THE_BUILD) or not name.split(".")[0] in _BUILD_PACKAGES:
            continue
        resolved = Path(path).resolve()
        if any(resolved.is_relative_to(root) for root in roots):
            files.append(resolved)
    return sorted(set(files))


def build_inputs(source: Path, read: Iterable[Path] = ()) -> list[Path]:
    """Every file and folder the build reads: ``read`` (what the FMUs carry, said by the build),
    the components' data files, the SSP sources at ``source`` and the build's own modules."""
    inputs = set(read)
    for component in COMPONENTS:
        inputs.update(path for path, _ in component.data_files())
    inputs.update(ssp_inputs(source))
    inputs.update(build_modules())
    return sorted(Path(path).resolve() for path in inputs)


def write_rule(target: str, inputs: Iterable[Path]) -> Path:
    """Write ``target.d``: the make rule of ``target`` over ``inputs`` (relative to the working
    folder where they lie inside it, as make names them), and an empty rule for each."""
    here = Path.cwd().resolve()
    names = [_make_name(os.path.relpath(path, here) if path.is_relative_to(here) else str(path)) for path in inputs]
    lines = [f"{_make_name(target)}: \\", *(f" {name} \\" for name in names[:-1]), f" {names[-1]}" if names else "", ""]
    lines += [f"{name}:" for name in names]
    path = Path(f"{target}.d")
    with atomic_output(path) as partial:
        partial.write_text("\n".join(lines) + "\n")
    return path


def _make_name(name: str) -> str:
    """``name`` as make reads it in a rule (spaces, '#', '$' and ':' escaped)."""
    return name.replace("$", "$$").replace("#", "\\#").replace(" ", "\\ ").replace(":", "\\:")
