"""The whole system as one FMU (fmus/ActiveSuspensionSystem.fmu) in the hosts a tool user has.

The system FMU runs the master's own schedule inside (the compiled step engine over the component
FMUs it carries), so that an importer that couples FMUs with held inputs still gets the master's
accuracy. In the C host of tests/hosts from a bare environment, in fmpy in a clean Python, in
libcosim and in ecos it equals the master's default coupling at 1 ms (within 1e-12 of each
output's peak, at communication steps of 1 ms and 10 ms of 1 ms inner steps), and stays within
0.5 % of the peak body acceleration of the master at 0.1 ms. The external road, the refusals and an
inner failure are tested in the C host; Renault's fmucontainer, built from the same SSP, is run
beside it: held inputs, at their cost.
"""

from __future__ import annotations


import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import (FMUS, SSP, assert_within_peak, ecos_rows, libcosim_rows, run_host, run_script,
                      with_controller)
from cosim import simulate
from cosim.export.system_plan import DEFAULT_CONFIGURATION

SYSTEM_FMU = FMUS / "ActiveSuspensionSystem.fmu"
CONFIGURATIONS = ["thesis-ch4-initial", "thesis-ch4-optimised", "thesis-ch5-asymmetric", "skyhook-comfort"]
OUTPUTS = ["plant.body.a", "plant.body.z", "plant.wheel.z", "plant.suspension.deflection", "plant.tire.force",
           "actuator.force", "controller.current", "road.z"]
STOP = 1.0  # s
STEPS = (1e-3, 1e-2)  # s: communication steps of 1 ms inner steps


def references(fmu=SYSTEM_FMU) -> dict[str, int]:
    return {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}


def system_plan(configuration: str, step: float, extra: list[str] = (), fmu=SYSTEM_FMU) -> list[str]:
    vr = references(fmu)
    return [f"fmu sys {fmu}", f"string sys {vr['configuration']} {configuration}", f"step {step!r}", f"stop {STOP!r}",
            *extra, *(f"output sys {vr[name]}" for name in OUTPUTS)]


@pytest.fixture(scope="module")
def masters(system):
    """The master's default coupling at 1 ms, and at 0.1 ms, of each configuration."""
    return {(c, h): simulate(system, c, stop_time=STOP, step_size=h) for c in CONFIGURATIONS for h in (1e-3, 1e-4)}


def expected(master, every: int) -> np.ndarray:
    return np.column_stack([master["time"][::every], *(master[name][::every] for name in OUTPUTS)])


def test_fmpy_validates_the_system_fmu(built):
    assert validate_fmu(str(SYSTEM_FMU)) == []


@pytest.mark.parametrize("configuration", CONFIGURATIONS)
@pytest.mark.parametrize("step", STEPS)
def test_in_a_c_host_the_system_fmu_is_the_masters_default_coupling(c_host, masters, tmp_path, configuration, step):
    done, result = run_host(c_host, system_plan(configuration, step), tmp_path)
    assert done.returncode == 0, done.stderr
    every = round(step / 1e-3)
    assert_within_peak(result, expected(masters[configuration, 1e-3], every), 1e-12, configuration,
                       ["time", *OUTPUTS])
    fine = masters[configuration, 1e-4]
    column = 1 + OUTPUTS.index("plant.body.a")
    error = np.max(np.abs(result[:, column] - fine["plant.body.a"][::10 * every]))
    assert error <= 0.005 * np.max(np.abs(fine["plant.body.a"])), error


def test_in_a_clean_python_fmpy_runs_the_system_fmu_as_the_master(built, clean_python, masters, tmp_path):
    runs = [[f"{c} {h}", str(SYSTEM_FMU), None, STOP, h, {"configuration": c}] for c in CONFIGURATIONS for h in STEPS]
    results = run_script(clean_python, {"simulate": runs, "outputs": OUTPUTS}, tmp_path)
    for configuration in CONFIGURATIONS:
        for step in STEPS:
            assert_within_peak(results[f"{configuration} {step}"],
                               expected(masters[configuration, 1e-3], round(step / 1e-3)), 1e-12,
                               f"{configuration} at {step} s", ["time", *OUTPUTS])


