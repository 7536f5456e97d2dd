"""The vehicle's files: its root directory, the flight logs written there (``ulog``), their
download over LOG_* (``log_handler``) and MAVLink FTP on the whole root (``ftp``), as PX4 keeps
its logs on the SD card and serves them with its logger, MavlinkLogHandler and MavlinkFTP.

The plant holds one VehicleFiles: ``update`` after each advance (open/close/write the flight log,
stream pending LOG_DATA and burst reads), ``handle`` for the LOG_* and FILE_TRANSFER_PROTOCOL
messages (the receiver's dispatch table), ``text`` for each STATUSTEXT, ``close`` at exit.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from mavcore.model.state import NO_EXTERNAL
from sitl_plant.firmware.ftp import FtpServer
from sitl_plant.firmware.log_handler import LogHandler
from sitl_plant.firmware.ulog import FlightLogger, ScenarioTap

if TYPE_CHECKING:
    from mavcore.link import Link
    from sitl_plant.simulator import Plant

MESSAGES = ("LOG_REQUEST_LIST", "LOG_REQUEST_DATA", "LOG_ERASE", "LOG_REQUEST_END",
            "FILE_TRANSFER_PROTOCOL")


class VehicleFiles:
    def __init__(self, plant: "Plant", root: Path, param_pck: bool = False):
        self.root = Path(root)
        (self.root / "log").mkdir(parents=True, exist_ok=True)
        plant.last_external = NO_EXTERNAL
        if not plant.scenario.is_empty:   # sim_disturbance: the inputs the physics got
            plant.scenario = ScenarioTap(plant.scenario, plant)
        self.flight_log = FlightLogger(plant, self.root)
        self.logs = LogHandler(self.root, plant.sysid, self._is_open)
        self.ftp = FtpServer(self.root, plant.sysid, plant.params, param_pck=param_pck)

    def _is_open(self, path: Path) -> bool:
        cur = self.flight_log.current
        return cur is not None and cur.path == path

    def handle(self, msg, link: "Link") -> None:
        if msg.get_type() == "FILE_TRANSFER_PROTOCOL":
            self.ftp.handle(msg, link)
        else:
            self.logs.handle(msg, link)
        self.pump()

    def pump(self) -> None:
        if self.logs.busy:
            self.logs.pump()
        if self.ftp.busy:
            self.ftp.pump()

    def update(self) -> None:
        self.flight_log.update()
        if self.logs.busy or self.ftp.busy:
            self.pump()

    def text(self, severity: int, text: str) -> None:
        self.flight_log.text(severity, text)

    def close(self) -> None:
        self.flight_log.close()
        self.logs.close()
        self.ftp.close()
