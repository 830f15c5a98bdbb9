"""Unpacking zip archives (SSP and FMU) without trusting them."""

from __future__ import annotations

import zipfile
import zlib
from pathlib import Path, PurePosixPath

from cosim.errors import ConfigurationError

MAX_ARCHIVE_BYTES = 512 * 1024 * 1024


def safe_extract(path: Path, directory: Path, limit: int = MAX_ARCHIVE_BYTES) -> None:
    """Unpack the zip archive (SSP or FMU) at ``path`` into ``directory``.

    Raises:
        ConfigurationError: for an entry that would land outside ``directory`` (an
            absolute path, ``..``, a backslash or drive letter), an archive that would
            unpack to more than ``limit`` bytes (as its entries declare it, and as they
            are read), or a damaged archive; nothing outside ``directory`` is written.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            entries = archive.infolist()
            for entry in entries:
                name = PurePosixPath(entry.filename)
                if name.is_absolute() or ".." in name.parts or "\\" in entry.filename or ":" in entry.filename:
                    raise ConfigurationError(f"{path}: archive entry {entry.filename!r} would escape the archive "
                                             "folder; entries must be relative paths inside it")
            if sum(entry.file_size for entry in entries) > limit:
                raise ConfigurationError(f"{path}: unpacks to more than the limit of {limit} bytes")
            written = 0
            for entry in entries:
                target = directory / entry.filename
                if entry.is_dir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                target.parent.mkdir(parents=True, exist_ok=True)
                with archive.open(entry) as source, open(target, "wb") as sink:
                    for block in iter(lambda: source.read(1 << 20), b""):
                        written += len(block)
                        if written > limit:  # entries that lie about their size
                            raise ConfigurationError(f"{path}: unpacks to more than the limit of {limit} bytes")
                        sink.write(block)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error, EOFError, OSError) as error:
        raise ConfigurationError(f"{path}: cannot unpack (damaged archive, or no room to write it): {error}") from None
