"""The standalone FMUs: each carries its own Python and runs on a machine without any (issue 25).

Built once per session (``suspension build --standalone``, cosim.export.standalone) into a
folder of the session. Another machine is simulated by a private mount namespace in which every
Python of this one is hidden (pyenv, the project's venv, Debian's executables, library folders
and libpython): the C host of tests/hosts runs each FMU from a bare environment there, one by
one against its cross-check reference and four at a time against the master. In a Python host
the bundled runtime is not loaded at all.
"""

from __future__ import annotations

import itertools
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from conftest import (BARE, MODELS, PROJECT_MODULES, REPOSITORY, TOLERANCE, assert_within_peak, c_compilers,
                      configuration_plan, cross_check_plan, every_python, hiding, jacobi_plan, needs_namespaces,
                      references, run_host, run_script)
from cosim import simulate

SIZE_LIMIT = 40e6  # bytes: the aim for an FMU that needs only numpy


@pytest.fixture(scope="session")
def standalone(built, tmp_path_factory) -> Path:
    """The standalone FMUs and their SSP, built once per session."""
    from cosim.export.fmus import build_all

    destination = tmp_path_factory.mktemp("standalone")
    build_all(destination, progress=lambda message: None, standalone=True)
    return destination / "standalone"


@pytest.fixture(scope="module")
def no_python(standalone):
    """The command prefix of a namespace in which this machine has no Python at all (checked)."""
    needs_namespaces()
    folders, files = every_python()
    wrapper = hiding(folders, files)
    probe = subprocess.run([*wrapper, "sh", "-c", "for p in python3 python3.11 python3.12 python python3.13; do "
                            "command -v $p && $p -c pass && echo RAN; done; find /usr/lib/python3* -mindepth 1 | head -1"],
                           capture_output=True, text=True, env=BARE)
    assert probe.returncode in (0, 1, 2) and "RAN" not in probe.stdout, probe.stdout + probe.stderr
    assert "mount" not in probe.stderr and not probe.stdout.strip(), probe.stdout + probe.stderr
    return wrapper


@pytest.mark.parametrize("model", MODELS)
def test_each_standalone_fmu_runs_where_there_is_no_python(c_host, no_python, standalone, tmp_path, model):
    plan, expected, columns = cross_check_plan(model, standalone / f"{model}.fmu")
    done, result = run_host(c_host, plan, tmp_path, BARE, no_python)
    assert done.returncode == 0, done.stderr
    assert_within_peak(result, expected, TOLERANCE, model, columns)


@pytest.mark.parametrize("configuration", ["thesis-ch4-initial", "thesis-ch4-optimised-hydraulic"])
def test_four_standalone_fmus_in_one_c_process_are_the_masters_jacobi(system, c_host, no_python, standalone,
                                                                     tmp_path, configuration):
    configured = configuration_plan(system, configuration)
    fmus = {name: standalone / Path(path).name for name, path in configured["fmus"].items()}
    plan, columns = jacobi_plan(configured, 1.0, fmus=fmus)
    done, result = run_host(c_host, plan, tmp_path, BARE, no_python)
    assert done.returncode == 0, done.stderr
    master = simulate(system, configuration, stop_time=1.0, coupling="jacobi")
    assert_within_peak(result, np.column_stack([master["time"], *(master[c] for c in columns)]), TOLERANCE,
                       configuration, ["time", *columns])


def _reordered(plan: list[str], order: list[str]) -> list[str]:
    """The C host's plan with its fmu lines (the order of loading and instantiation) in ``order``."""
    fmus = {line.split()[1]: line for line in plan if line.startswith("fmu ")}
    rest = [line for line in plan if not line.startswith("fmu ")]
    return [*(fmus[name] for name in order), *rest]


@pytest.fixture(scope="module")
def quarter_car_jacobi(system, standalone):
    """The quarter car's four standalone FMUs in the C host's plan, and the master's Jacobi to 0.2 s."""
    configured = configuration_plan(system, "thesis-ch4-initial")
    fmus = {name: standalone / Path(path).name for name, path in configured["fmus"].items()}
    plan, columns = jacobi_plan(configured, 0.2, fmus=fmus)
    master = simulate(system, "thesis-ch4-initial", stop_time=0.2, coupling="jacobi")
    return plan, np.column_stack([master["time"], *(master[c] for c in columns)]), ["time", *columns]


@pytest.mark.parametrize("order", list(itertools.permutations(["road", "plant", "actuator", "controller"])),
                         ids="-".join)
