"""Archive safety: SSP and FMU archives unpack only into their own folder, within a size limit."""

from __future__ import annotations

import io
import tempfile
import zipfile
from pathlib import Path

import pytest

from conftest import SSP

from cosim import load_system, simulate
from cosim.errors import ConfigurationError
from cosim.runtime.archive import safe_extract


def _with_entry(target: Path, name: str, data: bytes = b"x", replace: dict | None = None) -> Path:
    """A copy of the built SSP with one more entry ``name`` (and entries replaced)."""
    with zipfile.ZipFile(SSP) as original, zipfile.ZipFile(target, "w") as copy:
        for entry in original.infolist():
            copy.writestr(entry, (replace or {}).get(entry.filename, original.read(entry)))
        copy.writestr(zipfile.ZipInfo(name), data)
    return target


def _leftovers() -> set[str]:
    return {p.name for p in Path(tempfile.gettempdir()).glob("suspension_ssp_*")}


@pytest.mark.parametrize("entry", ["../escaped.txt", "resources/../../escaped.txt", "/tmp/escaped.txt",
                                   "C:/escaped.txt", "resources\\..\\escaped.txt"])
def test_ssp_entries_that_would_escape_are_refused(built, tmp_path, entry):
    crafted = _with_entry(tmp_path / "crafted.ssp", entry)
    before = _leftovers()
    with pytest.raises(ConfigurationError, match="would escape the archive folder"):
        load_system(crafted)
    assert not (tmp_path.parent / "escaped.txt").exists() and not Path("/tmp/escaped.txt").exists()
    assert _leftovers() == before  # the temporary folder of the failed load is gone


def test_fmu_entries_that_would_escape_are_refused(built, tmp_path):
    with zipfile.ZipFile(SSP) as original:
        fmu = io.BytesIO(original.read("resources/RoadProfile.fmu"))
    with zipfile.ZipFile(fmu, "a") as archive:
        archive.writestr(zipfile.ZipInfo("../../escaped.txt"), b"x")
    crafted = _with_entry(tmp_path / "crafted.ssp", "resources/readme.txt",
                          replace={"resources/RoadProfile.fmu": fmu.getvalue()})
    with load_system(crafted) as system:
        with pytest.raises(ConfigurationError, match="RoadProfile.fmu: archive entry '../../escaped.txt' would escape"):
            simulate(system, "passive", stop_time=0.01)
        assert not (system.directory / "escaped.txt").exists() and not (system.directory.parent / "escaped.txt").exists()


def test_size_limit(built, tmp_path):
    with pytest.raises(ConfigurationError, match="unpacks to more than the limit of 100000 bytes"):
        safe_extract(SSP, tmp_path, limit=100_000)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("where", [0.3, 0.5, 0.7])
def test_a_damaged_archive_is_an_error_not_a_crash(built, tmp_path, where):
    """Zeros across compressed data show as a CRC error or as a broken deflate stream
    (zlib.error), depending on where they fall: both must be a ConfigurationError."""
    damaged = tmp_path / "damaged.ssp"
    data = bytearray(SSP.read_bytes())
    start = int(len(data) * where)
    data[start: start + 4096] = bytes(4096)
    damaged.write_bytes(bytes(data))
    with pytest.raises(ConfigurationError):
        safe_extract(damaged, tmp_path / "out")
