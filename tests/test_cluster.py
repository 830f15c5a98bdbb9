"""Studies on a real Dask cluster whose worker shares nothing of the client's files (issue 29).

A ``dask scheduler`` and a ``dask worker`` are started as processes of their own on 127.0.0.1,
the worker in a private mount namespace (``unshare -m``, as root, which CI is) where the
project's ``fmus/`` and ``out/`` and the client's output folder are hidden by empty mounts and
its working folder is elsewhere: as on another machine of a cluster without a shared file system.
The system travels with the study (cosim.analysis.shipment); the tables must equal the
in-process engine's to the digit. A worker whose package reports another version stops the
study before its cases. The test ends every process it started, by its process group.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from conftest import CLI, FMUS, REPOSITORY, SSP, run_cli
from cosim.analysis.tradeoff import run_tradeoff

DASK = Path(sys.executable).parent / "dask"
pytestmark = pytest.mark.skipif(os.geteuid() != 0 or shutil.which("unshare") is None,
                                reason="a private mount namespace needs root and unshare (CI has both)")


def _start(command: list[str], log: Path, env: dict | None = None) -> subprocess.Popen:
    with open(log, "w") as output:
        return subprocess.Popen(command, stdout=output, stderr=subprocess.STDOUT, start_new_session=True,
                                env={**os.environ, **(env or {})})


def _end(process: subprocess.Popen) -> None:
    """End the process and its children (its own session), by id; remove its working folder."""
    for sent in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(process.pid, sent)
        except ProcessLookupError:
            break
        try:
            process.wait(timeout=15)
            break
        except subprocess.TimeoutExpired:
            continue
    if getattr(process, "workspace", None):
        shutil.rmtree(process.workspace, ignore_errors=True)


def _hidden_worker(address: str, folder: Path, hidden: list[Path], threads: str = "--nworkers 1 --nthreads 1") \
        -> list[str]:
    """``dask worker`` in a private mount namespace with ``hidden`` folders emptied, run from ``folder``;
    ``threads``: its options of processes and threads ("" for Dask's defaults: a thread per core)."""
    mounts = " && ".join(f"mount -t tmpfs none '{path}'" for path in hidden if path.is_dir())
    worker = (f"cd '{folder}' && exec '{DASK}' worker {address} {threads} --no-dashboard "
              f"--name hidden-files --death-timeout 60")
    return ["unshare", "-m", "sh", "-c", f"{mounts} && {worker}" if mounts else worker]


def _cluster(folder: Path, hidden: list[Path], env: dict | None = None, threads: str = "--nworkers 1 --nthreads 1"):
    """(scheduler address, processes) of a scheduler and one worker for which the folders ``hidden``
    are empty, working in a folder of its own outside them."""
    folder.mkdir(parents=True, exist_ok=True)
    scheduler_file = folder / "scheduler.json"
    scheduler = _start([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                        "--scheduler-file", str(scheduler_file)], folder / "scheduler.log")
    processes = [scheduler]
    try:
        for _ in range(300):
            if scheduler_file.is_file() and scheduler_file.stat().st_size:
                break
            assert scheduler.poll() is None, (folder / "scheduler.log").read_text()
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        workspace = Path(tempfile.mkdtemp(prefix="suspension-test-worker-"))
        processes.append(_start(_hidden_worker(address, workspace, hidden, threads), folder / "worker.log", env))
        processes[-1].workspace = workspace
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(1, timeout=120)
        return address, processes
    except BaseException:
        for process in processes:
            _end(process)
        raise


@pytest.fixture(scope="module")
def cluster(built, tmp_path_factory):
    """A cluster whose one worker runs this package but sees none of the client's files."""
    folder = tmp_path_factory.mktemp("cluster")
    # the project's built files and outputs, and every test's folder (the client's files)
    address, processes = _cluster(folder, [FMUS, REPOSITORY / "out", folder.parent])
    yield address
    for process in processes:
        _end(process)


def _cli(*arguments, cwd: Path) -> str:
    """What ``suspension ARGUMENTS`` printed, run as a user runs it: a process of its own (the
    study's client), which prints faulthandler's traceback if it dies of a signal, rather than the
    test process that many modules' runs have used."""
    completed = subprocess.run([str(CLI), *arguments], cwd=cwd, capture_output=True, text=True, timeout=900,
                               env={**os.environ, "PYTHONFAULTHANDLER": "1"})
    assert completed.returncode == 0, completed.stderr
    return completed.stdout


def test_the_worker_cannot_see_the_clients_files(cluster):
    from distributed import Client

    with Client(cluster) as client:
        seen = client.run(os.path.exists, str(SSP))
    assert list(seen.values()) == [False]


def test_a_sweep_on_the_cluster_gives_the_in_process_table(cluster, tmp_path):
    road = tmp_path / "client-road.csv"  # a file of the client's: it travels with the study
    road.write_text("time [s],elevation [m]\n0,0\n0.2,0\n0.25,0.03\n0.5,0.03\n0.55,0\n1,0\n")
    arguments = ("sweep", "--ssp", str(SSP), "--grid", "plant.body.mass=250,330", "--road", "step:0.05",
                 "--road", f"csv:{road}", "--stop-time", "0.6")
    _cli(*arguments, "--workers", "1", "--out-dir", "local", cwd=tmp_path)
    printed = _cli(*arguments, "--scheduler", cluster, "--out-dir", "remote", cwd=tmp_path)
    assert "sent " in printed and "ActiveSuspension.ssp" in printed, printed
    local, remote = (tmp_path / "local" / "sweep.csv").read_text(), (tmp_path / "remote" / "sweep.csv").read_text()
    assert remote == local and local.count(",ok,") == 4, local


@pytest.mark.parametrize("threads", ["", "--nthreads 4"], ids=["dask-defaults", "four-threads"])
def test_a_sweep_on_a_worker_of_many_threads_gives_the_in_process_table(built, tmp_path, threads):
    """Issue 37, finding 2: on a worker started with Dask's defaults (a thread per core) or four
    threads, several cases run at once in one process: the SSP and a client's file arrive in two
    threads at once, two runs each have a "plant", one case's FMU logs an error (a negative mass)
    while the others run. The table equals the in-process one, and only that case failed."""
    road = tmp_path / "client-road.csv"
    road.write_text("time [s],elevation [m]\n0,0\n0.1,0\n0.15,0.03\n0.3,0.03\n0.35,0\n1,0\n")
    masses = ",".join(["-50", *(f"{250 + 100 * i / 28:.6g}" for i in range(29))])  # 30 cases a road, one refused
    arguments = ("sweep", "--ssp", str(SSP), "--grid", f"plant.body.mass={masses}", "--road", f"csv:{road}",
                 "--road", "step:0.05", "--stop-time", "0.4")
    _cli(*arguments, "--workers", "1", "--out-dir", "local", cwd=tmp_path)
    address, processes = _cluster(tmp_path / "cluster", [FMUS, REPOSITORY / "out", tmp_path], threads=threads)
    try:
        from distributed import Client

        with Client(address) as client:
            threads_of = {w["id"]: w["nthreads"] for w in client.scheduler_info()["workers"].values()}
        _cli(*arguments, "--scheduler", address, "--out-dir", "remote", cwd=tmp_path)
    finally:
        for process in processes:
            _end(process)
    assert max(threads_of.values()) >= 2, threads_of  # the cases ran in threads of one process
    local, remote = (tmp_path / "local" / "sweep.csv").read_text(), (tmp_path / "remote" / "sweep.csv").read_text()
    assert remote == local and local.count(",ok,") == 58 and local.count("body.mass = -50") == 2, local[:3000]


def test_a_tradeoff_on_the_cluster_gives_the_in_process_table(cluster, tmp_path):
    """A small family (the passive car's five dampers, no marked designs) on a 100 m road."""
    from cosim.analysis.parallel import Engine
    from cosim.analysis.random_road import RandomRoad
    from cosim.analysis.tables import write_table

    road = RandomRoad(period=100.0)
    for name, engine in (("local", Engine(1)), ("remote", Engine(scheduler=cluster))):
        with engine:
            rows = run_tradeoff(SSP, road, ["passive"], engine, progress=False, marked=False)
        write_table(rows, tmp_path / name, "tradeoff")
    local = (tmp_path / "local" / "tradeoff.csv").read_text()
    assert (tmp_path / "remote" / "tradeoff.csv").read_text() == local and local.count(",ok,") == 5


def test_an_asymmetric_map_on_the_cluster_gives_the_in_process_table(cluster, tmp_path):
    """A 2 x 2 grid; the in-process map runs meanwhile in a command of its own."""
    arguments = ["asymmetric-map", "--ssp", str(SSP), "--c3", "-200", "-100", "--c6", "400", "700", "--limits",
                 "none"]
    local = subprocess.Popen([str(CLI), *arguments, "--workers", "1", "--out-dir", str(tmp_path / "local")],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _cli(*arguments, "--scheduler", cluster, "--out-dir", "remote", cwd=tmp_path)
    finally:
        _, errors = local.communicate(timeout=600)
    assert local.returncode == 0, errors
    expected = (tmp_path / "local" / "asymmetric_map.csv").read_text()
    assert (tmp_path / "remote" / "asymmetric_map.csv").read_text() == expected and len(expected.splitlines()) == 5


def test_a_worker_of_another_version_stops_the_study_before_its_cases(built, tmp_path):
    """A worker whose package reports 9.9.9 (a distribution's metadata first on its path)."""
    fake = tmp_path / "other-version"
    (fake / "active_suspension-9.9.9.dist-info").mkdir(parents=True)
    (fake / "active_suspension-9.9.9.dist-info" / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: active-suspension\nVersion: 9.9.9\n")
    address, processes = _cluster(tmp_path / "cluster", [FMUS, REPOSITORY / "out"], {"PYTHONPATH": str(fake)})
    try:
        completed = run_cli("sweep", "--ssp", str(SSP), "--grid", "plant.body.mass=250,330", "--scheduler", address,
                            "--out-dir", "study", cwd=tmp_path)
    finally:
        for process in processes:
            _end(process)
    assert completed.returncode == 2, completed.stderr
    assert "runs active-suspension 9.9.9, the client 0.1.0" in completed.stderr and "worker tcp://127.0.0.1:" in \
        completed.stderr, completed.stderr
    assert "Traceback" not in completed.stderr and "has not started" in completed.stderr
    assert not (tmp_path / "study").exists() or not any((tmp_path / "study").iterdir())