def test_the_standalone_quarter_car_runs_in_every_load_order(c_host, no_python, quarter_car_jacobi, tmp_path, order):
    """Finding 4: with the controller first, its runtime (without numpy) became the process's
    Python and the road failed "No module named 'numpy'". Whichever comes first, every later FMU
    finds the packages it carries."""
    plan, expected, columns = quarter_car_jacobi
    done, result = run_host(c_host, _reordered(plan, list(order)), tmp_path, BARE, no_python)
    assert done.returncode == 0, done.stderr[-3000:]
    assert_within_peak(result, expected, TOLERANCE, " then ".join(order), columns)


def test_the_whole_cars_ten_standalone_instances_run_with_the_controllers_first(system, c_host, no_python, standalone,
                                                                                tmp_path):
    configuration = "full-car-thesis-ch4-optimised"
    configured = configuration_plan(system, configuration)
    fmus = {name: standalone / Path(path).name for name, path in configured["fmus"].items()}
    plan, columns = jacobi_plan(configured, 0.2, fmus=fmus)
    controllers_first = sorted(fmus, key=lambda name: (not name.startswith("controller"), name))
    done, result = run_host(c_host, _reordered(plan, controllers_first), tmp_path, BARE, no_python)
    assert done.returncode == 0, done.stderr[-3000:]
    master = simulate(system, configuration, stop_time=0.2, coupling="jacobi")
    assert_within_peak(result, np.column_stack([master["time"], *(master[c] for c in columns)]), TOLERANCE,
                       configuration, ["time", *columns])


def test_a_standalone_fmu_refuses_a_python_of_another_minor_version_that_another_fmu_started(
        c_host, no_python, standalone, tmp_path):
    """A runtime of another minor version started first (here: the standalone FMU's record of its
    version edited to 3.99, as an FMU built by another Python would say): the second FMU is refused
    with fmi2Error naming both versions, and the host lives."""
    other = tmp_path / "other"
    with zipfile.ZipFile(standalone / "RoadProfile.fmu") as fmu:
        fmu.extractall(other)
    for path in other.rglob("*.so*"):
        path.chmod(0o755)
    record = other / "resources" / "python" / "runtime.txt"
    record.write_text(re.sub(r"version=3\.\d+", "version=3.99", record.read_text()))
    plan = [f"fmu first {standalone / 'LinearActuator.fmu'}", f"fmu second {other}", "step 0.001", "stop 0.01"]
    done, _ = run_host(c_host, plan, tmp_path, BARE, no_python)
    assert done.returncode == 1, done.stderr
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    assert "(status 3)" in done.stderr and "this FMU carries Python 3.99" in done.stderr, done.stderr
    assert f"the process runs Python {version} already, the Python {version} carried by the standalone FMU" in \
        done.stderr, done.stderr


def test_a_standalone_fmu_moved_after_unpacking_still_runs(c_host, no_python, standalone, tmp_path):
    """Unpacked into one folder, then the folder moved: nothing in it names where it was."""
    unpacked = tmp_path / "unpacked"
    with zipfile.ZipFile(standalone / "QuarterCar.fmu") as fmu:
        fmu.extractall(unpacked)
    for path in unpacked.rglob("*"):
        if path.is_file() and "binaries" in path.parts or path.suffix == ".so" or ".so." in path.name:
            path.chmod(0o755)
    moved = unpacked.rename(tmp_path / "elsewhere")
    plan, expected, columns = cross_check_plan("QuarterCar", standalone / "QuarterCar.fmu")
    plan[0] = f"fmu m {moved}"
    done, result = run_host(c_host, plan, tmp_path, BARE, no_python)
    assert done.returncode == 0, done.stderr
    assert_within_peak(result, expected, TOLERANCE, "QuarterCar moved", columns)


def test_standalone_fmus_in_a_clean_python_load_no_second_interpreter(built, clean_python, standalone, tmp_path):
    """fmpy in a Python that has never seen the project: the host's interpreter runs the standalone
    FMUs (their Python is not loaded) and the results equal the default FMUs' bit for bit."""
    from conftest import FMUS
    from cosim import __version__
    from cosim.export.cross_check import STEP, folder, stop_time

    runs = []
    for model in ("QuarterCar", "LinearActuator", "FeedbackController"):
        inputs = folder(FMUS / "cross-check", model, __version__) / f"{model}_in.csv"
        for label, fmu in (("standalone", standalone / f"{model}.fmu"), ("default", FMUS / f"{model}.fmu")):
            runs.append([f"{model} {label}", str(fmu), str(inputs) if inputs.is_file() else None, stop_time(model),
                         STEP])
    results = run_script(clean_python, {"simulate": runs}, tmp_path)
    for model in ("QuarterCar", "LinearActuator", "FeedbackController"):
        assert np.array_equal(results[f"{model} standalone"], results[f"{model} default"]), model
    libraries = [str(p) for p in results["libpythons"]]
    assert len(libraries) <= 1 and not any("resources/python" in p for p in libraries), libraries
    assert not PROJECT_MODULES & set(results["modules"])


