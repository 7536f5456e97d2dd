"""``@PARAM/param.pck``: the parameter set as one virtual MAVLink FTP file, as PX4 main serves
it since PX4/PX4-Autopilot#28435 (``src/modules/mavlink/mavlink_ftp_param.cpp``), in ArduPilot's
format (``libraries/AP_Filesystem/AP_Filesystem_Param.cpp``; MAVProxy reads it with
``MAVProxy/modules/lib/param_ftp.py``). Pure: no I/O.

Layout, little-endian::

    header  uint16 magic (0x671B; 0x671C with defaults), uint16 num_params (entries in the
            file), uint16 total_params (parameters on the vehicle)
    entry   uint8  type | flags << 4      type 3 INT32, 4 FLOAT; flag 1: a default follows
            uint8  common_len | (name_len - 1) << 4
            name[name_len]                the name's bytes after the common_len it shares with
                                          the previous entry's name
            value[4], default[4]          the default only with flag 1 (withdefaults=1 and the
                                          value differs from the default, bytewise)

Zero bytes before an entry are padding, so that its value (and default) never straddles a read
block of ``block_size`` bytes (PX4: the FTP payload, 239). The path takes a query
``?start=N&count=N&withdefaults=0|1`` (strtoul numbers; count 0: all from start; unknown options
ignored); an invalid one (start past the end, count >= 65535, withdefaults > 1) makes the open
fail. As PX4 main, the open freezes which parameters the file holds and which carry a default;
the values are read live at each read (the entry lengths do not depend on them).
"""
from __future__ import annotations

import struct

PATH = "@PARAM/param.pck"
MAGIC, MAGIC_WITH_DEFAULTS = 0x671B, 0x671C
TYPE_INT32, TYPE_FLOAT = 3, 4
HEADER = struct.Struct("<HHH")
MAX_NAME = 16
MAX_PARAMS = 4096                   # PX4's kMaxParams
_ULONG = 2**64


def is_param_path(path: str) -> bool:
    """PX4's ParamPckFile::is_param_path: the path itself, or it with a query."""
    return path.startswith(PATH) and (len(path) == len(PATH) or path[len(PATH)] == "?")


def _strtoul(text: str) -> int:
    """C's strtoul(text, NULL, 10) for a 64-bit unsigned long."""
    s = text.lstrip(" \t\n\v\f\r")
    sign = 1
    if s[:1] in ("+", "-"):
        sign = -1 if s[0] == "-" else 1
        s = s[1:]
    digits = len(s) - len(s.lstrip("0123456789"))
    if digits == 0:
        return 0
    value = min(int(s[:digits]), _ULONG - 1)
    return value if sign > 0 else (_ULONG - value) % _ULONG


def parse_query(path: str) -> tuple[int, int, int]:
    """(start, count, withdefaults) of the path's query, as PX4's open parses it."""
    start = count = with_defaults = 0
    if "?" in path:
        for option in path.split("?", 1)[1].split("&"):
            if option.startswith("start="):
                start = _strtoul(option[6:])
            elif option.startswith("count="):
                count = _strtoul(option[6:])
            elif option.startswith("withdefaults="):
                with_defaults = _strtoul(option[13:])
    return start, count, with_defaults


def _raw(is_int32: bool, value: float) -> bytes:
    return struct.pack("<i", int(value)) if is_int32 else struct.pack("<f", value)


def _entry(name: bytes, prev: bytes, is_int32: bool, value: bytes, default: bytes | None,
           offset: int, block_size: int) -> bytes:
    """One entry starting at file offset ``offset``, padding included (PX4's pack)."""
    common = 0
    while common < len(name) and common < len(prev) and name[common] == prev[common]:
        common += 1
    suffix = len(name) - common
    if suffix == 0:                  # the encoding cannot express an empty suffix
        suffix, common = 1, common - 1
    data = value + (default or b"")
    packed_len = 2 + suffix + len(data)
    end_mod = (offset + packed_len) % block_size
    pad = len(data) - end_mod if 0 < end_mod < len(data) else 0
    flags = 0x10 if default is not None else 0
    return (bytes(pad) + bytes([(TYPE_INT32 if is_int32 else TYPE_FLOAT) | flags,
                                common | (suffix - 1) << 4]) + name[common:] + data)


class ParamPckFile:
    """An opened ``@PARAM/param.pck``: ``size``, and ``seek``/``read``/``close`` as a file
    (what an FTP session reads). ``params``: names (in index order), ``defs[name]`` with
    ``type`` ("INT32" or "REAL32") and ``default``, ``values[name]`` (a ParamStore).
    ValueError for a query PX4 refuses."""

    def __init__(self, params, path: str, block_size: int):
        start, count, with_defaults = parse_query(path)
        used = len(params.names)
        if start >= used or count >= 0xFFFF or with_defaults > 1 or block_size == 0 \
                or used > MAX_PARAMS:
            raise ValueError(f"{path}: invalid query for {used} parameters")
        num = used - start
        if 0 < count < num:
            num = count
        self.params = params
        self.block_size = block_size
        self.with_defaults = with_defaults == 1
        self.num, self.total = num, used
        self.names = list(params.names[start:start + num])
        for name in self.names:
            if not 0 < len(name.encode()) <= MAX_NAME:
                raise ValueError(f"{path}: parameter name {name!r} cannot be packed")
        # frozen at open, as PX4 main's _has_default bitset: which entries carry a default
        self.has_default = {n for n in self.names if self.with_defaults and
                            self._value(n) != self._default(n)}
        self.size = len(self.encode())
        self._pos = 0

    def _int32(self, name: str) -> bool:
        return self.params.defs[name].type == "INT32"

    def _value(self, name: str) -> bytes:
        return _raw(self._int32(name), self.params.values[name])

    def _default(self, name: str) -> bytes:
        return _raw(self._int32(name), self.params.defs[name].default)

    def encode(self) -> bytes:
        """The whole file with the parameters' current values."""
        out = bytearray(HEADER.pack(MAGIC_WITH_DEFAULTS if self.with_defaults else MAGIC,
                                    self.num, self.total))
        prev = b""
        for name in self.names:
            raw = name.encode()
            default = self._default(name) if name in self.has_default else None
            out += _entry(raw, prev, self._int32(name), self._value(name), default, len(out),
                          self.block_size)
            prev = raw
        return bytes(out)

    def seek(self, offset: int) -> None:
        self._pos = offset

    def read(self, n: int = -1) -> bytes:
        data = self.encode()
        chunk = data[self._pos:] if n < 0 else data[self._pos:self._pos + n]
        self._pos += len(chunk)
        return chunk

    def close(self) -> None:
        pass
