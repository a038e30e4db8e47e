"""Classic Mac resource forks, and the containers that carry them off a Mac file system.

The Pangea games keep skeletons in resource forks (``Data/Skeletons/NAME.skeleton.rsrc``); off a Mac
those arrive as an AppleDouble file (magic ``00 05 16 07``, entry id 2 = resource fork), less often as
AppleSingle (``00 05 16 00``) or MacBinary I/II/III (128-byte header), or as the bare fork.  This
module unwraps the container and parses the fork into ``{type4cc: {id: (name, bytes)}}``.

Own parser rather than a dependency: the layout (Inside Macintosh: More Macintosh Toolbox, ch. 1) is
four offsets, a type list and 12-byte reference entries; every offset is bounds-checked so malformed
input raises one :class:`ResourceForkError` naming the byte offset, never an IndexError/struct.error.
"""
from __future__ import annotations

import struct

APPLE_SINGLE_MAGIC = 0x00051600
APPLE_DOUBLE_MAGIC = 0x00051607
ENTRY_DATA_FORK = 1
ENTRY_RESOURCE_FORK = 2
MACBINARY_HEADER = 128

Resources = dict[str, dict[int, tuple[str | None, bytes]]]


class ResourceForkError(ValueError):
    """Malformed container or resource fork; ``offset`` is the byte offset in the input where it went wrong."""

    def __init__(self, message: str, offset: int) -> None:
        super().__init__(f"@{offset}: {message}")
        self.offset = offset
        self.reason = message


def _u32(buf: bytes, off: int, what: str) -> int:
    if off < 0 or off + 4 > len(buf):
        raise ResourceForkError(f"{what}: 4 bytes needed, input ends at {len(buf)}", off)
    return struct.unpack_from(">I", buf, off)[0]


def _u16(buf: bytes, off: int, what: str) -> int:
    if off < 0 or off + 2 > len(buf):
        raise ResourceForkError(f"{what}: 2 bytes needed, input ends at {len(buf)}", off)
    return struct.unpack_from(">H", buf, off)[0]


def _apple_entries(buf: bytes) -> dict[int, tuple[int, int]]:
    """AppleSingle/AppleDouble entry table: id -> (offset, length), each checked against the file size."""
    count = _u16(buf, 24, "AppleDouble entry count")
    entries: dict[int, tuple[int, int]] = {}
    for i in range(count):
        at = 26 + 12 * i
        if at + 12 > len(buf):
            raise ResourceForkError(f"AppleDouble entry {i} of {count} runs past the end ({len(buf)} bytes)", at)
        eid, off, length = struct.unpack_from(">III", buf, at)
        if off + length > len(buf):
            raise ResourceForkError(f"AppleDouble entry {eid} ({off}+{length}) runs past the end ({len(buf)} bytes)",
                                    at)
        entries.setdefault(eid, (off, length))
    return entries


def _is_macbinary(buf: bytes) -> bool:
    """MacBinary I/II/III header: zero bytes at 0, 74 and 82, a 1..63 name length, forks that fit."""
    if len(buf) < MACBINARY_HEADER or buf[0] != 0 or buf[74] != 0 or buf[82] != 0 or not 1 <= buf[1] <= 63:
        return False
    data_len, rsrc_len = struct.unpack_from(">II", buf, 83)
    second = struct.unpack_from(">H", buf, 120)[0] if buf[122] >= 129 else 0  # v2+ secondary header
    start = MACBINARY_HEADER + (second + 127) // 128 * 128
    return start + (data_len + 127) // 128 * 128 + rsrc_len <= len(buf) + 127 and rsrc_len + data_len > 0


def unwrap(buf: bytes) -> tuple[str, bytes]:
    """``(container kind, resource fork bytes)``: "appledouble", "applesingle", "macbinary" or "raw".

    Raw is assumed when no container magic matches; the fork parser then checks it.
    """
    kind, start, length = locate_fork(buf)
    return kind, bytes(buf[start:start + length])


