"""The whole car as one FMU (fmus/ActiveSuspensionFullCar.fmu) in the hosts a tool user has (issue 38).

Its ten FMUs (the two-track road, the FullCar, four actuators and four corner controllers, or a
central VehicleController) run inside on the master's own schedule, so that in the C host of
tests/hosts from a bare environment, in fmpy in a clean Python, in libcosim and in ecos it equals
the master's default coupling at the same inner step: within 1e-12 of each output's peak, on every
full-car configuration, at communication steps of 1 ms and 10 ms of 1 ms inner steps. A moved
centre of gravity moves the road's wheelbase inside as it does in the master; the external road
(four inputs and their slopes, set through fmi2SetRealInputDerivatives) is the internal one within
1e-9.
"""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import FMUS, assert_within_peak, ecos_rows, libcosim_rows, run_host, run_script
from cosim import simulate
from cosim.export.system_plan import FULL_CAR, carried

FULL_CAR_FMU = FMUS / f"{FULL_CAR.model}.fmu"
WHEELS = ("fl", "fr", "rl", "rr")
# every configuration has these: the body's modes, each corner's body, wheel and tire, the actuators' forces, the road
OUTPUTS = ["plant.heave.a", "plant.pitch.acceleration", "plant.roll.acceleration", "plant.heave.z",
           "plant.roll.angle", *(f"plant.{w}.{q}" for w in WHEELS for q in ("body.a", "wheel.z", "tire.force")),
           *(f"actuator_{w}.force" for w in WHEELS), "road.fl.z", "road.rr.z"]
STOP = 1.0  # s
STEPS = (1e-3, 1e-2)  # s: communication steps of 1 ms inner steps


def references(fmu=FULL_CAR_FMU) -> dict[str, int]:
    return {v.name: v.valueReference for v in read_model_description(str(fmu)).modelVariables}


def plan(configuration: str, step: float, extra: list[str] = ()) -> list[str]:
    vr = references()
    return [f"fmu car {FULL_CAR_FMU}", f"string car {vr['configuration']} {configuration}", f"step {step!r}",
            f"stop {STOP!r}", *extra, *(f"output car {vr[name]}" for name in OUTPUTS)]


@pytest.fixture(scope="module")
def configurations(system) -> list[str]:
    found = carried(system, FULL_CAR)
    assert len(found) >= 7 and FULL_CAR.default in found, found  # the four of cosim.export.full_car and ssp/full-car's
    return found


@pytest.fixture(scope="module")
def masters(system, configurations):
    """The master's default coupling at 1 ms of each whole-car configuration."""
    return {c: simulate(system, c, stop_time=STOP, step_size=1e-3) for c in configurations}


def expected(master, every: int, names=OUTPUTS) -> np.ndarray:
    return np.column_stack([master["time"][::every], *(master[name][::every] for name in names)])


def test_fmpy_validates_the_whole_car_fmu(built):
    assert validate_fmu(str(FULL_CAR_FMU)) == []


def test_the_whole_car_fmu_names_its_corners_and_its_road_inputs(built):
    variables = {v.name: v for v in read_model_description(str(FULL_CAR_FMU)).modelVariables}
    assert [n for n, v in variables.items() if v.causality == "input"] == [f"road.{w}.input" for w in WHEELS]
    for name in ("plant.heave.a", "plant.pitch.angle", "plant.roll.angle", "plant.rl.tire.force", "actuator_rr.force"):
        assert variables[name].causality == "output", name
    for name in ("actuator_fl.damping", "controller_rr.gain.wheel_acceleration", "plant.cg.front", "road.track.rear"):
        assert variables.get(name) is not None and variables[name].causality == "parameter", name


@pytest.mark.parametrize("step", STEPS)
def test_in_a_c_host_the_whole_car_fmu_is_the_masters_default_coupling(c_host, configurations, masters, tmp_path,
                                                                       step):
    for configuration in configurations:
        done, result = run_host(c_host, plan(configuration, step), tmp_path)
        assert done.returncode == 0, (configuration, done.stderr[-3000:])
        assert_within_peak(result, expected(masters[configuration], round(step / 1e-3)), 1e-12, configuration,
                           ["time", *OUTPUTS])


def test_in_a_clean_python_fmpy_runs_the_whole_car_fmu_as_the_master(clean_python, masters, tmp_path):
    chosen = [FULL_CAR.default, "full-car-lqr", "full-car-hydraulic"]
    runs = [[f"{c} {h}", str(FULL_CAR_FMU), None, STOP, h, {"configuration": c}] for c in chosen for h in STEPS]
    results = run_script(clean_python, {"simulate": runs, "outputs": OUTPUTS}, tmp_path)
    for configuration in chosen:
        for step in STEPS:
            assert_within_peak(results[f"{configuration} {step}"], expected(masters[configuration],
                               round(step / 1e-3)), 1e-12, f"{configuration} at {step} s", ["time", *OUTPUTS])


@pytest.mark.parametrize("configuration", [FULL_CAR.default, "full-car-modal-skyhook"])
def test_libcosim_runs_the_whole_car_fmu_as_the_master(masters, configuration):
    rows = libcosim_rows(FULL_CAR_FMU, configuration, 1e-2, STOP, OUTPUTS)
    assert_within_peak(rows, expected(masters[configuration], 10)[1:, 1:], 1e-12, f"libcosim, {configuration}",
                       OUTPUTS)


@pytest.mark.parametrize("configuration", [FULL_CAR.default, "full-car-lqr"])
def test_ecos_runs_the_whole_car_fmu_as_the_master(ecos, masters, configuration):
    rows = ecos_rows(ecos, FULL_CAR_FMU, configuration, 1e-2, STOP, OUTPUTS)
    assert_within_peak(rows, expected(masters[configuration], 10)[:, 1:], 1e-12, f"ecos, {configuration}", OUTPUTS)