@pytest.mark.parametrize("model", [*MODELS, "ActiveSuspensionSystem", "ActiveSuspensionFullCar"])
def test_fmpy_validates_each_standalone_fmu_and_it_says_what_it_needs(standalone, model):
    """Each standalone FMU, the system FMUs too: valid, needing no tool, saying what it carries, with
    nothing of the build machine in any file, under the size aim; a system FMU carries one Python
    for all its component FMUs (issue 38), at its own resources/python."""
    from fmpy.validation import validate_fmu

    fmu = standalone / f"{model}.fmu"
    assert validate_fmu(str(fmu)) == []
    with zipfile.ZipFile(fmu) as archive:
        description = archive.read("modelDescription.xml").decode()
        texts = {name: archive.read(name).decode() for name in archive.namelist()
                 if name.endswith(".txt") and name.startswith("resources/") and "/python/lib/" not in name}
        runtimes = [name for name in archive.namelist() if re.search(r"python/lib/libpython3\.\d+\.so", name)]
    assert 'needsExecutionTool="false"' in description
    assert re.search(r"Standalone: carries CPython 3\.\d+\.\d+.*linux64, glibc 2\.\d+ or newer", description)
    assert runtimes == ["resources/python/lib/" + Path(runtimes[0]).name], runtimes  # one, the FMU's own
    if model in SYSTEM_RUNS:
        assert "one Python for all its component FMUs" in description
    from cosim.export.standalone import SYSTEM_PREFIXES

    prefixes = [p for p in (sys.base_prefix, sys.prefix) if p.rstrip("/") not in SYSTEM_PREFIXES]  # /usr: everyone's
    build_paths = [str(REPOSITORY), *prefixes, str(Path.home())]
    for name, text in texts.items():  # interpreter.txt, runtime.txt, libraries.txt, requirements ...
        assert not any(path in text for path in build_paths), (name, text)
    with zipfile.ZipFile(fmu) as archive:  # nor in any file at all, binaries included
        named = [name for name in archive.namelist()
                 if any(path.encode() in archive.read(name) for path in (str(REPOSITORY), *prefixes[:1]))]
    assert named == [], named[:5]
    assert fmu.stat().st_size < SIZE_LIMIT, f"{model}: {fmu.stat().st_size / 1e6:.1f} MB"


# each standalone system FMU and the configurations it is run on where there is no Python
SYSTEM_RUNS = {"ActiveSuspensionSystem": ("thesis-ch4-optimised", "skyhook-comfort"),
               "ActiveSuspensionFullCar": ("full-car-thesis-ch4-optimised", "full-car-lqr", "full-car-hydraulic")}


def _system_plan(fmu: Path, configuration: str, outputs) -> list[str]:
    from fmpy import read_model_description

    vr = {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}
    return [f"fmu sys {fmu}", f"string sys {vr['configuration']} {configuration}", "step 0.001", "stop 1.0",
            *(f"output sys {vr[name]}" for name in outputs)]


@pytest.mark.parametrize("model", SYSTEM_RUNS)
def test_each_standalone_system_fmu_runs_where_there_is_no_python(system, c_host, no_python, standalone, tmp_path,
                                                                  model):
    """Issue 38: the system FMUs in their standalone flavour carry one Python for all their
    component FMUs (which carry none): in the C host, every Python of the machine hidden, each
    equals the master's default coupling of the default FMUs to 1e-12 of each output's peak."""
    from cosim.export.cross_check import SYSTEM_OUTPUTS

    outputs = SYSTEM_OUTPUTS[model]
    for configuration in SYSTEM_RUNS[model]:
        done, result = run_host(c_host, _system_plan(standalone / f"{model}.fmu", configuration, outputs), tmp_path,
                                BARE, no_python)
        assert done.returncode == 0, (configuration, done.stderr[-3000:])
        master = simulate(system, configuration, stop_time=1.0, step_size=1e-3)
        assert_within_peak(result, np.column_stack([master["time"], *(master[n] for n in outputs)]), 1e-12,
                           f"{model} {configuration}", ["time", *outputs])


