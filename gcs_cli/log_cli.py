"""`gcs log list|download|show`: the vehicle's flight logs (ULog) over LOG_* as PX4 serves them
(src/modules/mavlink/mavlink_log_handler.cpp), and a summary or the standard plots of a .ulg
(read with pyulog, PX4's reference reader). docs/logs.md."""
from __future__ import annotations

import sys
import time
from pathlib import Path

from gcs_cli.args import FilesError, UsageError
from gcs_cli.connection import GcsError, Vehicle

DATA_LEN = 90
QUIET_S = 0.5          # no LOG_DATA for this long: ask again from the first missing byte
TIMEOUT_S = 10.0       # nothing at all for this long: give up (the .part file stays: resume)


def entries(vehicle: Vehicle, timeout_s: float = 3.0) -> list:
    """The vehicle's LOG_ENTRYs, by id (empty: no logs)."""
    vehicle.conn.mav.log_request_list_send(vehicle.sysid, 1, 0, 0xFFFF)
    got: dict[int, object] = {}
    deadline = time.monotonic() + timeout_s
    total = None
    while time.monotonic() < deadline:
        m = vehicle.recv("LOG_ENTRY", 0.5 if total is not None else deadline - time.monotonic())
        if m is None:
            break
        total = m.num_logs
        if total == 0:
            return []
        got[m.id] = m
        if len(got) >= total:
            break
    if total is None:
        raise GcsError("the vehicle sent no LOG_ENTRY: is it a PX4 vehicle with logging?")
    return [got[i] for i in sorted(got)]


def cmd_list(vehicle: Vehicle) -> int:
    logs = entries(vehicle)
    if not logs:
        print("no logs on the vehicle (a log is written from arming to disarming)")
        return 0
    print(f"{'id':>3}  {'date (UTC)':<19}  {'size':>10}")
    for e in logs:
        date = time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(e.time_utc))
        print(f"{e.id:>3}  {date:<19}  {e.size:>10}")
    return 0


def download(vehicle: Vehicle, which: str, out: Path | None, progress=True) -> Path:
    logs = entries(vehicle)
    if not logs:
        raise GcsError("no logs on the vehicle to download")
    if which == "latest":
        entry = logs[-1]
    else:
        try:
            entry = next(e for e in logs if e.id == int(which))
        except (ValueError, StopIteration):
            raise UsageError(f"no log {which!r}: the vehicle has ids "
                             f"{', '.join(str(e.id) for e in logs)}; fix: one of them, or "
                             "latest (see `gcs log list`)") from None
    date = time.strftime("%Y-%m-%d_%H-%M-%S", time.gmtime(entry.time_utc))
    out = out or Path(f"log_{entry.id}_{date}.ulg")
    part = out.with_name(out.name + ".part")
    size = entry.size
    try:
        if out.is_dir():
            raise FilesError(f"{out} is a directory; fix: give a file name")
        f = open(part, "r+b" if part.exists() else "w+b")
    except OSError as exc:
        raise FilesError(f"cannot write {part}: {exc.strerror}; fix: check the path") from None
    with f:
        have = min(f.seek(0, 2), size)   # resume: what an earlier download left
        have -= have % DATA_LEN
        f.truncate(have)
        got = set(range(0, have, DATA_LEN))
        needed = set(range(0, size, DATA_LEN))
        mav = vehicle.conn.mav
        last_data = time.monotonic()
        shown = -1
        mav.log_request_data_send(vehicle.sysid, 1, entry.id, have, 0xFFFFFFFF)
        while got < needed:
            m = vehicle.recv("LOG_DATA", QUIET_S, lambda m: m.id == entry.id)
            now = time.monotonic()
            if m is None:
                if now - last_data > TIMEOUT_S:
                    raise GcsError(f"log {entry.id}: no data for {TIMEOUT_S:g} s at "
                                   f"{len(got) * DATA_LEN}/{size} bytes; run the same "
                                   "command again to resume")
                first = min(needed - got)
                mav.log_request_data_send(vehicle.sysid, 1, entry.id, first, 0xFFFFFFFF)
                continue
            last_data = now
            if m.count:
                f.seek(m.ofs)
                f.write(bytes(m.data[:m.count]))
                got.add(m.ofs)
            pct = int(100 * len(got) / max(1, len(needed)))
            if progress and pct != shown and pct % 10 == 0:
                shown = pct
                print(f"\rlog {entry.id}: {pct:3d}% of {size} bytes", end="", file=sys.stderr)
        mav.log_request_end_send(vehicle.sysid, 1)
        f.truncate(size)
    if progress:
        print(file=sys.stderr)
    part.replace(out)
    return out


