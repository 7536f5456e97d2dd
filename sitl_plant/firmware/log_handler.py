"""Log download over MAVLink: LOG_REQUEST_LIST / LOG_ENTRY / LOG_REQUEST_DATA / LOG_DATA /
LOG_ERASE / LOG_REQUEST_END, as PX4's ``src/modules/mavlink/mavlink_log_handler.cpp``.

The logs are the ``.ulg`` files under ``<root>/log/*/``, numbered from 0 in the order of their
directory and file names (oldest first, as the names are dates). A list request answers one
LOG_ENTRY per log in the requested range (num_logs 0 and id 0 when there is none, as PX4);
a data request streams LOG_DATA of 90 bytes from its offset for its count (0xFFFFFFFF: to the
end), a shorter one last, from the plant's loop (``pump``) a bounded number per call so the
loop never stalls; a new request replaces the one in progress (how clients resume). LOG_ERASE
removes every log; LOG_REQUEST_END stops a transfer. Requests for another system are ignored.
"""
from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mavcore.link import Link

log = logging.getLogger("sitl_plant.logs")

DATA_LEN = 90               # LOG_DATA.data
PACKETS_PER_PUMP = 48       # per loop iteration (PX4: as many as the link's buffer takes)


def list_logs(root: Path) -> list[Path]:
    """The .ulg files under root/log/<day>/, oldest first."""
    base = Path(root) / "log"
    if not base.is_dir():
        return []
    return sorted(p for p in base.glob("*/*.ulg") if p.is_file() and not p.is_symlink())


class LogHandler:
    def __init__(self, root: Path, sysid: int, is_open=lambda path: False):
        self.root = Path(root)
        self.sysid = sysid
        self.is_open = is_open     # the flight log being written now (not erased under it)
        self._logs: list[Path] = []
        self._listing: tuple["Link", int, int] | None = None      # link, next id, last id
        self._sending = None       # (link, id, file, offset, remaining)

    def _for_us(self, msg) -> bool:
        return msg.target_system in (0, self.sysid)

    def handle(self, msg, link: "Link") -> None:
        kind = msg.get_type()
        if not self._for_us(msg):
            return
        if kind == "LOG_REQUEST_LIST":
            self._logs = list_logs(self.root)
            n = len(self._logs)
            first = min(msg.start, max(n - 1, 0))
            last = min(msg.end, max(n - 1, 0))
            self._listing = (link, first, last)
        elif kind == "LOG_REQUEST_DATA":
            self._request_data(msg, link)
        elif kind == "LOG_ERASE":
            self._stop()
            for path in list_logs(self.root):
                if not self.is_open(path):
                    path.unlink(missing_ok=True)
            self._logs = []
        elif kind == "LOG_REQUEST_END":
            self._stop()

    def _request_data(self, msg, link) -> None:
        if not self._logs:
            self._logs = list_logs(self.root)
        if msg.id >= len(self._logs):
            log.info("LOG_REQUEST_DATA for log %d of %d", msg.id, len(self._logs))
            return
        self._listing = None
        path = self._logs[msg.id]
        if self._sending is not None and self._sending[1] == msg.id:
            f = self._sending[2]
        else:
            self._stop()
            try:
                f = open(path, "rb")
            except OSError as exc:
                log.warning("cannot open %s: %s", path, exc)
                return
        size = path.stat().st_size
        remaining = 0 if msg.ofs >= size else min(size - msg.ofs, msg.count)
        self._sending = (link, msg.id, f, msg.ofs, remaining)

    def _stop(self) -> None:
        if self._sending is not None:
            self._sending[2].close()
        self._sending = None
        self._listing = None

    @property
    def busy(self) -> bool:
        return self._listing is not None or self._sending is not None

    def pump(self) -> None:
        """Send what is pending: the rest of a listing, a bounded number of LOG_DATA."""
        if self._listing is not None:
            link, i, last = self._listing
            n = len(self._logs)
            while True:
                size, date = 0, 0
                if i < n:
                    try:
                        st = self._logs[i].stat()
                        size, date = st.st_size, int(st.st_mtime)
                    except OSError:
                        pass
                link.send(link.mav.log_entry_encode(i, n, last, date, size))
                if i >= last:
                    break
                i += 1
            self._listing = None
        if self._sending is not None:
            link, log_id, f, ofs, remaining = self._sending
            for _ in range(PACKETS_PER_PUMP):
                f.seek(ofs)
                data = f.read(min(DATA_LEN, remaining))
                link.send(link.mav.log_data_encode(log_id, ofs, len(data),
                                                   data.ljust(DATA_LEN, b"\0")))
                ofs += len(data)
                remaining -= len(data)
                if len(data) < DATA_LEN or remaining == 0:
                    f.close()
                    self._sending = None
                    return
            self._sending = (link, log_id, f, ofs, remaining)

    def close(self) -> None:
        self._stop()
