"""The package's architecture: dependencies point one way, and each layer imports only what it needs.

The layers, lowest first (a module may import from its own package and from layers below):

    fmu_runtime                       what every FMU carries
    plant, actuator, controller       the components (each on its own)
    cosim.errors, .files, .paths      the host side's foundation (in this order)
    cosim.runtime                     SSP, parameters, instances, master, results
    cosim (its __init__)              re-exports the runtime's entry points
    cosim.export | cosim.analysis      side by side: neither imports the other
    cosim.report
    cosim.cli

Every import statement counts, at module level or inside a function. Importing any module of
``cosim`` runs the package's ``__init__``, which is why that may import the runtime only.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from graphlib import CycleError, TopologicalSorter
from pathlib import Path

import pytest

from conftest import REPOSITORY, SSP

PACKAGES = ("fmu_runtime", "plant", "actuator", "controller", "cosim")
# (layer, rank): equal ranks are siblings that must not import each other.
LAYERS = {"fmu_runtime": 0, "plant": 1, "actuator": 1, "controller": 1, "cosim.errors": 2, "cosim.files": 2.1,
          "cosim.paths": 2.2, "cosim.runtime": 3, "cosim": 4, "cosim.export": 5, "cosim.analysis": 5,
          "cosim.report": 6, "cosim.cli": 7}
# The only dependencies imported inside functions, outside the CLI's handlers: heavy and
# needed by one feature each (LTI models, parallel sweeps, Parquet, libcosim, the report's container FMU).
OPTIONAL = ("control", "distributed", "dask", "pyarrow", "libcosimpy", "fmu_manipulation_toolbox", "mkdocs")


def module_name(root: Path, path: Path) -> str:
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer(module: str) -> str:
    """The layer of a project module: the longest key of LAYERS that is it or a package of it."""
    candidates = [key for key in LAYERS if module == key or module.startswith(key + ".")]
    return max(candidates, key=len)


def imports(root: Path) -> dict[str, list[tuple[str, int, bool]]]:
    """Project module -> the project modules it imports: (name, line, inside a function)."""
    modules = {module_name(root, path): path for package in PACKAGES for path in (root / package).rglob("*.py")}
    found = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(), str(path))
        in_function = {id(node) for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
                       for node in ast.walk(f)}
        edges = []
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                # "from cosim import files" imports the module cosim.files; "from cosim import simulate", cosim
                targets = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module
                           for a in node.names]
            else:
                continue
            for target in targets:
                if target.split(".")[0] in PACKAGES:
                    edges.append((target, node.lineno, id(node) in in_function))
        found[name] = edges
    return found


def violations(root: Path) -> list[str]:
    """Every import that points up or sideways, and every import cycle."""
    graph, problems = imports(root), []
    for module, edges in graph.items():
        for target, line, _ in edges:
            here, there = layer(module), layer(target)
            if here == there:
                continue
            if LAYERS[there] >= LAYERS[here]:
                problems.append(f"{module}:{line} imports {target}: {there} is not below {here}")
    try:
        TopologicalSorter({m: {t for t, _, _ in edges if t in graph and t != m} for m, edges in graph.items()}
                          ).prepare()
    except CycleError as cycle:
        problems.append(f"import cycle: {' -> '.join(cycle.args[1])}")
    return problems


def test_every_import_points_down_and_none_closes_a_cycle():
    assert violations(REPOSITORY) == []


def test_the_check_finds_an_upward_import_a_sideways_one_and_a_cycle(tmp_path):
    for package in PACKAGES:
        (tmp_path / package).mkdir()
        (tmp_path / package / "__init__.py").write_text("")
    for folder in ("runtime", "analysis", "export"):
        (tmp_path / "cosim" / folder).mkdir()
        (tmp_path / "cosim" / folder / "__init__.py").write_text("")
    (tmp_path / "cosim" / "runtime" / "master.py").write_text(
        "def simulate():\n    from cosim.analysis.linear import LinearModel\n")
    (tmp_path / "cosim" / "analysis" / "linear.py").write_text("from cosim.export import registry\n")
    (tmp_path / "cosim" / "runtime" / "a.py").write_text("import cosim.runtime.b\n")
    (tmp_path / "cosim" / "runtime" / "b.py").write_text("from cosim.runtime import a\n")
    found = violations(tmp_path)
    assert any(p.startswith("cosim.runtime.master:2 imports cosim.analysis.linear") for p in found), found
    assert any(p.startswith("cosim.analysis.linear:1 imports cosim.export") for p in found), found
    assert any(p.startswith("import cycle:") and "cosim.runtime.a" in p for p in found), found


def test_imports_inside_functions_are_for_optional_dependencies_or_the_cli_handlers():
    """Below the CLI, a function imports only a heavy optional dependency; the CLI's handlers
    import what they run, so that parsing (--help) imports none of it. A package's module-level
    ``__getattr__`` (PEP 562) imports the entry points it re-exports on first use."""
    lazy = []
    for path in (REPOSITORY / "cosim").rglob("*.py"):
        if path.parent.name == "cli":
            continue
        tree = ast.parse(path.read_text())
        re_exports = {id(f) for f in tree.body if path.name == "__init__.py" and isinstance(f, ast.FunctionDef)
                      and f.name == "__getattr__"}
        for function in ast.walk(tree):
            if isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)) and id(function) not in re_exports:
                for node in ast.walk(function):
                    if isinstance(node, (ast.Import, ast.ImportFrom)):
                        names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module]
                        lazy += [f"{path.relative_to(REPOSITORY)}:{node.lineno} {n}" for n in names
                                 if n.split(".")[0] not in OPTIONAL]
    assert lazy == []


def run_python(code: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def test_the_runtime_runs_without_the_analysis_stack(built, tmp_path):
    """With python-control, Dask, pyarrow, matplotlib and libcosim made unimportable, the runtime
    loads the SSP and co-simulates, and none of them was asked for."""
    done = run_python(f"""
        import sys
        BLOCKED = {OPTIONAL + ("matplotlib",)!r}
        asked = []

        class Block:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in BLOCKED:
                    asked.append(name)
                    raise ImportError(f"{{name}} is blocked")

        sys.meta_path.insert(0, Block())
        from cosim import load_system, simulate
        with load_system({str(SSP)!r}) as system:
            result = simulate(system, "thesis-ch4-initial", stop_time=0.2)
        print(result["plant.body.z"][-1], asked)
        """, tmp_path)
    assert done.returncode == 0, done.stderr
    value, asked = done.stdout.split(" ", 1)
    assert float(value) > 0.0 and asked.strip() == "[]"


def test_a_command_that_needs_a_missing_part_of_the_analysis_stack_says_so(built, tmp_path):
    done = run_python(f"""
        import sys

        class Block:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] == "control":
                    raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)

        sys.meta_path.insert(0, Block())
        from cosim.cli import main
        sys.exit(main(["describe", "--ssp", {str(SSP)!r}, "--configuration", "passive"]))
        """, tmp_path)
    assert done.returncode == 2 and not done.stdout, done.stderr
    assert done.stderr.startswith("error: 'suspension describe' needs control, which is not installed: it is part "
                                  "of the analysis stack, pip install 'active-suspension[analysis]'"), done.stderr


def test_plotting_leaves_the_matplotlib_backend_alone(built, tmp_path):
    """A notebook user's backend survives importing the plots and saving a figure."""
    done = run_python(f"""
        import sys
        import matplotlib
        matplotlib.use("svg")
        from cosim import load_system, simulate
        from cosim.report.plots import plot_overview, save_figure
        with load_system({str(SSP)!r}) as system:
            save_figure(plot_overview(simulate(system, "passive", stop_time=0.2)), "overview.png")
        print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules)
        """, tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["svg", "False"]
    assert (tmp_path / "overview.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("folder", ["cosim", "cosim/runtime", "cosim/export", "cosim/analysis", "cosim/report",
                                    "cosim/cli", "fmu_runtime", "plant", "actuator", "controller", "ssp", "tests"])
def test_every_folder_says_what_is_in_it(folder):
    readme = REPOSITORY / folder / "README.md"
    assert readme.is_file(), f"{folder} has no README.md"
    modules = sorted(p.name for p in (REPOSITORY / folder).glob("*.py") if p.name != "__init__.py")
    missing = [m for m in modules if m not in readme.read_text()]
    assert missing == [], f"{folder}/README.md does not mention {missing}"
