"""A small MAVLink FTP client (read one file, list a directory), as MAVSDK's and MAVProxy's ftp
plugins do: OpenFileRO, ReadFile at increasing offsets (each retried on silence),
TerminateSession; ListDirectory from entry index 0 until the server's EOF. Opcodes and payload:
mavlink.io "File Transfer Protocol", PX4 mavlink_ftp.h."""
from __future__ import annotations

import struct
import time

from gcs_cli.connection import GcsError, Vehicle

HEADER = struct.Struct("<HBBBBBBI")
LIST, OPEN_RO, READ, TERMINATE, ACK, NAK = 3, 4, 5, 1, 128, 129
ERRORS = {1: "failed", 2: "failed (errno)", 3: "invalid data size", 4: "invalid session",
          5: "no sessions available", 6: "end of file", 7: "unknown command",
          8: "file exists", 9: "file protected", 10: "file not found"}


class FtpError(GcsError):
    """The vehicle's FTP server refused or did not answer (exit 1)."""


def _request(vehicle: Vehicle, seq: int, opcode: int, data: bytes = b"", offset: int = 0,
             size: int | None = None, tries: int = 3):
    payload = HEADER.pack(seq, 0, opcode, len(data) if size is None else size, 0, 0, 0,
                          offset) + data
    for _ in range(tries):
        vehicle.conn.mav.file_transfer_protocol_send(0, vehicle.sysid, 1,
                                                     payload.ljust(251, b"\0"))
        deadline = time.monotonic() + 1.0
        while time.monotonic() < deadline:
            m = vehicle.recv("FILE_TRANSFER_PROTOCOL", deadline - time.monotonic())
            if m is None:
                break
            p = bytes(m.payload)
            rseq, _s, op, rsize, req, _b, _p, rofs = HEADER.unpack_from(p)
            if rseq == (seq + 1) & 0xFFFF and req == opcode:
                body = p[12:12 + rsize]
                if op == NAK:
                    return None, body[0] if body else 1
                return body, rofs
    raise FtpError("the vehicle's FTP server did not answer: is it a PX4 vehicle with "
                   "MAVLink FTP (AUTOPILOT_VERSION capability FTP)?")


def read_file(vehicle: Vehicle, path: str) -> bytes:
    """The whole file at path on the vehicle."""
    seq = 0
    body, err = _request(vehicle, seq, OPEN_RO, path.encode())
    if body is None:
        raise FtpError(f"{path}: {ERRORS.get(err, f'error {err}')}")
    size = struct.unpack("<I", body[:4])[0]
    out = bytearray()
    try:
        while len(out) < size:
            seq += 2
            body, err = _request(vehicle, seq, READ, offset=len(out), size=239)
            if body is None:
                if err == 6:
                    break
                raise FtpError(f"{path}: read at {len(out)}: {ERRORS.get(err, err)}")
            if not body:
                break
            out += body
    finally:
        seq += 2
        try:
            _request(vehicle, seq, TERMINATE, tries=1)
        except FtpError:
            pass
    return bytes(out)


def list_directory(vehicle: Vehicle, path: str) -> list[tuple[str, str, int | None]]:
    """The entries of the directory at path on the vehicle, as (kind, name, size): kind "D"
    (directory, size None) or "F" (file, its size in bytes); PX4's skipped entries ("S") left
    out. Raises FtpError naming the path when the server refuses it."""
    out: list[tuple[str, str, int | None]] = []
    seq, index = 0, 0
    while True:
        body, err = _request(vehicle, seq, LIST, path.encode(), offset=index)
        seq += 2
        if body is None:
            if err == 6 and index > 0:     # end of the directory
                return out
            raise FtpError(f"{path}: {ERRORS.get(err, f'error {err}')}")
        entries = [e for e in body.split(b"\0") if e]
        if not entries:
            return out
        for e in entries:
            kind, rest = chr(e[0]), e[1:].decode(errors="replace")
            if kind == "D":
                out.append(("D", rest, None))
            elif kind == "F":
                name, _tab, size = rest.partition("\t")
                out.append(("F", name, int(size) if size.isdigit() else None))
        index += len(entries)
