"""Bad input: each a clear error naming the culprit, with no traceback and no result file."""

from __future__ import annotations

import math
import zipfile

import pytest

from conftest import SSP, edited_ssp, run_cli
from cosim import load_system, simulate
from cosim.errors import ConfigurationError, ParameterError


@pytest.mark.parametrize("name, value, expected", [
    ("plant.body.mass", -1.0, r"plant\.body\.mass = -1\.0: expected a finite number in \(0, inf\) kg"),
    ("plant.wheel.mass", 0.0, r"plant\.wheel\.mass = 0\.0: expected .*\(0, inf\) kg"),
    ("actuator.time_constant", 0.0, r"actuator\.time_constant = 0\.0: expected .*\(0, 10\) s"),
    ("plant.tire.stiffness", math.nan, r"plant\.tire\.stiffness = nan"),
    ("controller.actuator_gain", math.inf, r"controller\.actuator_gain = inf"),
    ("road.profile", "bumpy", r"road\.profile = 'bumpy': expected one of 'flat', 'step', 'sine'"),
])
def test_invalid_parameter_is_named_by_the_fmu(system, name, value, expected):
    with pytest.raises(ParameterError, match=expected):
        simulate(system, "passive", {name: value}, stop_time=0.1)


def test_all_invalid_parameters_are_reported_together(system):
    with pytest.raises(ParameterError) as error:
        simulate(system, "passive", {"plant.body.mass": -1.0, "actuator.time_constant": -2.0}, stop_time=0.1)
    assert "plant.body.mass" in str(error.value) and "actuator.time_constant" in str(error.value)


def test_system_still_runs_after_a_rejected_parameter(system):
    with pytest.raises(ParameterError):
        simulate(system, "passive", {"plant.body.mass": -1.0}, stop_time=0.1)
    assert simulate(system, "passive", stop_time=0.1)["time"][-1] == pytest.approx(0.1)


def test_unknown_set_name_lists_the_known_ones(system):
    with pytest.raises(ConfigurationError, match=r"unknown parameter 'plant\.body\.mas'.*plant\.body\.mass"):
        simulate(system, "passive", {"plant.body.mas": 1.0}, stop_time=0.1)


def test_unknown_configuration_lists_the_known_ones(system):
    with pytest.raises(ConfigurationError, match="unknown configuration 'sporty'.*passive, .*thesis-ch4-initial"):
        simulate(system, "sporty", stop_time=0.1)


@pytest.mark.parametrize("stop, step, expected", [
    (1.0, 0.0, "step size = 0.0 s: expected a positive"),
    (1.0, -1e-3, "step size = -0.001 s: expected a positive"),
    (1.0, 2.0, "step size = 2.0 s: expected at most the simulated interval 1.0 s"),
    (1.0, 0.3, "step size = 0.3 s: expected a whole fraction"),
    (-1.0, 1e-3, "stop time = -1.0 s: expected a time after"),
    (1.0, math.nan, "step size = nan: expected a finite"),
])
def test_bad_times(system, stop, step, expected):
    with pytest.raises(ConfigurationError, match=expected):
        simulate(system, "passive", stop_time=stop, step_size=step)


def test_unconnected_input_is_refused(tmp_path):
    broken = tmp_path / "broken.ssp"
    edited_ssp(broken, {"SystemStructure.ssd": lambda ssd: ssd.replace(
        '<ssd:Connection startElement="controller" startConnector="current" endElement="actuator" '
        'endConnector="current"/>', "")})
    with pytest.raises(ConfigurationError, match=r"input actuator\.current is not connected"):
        load_system(broken)


def test_unknown_variable_and_output_to_output_are_listed_together(tmp_path):
    broken = tmp_path / "broken.ssp"
    edited_ssp(broken, {"SystemStructure.ssd": lambda ssd: ssd.replace(
        'endConnector="road.z"', 'endConnector="road.zz"').replace(
        'startElement="actuator" startConnector="force" endElement="plant" endConnector="actuator.force"',
        'startElement="actuator" startConnector="force" endElement="plant" endConnector="body.a"')})
    with pytest.raises(ConfigurationError) as error:
        load_system(broken)
    message = str(error.value)
    assert "plant has no variable 'road.zz'" in message
    assert "must join an output to an input, not an output to an output" in message
    assert "input plant.road.z is not connected" in message


def test_ssd_failing_its_schema_is_refused(tmp_path):
    broken = tmp_path / "broken.ssp"
    edited_ssp(broken, {"SystemStructure.ssd": lambda ssd: ssd.replace("<ssd:Elements>", "<ssd:Elementz>", 1)})
    with pytest.raises(ConfigurationError, match="invalid SystemStructure.ssd"):
        load_system(broken)


