"""The ``suspension`` command, as a user runs it (the README's and the site's examples: test_docs.py)."""

from __future__ import annotations

import csv
import re
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from conftest import CLI, REPOSITORY, SSP, edited_ssp, run_cli


def test_validate_finds_no_problem(built, tmp_path):
    completed = run_cli("validate", "--ssp", str(SSP), cwd=tmp_path)
    assert completed.returncode == 0, completed.stdout + completed.stderr
    assert completed.stdout.strip().endswith("0 problem(s)")


def test_validate_counts_problems(built, tmp_path):
    (tmp_path / "broken.fmu").write_bytes(b"not an fmu")
    completed = run_cli("validate", "--ssp", str(SSP), "broken.fmu", cwd=tmp_path)
    assert completed.returncode >= 1 and "broken.fmu:" in completed.stdout


def test_simulate_writes_csv_and_plot(built, tmp_path):
    completed = run_cli("simulate", "--ssp", str(SSP), "--configuration", "thesis-ch4-initial",
                        "--set", "road.height=0.0762", "--stop-time", "1.0", "--out", "result.csv",
                        "--plot", "result.png", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    with open(tmp_path / "result.csv") as handle:
        header = next(csv.reader(handle))
    assert header[0] == "time" and "plant.body.a" in header and "actuator.force" in header
    data = np.loadtxt(tmp_path / "result.csv", delimiter=",", skiprows=1)
    assert data.shape == (1001, len(header))
    assert data[-1, 0] == pytest.approx(1.0)
    assert np.max(data[:, header.index("road.z")]) == pytest.approx(0.0762)
    assert (tmp_path / "result.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_step_response_job(built, tmp_path):
    completed = run_cli("step-response", "--ssp", str(SSP), "--stop-time", "1.0", "--out-dir", "out", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    table = completed.stdout
    assert "passive" in table and "thesis-ch4-initial" in table
    assert (tmp_path / "out" / "step_response.png").is_file()
    header = (tmp_path / "out" / "step_response.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "time" and "passive/plant.body.a" in header and "thesis-ch4-initial/plant.body.z" in header


def test_the_console_script_runs(built, tmp_path):
    """The installed ``suspension`` command itself: its help lists every sub-command, and a
    purposeful error is one ``error:`` paragraph with exit status 2."""
    completed = subprocess.run([str(CLI), "--help"], capture_output=True, text=True)
    for command in ("build", "validate", "simulate", "step-response", "describe", "frequency-response", "optimise",
                    "size-actuator", "sweep", "step-study", "optimise-ch5", "report"):
        assert command in completed.stdout
    failed = subprocess.run([str(CLI), "simulate", "--ssp", str(tmp_path / "missing.ssp")], capture_output=True,
                            text=True, cwd=tmp_path)
    assert failed.returncode == 2 and failed.stderr.startswith("error: no SSP file at ") and not failed.stdout


def test_validate_exit_status_counts_the_problems_of_a_broken_ssp(built, tmp_path):
    broken = edited_ssp(tmp_path / "broken.ssp", {"SystemStructure.ssd": lambda ssd: ssd.replace(
        'startElement="road" startConnector="z" endElement="plant" endConnector="road.z"',
        'startElement="road" startConnector="v" endElement="plant" endConnector="body.z"')})
    completed = run_cli("validate", "--ssp", str(broken), cwd=tmp_path)
    problems = completed.stdout.strip().splitlines()[:-1]
    assert completed.returncode == len(problems) == 2, completed.stdout
    assert "must join an output to an input, not an output to an output" in problems[0]
    assert "input plant.road.z is not connected" in problems[1]


def test_validate_checks_parameter_sets_against_the_fmus_bounds(built, tmp_path):
    broken = edited_ssp(tmp_path / "broken.ssp", {"resources/parameters/passive/plant.ssv": lambda ssv: ssv.replace(
        '<ssv:Real value="291.878058"', '<ssv:Real value="-291.878058"')})
    completed = run_cli("validate", "--ssp", str(broken), cwd=tmp_path)
    assert completed.returncode == 1, completed.stdout
    assert "passive/plant.ssv: plant.body.mass = -291.878058 is below its minimum 0.0 kg" in completed.stdout


def test_step_study_prints_writes_and_compares(built, tmp_path):
    completed = run_cli("step-study", "--ssp", str(SSP), "--configuration", "thesis-ch4-optimised",
                        "thesis-ch5-asymmetric", "--heights", "-4in", "--stop-time", "1.0", "--step-size", "0.001",
                        "--out-dir", "study", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    rows = list(csv.DictReader(open(tmp_path / "study" / "step_study.csv")))
    assert [r["configuration"] for r in rows] == ["thesis-ch4-optimised", "thesis-ch5-asymmetric"]
    assert float(rows[0]["step_height_m"]) == pytest.approx(-0.1016)
    assert float(rows[0]["airborne_time_s"]) > 0.03  # lift-off switched on for the ch. IV design too
    change = float(rows[1]["ise_body_acceleration_m2_s3"]) / float(rows[0]["ise_body_acceleration_m2_s3"]) - 1
    assert f"{change:+.1%}" in completed.stdout
    assert (tmp_path / "study" / "step_study.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_asymmetric_map_cli_writes_its_cells(built, tmp_path):
    """A 1 x 2 map: one CSV row per cell with the grid's gains; a badly spaced grid is refused."""
    completed = run_cli("asymmetric-map", "--ssp", str(SSP), "--c3", "-100", "--c6", "100", "400", "--limits", "none",
                        "--workers", "1", "--out-dir", "map", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    rows = list(csv.DictReader(open(tmp_path / "map" / "asymmetric_map.csv")))
    assert [(float(r["C3_lb_s_per_ft"]), float(r["C6_lb_per_ft"])) for r in rows] == [(-100.0, 100.0), (-100.0, 400.0)]
    assert all(float(r["J_plus_m2_s3"]) <= float(r["J_plus_symmetric_m2_s3"]) + float(r["J_minus_symmetric_m2_s3"])
               for r in rows)
    assert "| -100 lb s/ft |" in completed.stdout
    refused = run_cli("asymmetric-map", "--ssp", str(SSP), "--c3", "0", "-100", "--c6", "100", cwd=tmp_path)
    assert refused.returncode == 2 and "C3 grid 0 -100: expected finite values, ascending and evenly spaced" in \
        refused.stderr


def test_step_study_names_an_unknown_configuration(built, tmp_path):
    completed = run_cli("step-study", "--ssp", str(SSP), "--configuration", "no-such-design", "--heights", "3in",
                        "--out-dir", "study", cwd=tmp_path)
    assert completed.returncode == 2
    assert "no-such-design" in completed.stderr and "thesis-ch5-asymmetric" in completed.stderr
    assert not (tmp_path / "study").exists()


def test_the_project_folder_is_found_from_the_variable_then_the_working_directory(tmp_path, monkeypatch):
    """cosim.paths: $SUSPENSION_PROJECT, else the nearest folder holding ssp/SystemStructure.ssd at or
    above the working directory; a variable naming a folder without the sources is an error."""
    from cosim.errors import ConfigurationError
    from cosim.paths import built_folder, configurations_folder, project_root

    other = tmp_path / "other"
    (other / "ssp").mkdir(parents=True)
    (other / "ssp" / "SystemStructure.ssd").write_text("<ssd/>")
    monkeypatch.delenv("SUSPENSION_PROJECT", raising=False)
    monkeypatch.chdir(other / "ssp")
    assert project_root() == other and configurations_folder() == other / "ssp" / "parameters"
    monkeypatch.chdir(REPOSITORY / "tests" / "hosts")
    assert project_root() == REPOSITORY and built_folder() == REPOSITORY / "fmus"
    monkeypatch.setenv("SUSPENSION_PROJECT", str(other))
    assert project_root() == other
    monkeypatch.setenv("SUSPENSION_PROJECT", str(tmp_path))
    with pytest.raises(ConfigurationError, match=r"SUSPENSION_PROJECT=.*: no ssp/SystemStructure.ssd there"):
        project_root()
    completed = run_cli("build", cwd=tmp_path)
    assert completed.returncode == 2 and "SUSPENSION_PROJECT=" in completed.stderr


def test_the_packages_work_installed_outside_a_checkout(built, tmp_path):
    """The packages copied as an installation puts them (no ssp/ beside them), run from a folder
    outside the checkout: they co-simulate a built SSP; a build finds no project folder and says
    so; with SUSPENSION_PROJECT naming the sources it builds FMUs that run as the shipped ones."""
    import shutil
    import sys

    site, elsewhere = tmp_path / "site", tmp_path / "elsewhere"
    for package in ("cosim", "fmu_runtime", "plant", "actuator", "controller"):
        shutil.copytree(REPOSITORY / package, site / package, ignore=shutil.ignore_patterns("__pycache__"))
    elsewhere.mkdir()

    def suspension(*arguments, **environment):
        return subprocess.run([sys.executable, "-c", "import sys, cosim; from cosim.cli import main; "
                               "print('from', cosim.__file__); sys.exit(main(sys.argv[1:]))", *arguments],
                              capture_output=True, text=True, cwd=elsewhere, timeout=600,
                              env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path), "PYTHONPATH": str(site),
                                   **environment})

    shipped = suspension("simulate", "--ssp", str(SSP), "--configuration", "thesis-ch4-initial", "--stop-time",
                         "0.5", "--out", "shipped.csv")
    assert shipped.returncode == 0, shipped.stderr
    assert f"from {site / 'cosim' / '__init__.py'}" in shipped.stdout
    lost = suspension("build", "--destination", "built")
    assert lost.returncode == 2 and "error: no project folder" in lost.stderr and not (elsewhere / "built").exists()
    built_here = suspension("build", "--destination", "built", SUSPENSION_PROJECT=str(REPOSITORY))
    assert built_here.returncode == 0, built_here.stderr
    again = suspension("simulate", "--ssp", "built/ActiveSuspension.ssp", "--configuration", "thesis-ch4-initial",
                       "--stop-time", "0.5", "--out", "again.csv")
    assert again.returncode == 0, again.stderr
    first, second = (np.loadtxt(elsewhere / name, delimiter=",", skiprows=1) for name in ("shipped.csv", "again.csv"))
    assert first.shape == second.shape and np.array_equal(first, second)


def test_the_former_option_name_still_chooses_the_configuration(built, tmp_path):
    """--configuration is the option's name; --parameters, its former name, still works and is not advertised."""
    new = run_cli("describe", "--ssp", str(SSP), "--configuration", "passive", cwd=tmp_path)
    old = run_cli("describe", "--ssp", str(SSP), "--parameters", "passive", cwd=tmp_path)
    assert new.returncode == old.returncode == 0 and new.stdout == old.stdout and "configuration passive" in new.stdout
    assert "--parameters" not in run_cli("simulate", "--help", cwd=tmp_path).stdout


def test_a_length_option_takes_metres_or_inches_with_their_suffix():
    """One unit per option name: metres, with the thesis's inches accepted where they are written so."""
    import argparse

    from cosim.cli.common import length

    assert length("0.1016") == pytest.approx(0.1016, rel=1e-15)
    assert length("4in") == pytest.approx(0.1016, rel=1e-15) and length("-3in") == pytest.approx(-0.0762, rel=1e-15)
    with pytest.raises(argparse.ArgumentTypeError, match="expected a length in m, or in inches"):
        length("4 inches")


def test_help_imports_neither_numpy_nor_fmpy_nor_the_runtime():
    """``suspension --help`` and every ``suspension COMMAND --help``, in a fresh interpreter: parsing
    imports none of what the commands run (issue 30; a test of modules loaded, not of time)."""
    code = textwrap.dedent("""
        import sys
        from cosim.cli import make_parser, main

        commands = [[]]
        for action in make_parser()._subparsers._group_actions:
            for name, sub in action.choices.items():
                laws = [a for a in sub._actions if a.__class__.__name__ == "_SubParsersAction"]
                commands += [[name, law] for a in laws for law in a.choices] or [[name]]
        heavy = ("numpy", "fmpy", "scipy", "cosim.runtime.master", "cosim.runtime.system")
        for command in commands:
            try:
                main([*command, "--help"])
            except SystemExit:
                pass
            loaded = [m for m in heavy if m in sys.modules]
            if loaded:
                print("suspension", *command, "--help imported", *loaded, file=sys.stderr)
                sys.exit(1)
        print(len(commands), file=sys.stderr)
        """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert int(done.stderr.split()[-1]) >= 15, done.stderr  # every sub-command (and design's laws) was asked


def test_the_version_is_the_changelogs_newest(tmp_path):
    """``suspension --version`` prints the package's version, the one CHANGELOG.md records newest."""
    from fmu_runtime import __version__

    done = subprocess.run([str(CLI), "--version"], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert done.returncode == 0 and done.stdout.strip() == f"suspension {__version__}", done.stdout + done.stderr
    newest = re.search(r"^## \[([^\]]+)\]", (REPOSITORY / "CHANGELOG.md").read_text(), re.M)
    assert newest and newest[1] == __version__, newest
