"""Parameter sweeps: the same table serially and on a real dask.distributed cluster."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import SSP, run_cli

from cosim.errors import ConfigurationError
from cosim.analysis.sweep import Road, cases, grid_design, random_design, run_sweep

ROADS = [Road("step", 0.0762), Road("step", -0.0762)]


def _design():
    return grid_design({"controller.gain.deflection": [-5000.0, 0.0]}) + [{"plant.body.mass": -1.0}]


def test_dask_cluster_gives_the_serial_table(built):
    from distributed import LocalCluster

    all_cases = cases(_design(), ROADS)
    serial = run_sweep(SSP, "thesis-ch4-optimised", all_cases, 0.5, 1e-3, workers=1, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        parallel = run_sweep(SSP, "thesis-ch4-optimised", all_cases, 0.5, 1e-3, scheduler=cluster.scheduler_address,
                             progress=False)
    assert [row["case"] for row in parallel] == list(range(len(all_cases)))
    for a, b in zip(serial, parallel):
        assert a.keys() == b.keys()
        for key in a:
            assert (a[key] == b[key]) or (isinstance(a[key], float) and math.isnan(a[key]) and math.isnan(b[key])), key
    failed = [row for row in serial if row["status"] == "failed"]
    assert len(failed) == 2 and all("plant.body.mass = -1.0" in row["error"] for row in failed)
    ok = [row for row in serial if row["status"] == "ok"]
    assert all(row["ise_body_acceleration"] > 0 and row["peak_suspension_deflection"] > 0 for row in ok)


def test_metrics_against_the_co_simulation(system):
    """The sweep's row equals metrics computed here from the same run."""
    from cosim import simulate

    case = cases([{"controller.gain.deflection": -2000.0}], [Road("step", 0.05)])[0]
    row = run_sweep(SSP, "thesis-ch4-optimised", [case], 1.0, 1e-3, workers=1, progress=False)[0]
    result = simulate(system, "thesis-ch4-optimised", {**case.road.overrides(), **case.parameters}, stop_time=1.0)
    acceleration = result["plant.body.a"]
    assert row["ise_body_acceleration"] == pytest.approx(np.trapezoid(acceleration ** 2, result["time"]), rel=1e-12)
    assert row["rms_body_acceleration"] == pytest.approx(math.sqrt(row["ise_body_acceleration"] / 1.0), rel=1e-12)
    assert row["peak_tire_force"] == pytest.approx(np.max(np.abs(result["plant.tire.force"])), rel=1e-12)
    assert row["airborne_time"] == 0.0  # the linear tire never leaves the road


def test_random_design_is_reproducible():
    a = random_design({"actuator.time_constant": (0.001, 0.01)}, 5, seed=3)
    b = random_design({"actuator.time_constant": (0.001, 0.01)}, 5, seed=3)
    assert a == b and len({p["actuator.time_constant"] for p in a}) == 5
    assert a != random_design({"actuator.time_constant": (0.001, 0.01)}, 5, seed=4)


def test_unknown_names_are_refused_before_anything_runs(built):
    with pytest.raises(ConfigurationError, match="unknown parameter 'plant.nope'"):
        run_sweep(SSP, None, cases([{"plant.nope": 1.0}], ROADS), 0.5, 1e-3, workers=1, progress=False)


def test_sweep_cli_writes_parquet_and_csv(built, tmp_path):
    import pyarrow.parquet

    completed = run_cli("sweep", "--ssp", str(SSP), "--random", "actuator.damping=500:2000", "--samples", "2",
                        "--road", "step:0.05", "--stop-time", "0.5", "--workers", "1", "--out-dir", "out", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    table = pyarrow.parquet.read_table(tmp_path / "out" / "sweep.parquet").to_pydict()
    assert table["case"] == [0, 1] and table["status"] == ["ok", "ok"]
    assert (tmp_path / "out" / "sweep.csv").read_text().splitlines()[0].startswith("case,actuator.damping,")
    bad = run_cli("sweep", "--ssp", str(SSP), "--road", "bump:1", "--workers", "1", cwd=tmp_path)
    assert bad.returncode == 2 and "road 'bump:1'" in bad.stderr
