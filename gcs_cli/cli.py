"""Ground station for the SITL quadrotor: vehicle actions, parameters, trajectory planning,
missions and ILC campaigns over MAVLink.

Every failure is one readable line naming the fix, and a non-zero exit."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from gcs_cli.args import EXIT_FILES, EXIT_INTERRUPTED, exit_code, exit_codes_text, mode_name
from gcs_cli.connection import DEFAULT_URL, GcsError, add_signing_argument, mavlink
from mavcore.process import output_closed
from mavcore.px4_mode import Mode


def _connect(args):
    from gcs_cli.connection import connect
    return connect(args.connect, timeout_s=args.timeout)


def cmd_status(args) -> int:
    from gcs_cli.telemetry import read_status
    vehicle = _connect(args)
    print(f"vehicle sysid {vehicle.sysid} on {vehicle.url}")
    print("\n".join(read_status(vehicle).lines()))
    return 0


def cmd_watch(args) -> int:
    from gcs_cli.telemetry import read_status
    vehicle = _connect(args)
    end = time.monotonic() + args.duration if args.duration else float("inf")
    tty = sys.stdout.isatty()
    while time.monotonic() < end:
        lines = read_status(vehicle, window_s=args.interval).lines()
        if tty:
            sys.stdout.write("\x1b[H\x1b[2J")
        print(f"vehicle sysid {vehicle.sysid} on {vehicle.url}  ({time.strftime('%H:%M:%S')})")
        print("\n".join(lines), flush=True)
    return 0


def cmd_action(args) -> int:
    from gcs_cli import action
    vehicle = _connect(args)
    name = args.command
    if name == "arm":
        action.arm(vehicle, args.force)
    elif name == "disarm":
        action.disarm(vehicle, args.force)
    elif name == "takeoff":
        action.takeoff(vehicle, args.altitude)
        hb = vehicle.last_heartbeat
        if hb is not None and not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
            print("takeoff: accepted; the vehicle is not armed, it takes off once armed "
                  "(`gcs arm`), as PX4 does")
            return 0
    elif name == "land":
        action.land(vehicle)
    elif name == "hold":
        action.hold(vehicle)
    elif name == "mode":
        mode = action.set_mode(vehicle, args.name)
        hb = vehicle.last_heartbeat
        if mode is Mode.OFFBOARD and hb is not None and \
                not hb.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
            # PX4 takes any mode while disarmed (commander/UserModeIntention.cpp) and checks
            # the setpoint stream only when arming
            print("mode: accepted; the vehicle is disarmed, and arming in Offboard needs a "
                  "setpoint stream (the offboard process), as PX4")
            return 0
    print(f"{name}: accepted")
    return 0


def cmd_param(args) -> int:
    from gcs_cli import param
    vehicle = _connect(args)
    compid = param.COMPONENTS[args.component]
    if args.param_command == "get":
        print(f"{args.name} = {param.get(vehicle, args.name, compid)}")
    elif args.param_command == "set":
        print(f"{args.name} = {param.set_(vehicle, args.name, args.value, compid)}")
    else:
        values = param.list_all(vehicle, compid)
        width = max(len(n) for n in values)
        for name, value in values.items():
            if not args.filter or args.filter.upper() in name:
                print(f"{name:<{width}}  {value}")
    return 0


def cmd_param_file(args) -> int:
    from gcs_cli import param_file
    if args.param_command == "load":
        param_file.parse(args.file)   # an unreadable or malformed file: said before connecting
    vehicle = _connect(args)
    if args.param_command == "save":
        n = param_file.save(vehicle, args.file)
        print(f"saved {n} parameters to {args.file}")
    else:
        diff = param_file.load(vehicle, args.file, args.dry_run)
        print(f"{'would set' if args.dry_run else 'set'} {len(diff)} parameters from {args.file}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="gcs", description=__doc__.split("\n\n")[0].replace("\n", " "),
        epilog="Start with `gcs demo`; docs/user-guide.md walks through the rest.\n\n"
               + exit_codes_text(), formatter_class=argparse.RawDescriptionHelpFormatter)
    add_signing_argument(ap, dest="signing_key_global")   # `gcs --signing-key FILE COMMAND`
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--connect", default=DEFAULT_URL, metavar="URL",
                        help=f"MAVLink URL of the vehicle's GCS link (default {DEFAULT_URL}, "
                             "where sitl-plant and PX4 SITL send, as QGroundControl listens)")
    common.add_argument("--timeout", type=float, default=5.0, metavar="S",
                        help="seconds to wait for the vehicle's heartbeat (default 5)")
    add_signing_argument(common)
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("status", parents=[common], help="show mode, armed, position, attitude, "
                       "battery once")
    p.set_defaults(fn=cmd_status)
    p = sub.add_parser("watch", parents=[common], help="show the status live until Ctrl-C")
    p.add_argument("--interval", type=float, default=1.0, metavar="S",
                   help="refresh period (default 1 s)")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    p.set_defaults(fn=cmd_watch)

    for name, text in (("arm", "arm the vehicle"), ("disarm", "disarm the vehicle")):
        p = sub.add_parser(name, parents=[common], help=text)
        p.add_argument("--force", action="store_true",
                       help="skip the checks (PX4 force, 21196); a forced disarm in air kills")
        p.set_defaults(fn=cmd_action)
    p = sub.add_parser("takeoff", parents=[common], help="take off and hold")
    p.add_argument("--altitude", type=float, metavar="M",
                   help="altitude above home (default: the vehicle's MIS_TAKEOFF_ALT)")
    p.set_defaults(fn=cmd_action)
    for name, text in (("land", "land here (auto-disarm after touchdown)"),
                       ("hold", "switch to Hold (loiter)")):
        p = sub.add_parser(name, parents=[common], help=text)
        p.set_defaults(fn=cmd_action)
    p = sub.add_parser("mode", parents=[common], help="switch flight mode")
    p.add_argument("name", type=mode_name, help="hold, offboard, land, rtl, takeoff, position, "
                                                "altitude, manual, acro, stabilized, ...")
    p.set_defaults(fn=cmd_action)

    p = sub.add_parser("param", help="get, set or list parameters of the plant or the offboard")
    psub = p.add_subparsers(dest="param_command", required=True, metavar="ACTION")
    for pname, text in (("get", "print one parameter"), ("set", "set one parameter"),
                        ("list", "print all parameters")):
        q = psub.add_parser(pname, parents=[common], help=text)
        q.add_argument("--component", choices=("plant", "offboard"), default="plant",
                       help="plant (compid 1, default) or offboard (compid 191, via the plant)")
        if pname in ("get", "set"):
            q.add_argument("name", help="parameter name, e.g. MIS_TAKEOFF_ALT")
        if pname == "set":
            q.add_argument("value", help="new value (integer for INT32 parameters)")
        if pname == "list":
            q.add_argument("--filter", metavar="TEXT", help="only names containing TEXT")
        q.set_defaults(fn=cmd_param)
    for pname, text in (("save", "save the plant's parameters to FILE (.params: QGroundControl, "
                                 ".parm: MAVProxy)"),
                        ("load", "load FILE (.params or .parm): every entry checked first, the "
                                 "diff shown, then the changes set")):
        q = psub.add_parser(pname, parents=[common], help=text)
        q.add_argument("file", type=Path, help="parameter file")
        if pname == "load":
            q.add_argument("--dry-run", action="store_true", help="check and show the diff only")
        q.set_defaults(fn=cmd_param_file)
    from gcs_cli.log_cli import add_log_commands
    add_log_commands(sub, common)
    from gcs_cli.fly import add_flight_mode_commands   # fly, orbit, follow
    add_flight_mode_commands(sub, common)
    p = sub.add_parser("trial", help="ILC campaigns: run, resume, list, show, compare, export")
    tsub = p.add_subparsers(dest="trial_command", required=True, metavar="ACTION")
    from gcs_cli.campaign_cli import add_campaign_commands
    from gcs_cli.compare import add_compare_command
    from gcs_cli.mission import add_mission_command
    from gcs_cli.plan import add_plan_command
    from gcs_cli.sweep_cli import add_sweep_command
    from gcs_cli.trial_view import add_trial_view_commands
    add_campaign_commands(sub, tsub, common)
    add_trial_view_commands(tsub)
    add_plan_command(sub, common)
    add_mission_command(sub, common)
    add_compare_command(sub, common)
    add_sweep_command(sub)
    from gcs_cli.reproduce import add_reproduce_command
    add_reproduce_command(sub)
    return ap


def main(argv: list[str] | None = None) -> int:
    try:
        return _run(build_parser(), argv)
    except BrokenPipeError:   # stdout's reader went away (`gcs trial list | head`, or --help)
        return output_closed()


def _run(ap: argparse.ArgumentParser, argv: list[str] | None) -> int:
    from gcs_cli.mission_cli import argv_with_fly
    from gcs_cli.sweep_cli import argv_with_action
    args = ap.parse_args(argv_with_fly(argv_with_action(
        list(sys.argv[1:] if argv is None else argv))))
    try:
        from gcs_cli.connection import use_signing_key
        use_signing_key(getattr(args, "signing_key", None) or args.signing_key_global)
        code = args.fn(args)
        sys.stdout.flush()   # a reader gone shows here, not at the interpreter's exit
        return code
    except OSError as exc:   # a file the command writes, not handled where it is written
        if exc.filename is None:
            raise
        print(f"gcs {args.command}: {exc.filename}: {exc.strerror}; fix: check the path and "
              "its permissions", file=sys.stderr)
        return EXIT_FILES
    except GcsError as exc:
        print(f"gcs {args.command}: {exc}", file=sys.stderr)
        return exit_code(exc)   # gcs_cli/args.py: the one table of exit codes
    except KeyboardInterrupt:
        print(f"gcs {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