def test_a_moved_centre_of_gravity_moves_the_road_inside_the_fmu(c_host, system, tmp_path):
    """plant.cg.front set on the FMU: its road's wheelbase follows (the plan's follow record), read
    back as the value in effect, and the run is the master's with the same override (whose road
    follows the car in cosim.runtime.parameters) to 1e-12. Without the follow the rear wheels
    would meet the bump 27 ms early (2.814 m against 3.203 m at 20 m/s)."""
    from cosim import parameter_values

    configuration, moved = "full-car-passive", {"plant.cg.front": 1.4}
    vr = references()
    wheelbase = parameter_values(system, configuration, moved)["road.wheelbase"]
    master = simulate(system, configuration, moved, stop_time=STOP, step_size=1e-3)
    done, result = run_host(c_host, plan(configuration, 1e-3, [f"real car {vr['plant.cg.front']} 1.4"]), tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    assert_within_peak(result, expected(master, 1), 1e-12, "cg.front = 1.4 m", ["time", *OUTPUTS])
    assert wheelbase == pytest.approx(1.4 + parameter_values(system, configuration)["plant.cg.rear"], rel=1e-15)

    import fmpy.fmi2
    from fmpy import extract

    description = read_model_description(str(FULL_CAR_FMU))
    slave = fmpy.fmi2.FMU2Slave(guid=description.guid, unzipDirectory=extract(str(FULL_CAR_FMU), str(tmp_path / "u")),
                                modelIdentifier=FULL_CAR.model, instanceName="car")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setString([vr["configuration"]], [configuration])
    before = slave.getReal([vr["road.wheelbase"]])[0]
    slave.setReal([vr["plant.cg.front"]], [1.4])
    after = slave.getReal([vr["road.wheelbase"]])[0]
    slave.setReal([vr["road.wheelbase"]], [2.5])  # the host's own value wins
    own = slave.getReal([vr["road.wheelbase"]])[0]
    slave.freeInstance()  # in initialization mode: fmi2Terminate is not a call of that state
    assert before == pytest.approx(parameter_values(system, configuration)["road.wheelbase"], rel=1e-15)
    assert after == pytest.approx(wheelbase, rel=1e-15) and own == 2.5


def test_the_external_road_with_its_slopes_is_the_internal_road(c_host, system, tmp_path):
    """Four road inputs, one per wheel, set with their slopes (fmi2SetRealInputDerivatives, order 1)
    at each communication point, against the master with the same road inside: a CSV track per
    side of straight pieces 10 ms long (the TwoTrackRoad's csv profile by time), the rear wheels
    0.14 s behind (road.wheelbase 2.8 m at 20 m/s), so that every knot is a communication point and
    the polynomial the FMU takes over a step is the road itself. Every state and acceleration within
    1e-9 of its peak. Not the tire forces, which feed the road through: read after a step and before
    the host sets the next point's road, they are the polynomial's (in any FMU with an input), and
    at a knot that rounding puts on the other segment, or the first (whose slope the road gives as
    0), that is the wrong slope's for one point (measured: 0 elsewhere; the states, which the next
    point's input sets right, stay equal)."""
    generator = np.random.default_rng(5)
    knots = np.arange(0.0, STOP + 0.0101, 0.01)
    files = {}
    for side in ("left", "right"):
        heights = np.cumsum(generator.normal(0.0, 0.003, knots.size)) * (knots > 0)  # from the level road on
        files[side] = tmp_path / f"{side}.csv"
        files[side].write_text("time [s],elevation [m]\n" + "".join(f"{float(t)!r},{float(z)!r}\n"
                                                                   for t, z in zip(knots, heights)))
    road = {"road.profile": "csv", "road.file.left": str(files["left"]), "road.file.right": str(files["right"]),
            "road.wheelbase": 2.8, "road.time": 0.1}
    master = simulate(system, FULL_CAR.default, road, stop_time=STOP, step_size=1e-3)
    columns = [master["time"]]
    for wheel in WHEELS:
        columns += [master[f"road.{wheel}.{q}"] for q in ("z", "v")]
    np.savetxt(tmp_path / "road.csv", np.column_stack(columns), delimiter=",", comments="",
               header="t," + ",".join(f"{w}.{q}" for w in WHEELS for q in ("z", "v")))
    vr = references()
    external = [f"string car {vr['road.source']} external", f"inputs {tmp_path / 'road.csv'}"]
    for k, wheel in enumerate(WHEELS):
        external += [f"input car {vr[f'road.{wheel}.input']} {1 + 2 * k}",
                     f"derivative car {vr[f'road.{wheel}.input']} 1 {2 + 2 * k}"]
    done, result = run_host(c_host, plan(FULL_CAR.default, 1e-3, external), tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    inside = [name for name in OUTPUTS if not name.startswith("road.") and not name.endswith("tire.force")]
    picked = [0, *(1 + OUTPUTS.index(name) for name in inside)]
    assert_within_peak(result[:, picked], expected(master, 1, inside), 1e-9, "the external road", ["time", *inside])
    held = [line for line in external if not line.startswith("derivative")]
    done, result = run_host(c_host, plan(FULL_CAR.default, 1e-3, held), tmp_path)
    assert done.returncode == 0, done.stderr[-3000:]
    error = np.max(np.abs(result[:, 1] - master["plant.heave.a"])) / np.max(np.abs(master["plant.heave.a"]))
    assert error > 1e-6, error  # without the slopes the road is held over each step: the slopes are what count
