"""MAVLink FTP (FILE_TRANSFER_PROTOCOL) server, as PX4's ``src/modules/mavlink/mavlink_ftp.cpp``.

The payload (mavlink.io "File Transfer Protocol"; PX4 ``mavlink_ftp.h`` PayloadHeader): seq
uint16, session, opcode, size, req_opcode, burst_complete, padding (uint8 each), offset
uint32, data[239]. Every request is answered with seq + 1, ACK (128) or NAK (129) whose first
data byte is the error code (2 = errno, with errno in the second byte); a burst read is
answered by a stream of ACKs of data from the loop (``pump``), the last with burst_complete,
and NAK EOF past the end. One session at a time, as PX4 (Open while one is open:
NoSessionsAvailable).

Paths are those of the vehicle's root directory (``/`` = root; PX4's NuttX prefix
``/fs/microsd`` is accepted too): a path that leaves the root (``..``, or a symlink that points
out) is refused (FileProtected) before anything is opened, so no request reads or writes outside
it. By default there is no ``@PARAM/param.pck`` (ArduPilot's packed parameter table,
``libraries/AP_Filesystem/AP_Filesystem_Param.cpp``), as in PX4 v1.16's ``mavlink_ftp.cpp``:
its open is answered NAK FileNotFound, so MAVProxy, which asks for it at connect, falls back to
PARAM_REQUEST_LIST and learns each parameter's type from PARAM_VALUE. With ``param_pck`` (the
plant's ``--param-pck``) the open of that path, with its query, is served as PX4 main serves it
(``param_pck.py``; an invalid query: NAK FailErrno EINVAL, as PX4's ``_workOpen``). It is off by
default: after an FTP download MAVProxy records every parameter as REAL32 whatever the file's
type codes say, and sends every later PARAM_SET as REAL32, which PX4's
``mavlink_parameters.cpp`` refuses for an INT32 parameter (docs/logs.md, "MAVProxy and
@PARAM/param.pck", has the lines).
``/etc/extras/parameters.json.xz`` is PX4's parameter metadata and
``/etc/extras/component_general.json.xz`` the general metadata file that points to it (what
COMPONENT_METADATA names: mavcore/component_metadata.py), which QGroundControl reads at connect.
"""
from __future__ import annotations

import errno
import io
import logging
import os
import shutil
import struct
import zlib
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from sitl_plant.firmware.param_pck import ParamPckFile, is_param_path

if TYPE_CHECKING:
    from mavcore.link import Link

log = logging.getLogger("sitl_plant.ftp")

HEADER = struct.Struct("<HBBBBBBI")
MAX_DATA = 239
PAYLOAD_LEN = 251
BURST_BYTES = 16 * 1024         # one burst, then burst_complete (the client asks for the next)
PACKETS_PER_PUMP = 32

# opcodes (PX4 mavlink_ftp.h Opcode)
NONE, TERMINATE, RESET, LIST, OPEN_RO, READ, CREATE, WRITE, REMOVE, MKDIR, RMDIR, OPEN_WO, \
    TRUNCATE, RENAME, CRC32, BURST = range(16)
ACK, NAK = 128, 129
# NAK error codes (PX4 mavlink_ftp.h ErrorCode)
ERR_FAIL, ERR_FAIL_ERRNO, ERR_INVALID_DATA_SIZE, ERR_INVALID_SESSION, ERR_NO_SESSIONS, ERR_EOF, \
    ERR_UNKNOWN_COMMAND, ERR_FILE_EXISTS, ERR_FILE_PROTECTED, ERR_FILE_NOT_FOUND = range(1, 11)

NUTTX_PREFIX = "/fs/microsd"
PARAM_METADATA = "etc/extras/parameters.json.xz"   # PX4's component metadata path (mftp://)
GENERAL_METADATA = "etc/extras/component_general.json.xz"   # PX4 COMPONENT_METADATA.hpp's uri


def param_metadata(params) -> bytes:
    """PX4's parameter metadata (``parameters.json.xz``: version, parameters with name, type,
    default, min, max, units, shortDesc), lzma-compressed, as ground stations fetch it."""
    import json
    import lzma
    entries = []
    for name in params.names:
        d = params.defs[name]
        entries.append({"name": name, "type": "Int32" if d.type == "INT32" else "Float",
                        "default": d.default, "min": d.min, "max": d.max, "units": d.unit,
                        "shortDesc": d.description, "rebootRequired": d.reboot_required})
    return lzma.compress(json.dumps({"version": 1, "parameters": entries}).encode(),
                         format=lzma.FORMAT_XZ)