def test_missing_fmu_is_named(tmp_path):
    broken = tmp_path / "broken.ssp"
    edited_ssp(broken, {"SystemStructure.ssd": lambda ssd: ssd.replace("resources/QuarterCar.fmu",
                                                                   "resources/Missing.fmu")})
    with pytest.raises(ConfigurationError, match="component 'plant': its FMU 'resources/Missing.fmu' is not in"):
        load_system(broken)


def test_missing_empty_and_corrupt_ssp(tmp_path):
    with pytest.raises(ConfigurationError, match="no SSP file at"):
        load_system(tmp_path / "nothing.ssp")
    (tmp_path / "empty.ssp").write_bytes(b"")
    with pytest.raises(ConfigurationError, match="not a zip file"):
        load_system(tmp_path / "empty.ssp")
    (tmp_path / "garbage.ssp").write_bytes(b"PK\x03\x04 definitely not a zip archive")
    with pytest.raises(ConfigurationError, match="not a zip file"):
        load_system(tmp_path / "garbage.ssp")
    with zipfile.ZipFile(tmp_path / "nossd.ssp", "w") as archive:
        archive.writestr("readme.txt", "no system here")
    with pytest.raises(ConfigurationError, match="has no SystemStructure.ssd"):
        load_system(tmp_path / "nossd.ssp")


def test_archive_entries_escaping_the_folder_are_refused(tmp_path):
    evil = tmp_path / "evil.ssp"
    with zipfile.ZipFile(evil, "w") as archive:
        archive.writestr("SystemStructure.ssd", "<x/>")
        archive.writestr("../outside.txt", "escape")
    with pytest.raises(ConfigurationError, match="would escape"):
        load_system(evil)
    assert not (tmp_path.parent / "outside.txt").exists()


@pytest.mark.parametrize("arguments, culprit", [
    (["--set", "plant.body.mass=-5"], "plant.body.mass = -5.0"),
    (["--set", "actuator.time_constant=0"], "actuator.time_constant = 0.0"),
    (["--set", "plant.tire.stiffness=nan"], "plant.tire.stiffness = nan"),
    (["--set", "plant.body.mas=300"], "unknown parameter 'plant.body.mas'"),
    (["--set", "plant.body.mass"], "expected NAME=VALUE"),
    (["--set", "plant.body.mass=heavy"], "plant.body.mass = 'heavy': expected a Real"),
    (["--ssp", "missing.ssp"], "no SSP file at missing.ssp"),
    (["--configuration", "sporty"], "unknown configuration 'sporty'"),
])
def test_cli_errors_are_clear_and_write_nothing(tmp_path, arguments, culprit):
    (tmp_path / "corrupt.ssp").write_bytes(b"not a zip")
    completed = run_cli("simulate", "--ssp", str(SSP), "--stop-time", "0.2", "--out", "result.csv",
                     "--plot", "result.png", *arguments, cwd=tmp_path)
    assert completed.returncode == 2
    assert culprit in completed.stderr
    assert "Traceback" not in completed.stderr + completed.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["corrupt.ssp"]


def test_cli_corrupt_ssp(tmp_path):
    (tmp_path / "corrupt.ssp").write_bytes(b"not a zip")
    completed = run_cli("simulate", "--ssp", "corrupt.ssp", "--out", "r.csv", cwd=tmp_path)
    assert completed.returncode == 2 and "corrupt.ssp is not an SSP archive" in completed.stderr
    assert not (tmp_path / "r.csv").exists()


def test_cli_unconnected_input_names_it_and_writes_nothing(tmp_path):
    broken = tmp_path / "broken.ssp"
    edited_ssp(broken, {"SystemStructure.ssd": lambda ssd: ssd.replace(
        '<ssd:Connection startElement="plant" startConnector="suspension.velocity" endElement="actuator" '
        'endConnector="stroke.velocity"/>', "")})
    completed = run_cli("simulate", "--ssp", "broken.ssp", "--out", "r.csv", "--plot", "r.png", cwd=tmp_path)
    assert completed.returncode == 2
    assert "input actuator.stroke.velocity is not connected" in completed.stderr
    assert "Traceback" not in completed.stderr + completed.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.ssp"]


def test_a_reused_instance_still_reports_its_parameters(system):
    """A system keeps its FMUs between runs; one kept while another system's instances of
    the same names came and went must still hear its own FMU's messages."""
    simulate(system, "passive", stop_time=0.01)
    with load_system(SSP) as other:
        with pytest.raises(ParameterError):
            simulate(other, "passive", {"plant.body.mass": -1.0}, stop_time=0.01)
    with pytest.raises(ParameterError, match=r"plant\.body\.mass = -2\.0"):
        simulate(system, "passive", {"plant.body.mass": -2.0}, stop_time=0.01)
    assert simulate(system, "passive", stop_time=0.01)["time"][-1] == pytest.approx(0.01)