@pytest.mark.parametrize("configuration", CONFIGURATIONS)
@pytest.mark.parametrize("step", STEPS)
def test_libcosim_runs_the_system_fmu_as_the_master(built, masters, configuration, step):
    rows = libcosim_rows(SYSTEM_FMU, configuration, step, STOP, OUTPUTS)
    assert_within_peak(rows, expected(masters[configuration, 1e-3], round(step / 1e-3))[1:, 1:], 1e-12,
                       f"libcosim, {configuration} at {step} s", OUTPUTS)


@pytest.mark.parametrize("configuration", CONFIGURATIONS)
@pytest.mark.parametrize("step", STEPS)
def test_ecos_runs_the_system_fmu_as_the_master(built, ecos, masters, configuration, step):
    rows = ecos_rows(ecos, SYSTEM_FMU, configuration, step, STOP, OUTPUTS)
    assert_within_peak(rows, expected(masters[configuration, 1e-3], round(step / 1e-3))[:, 1:], 1e-12,
                       f"ecos, {configuration} at {step} s", OUTPUTS)


def test_an_external_road_with_its_derivatives_is_the_masters_road(c_host, system, tmp_path):
    """A road of straight pieces 10 ms long given to road.input by a host that sets its slope
    (the C host's fmi2SetRealInputDerivatives), against the master with the same road as a CSV
    road of the RoadProfile FMU; and by a host that does not: held over each step, at the cost
    measured here."""
    generator = np.random.default_rng(3)
    knots = np.arange(0.0, STOP + 0.0101, 0.01)
    heights = np.cumsum(generator.normal(0.0, 0.004, knots.size)) * (knots > 0.1)
    (tmp_path / "road-knots.csv").write_text("time [s],elevation [m]\n" + "".join(
        f"{float(t)!r},{float(z)!r}\n" for t, z in zip(knots, heights)))
    t = np.arange(round(STOP / 1e-3) + 1) * 1e-3
    segment = np.minimum(np.searchsorted(knots, t + 1e-12, side="right") - 1, knots.size - 2)
    slopes = (heights[segment + 1] - heights[segment]) / (knots[segment + 1] - knots[segment])
    values = heights[segment] + slopes * (t - knots[segment])
    np.savetxt(tmp_path / "road.csv", np.column_stack([t, values, slopes, 0.0 * t]), delimiter=",",
               header="t,z,dz,ddz", comments="")
    vr = references()
    road = {"road.profile": "csv", "road.file": str(tmp_path / "road-knots.csv"), "road.time": 0.0}
    master = simulate(system, "thesis-ch4-optimised", road, stop_time=STOP)
    external = [f"string sys {vr['road.source']} external", f"inputs {tmp_path / 'road.csv'}",
                f"input sys {vr['road.input']} 1"]
    derivatives = [f"derivative sys {vr['road.input']} 1 2", f"derivative sys {vr['road.input']} 2 3"]
    done, given = run_host(c_host, system_plan("thesis-ch4-optimised", 1e-3, external + derivatives), tmp_path)
    assert done.returncode == 0, done.stderr
    columns = [name for name in OUTPUTS if name != "road.z"]
    picked = [0, *(1 + OUTPUTS.index(name) for name in columns)]
    reference = np.column_stack([master["time"], *(master[name] for name in columns)])
    assert_within_peak(given[:, picked], reference, 1e-9, "external road with its slope", ["time", *columns])
    done, held = run_host(c_host, system_plan("thesis-ch4-optimised", 1e-3, external), tmp_path)
    assert done.returncode == 0, done.stderr
    column = 1 + OUTPUTS.index("plant.body.a")
    error = np.max(np.abs(held[:, column] - master["plant.body.a"])) / np.max(np.abs(master["plant.body.a"]))
    assert 1e-6 < error < HELD_ROAD_ERROR, error  # holding costs something, and no more than measured


HELD_ROAD_ERROR = 0.06  # of the peak body acceleration: this road held over 1 ms steps (measured: 0.0553)


def test_a_step_that_is_not_a_whole_number_of_inner_steps_is_refused(c_host, tmp_path):
    done, _ = run_host(c_host, system_plan("thesis-ch4-initial", 1.5e-3), tmp_path)
    assert done.returncode == 1 and "is not a whole number of inner steps of 0.001 s" in done.stderr, done.stderr


