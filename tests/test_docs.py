"""The documentation: the site builds with no broken link and no page outside its navigation, and
every example in it and in the README runs (issue 41).

The examples are the fenced ``python`` and ``sh`` blocks of README.md and docs/*.md. Each runs in
a folder of its own whose ``fmus`` is the built one, a Python block with this interpreter, a shell
block with bash -e and the project's ``.venv/bin`` first on PATH; it must exit 0. A block that
cannot run here is marked on the line before it with ``<!-- not run: REASON -->``, and is
reported skipped with its reason.

The worked example of docs/developing.md (a controller FMU added end to end) changes the project:
its blocks, marked ``<!-- worked example[: file PATH | append PATH | components] -->``, are done
in order in a copy of the project (a file written, a file appended to, a line added to the
build's registry, a block run), which is then built and run (:func:`test_the_worked_example`).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from conftest import FMUS, REPOSITORY

PAGES = [REPOSITORY / "README.md", *sorted((REPOSITORY / "docs").glob("*.md"))]
NOT_RUN = re.compile(r"<!--\s*not run:\s*(.+?)\s*-->")
WORKED = re.compile(r"<!--\s*worked example(?::\s*(file|append|components)\s*(\S*))?\s*-->")
FENCE = re.compile(r"^```(\w*)\s*$")


@dataclass(frozen=True)
class Example:
    page: Path
    line: int  # of its opening fence, 1-based
    language: str
    code: str
    not_run: str | None  # the reason, for a block marked not to run
    worked: tuple[str, str] | None = None  # the worked example's step: (what, its path), ("run", "")

    def __str__(self) -> str:
        return f"{self.page.relative_to(REPOSITORY)}:{self.line}"


def examples(page: Path) -> list[Example]:
    """The page's python and sh blocks, and its worked example's blocks of any language, in order."""
    found, lines = [], page.read_text().splitlines()
    k = 0
    while k < len(lines):
        opening = FENCE.match(lines[k])
        if not opening:
            k += 1
            continue
        end = next(j for j in range(k + 1, len(lines)) if lines[j].startswith("```"))
        code = "\n".join(lines[k + 1:end]) + "\n"
        worked = WORKED.search(lines[k - 1]) if k else None
        if worked:
            found.append(Example(page, k + 1, opening[1], code, None, (worked[1] or "run", worked[2] or "")))
        elif opening[1] in ("python", "sh", "bash"):
            marked = NOT_RUN.search(lines[k - 1]) if k else None
            found.append(Example(page, k + 1, "python" if opening[1] == "python" else "sh", code,
                                 marked[1] if marked else None))
        k = end + 1
    return found


EVERY = [example for page in PAGES for example in examples(page)]
EXAMPLES = [example for example in EVERY if example.worked is None]
WORKED_EXAMPLE = [example for example in EVERY if example.worked is not None]


def test_the_collector_finds_the_examples_and_the_marks():
    """The collector's own check: the README's two blocks that run, and its marked one."""
    readme = [e for e in EXAMPLES if e.page.name == "README.md"]
    assert [(e.language, e.not_run is None) for e in readme] == [("sh", False), ("sh", True), ("python", True)]
    assert len([e for e in EXAMPLES if e.not_run is None]) >= 6, [str(e) for e in EXAMPLES]


@pytest.mark.parametrize("example", EXAMPLES, ids=str)
def test_every_example_runs(built, example, tmp_path):
    if example.not_run:
        pytest.skip(f"marked not run: {example.not_run}")
    (tmp_path / "fmus").symlink_to(FMUS, target_is_directory=True)
    environment = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
                   "SUSPENSION_PROJECT": str(REPOSITORY), "MPLBACKEND": "Agg"}
    command = [sys.executable, "-c", example.code] if example.language == "python" else ["bash", "-e", "-c",
                                                                                           example.code]
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=900, env=environment)
    assert done.returncode == 0, f"{example}:\n{example.code}\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}"


def test_the_site_builds_with_no_broken_link(built, tmp_path):
    """mkdocs build --strict: a broken link, a page outside the navigation or a docstring that
    mkdocstrings cannot render fails it (the docs extra, which make test installs)."""
    mkdocs = Path(sys.executable).with_name("mkdocs")
    assert mkdocs.is_file(), "no mkdocs: pip install -e '.[docs]' (make test installs it)"
    done = subprocess.run([str(mkdocs), "build", "--strict", "--site-dir", str(tmp_path / "site")], cwd=REPOSITORY,
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    built = {p.relative_to(tmp_path / "site").as_posix() for p in (tmp_path / "site").rglob("index.html")}
    assert {"index.html", "whole-car/index.html", "other-tools/index.html", "api/index.html"} <= built, sorted(built)
    assert "cosim.runtime.master.simulate" in (tmp_path / "site" / "api" / "index.html").read_text()
    figure = tmp_path / "site" / "figures" / "step-response.png"  # drawn by the build from the FMUs
    assert figure.read_bytes()[:4] == b"\x89PNG" and 'src="figures/step-response.png"' in (
        tmp_path / "site" / "index.html").read_text()


def _copy_of_the_project(target: Path) -> Path:
    """The project's tracked files (git ls-files), without its build output, at ``target``."""
    import shutil

    listed = subprocess.run(["git", "ls-files", "-z"], cwd=REPOSITORY, capture_output=True, text=True, check=True)
    for name in filter(None, listed.stdout.split("\0")):
        source = REPOSITORY / name
        if source.is_file():
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target / name)
    return target


def test_the_worked_example(built, tmp_path):
    """docs/developing.md's controller FMU added end to end, every step as the page gives it, in a
    copy of the project whose packages the copy's commands import (PYTHONPATH): the build makes
    the new FMU and its configuration, validate finds no problem, and the run holds the law (the
    page's last block checks it against the run's own outputs)."""
    kinds = [e.worked[0] for e in WORKED_EXAMPLE]
    assert kinds.count("file") >= 3 and "components" in kinds and kinds[-1] == "run", kinds
    project = _copy_of_the_project(tmp_path / "project")
    environment = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
                   "PYTHONPATH": str(project), "SUSPENSION_PROJECT": str(project), "MPLBACKEND": "Agg"}
    for example in WORKED_EXAMPLE:
        what, path = example.worked
        if what == "file":
            (project / path).parent.mkdir(parents=True, exist_ok=True)
            (project / path).write_text(example.code)
        elif what == "append":
            with open(project / path, "a") as target:
                target.write(example.code)
        elif what == "components":
            registry = project / "cosim" / "export" / "components.py"
            text = registry.read_text()
            assert "\n)\nMODELS = " in text, "the registry's COMPONENTS no longer ends as the page says"
            registry.write_text(text.replace("\n)\nMODELS = ", "\n" + example.code.rstrip("\n") + "\n)\nMODELS = ", 1))
        else:
            command = ([sys.executable, "-c", example.code] if example.language == "python"
                       else ["bash", "-e", "-c", example.code])
            done = subprocess.run(command, cwd=project, capture_output=True, text=True, timeout=900, env=environment)
            assert done.returncode == 0, f"{example}:\n{example.code}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    assert (project / "fmus" / "BodyVelocityController.fmu").is_file()
    assert "the law held at every step" in done.stdout, done.stdout