@pytest.mark.parametrize("first", ["FeedbackController", "RoadProfile"])
def test_a_standalone_system_fmu_joins_the_python_another_standalone_fmu_started(system, c_host, standalone,
                                                                                 tmp_path, first):
    """One C process, no Python and no C compiler on the machine: a standalone component FMU (a
    controller, whose runtime carries no numpy, or the road, whose runtime does) is instantiated
    first and starts the Python it carries; the standalone whole-car system FMU, loaded after it,
    runs its ten inner FMUs in that Python (its own packages, numpy among them, at the end of the
    path) and equals the master's default coupling to 1e-12 of each output's peak."""
    from cosim.export.cross_check import SYSTEM_OUTPUTS

    needs_namespaces()
    folders, files = every_python()
    wrapper = hiding(folders, [*files, *c_compilers()])
    probe = subprocess.run([*wrapper, "sh", "-c", "gcc --version || cc --version || echo NONE"], capture_output=True,
                           text=True, env=BARE)
    assert "NONE" in probe.stdout, probe.stdout + probe.stderr  # no compiler runs there
    model, configuration = "ActiveSuspensionFullCar", "full-car-thesis-ch4-optimised"
    outputs = SYSTEM_OUTPUTS[model]
    plan = [f"fmu first {standalone / f'{first}.fmu'}",
            *_system_plan(standalone / f"{model}.fmu", configuration, outputs)]
    done, result = run_host(c_host, plan, tmp_path, BARE, wrapper)
    assert done.returncode == 0, done.stderr[-3000:]
    master = simulate(system, configuration, stop_time=1.0, step_size=1e-3)
    assert_within_peak(result, np.column_stack([master["time"], *(master[n] for n in outputs)]), 1e-12,
                       f"{first} then {model}", ["time", *outputs])


def test_the_standalone_whole_car_in_a_clean_python_is_the_default_one_bit_for_bit(built, clean_python, standalone,
                                                                                   tmp_path):
    """fmpy in a Python that has never seen the project: the standalone whole car joins the host's
    Python (its own is not loaded) and equals the default whole-car FMU bit for bit."""
    from conftest import FMUS
    from cosim.export.cross_check import SYSTEM_OUTPUTS

    model = "ActiveSuspensionFullCar"
    runs = [[label, str(fmu), None, 0.5, 1e-3, {"configuration": "full-car-lqr"}]
            for label, fmu in (("standalone", standalone / f"{model}.fmu"), ("default", FMUS / f"{model}.fmu"))]
    results = run_script(clean_python, {"simulate": runs, "outputs": list(SYSTEM_OUTPUTS[model])}, tmp_path)
    assert np.array_equal(results["standalone"], results["default"])
    assert not any("resources/python" in str(p) for p in results["libpythons"]), results["libpythons"]


def test_the_default_fmus_keep_needing_a_python(built):
    from conftest import FMUS

    with zipfile.ZipFile(FMUS / "QuarterCar.fmu") as archive:
        assert 'needsExecutionTool="true"' in archive.read("modelDescription.xml").decode()
        assert not any(name.startswith("resources/python/") for name in archive.namelist())


@pytest.mark.parametrize("configuration", ["thesis-ch4-initial", "thesis-ch4-optimised-hydraulic",
                                           "full-car-thesis-ch4-optimised"])
def test_the_standalone_ssp_runs_its_configurations(system, standalone, configuration):
    """The standalone SSP in this project's master: the same system as the default one, bit for bit
    (in a Python host both run in the host's interpreter)."""
    from cosim import load_system

    with load_system(standalone / "ActiveSuspension.ssp") as carried:
        result = simulate(carried, configuration, stop_time=0.3)
    default = simulate(system, configuration, stop_time=0.3)
    assert result.columns == default.columns and np.array_equal(result.data, default.data), configuration


DEBIAN = Path("/usr/bin/python3")
BUILD_STANDALONE = """
import sys, tempfile
from pathlib import Path
from cosim.export.components import COMPONENTS
from cosim.export.fmus import build_fmu
from cosim.export.front import compile_front
from cosim.export.standalone import python_runtime
staging = Path(tempfile.mkdtemp())
front, runtime = compile_front(staging), python_runtime(staging)
for model in sys.argv[2:]:
    component = next(c for c in COMPONENTS if c.model == model)
    print(build_fmu(component, Path(sys.argv[1]), front, progress=print, runtime=runtime))
"""