def test_an_unknown_configuration_is_refused_by_name(c_host, tmp_path):
    done, _ = run_host(c_host, system_plan("no-such-design", 1e-3), tmp_path)
    assert done.returncode == 1 and "configuration = 'no-such-design'" in done.stderr, done.stderr


def test_a_component_parameter_set_on_the_system_fmu_reaches_its_fmu(c_host, system, tmp_path):
    vr = references()
    heavier = [f"real sys {vr['plant.body.mass']} 350.0"]
    done, result = run_host(c_host, system_plan("thesis-ch4-initial", 1e-2, heavier), tmp_path)
    assert done.returncode == 0, done.stderr
    master = simulate(system, "thesis-ch4-initial", {"plant.body.mass": 350.0}, stop_time=STOP)
    assert_within_peak(result, expected(master, 10), 1e-12, "body mass 350 kg", ["time", *OUTPUTS])


def test_the_system_fmu_passes_the_roads_integer_seed_on(c_host, system, tmp_path):
    """road.iso8608.seed is an FMI Integer of the system FMU as of the road's: a C host sets it
    (fmi2SetInteger) with the random profile, and the run is the master's with the same seed."""
    variables = {v.name: v for v in read_model_description(str(SYSTEM_FMU)).modelVariables}
    assert variables["road.iso8608.seed"].type == "Integer"
    vr = references()
    road = {"road.profile": "iso8608", "road.iso8608.seed": 7}
    extra = [f"string sys {vr['road.profile']} iso8608", f"int sys {vr['road.iso8608.seed']} 7"]
    done, result = run_host(c_host, system_plan("passive", 1e-2, extra), tmp_path)
    assert done.returncode == 0, done.stderr
    master = simulate(system, "passive", road, stop_time=STOP)
    assert_within_peak(result, expected(master, 10), 1e-12, "seed 7", ["time", *OUTPUTS])
    other = simulate(system, "passive", {**road, "road.iso8608.seed": 8}, stop_time=STOP)
    assert np.max(np.abs(other["road.z"] - master["road.z"])) > 1e-3  # another seed, another road


@pytest.mark.parametrize("instance, model, replaced, script", [
    ("road", "FaultyRoad", "RoadProfile.fmu", "tests/faults/faulty_fmus.py"),
    ("plant", "FaultyQuarterCar", "QuarterCar.fmu", "tests/faults/faulty_fmus.py"),
    ("actuator", "FaultyActuator", "LinearActuator.fmu", "tests/faults/faulty_fmus.py"),
    ("controller", "FaultyController", "FeedbackController.fmu", "tests/faults/faulty_controller_fmu.py"),
])
@pytest.mark.parametrize("kind", ["discard", "logged"])
def test_an_inner_fmu_that_fails_is_an_error_of_the_system_fmu_naming_it_and_the_host_lives(
        built, c_host, tmp_path, instance, model, replaced, script, kind):
    """A fault-injection FMU of tests/faults in place of each inner FMU in turn, inside a system FMU
    built from its SSP: a refused step (fmi2Discard) or an error logged with fmi2OK. The system
    FMU's doStep fails naming that component, its call and the time, with its own message."""
    from cosim.export.components import ComponentBuild
    from cosim.export.fmus import build_fmu
    from cosim.export.system_fmu import build_system_fmu

    faulty = build_fmu(ComponentBuild(model, script, ("numpy",) if instance in ("road", "plant") else ()), tmp_path)
    fmu = build_system_fmu(with_controller(tmp_path / "faulty.ssp", faulty, replaced), tmp_path)
    vr = references(fmu)
    faults = [f"string sys {vr[f'{instance}.fault.kind']} {kind}", f"real sys {vr[f'{instance}.fault.time']} 0.05"]
    done, _ = run_host(c_host, system_plan("thesis-ch4-optimised", 1e-2, faults, fmu), tmp_path)
    assert done.returncode == 1, done.stderr  # the failed doStep reported, the host's own exit
    # the step from t = 0.049 s reaches the fault's time
    what = "failed" if kind == "discard" else "logged an error"
    assert f"inner component {instance}: fmi2DoStep {what} at t = 0.049 s" in done.stderr, done.stderr
    assert f"{instance}: injected" in done.stderr  # the inner FMU's own message, passed on
    others = {"road", "plant", "actuator", "controller"} - {instance}
    assert not any(f"inner component {other}:" in done.stderr for other in others), done.stderr


