"""A MAVSDK-Python script as PX4 users write it for the gRPC wrapper (PyPI `mavsdk<4`, whose
bundled `mavsdk_server` is MAVSDK's C++), in the style of MAVSDK-Python's own examples
(logfile_download.py, ftp_list_dir.py, ftp_download_file.py): connect, list the vehicle's logs
with LogFiles and download the newest, then list the log directory with Ftp and download the
same file over FTP (burst read).

    python log_files_ftp.py udpin://127.0.0.1:14540 OUT_DIR GRPC_PORT

GRPC_PORT: the port of its mavsdk_server (50051 by default in MAVSDK; a test gives each run its
own). Prints "-- ..." progress lines, one JSON line (the entries, the downloaded files, the
listings) and "PASS"; exits non-zero with the reason on failure.
"""
import asyncio
import sys
from pathlib import Path

from mavsdk import System

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))   # the native scripts' steps
from client_steps import StepFailed, report  # noqa: E402


async def within(coro, timeout_s, what):
    try:
        return await asyncio.wait_for(coro, timeout_s)
    except asyncio.TimeoutError:
        raise StepFailed(f"no {what} within {timeout_s} s") from None


async def first(aiter, predicate):
    async for item in aiter:
        if predicate(item):
            return item


async def drain(aiter):
    last = None
    async for item in aiter:
        last = item
    return last


async def run(url: str, out: Path, grpc_port: int) -> dict:
    drone = System(port=grpc_port)
    await drone.connect(system_address=url)
    print("-- waiting for the vehicle", flush=True)
    await within(first(drone.core.connection_state(), lambda s: s.is_connected), 20,
                 "connection")

    entries = await within(drone.log_files.get_entries(), 20, "log entries")
    print(f"-- {len(entries)} log(s): " + ", ".join(
        f"{e.id} {e.date} {e.size_bytes} B" for e in entries), flush=True)
    if not entries:
        raise StepFailed("the vehicle lists no logs")
    newest = entries[-1]
    log_target = out / f"grpc_log_{newest.id}.ulg"
    await within(drain(drone.log_files.download_log_file(newest, str(log_target))), 60,
                 "end of the log download")
    print(f"-- downloaded log {newest.id} to {log_target}", flush=True)

    root = await within(drone.ftp.list_directory("/log"), 20, "FTP listing of /log")
    # MAVSDK's ListDirectoryData: the names of the directories and of the files
    days = sorted(d for d in root.dirs if d not in (".", ".."))
    if not days:
        raise StepFailed(f"no day directory under /log: {root}")
    day = await within(drone.ftp.list_directory(f"/log/{days[-1]}"), 20,
                       f"FTP listing of /log/{days[-1]}")
    files = sorted(day.files)
    if not files:
        raise StepFailed(f"no file under /log/{days[-1]}: {day}")
    newest_file = files[-1]
    ftp_dir = out / "ftp"
    ftp_dir.mkdir(exist_ok=True)
    await within(drain(drone.ftp.download(f"/log/{days[-1]}/{newest_file}", str(ftp_dir),
                                          True)), 60, "end of the FTP download")
    print(f"-- FTP: downloaded /log/{days[-1]}/{newest_file}", flush=True)
    return {"entries": [{"id": e.id, "size": e.size_bytes, "date": e.date} for e in entries],
            "downloaded": str(log_target), "log_dirs": days, "day_files": files,
            "ftp_downloaded": str(ftp_dir / newest_file)}


def main() -> int:
    url, out, grpc_port = sys.argv[1], Path(sys.argv[2]), int(sys.argv[3])
    return report(run(url, out, grpc_port))


if __name__ == "__main__":
    sys.exit(main())
