"""The run-time search path of an ELF binary (64-bit, little-endian: linux64), edited in place.

A relocated interpreter's binaries must not name the folder they were built in: pyenv links each
with a RUNPATH of its prefix (``/root/.pyenv/versions/3.11.7/lib``). :func:`set_runpath` writes
another path over that entry of the dynamic string table, never longer than the old one (the
rest is NUL), so that no offset in the file moves; a binary without a RUNPATH or RPATH is left
as it is.
"""

from __future__ import annotations

import struct

PT_LOAD, PT_DYNAMIC = 1, 2
DT_NULL, DT_STRTAB, DT_RPATH, DT_RUNPATH = 0, 5, 15, 29


class ElfError(ValueError):
    """A binary this module cannot edit: not a 64-bit little-endian ELF file, or a path too long."""


def _segments(data: bytes) -> list[tuple[int, int, int, int]]:
    """(type, file offset, virtual address, file size) of each program header."""
    if data[:4] != b"\x7fELF" or data[4] != 2 or data[5] != 1:
        raise ElfError("not a 64-bit little-endian ELF file")
    offset, = struct.unpack_from("<Q", data, 0x20)
    size, count = struct.unpack_from("<HH", data, 0x36)
    segments = []
    for i in range(count):
        kind, _, file_offset, address, _, file_size = struct.unpack_from("<IIQQQQ", data, offset + i * size)
        segments.append((kind, file_offset, address, file_size))
    return segments


def _file_offset(segments, address: int) -> int:
    for kind, offset, start, size in segments:
        if kind == PT_LOAD and start <= address < start + size:
            return address - start + offset
    raise ElfError(f"address {address:#x} is in no loaded segment")


def _search_paths(data: bytes) -> list[int]:
    """The file offsets of the RUNPATH and RPATH strings."""
    segments = _segments(data)
    dynamic = next(((offset, size) for kind, offset, _, size in segments if kind == PT_DYNAMIC), None)
    if dynamic is None:
        return []
    entries, strtab = [], None
    for position in range(dynamic[0], dynamic[0] + dynamic[1], 16):
        tag, value = struct.unpack_from("<qQ", data, position)
        if tag == DT_NULL:
            break
        if tag == DT_STRTAB:
            strtab = value
        elif tag in (DT_RPATH, DT_RUNPATH):
            entries.append(value)
    if not entries:
        return []
    base = _file_offset(segments, strtab)
    return [base + entry for entry in entries]


def runpaths(data: bytes) -> list[str]:
    """The RUNPATH and RPATH strings of the ELF file ``data``."""
    return [data[offset:data.index(b"\0", offset)].decode() for offset in _search_paths(data)]


def set_runpath(data: bytearray, path: str) -> bool:
    """Write ``path`` over every RUNPATH and RPATH of the ELF file ``data`` (in place); whether
    there was one.

    Raises:
        ElfError: if ``path`` is longer than a search path it replaces.
    """
    offsets = _search_paths(bytes(data))
    for offset in offsets:
        end = data.index(b"\0", offset)
        if len(path) > end - offset:
            raise ElfError(f"the search path {data[offset:end].decode()!r} is shorter than {path!r}")
        data[offset:end] = path.encode().ljust(end - offset, b"\0")
    return bool(offsets)