def test_fmucontainer_holds_the_inputs_and_the_system_fmu_keeps_the_masters_accuracy(system):
    """Renault's fmucontainer built from the same SSP (cosim.analysis.importers, as the report runs
    it), beside the system FMU: the container is the master's Jacobi coupling (held inputs), the
    system FMU its default coupling; the errors against the master at 0.1 ms are printed."""
    from cosim.analysis.importers import STEP, tool_runs, tool_table

    comparison = tool_runs(SSP, stop_time=STOP, report=lambda _: None)
    rows, reference = comparison.rows, comparison.reference
    assert comparison.configuration == DEFAULT_CONFIGURATION  # read from the system FMU's description
    print("\n".join(tool_table(rows)))
    container = next(row for row in rows if "fmucontainer" in row.way)
    carried = next(row for row in rows if "system FMU" in row.way and row.communication_step == STEP)
    held = simulate(system, DEFAULT_CONFIGURATION, stop_time=STOP, step_size=STEP, coupling="jacobi")
    ours = simulate(system, DEFAULT_CONFIGURATION, stop_time=STOP, step_size=STEP)
    fine = simulate(system, DEFAULT_CONFIGURATION, stop_time=STOP, step_size=1e-4)["plant.body.a"]
    assert np.allclose(reference, fine[::10], rtol=0, atol=0)
    peak = np.max(np.abs(fine))
    assert np.max(np.abs(container.body_acceleration - held["plant.body.a"])) <= 1e-12 * peak
    assert np.max(np.abs(carried.body_acceleration - ours["plant.body.a"])) <= 1e-12 * peak
    assert container.error > 1.0  # held inputs at 1 ms: more than the peak itself off (182 % measured)
    assert carried.error < 0.005  # the master's accuracy (0.25 % measured)
    # libcosim's ECCO went to its smallest step at the road step and kept it (whatever its tolerance,
    # benchmarks/work_precision.py): it is then held inputs at that step, within 5 % of their error
    ecco = next(row for row in rows if "ECCO" in row.way)
    assert ecco.communication_step == pytest.approx(1e-4, rel=1e-6), ecco.communication_step
    at_its_step = simulate(system, DEFAULT_CONFIGURATION, stop_time=STOP, step_size=1e-4, coupling="jacobi")
    held_error = np.max(np.abs(at_its_step["plant.body.a"] - fine)) / peak
    assert ecco.error == pytest.approx(held_error, rel=0.05), (ecco.error, held_error)


def test_the_system_fmus_output_derivatives_are_its_inner_fmus(c_host, masters, tmp_path):
    """fmi2GetRealOutputDerivatives of the system FMU, passed on to the inner FMU: the body's
    displacement has its velocity and its acceleration as derivatives (the plant's exact ones),
    and the body acceleration's first derivative is the jerk, against its finite difference."""
    vr = references()
    wanted = [f"output-derivative sys {vr['plant.body.z']} 1", f"output-derivative sys {vr['plant.body.z']} 2",
              f"output-derivative sys {vr['plant.body.a']} 1"]
    done, result = run_host(c_host, system_plan("thesis-ch4-initial", 1e-3, wanted), tmp_path)
    assert done.returncode == 0, done.stderr
    master = masters["thesis-ch4-initial", 1e-3]
    rate, second, jerk = (result[:, 1 + i] for i in range(3))  # the plan's extra lines come first
    assert_within_peak(np.column_stack([rate, second]), np.column_stack([master["plant.body.v"], master["plant.body.a"]]),
                       1e-12, "der(body.z), der(der(body.z))", ["der(body.z)", "der(der(body.z))"])
    body = result[:, 1 + len(wanted) + OUTPUTS.index("plant.body.a")]
    smooth = slice(200, None)  # after the road step at 0.1 s, where the acceleration jumps
    difference = np.gradient(body, 1e-3)[smooth] - jerk[smooth]
    assert np.max(np.abs(difference)) < 0.01 * np.max(np.abs(jerk[smooth])), np.max(np.abs(difference))