def locate_fork(buf: bytes) -> tuple[str, int, int]:
    """``(container kind, offset, length)`` of the resource fork inside ``buf``."""
    if len(buf) >= 4:
        magic = struct.unpack_from(">I", buf, 0)[0]
        if magic in (APPLE_DOUBLE_MAGIC, APPLE_SINGLE_MAGIC):
            kind = "appledouble" if magic == APPLE_DOUBLE_MAGIC else "applesingle"
            entries = _apple_entries(buf)
            if ENTRY_RESOURCE_FORK not in entries:
                raise ResourceForkError(f"{kind} file has no resource-fork entry (id 2); entries: {sorted(entries)}",
                                        24)
            off, length = entries[ENTRY_RESOURCE_FORK]
            return kind, off, length
    if _is_macbinary(buf):
        data_len, rsrc_len = struct.unpack_from(">II", buf, 83)
        second = struct.unpack_from(">H", buf, 120)[0] if buf[122] >= 129 else 0
        start = MACBINARY_HEADER + (second + 127) // 128 * 128 + (data_len + 127) // 128 * 128
        if start + rsrc_len > len(buf):
            raise ResourceForkError(f"MacBinary resource fork ({rsrc_len} bytes) runs past the end", start)
        return "macbinary", start, rsrc_len
    return "raw", 0, len(buf)


def parse_fork(fork: bytes, base: int = 0) -> Resources:
    """Parse a resource fork into ``{type: {id: (name or None, data)}}``.

    ``base`` is where the fork starts in the original file, so error offsets point into that file.
    """
    def err(msg: str, off: int) -> ResourceForkError:
        return ResourceForkError(msg, base + off)

    if len(fork) < 16:
        raise err(f"resource fork header needs 16 bytes, got {len(fork)}", 0)
    data_off, map_off, data_len, map_len = struct.unpack_from(">IIII", fork, 0)
    if data_off + data_len > len(fork):
        raise err(f"resource data ({data_off}+{data_len}) runs past the fork's end ({len(fork)})", 0)
    if map_off + map_len > len(fork) or map_len < 30:
        raise err(f"resource map ({map_off}+{map_len}) is outside the fork ({len(fork)} bytes) or too short", 4)
    type_list = map_off + _u16(fork, map_off + 24, "type list offset")
    name_list = map_off + _u16(fork, map_off + 26, "name list offset")
    n_types = (_u16(fork, type_list, "type count") + 1) & 0xFFFF
    if type_list + 2 + 8 * n_types > len(fork):
        raise err(f"type list of {n_types} types runs past the fork's end", type_list)
    out: Resources = {}
    for t in range(n_types):
        at = type_list + 2 + 8 * t
        code = fork[at:at + 4].decode("mac_roman")
        count = (_u16(fork, at + 4, "resource count") + 1) & 0xFFFF
        refs = type_list + _u16(fork, at + 6, "reference list offset")
        if refs + 12 * count > len(fork):
            raise err(f"reference list of '{code}' ({count} entries) runs past the fork's end", refs)
        table = out.setdefault(code, {})
        for r in range(count):
            ra = refs + 12 * r
            rid, name_off, word = struct.unpack_from(">hHI", fork, ra)
            where = data_off + (word & 0xFFFFFF)
            length = _u32(fork, where, f"length of '{code}' {rid}")
            if where + 4 + length > data_off + data_len:
                raise err(f"'{code}' {rid}: {length} bytes at {where + 4} run past the resource data", where)
            name: str | None = None
            if name_off != 0xFFFF:
                na = name_list + name_off
                if na >= len(fork) or na + 1 + fork[na] > len(fork):
                    raise err(f"name of '{code}' {rid} runs past the fork's end", na if na < len(fork) else ra)
                name = fork[na + 1:na + 1 + fork[na]].decode("mac_roman")
            table[rid] = (name, bytes(fork[where + 4:where + 4 + length]))
    return out


def read_resources(buf: bytes) -> Resources:
    """Unwrap any container and parse the resource fork it holds."""
    _kind, start, length = locate_fork(buf)
    return parse_fork(bytes(buf[start:start + length]), base=start)


def read_resource_file(path: str) -> Resources:
    """:func:`read_resources` of a file's bytes (an ``OSError`` passes through for the caller to report)."""
    with open(path, "rb") as fh:
        return read_resources(fh.read())


from threedmf.model import skeleton as _skeleton  # noqa: E402  (the model's skeleton reader is this parser)

_skeleton.set_resource_reader(read_resources)

__all__ = ["ResourceForkError", "Resources", "unwrap", "locate_fork", "parse_fork", "read_resources", "read_resource_file"]