# -- every ParameterError reaches the host with its words ------------------------------------------
#
# Each `raise ParameterError(` in the packages an FMU carries, by (file, function), and how a host
# makes it happen: through the built FMUs in the master (its message is what the FMU logged), or
# for what no FMI call reaches, through the slave in-process (its log queue) or the command line.

def _through_the_fmus(configuration, overrides):
    def run(system, tmp_path):
        with pytest.raises(ParameterError) as caught:
            simulate(system, configuration, overrides, stop_time=0.01)
        return str(caught.value)
    return run


def _through_the_slave(model, values):
    def run(system, tmp_path):
        from cosim.export.components import component_of, slave_class

        slave = slave_class(component_of(model))(instance_name="probe")
        slave.parameter_values.update(values)
        slave.exit_initialization_mode()
        return "\n".join(message.msg for message in slave.log_queue)
    return run


def _through_the_cli(*arguments):
    def run(system, tmp_path):
        completed = run_cli(*arguments, cwd=tmp_path)
        assert completed.returncode == 2 and "Traceback" not in completed.stderr, completed.stderr
        return completed.stderr
    return run


RAISE_SITES = {
    ("fmu_runtime/declarations.py", "validate_fields"):
        (_through_the_fmus("passive", {"plant.body.mass": -1.0}), "plant.body.mass = -1.0: expected a finite number"),
    ("fmu_runtime/declarations.py", "from_fmi_values"):
        (_through_the_slave("QuarterCar", {"body.masss": 1.0}), "probe.body.masss = 1.0: expected a known parameter"),
    ("plant/road_profile.py", "read_csv_road"):
        (_through_the_fmus("passive", {"road.profile": "csv", "road.file": "no-such-road.csv"}),
         "road.file = 'no-such-road.csv': expected a CSV file"),
    ("plant/two_track_road.py", "__post_init__"):
        (_through_the_slave("TwoTrackRoad", {"profile": "csv", "file.left": "speed-hump.csv"}),
         "probe.file.right = '': expected a CSV file for the csv profile"),
    ("plant/two_track_road.py", "__init__"):
        (_through_the_slave("TwoTrackRoad", {"profile": "csv", "file.left": "no-such-road.csv",
                                              "file.right": "speed-hump.csv"}),
         "probe.file.left = 'no-such-road.csv': expected a CSV file"),
    ("actuator/hydraulic_actuator.py", "__post_init__"):
        (_through_the_fmus("thesis-ch4-optimised-hydraulic", {"actuator.pressure.return": 2e7}),
         "actuator.pressure.return = 20000000.0: expected a pressure below pressure.supply"),
    ("actuator/hydraulic_sizing.py", "size"):
        (_through_the_cli("size-actuator", "--solenoid-gain", "0.1"), "solenoid_gain = 0.1: expected"),
}


def _raise_sites() -> set[tuple[str, str]]:
    """(file, function) of every ``raise ParameterError(...)`` in the packages the FMUs bundle."""
    import ast
    from pathlib import Path

    from cosim.export.components import PROJECT_PACKAGES, package_folder

    sites = set()
    for package in PROJECT_PACKAGES:
        for path in sorted(package_folder(package).glob("*.py")):
            tree = ast.parse(path.read_text())
            for function in ast.walk(tree):
                if not isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    continue
                for node in ast.walk(function):
                    if isinstance(node, ast.Raise) and node.exc is not None and any(
                            isinstance(call, ast.Call) and getattr(call.func, "id", "") == "ParameterError"
                            for call in ast.walk(node.exc)):
                        sites.add((f"{package}/{Path(path).name}", function.name))
    return sites


def test_the_raise_sites_are_all_listed():
    assert _raise_sites() == set(RAISE_SITES), "list a new raise site in RAISE_SITES, with how a host reaches it"


@pytest.mark.parametrize("site", sorted(RAISE_SITES), ids=lambda site: f"{site[0]}:{site[1]}")
def test_every_raise_sites_message_reaches_the_host(system, tmp_path, site):
    trigger, expected = RAISE_SITES[site]
    assert expected in trigger(system, tmp_path)


def test_a_parameter_error_is_built_from_its_problems_only():
    error = ParameterError([("body.mass", -5.0, "a finite number in (0, inf) kg")])
    assert str(error) == "body.mass = -5.0: expected a finite number in (0, inf) kg"
    assert str(error.within("plant")) == "plant.body.mass = -5.0: expected a finite number in (0, inf) kg"
    assert str(ParameterError(["plant: rejected"]).within("plant")) == "plant: rejected"
    for bad in ("a bare message", [], [("body.mass", -5.0)], [""]):
        with pytest.raises(TypeError):
            ParameterError(bad)
