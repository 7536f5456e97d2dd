"""MAVSDK (4.x native binding): LogFiles lists and downloads the newest log, Ftp lists the log
directory and downloads a file, against a PX4-like vehicle.

    python mavsdk_logs.py udpin://0.0.0.0:14540 OUT_DIR

Prints one JSON object on the last stdout line (entries, the downloaded file, the listings);
exits 0 if it got that far.
"""
from __future__ import annotations

import asyncio
import json
import sys
from pathlib import Path

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.ftp import FtpAsync
from mavsdk.asyncio.plugins.log_files import LogFilesAsync


async def run(url: str, out: Path) -> dict:
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        drone = await mavsdk.first_autopilot(timeout_s=15.0)
        if drone is None:
            raise SystemExit("no autopilot discovered within 15 s")
        logs = LogFilesAsync(drone)
        entries = await asyncio.wait_for(logs.get_entries(), 15.0)
        newest = entries[-1]
        target = out / "mavsdk_download.ulg"
        async def download():
            async for _result, _progress in logs.download_log_file(newest, str(target)):
                pass
        await asyncio.wait_for(download(), 30.0)
        ftp = FtpAsync(drone)
        root = await asyncio.wait_for(ftp.list_directory("/log"), 15.0)
        dirs = [e.name for e in root.entries if e.entry_type == e.EntryType.DIRECTORY]
        listing = await asyncio.wait_for(ftp.list_directory(f"/log/{dirs[0]}"), 15.0)
        files = {e.name: e.size_bytes for e in listing.entries
                 if e.entry_type == e.EntryType.FILE}
        return {"entries": [{"id": e.id, "size": e.size_bytes, "date": e.date} for e in entries],
                "downloaded": str(target), "log_dirs": dirs, "day_files": files}


if __name__ == "__main__":
    print(json.dumps(asyncio.run(run(sys.argv[1], Path(sys.argv[2])))))