@pytest.fixture(scope="module")
def debian_standalone(tmp_path_factory) -> Path:
    """The folder of the standalone QuarterCar and TwoTrackRoad built by Debian's own
    /usr/bin/python3 (prefix /usr, shorter than "$ORIGIN", and a shared libpython under /usr/lib):
    from a venv of it with the build's packages at the build's versions. python3-venv (its
    ensurepip) is installed with apt-get where the venv cannot be made: the test is about the
    distribution's interpreter, as a Debian user has it."""
    from importlib import metadata

    from conftest import apt_install, pip_install

    if not DEBIAN.is_file():
        pytest.fail(f"no {DEBIAN}: the distribution's Python is what this test builds with")
    root = tmp_path_factory.mktemp("debian") / "venv"
    if subprocess.run([str(DEBIAN), "-m", "venv", str(root)], capture_output=True).returncode:
        apt_install("python3-venv")
        subprocess.run([str(DEBIAN), "-m", "venv", str(root)], check=True, capture_output=True)
    pip_install(root / "bin" / "pip", *(f"{name}=={metadata.version(name)}" for name in
                                        ("numpy", "fmpy", "pythonfmu", "lxml", "scipy", "tqdm")))
    destination = root.parent / "fmus"
    done = subprocess.run([str(root / "bin" / "python"), "-c", BUILD_STANDALONE, str(destination), "QuarterCar",
                           "TwoTrackRoad"],
                          capture_output=True, text=True, timeout=600, cwd=root.parent,
                          env={**BARE, "PYTHONPATH": str(REPOSITORY)})
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    return destination


def test_a_standalone_fmu_built_by_debians_python_runs_where_there_is_no_python(c_host, debian_standalone, tmp_path):
    """Finding 5: the relocation wrote "$ORIGIN" over the 4-byte prefix /usr, shifting every
    binary it touched, and the FMU crashed its host. Now nothing of /usr is rewritten (the front
    library sets PYTHONHOME; the binaries' search paths name only system folders) and no edit
    changes a file's length."""
    needs_namespaces()
    fmu_path = debian_standalone / "QuarterCar.fmu"
    with zipfile.ZipFile(fmu_path) as fmu:
        description = fmu.read("modelDescription.xml").decode()
        runtime = fmu.read("resources/python/runtime.txt").decode()
    assert "version=3.11" in runtime and re.search(r"carries CPython 3\.11\.\d+", description), runtime
    folders, files = every_python()
    wrapper = hiding([*folders, debian_standalone.parent / "venv"], files)
    plan, expected, columns = cross_check_plan("QuarterCar", fmu_path)
    done, result = run_host(c_host, plan, tmp_path, BARE, wrapper)
    assert done.returncode == 0, done.stderr[-3000:]
    assert_within_peak(result, expected, TOLERANCE, "QuarterCar built by Debian's Python", columns)


def test_the_whole_cars_road_built_by_debians_python_draws_the_rear_track_as_the_builds(c_host, debian_standalone,
                                                                                       standalone, tmp_path):
    """The whole car's road (TwoTrackRoad) built by Debian's Python, run where there is no Python,
    on its ISO 8608 road with a rear track of its own (1.0 m behind 1.522 m: the rear lines drawn
    given the front ones), equals the same FMU built by the build's Python and run likewise, to
    1e-12 of each output's peak; and its rear lines are not those of equal tracks."""
    needs_namespaces()
    folders, files = every_python()
    wrapper = hiding([*folders, debian_standalone.parent / "venv"], files)
    names = [f"{wheel}.{kind}" for wheel in ("fl", "fr", "rl", "rr") for kind in ("z", "v", "a")]

    def run(fmu: Path, rear: float, name: str):
        vr = references(fmu)
        plan = [f"fmu road {fmu}", f"string road {vr['profile']} iso8608", f"real road {vr['track.rear']} {rear!r}",
                "step 0.001", "stop 2.0", *(f"output road {vr[n]}" for n in names)]
        (tmp_path / name).mkdir()
        done, result = run_host(c_host, plan, tmp_path / name, BARE, wrapper)
        assert done.returncode == 0, (name, done.stderr[-3000:])
        return result

    debian = run(debian_standalone / "TwoTrackRoad.fmu", 1.0, "debian")
    build = run(standalone / "TwoTrackRoad.fmu", 1.0, "build")
    assert_within_peak(debian, build, 1e-12, "TwoTrackRoad built by Debian's Python", ["time", *names])
    equal_tracks = run(standalone / "TwoTrackRoad.fmu", 1.522, "equal-tracks")
    rear = [1 + names.index(n) for n in ("rl.z", "rr.z")]
    assert np.max(np.abs(build[:, rear] - equal_tracks[:, rear])) > 1e-3 * np.max(np.abs(equal_tracks[:, rear]))