class FtpError(Exception):
    """A NAK: args = (error code, errno or 0)."""


def _os_error(exc: OSError) -> FtpError:
    if exc.errno == errno.ENOENT:
        return FtpError(ERR_FILE_NOT_FOUND, 0)
    if exc.errno == errno.EEXIST:
        return FtpError(ERR_FILE_EXISTS, 0)
    return FtpError(ERR_FAIL_ERRNO, (exc.errno or 0) & 0xFF)


def px4_crc32(data: bytes, crc: int = 0) -> int:
    """PX4's crc32part (NuttX crc32.c): the CRC-32 table, initial value crc, no final xor;
    zlib's crc32 inverts both ends."""
    return ~zlib.crc32(data, ~crc & 0xFFFFFFFF) & 0xFFFFFFFF


class Session:
    def __init__(self, f, size: int, writable: bool):
        self.f, self.size, self.writable = f, size, writable
        self.number = 0
        self.burst = None             # (link, seq, offset, end, packet size, target sys, comp)


class FtpServer:
    def __init__(self, root: Path, sysid: int, params=None,
                 on_request: Callable[[], None] | None = None, param_pck: bool = False):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self.real_root = os.path.realpath(self.root)
        self.sysid = sysid
        self.params = params
        self.session: Session | None = None
        self.on_request = on_request
        self.param_pck = param_pck and params is not None   # serve @PARAM/param.pck (PX4 main)
        self._metadata: dict[str, bytes] = {}     # the metadata files (the definitions are fixed)

    def metadata_file(self, path: str) -> bytes:
        """PARAM_METADATA or GENERAL_METADATA, built once: the same bytes, so the same CRC, for
        every reader (the CRC in the general file and in COMPONENT_METADATA)."""
        if path not in self._metadata:
            if path == PARAM_METADATA:
                self._metadata[path] = param_metadata(self.params)
            else:
                from mavcore.component_metadata import general_metadata
                from mavcore.wire import COMP_METADATA_TYPE_PARAMETER
                self._metadata[path] = general_metadata({COMP_METADATA_TYPE_PARAMETER: (
                    "mftp://" + PARAM_METADATA, self.metadata_file(PARAM_METADATA))})
        return self._metadata[path]

    # ---- paths ------------------------------------------------------------------------------
    def resolve(self, raw: bytes) -> str:
        """The real path of a request's path inside the root; FtpError(FileProtected) for one
        that leaves it (.., a symlink out), FileNotFound for an empty or undecodable one."""
        text = raw.split(b"\0", 1)[0].decode("utf-8", errors="strict") if raw else ""
        if text.startswith(NUTTX_PREFIX):
            text = text[len(NUTTX_PREFIX):]
        parts = [p for p in text.split("/") if p not in ("", ".")]
        if any(p == ".." for p in parts):
            raise FtpError(ERR_FILE_PROTECTED, 0)
        path = os.path.join(self.real_root, *parts)
        real = os.path.realpath(path)
        if real != self.real_root and not real.startswith(self.real_root + os.sep):
            raise FtpError(ERR_FILE_PROTECTED, 0)
        return real

    # ---- the protocol -----------------------------------------------------------------------
    def handle(self, msg, link: "Link") -> None:
        if msg.target_system != self.sysid:
            return
        payload = bytes(msg.payload).ljust(PAYLOAD_LEN, b"\0")
        seq, session, opcode, size, _req, _bc, _pad, offset = HEADER.unpack_from(payload)
        data = payload[HEADER.size:HEADER.size + min(size, MAX_DATA)]
        if self.on_request is not None:
            self.on_request()
        try:
            if size > MAX_DATA:
                raise FtpError(ERR_INVALID_DATA_SIZE, 0)
            fn = self._ops.get(opcode)
            if fn is None:
                raise FtpError(ERR_UNKNOWN_COMMAND, 0)
            result = fn(self, session, offset, size, data, link, seq, msg)
        except FtpError as exc:
            code, err = exc.args
            body = bytes([code, err]) if code == ERR_FAIL_ERRNO else bytes([code])
            self._reply(link, msg, seq + 1, session, NAK, opcode, body, offset)
            return
        except UnicodeDecodeError:
            self._reply(link, msg, seq + 1, session, NAK, opcode, bytes([ERR_FILE_NOT_FOUND]),
                        offset)
            return
        if result is not None:          # None: a burst, answered from pump
            body, out_offset = result
            self._reply(link, msg, seq + 1, session, ACK, opcode, body, out_offset)

    def _reply(self, link, msg, seq, session, opcode, req_opcode, body, offset,
               burst_complete=0, target=None) -> None:
        payload = HEADER.pack(seq & 0xFFFF, session, opcode, len(body), req_opcode,
                              burst_complete, 0, offset & 0xFFFFFFFF) + body
        sysid, compid = target if target else (msg.get_srcSystem(), msg.get_srcComponent())
        link.send(link.mav.file_transfer_protocol_encode(0, sysid, compid,
                                                         payload.ljust(PAYLOAD_LEN, b"\0")))

    def _session(self, session: int) -> Session:
        """The open session. Its number is not checked: PX4 checks it only when no file is
        open (``_workBurst``, ``_workWrite``), and MAVProxy numbers its sessions itself."""
        if self.session is None:
            raise FtpError(ERR_INVALID_SESSION, 0)
        return self.session

    def _close(self) -> None:
        if self.session is not None:
            self.session.f.close()
            self.session = None

    def op_terminate(self, session, offset, size, data, link, seq, msg):
        self._session(session)
        self._close()
        return b"", 0

    def op_reset(self, session, offset, size, data, link, seq, msg):
        self._close()
        return b"", 0

    def op_list(self, session, offset, size, data, link, seq, msg):
        path = self.resolve(data)
        try:
            names = sorted(os.listdir(path))
        except OSError as exc:
            raise _os_error(exc) from None
        out = bytearray()
        entries = 0
        for name in names[offset:]:
            full = os.path.join(path, name)
            if name.startswith("."):
                entry = b"S"
            elif os.path.islink(full) and not self._inside(full):
                entry = b"S"              # a symlink out of the root is not shown
            elif os.path.isdir(full):
                entry = b"D" + name.encode()
            elif os.path.isfile(full):
                entry = b"F" + name.encode() + b"\t" + str(os.path.getsize(full)).encode()
            else:
                entry = b"S"
            if len(out) + len(entry) + 1 > MAX_DATA:
                break
            out += entry + b"\0"
            entries += 1
        if offset != 0 and entries == 0:
            raise FtpError(ERR_EOF, 0)
        return bytes(out), offset

    def _inside(self, path: str) -> bool:
        real = os.path.realpath(path)
        return real == self.real_root or real.startswith(self.real_root + os.sep)

    def _virtual(self, data: bytes) -> bytes | None:
        text = data.split(b"\0", 1)[0].decode("utf-8", errors="replace")
        if self.params is None:
            return None
        path = text.lstrip("/")
        if path.startswith(NUTTX_PREFIX.lstrip("/")):
            path = path[len(NUTTX_PREFIX):].lstrip("/")
        if path in (PARAM_METADATA, GENERAL_METADATA):
            return self.metadata_file(path)
        return None

    def _param_pck(self, data: bytes) -> ParamPckFile | None:
        """The opened @PARAM/param.pck (with ``param_pck`` on and the path PX4 main's, query
        and all: the path as sent, no leading ``/``); None for any other path."""
        if not self.param_pck:
            return None
        path = data.split(b"\0", 1)[0].decode("latin-1")
        if not is_param_path(path):
            return None
        try:
            return ParamPckFile(self.params, path, MAX_DATA)
        except ValueError:
            raise FtpError(ERR_FAIL_ERRNO, errno.EINVAL) from None

    def op_open_ro(self, session, offset, size, data, link, seq, msg):
        if self.session is not None:
            raise FtpError(ERR_NO_SESSIONS, 0)
        pck = self._param_pck(data)
        blob = self._virtual(data) if pck is None else None
        if pck is not None:
            self.session = Session(pck, pck.size, False)
        elif blob is not None:
            self.session = Session(io.BytesIO(blob), len(blob), False)
        else:
            path = self.resolve(data)
            try:
                if os.path.isdir(path):
                    raise FtpError(ERR_FAIL_ERRNO, errno.EISDIR)
                f = open(path, "rb")
            except OSError as exc:
                raise _os_error(exc) from None
            self.session = Session(f, os.fstat(f.fileno()).st_size, False)
        return struct.pack("<I", self.session.size), 0

    def _open_write(self, data, mode: str):
        if self.session is not None:
            raise FtpError(ERR_NO_SESSIONS, 0)
        path = self.resolve(data)
        try:
            f = open(path, mode)
        except OSError as exc:
            raise _os_error(exc) from None
        self.session = Session(f, os.fstat(f.fileno()).st_size, True)
        return struct.pack("<I", self.session.size), 0

    def op_create(self, session, offset, size, data, link, seq, msg):
        return self._open_write(data, "xb")

    def op_open_wo(self, session, offset, size, data, link, seq, msg):
        path = self.resolve(data)
        return self._open_write(data, "r+b" if os.path.isfile(path) else "wb")

    def op_read(self, session, offset, size, data, link, seq, msg):
        s = self._session(session)
        if offset >= s.size:
            raise FtpError(ERR_EOF, 0)
        s.f.seek(offset)
        return s.f.read(size if 0 < size <= MAX_DATA else MAX_DATA), offset

    def op_burst(self, session, offset, size, data, link, seq, msg):
        s = self._session(session)
        if offset >= s.size:
            raise FtpError(ERR_EOF, 0)
        packet = size if 0 < size <= MAX_DATA else MAX_DATA
        s.number = session
        s.burst = (link, seq + 1, offset, min(s.size, offset + BURST_BYTES), packet,
                   (msg.get_srcSystem(), msg.get_srcComponent()))
        return None

    def op_write(self, session, offset, size, data, link, seq, msg):
        s = self._session(session)
        if not s.writable:
            raise FtpError(ERR_INVALID_SESSION, 0)
        s.f.seek(offset)
        s.f.write(data)
        s.f.flush()
        s.size = max(s.size, offset + len(data))
        return struct.pack("<I", len(data)), offset

    def op_remove(self, session, offset, size, data, link, seq, msg):
        path = self.resolve(data)
        if path == self.real_root:
            raise FtpError(ERR_FILE_PROTECTED, 0)
        try:
            os.unlink(path)
        except OSError as exc:
            raise _os_error(exc) from None
        return b"", 0

    def op_mkdir(self, session, offset, size, data, link, seq, msg):
        try:
            os.mkdir(self.resolve(data))
        except OSError as exc:
            raise _os_error(exc) from None
        return b"", 0

    def op_rmdir(self, session, offset, size, data, link, seq, msg):
        path = self.resolve(data)
        if path == self.real_root:
            raise FtpError(ERR_FILE_PROTECTED, 0)
        try:
            os.rmdir(path)
        except OSError as exc:
            raise _os_error(exc) from None
        return b"", 0

    def op_truncate(self, session, offset, size, data, link, seq, msg):
        try:
            os.truncate(self.resolve(data), offset)
        except OSError as exc:
            raise _os_error(exc) from None
        return b"", 0

    def op_rename(self, session, offset, size, data, link, seq, msg):
        old, _, new = data.partition(b"\0")
        src, dst = self.resolve(old), self.resolve(new)
        try:
            shutil.move(src, dst) if os.path.exists(src) else os.rename(src, dst)
        except OSError as exc:
            raise _os_error(exc) from None
        return b"", 0

    def op_crc32(self, session, offset, size, data, link, seq, msg):
        blob = self._virtual(data)
        if blob is not None:
            return struct.pack("<I", px4_crc32(blob)), 0
        crc = 0
        try:
            with open(self.resolve(data), "rb") as f:
                while chunk := f.read(65536):
                    crc = px4_crc32(chunk, crc)
        except IsADirectoryError:
            raise FtpError(ERR_FAIL_ERRNO, errno.EISDIR) from None
        except OSError as exc:
            raise _os_error(exc) from None
        return struct.pack("<I", crc), 0

    def op_none(self, session, offset, size, data, link, seq, msg):
        return b"", 0

    _ops = {NONE: op_none, TERMINATE: op_terminate, RESET: op_reset, LIST: op_list,
            OPEN_RO: op_open_ro, READ: op_read, CREATE: op_create, WRITE: op_write,
            REMOVE: op_remove, MKDIR: op_mkdir, RMDIR: op_rmdir, OPEN_WO: op_open_wo,
            TRUNCATE: op_truncate, RENAME: op_rename, CRC32: op_crc32, BURST: op_burst}

    @property
    def busy(self) -> bool:
        return self.session is not None and self.session.burst is not None

    def pump(self) -> None:
        """Send the next packets of a burst read."""
        s = self.session
        if s is None or s.burst is None:
            return
        link, seq, offset, end, packet, target = s.burst
        for _ in range(PACKETS_PER_PUMP):
            s.f.seek(offset)
            chunk = s.f.read(min(packet, end - offset))
            offset += len(chunk)
            done = offset >= end or not chunk
            self._reply(link, None, seq, s.number, ACK, BURST, chunk, offset - len(chunk),
                        burst_complete=1 if done else 0, target=target)
            seq += 1
            if done:
                s.burst = None
                return
        s.burst = (link, seq, offset, end, packet, target)

    def close(self) -> None:
        self._close()