def show(path: Path, plot: Path | None) -> int:
    try:
        from pyulog import ULog
    except ImportError:
        raise GcsError("reading .ulg needs pyulog; fix: pip install pyulog") from None
    try:
        ulog = ULog(str(path))
    except (OSError, Exception) as exc:   # pyulog raises several kinds on a bad file
        if isinstance(exc, FileNotFoundError):
            raise FilesError(f"{path}: no such file; fix: check the path") from None
        raise UsageError(f"{path}: not a ULog file ({exc}); fix: give a .ulg") from None
    dur = (ulog.last_timestamp - ulog.start_timestamp) * 1e-6
    print(f"{path}: {dur:.1f} s from t = {ulog.start_timestamp * 1e-6:.3f} s (sim time)")
    for key in ("sys_name", "ver_sw", "airframe", "sim_scenario"):
        if key in ulog.msg_info_dict:
            print(f"  {key}: {ulog.msg_info_dict[key]}")
    print(f"  parameters: {len(ulog.initial_parameters)}, changed in flight: "
          f"{len(ulog.changed_parameters)}")
    for d in sorted(ulog.data_list, key=lambda d: d.name):
        print(f"  {d.name:<28} {len(d.data['timestamp']):>6} samples")
    for m in ulog.logged_messages:
        print(f"  {m.timestamp * 1e-6:9.3f} s  {m.message}")
    if plot is not None:
        _plot(ulog, plot)
        print(f"plots: {plot}")
    return 0


def _plot(ulog, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    def topic(name):
        try:
            return ulog.get_dataset(name).data
        except (KeyError, IndexError, ValueError):
            return None

    def euler(d, prefix):
        w, x, y, z = (d[f"{prefix}[{i}]"] for i in range(4))
        roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1, 1))
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return roll, pitch, yaw

    fig, axes = plt.subplots(3, 1, figsize=(9, 10), sharex=True)
    att, sp = topic("vehicle_attitude"), topic("vehicle_attitude_setpoint")
    if att is not None:
        t = att["timestamp"] * 1e-6
        for angles, label, style in ((euler(att, "q"), "", "-"),):
            for a, n in zip(angles, ("roll", "pitch", "yaw")):
                axes[0].plot(t, np.degrees(a), style, label=n)
    if sp is not None:
        t = sp["timestamp"] * 1e-6
        for a, n in zip(euler(sp, "q_d"), ("roll", "pitch", "yaw")):
            axes[0].plot(t, np.degrees(a), "--", label=f"{n} setpoint")
    axes[0].set_ylabel("attitude (deg)")
    pos, traj = topic("vehicle_local_position"), topic("trajectory_setpoint")
    if pos is not None:
        for k in ("x", "y", "z"):
            axes[1].plot(pos["timestamp"] * 1e-6, pos[k], label=k)
    if traj is not None:
        for i, k in enumerate("xyz"):
            axes[1].plot(traj["timestamp"] * 1e-6, traj[f"position[{i}]"], "--",
                         label=f"{k} setpoint")
    axes[1].set_ylabel("position NED (m)")
    mot = topic("actuator_motors")
    if mot is not None:
        for i in range(4):
            axes[2].plot(mot["timestamp"] * 1e-6, mot[f"control[{i}]"], label=f"motor {i + 1}")
    axes[2].set_ylabel("motor command")
    axes[2].set_xlabel("time (s, sim)")
    for ax in axes:
        ax.grid(True)
        ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    try:
        fig.savefig(out, dpi=90)
    except OSError as exc:
        raise FilesError(f"cannot write {out}: {exc.strerror}; fix: check the path") from None
    finally:
        plt.close(fig)


def add_log_commands(sub, common) -> None:
    p = sub.add_parser("log", help="the vehicle's flight logs (ULog): list, download, show")
    lsub = p.add_subparsers(dest="log_command", required=True, metavar="ACTION")
    q = lsub.add_parser("list", parents=[common], help="list the logs on the vehicle")
    q.set_defaults(fn=run)
    q = lsub.add_parser("download", parents=[common],
                        help="download a log over MAVLink (LOG_*), resuming a partial one")
    q.add_argument("id", help="log id from `gcs log list`, or latest")
    q.add_argument("--out", type=Path, metavar="FILE",
                   help="where to write it (default log_ID_DATE.ulg here)")
    q.set_defaults(fn=run)
    q = lsub.add_parser("show", help="summarise a .ulg (topics, info, messages)")
    q.add_argument("file", type=Path, help="a .ulg file")
    q.add_argument("--plot", nargs="?", const=True, metavar="PNG",
                   help="also write the standard plots (attitude vs setpoint, position, motor "
                        "outputs) to PNG (default FILE.png)")
    q.set_defaults(fn=run)


def run(args) -> int:
    if args.log_command == "show":
        plot = None
        if args.plot is True:
            plot = args.file.with_suffix(".png")
        elif args.plot:
            plot = Path(args.plot)
        return show(args.file, plot)
    from gcs_cli.connection import connect
    vehicle = connect(args.connect, args.timeout)
    try:
        if args.log_command == "list":
            return cmd_list(vehicle)
        out = download(vehicle, args.id, args.out)
        print(f"downloaded {out} ({out.stat().st_size} bytes)")
        return 0
    finally:
        vehicle.close()
