"""Telemetry logs (.tlog) as pymavlink, MAVProxy and QGroundControl write them.

Format (pymavlink ``mavutil.mavlogfile``, read by ``mavlogdump.py``): for each message an 8-byte
big-endian unsigned timestamp in microseconds since the UNIX epoch (wall clock of reception),
followed by the raw MAVLink frame ``msg.get_msgbuf()``. No header, no index. pymavlink's reader
also takes the timestamp's two low bits as a link number; we write them as they fall, as
MAVProxy does.

Reading goes through ``mavutil.mavlink_connection(path)``, the same seam as a live link
(gcs_cli/connection.py): pymavlink treats a .tlog like a link, so anything that reads a link
reads a log.
"""
from __future__ import annotations

import os
import struct
import time
from pathlib import Path
from typing import Iterable, NamedTuple

from gcs_cli.args import FilesError
from gcs_cli.connection import mavutil

_STAMP = struct.Struct(">Q")


class TlogMessage(NamedTuple):
    """One logged message: t_unix_s is the log's reception time (s since the UNIX epoch)."""

    t_unix_s: float
    msg: object


class TlogWriter:
    """Append MAVLink messages to a .tlog file.

    ``write(msg)`` takes a received pymavlink message (its frame bytes are kept from the wire) or
    raw frame bytes; an encoded-but-never-sent message is packed with ``mav`` (a
    ``mavutil.mavlink.MAVLink`` whose sysid/compid it then carries) or raises ValueError.
    """

    def __init__(self, path: str | os.PathLike, mav=None, append: bool = False):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "ab" if append else "wb")
        self._mav = mav
        self.count = 0

    def write(self, msg, t_unix_s: float | None = None) -> None:
        """Log msg (pymavlink message or frame bytes) at t_unix_s (default: now, wall clock)."""
        if isinstance(msg, (bytes, bytearray, memoryview)):
            buf = bytes(msg)
        else:
            buf = msg.get_msgbuf()
            if not buf:   # pymavlink: empty until the message is packed
                if self._mav is None:
                    raise ValueError(f"{msg.get_type()} was never packed: pass a received "
                                     "message, raw bytes, or TlogWriter(path, mav=...)")
                buf = msg.pack(self._mav)
        t = time.time() if t_unix_s is None else t_unix_s
        self._fh.write(_STAMP.pack(int(round(t * 1e6))) + bytes(buf))
        self.count += 1

    def flush(self) -> None:
        """Flush to the operating system (a crash of this process then loses nothing)."""
        self._fh.flush()

    def close(self) -> None:
        if not self._fh.closed:
            self._fh.close()

    def __enter__(self) -> "TlogWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_tlog(path: str | os.PathLike, types: Iterable[str] | str | None = None
              ) -> list[TlogMessage]:
    """Every message of the given type(s) (None: all but BAD_DATA) in the tlog, in order.
    Raises FilesError (a GcsError) naming the file when it is missing."""
    p = Path(path)
    if not p.is_file():
        raise FilesError(f"tlog {p} not found: it was moved or deleted (the metrics are still in "
                         "`gcs trial show`); restore it to plot this iteration")
    if p.stat().st_size == 0:   # pymavlink's mmap reader cannot map an empty file
        return []
    wanted = [types] if isinstance(types, str) else (list(types) if types is not None else None)
    conn = mavutil.mavlink_connection(str(p))
    out: list[TlogMessage] = []
    try:
        while True:
            msg = conn.recv_match(type=wanted)
            if msg is None:
                break
            if msg.get_type() != "BAD_DATA":
                out.append(TlogMessage(msg._timestamp, msg))
    finally:
        conn.close()
    return out
