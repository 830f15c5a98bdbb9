"""The ``suspension`` command and the README's Python example, as a user runs them."""

from __future__ import annotations

import csv
import re
import subprocess

import numpy as np
import pytest

from conftest import CLI, REPOSITORY, SSP


def _cli(*arguments, cwd):
    return subprocess.run([str(CLI), *arguments], capture_output=True, text=True, cwd=cwd, timeout=600)


def test_validate_finds_no_problem(built, tmp_path):
    completed = _cli("validate", "--ssp", str(SSP), cwd=tmp_path)
    assert completed.returncode == 0, completed.stdout + completed.stderr
    assert completed.stdout.strip().endswith("0 problem(s)")


def test_validate_counts_problems(built, tmp_path):
    (tmp_path / "broken.fmu").write_bytes(b"not an fmu")
    completed = _cli("validate", "--ssp", str(SSP), "broken.fmu", cwd=tmp_path)
    assert completed.returncode >= 1 and "broken.fmu:" in completed.stdout


def test_simulate_writes_csv_and_plot(built, tmp_path):
    completed = _cli("simulate", "--parameters", "thesis-ch4-initial", "--set", "road.height=0.0762",
                     "--stop-time", "1.0", "--out", "result.csv", "--plot", "result.png", cwd=tmp_path)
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
    completed = _cli("step-response", "--stop-time", "1.0", "--out-dir", "out", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    table = completed.stdout
    assert "passive" in table and "thesis-ch4-initial" in table
    assert (tmp_path / "out" / "step_response.png").is_file()
    header = (tmp_path / "out" / "step_response.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "time" and "passive/plant.body.a" in header and "thesis-ch4-initial/plant.body.z" in header


def test_help_lists_the_commands():
    completed = subprocess.run([str(CLI), "--help"], capture_output=True, text=True)
    for command in ("build", "validate", "simulate", "step-response"):
        assert command in completed.stdout


def test_readme_python_example_runs(built, tmp_path, monkeypatch):
    readme = (REPOSITORY / "README.md").read_text()
    example = re.search(r"```python\n(.*?)```", readme, re.S).group(1)
    (tmp_path / "fmus").symlink_to(REPOSITORY / "fmus")
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(example, "README.md", "exec"), namespace)
    assert namespace["result"]["plant.body.a"].size == 1001
    assert (tmp_path / "result.csv").is_file()
